// Calibration and self-test of the instruction-count helper (port/cortex-m/sc_icount.h)
// under QEMU -icount shift=7. Prints the numbers quoted in benchmarks/port/RESULTS.md and
// a PASS line only if the helper measures a loop of known length exactly.
#include <stdint.h>
#include <stdio.h>

#include "sc_icount.h"

// A hand-written loop of exactly 3 instructions per iteration (mla, subs, bne), so the
// difference between n and 2n iterations is exactly 3n instructions, independent of
// compiler flags. TOL_ICOUNT_INSTR: the tick-to-instruction rounding (1 tick = 0.3125
// instructions) of two measurements.
#define LOOP_N 1000u
#define INSTR_PER_ITER 3u
#define TOL_ICOUNT_INSTR 1u
#define MAC_N 1000
// Long enough for several SysTick wraps (a wrap is 2^24 ticks = 5.24 M instructions).
#define LONG_LOOP_N 4000000u

static void asm_loop(void *arg)
{
    const uint32_t n = *(const uint32_t *)arg;
    uint32_t acc = 0u;
    uint32_t cnt = n;
    __asm__ volatile("1:\n"
                     "mla %0, %1, %1, %0\n"
                     "subs %1, %1, #1\n"
                     "bne 1b\n"
                     : "+r"(acc), "+r"(cnt)
                     :
                     : "cc");
    (void)acc;
}

static double g_mac_a[MAC_N];
static double g_mac_b[MAC_N];
static volatile double g_mac_sink;

// 1000 double multiply-adds in plain C (vmul + vadd on the M7: -ffp-contract=off, no FMA;
// software double on the M4F).
static void c_mac(void *arg)
{
    (void)arg;
    double s = 0.0;
    for (int i = 0; i < MAC_N; ++i) {
        s += g_mac_a[i] * g_mac_b[i];
    }
    g_mac_sink = s;
}

static void c_empty(void *arg)
{
    (void)arg;
}

static uint64_t diff_u64(uint64_t a, uint64_t b)
{
    return a > b ? a - b : b - a;
}

int main(void)
{
    if (sc_icount_init() != 0) {
        (void)printf("icount: SysTick does not advance 3.2 ticks per instruction "
                     "(run QEMU with -icount shift=7)\n");
        return 1;
    }
    for (int i = 0; i < MAC_N; ++i) {
        g_mac_a[i] = 1.0 + (double)i * 1e-3;
        g_mac_b[i] = 2.0 - (double)i * 1e-3;
    }
    uint32_t n1 = LOOP_N;
    uint32_t n2 = 2u * LOOP_N;
    const uint64_t i1 = sc_icount_measure(asm_loop, &n1);
    const uint64_t i2 = sc_icount_measure(asm_loop, &n2);
    const uint64_t i2_again = sc_icount_measure(asm_loop, &n2);
    uint32_t n_long = LONG_LOOP_N;
    const uint64_t i_long = sc_icount_measure(asm_loop, &n_long);
    const uint64_t empty = sc_icount_measure(c_empty, NULL);
    const uint64_t mac = sc_icount_measure(c_mac, NULL);
    (void)printf("icount: empty call overhead (subtracted) = %lu instructions\n",
                 (unsigned long)sc_icount_empty_call());
    (void)printf("icount: empty call after subtraction = %lu instructions\n",
                 (unsigned long)empty);
    (void)printf("icount: asm loop %lu iterations = %lu, %lu iterations = %lu instructions\n",
                 (unsigned long)n1, (unsigned long)i1, (unsigned long)n2, (unsigned long)i2);
    (void)printf("icount: asm loop %lu iterations = %lu instructions (%lu SysTick wraps)\n",
                 (unsigned long)n_long, (unsigned long)i_long,
                 (unsigned long)(i_long * 16u / 5u >> 24));
    (void)printf("icount: 1000 double multiply-adds (C loop) = %lu instructions\n",
                 (unsigned long)mac);
    const uint64_t expect = (uint64_t)INSTR_PER_ITER * LOOP_N;
    int ok = 1;
    if (diff_u64(i2 - i1, expect) > TOL_ICOUNT_INSTR) {
        (void)printf("icount FAIL: %lu extra iterations cost %lu, expected %lu\n",
                     (unsigned long)LOOP_N, (unsigned long)(i2 - i1), (unsigned long)expect);
        ok = 0;
    }
    // The same fixed entry/exit instructions (i1 - 3 LOOP_N) around a multi-wrap loop.
    const uint64_t expect_long = (uint64_t)INSTR_PER_ITER * LONG_LOOP_N + (i1 - expect);
    if (diff_u64(i_long, expect_long) > TOL_ICOUNT_INSTR) {
        (void)printf("icount FAIL: %lu iterations measured %lu, expected %lu (wrap counting)\n",
                     (unsigned long)LONG_LOOP_N, (unsigned long)i_long,
                     (unsigned long)expect_long);
        ok = 0;
    }
    if (diff_u64(i2, i2_again) > TOL_ICOUNT_INSTR || empty > TOL_ICOUNT_INSTR) {
        (void)printf("icount FAIL: not repeatable (%lu vs %lu, empty %lu)\n",
                     (unsigned long)i2, (unsigned long)i2_again, (unsigned long)empty);
        ok = 0;
    }
    if (ok) {
        (void)printf("PASS icount calibration\n");
    }
    return ok ? 0 : 1;
}
