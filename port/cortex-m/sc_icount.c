// Instruction counts from SysTick under QEMU -icount shift=7 (see sc_icount.h).
#include "sc_icount.h"

#include <stddef.h>

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define SCB_ICSR (*(volatile uint32_t *)0xE000ED04u)
#define SYST_CSR_ENABLE 1u
#define SYST_CSR_TICKINT 2u
#define SYST_CSR_CLKSOURCE_CPU 4u
#define SCB_ICSR_PENDSTSET (1u << 26)
#define SYST_RELOAD 0xFFFFFFu
#define TICKS_PER_WRAP (1ull << 24)
// 25 MHz SysTick x 128 ns per instruction = 3.2 = 16/5 ticks per instruction.
#define TICKS_NUM 5u
#define TICKS_DEN 16u
// Plausibility of the calibration loop (CALIB_ITER iterations of a few instructions).
#define CALIB_ITER 1000u
#define CALIB_MIN_INSTR_PER_ITER 2u
#define CALIB_MAX_INSTR_PER_ITER 20u

void SysTick_Handler(void);

#define SYSTICK_HANDLER_INSTR 5u

// Used from the SysTick handler's assembly.
volatile uint32_t sc_icount_wraps;
static uint64_t g_empty_instr;

// Written in assembly so its cost is exactly SYSTICK_HANDLER_INSTR instructions whatever
// the compiler flags; measure_raw() subtracts it once per wrap inside a measurement.
__attribute__((naked)) void SysTick_Handler(void)
{
    __asm__ volatile("ldr r0, =sc_icount_wraps\n"
                     "ldr r1, [r0]\n"
                     "adds r1, r1, #1\n"
                     "str r1, [r0]\n"
                     "bx lr\n");
}

uint64_t sc_icount_ticks(void)
{
    uint32_t w;
    uint32_t v;
    uint32_t pending;
    do {
        w = sc_icount_wraps;
        v = SYST_CVR;
        pending = SCB_ICSR & SCB_ICSR_PENDSTSET;
    } while (w != sc_icount_wraps);
    // The counter reloaded but its interrupt has not run yet: a value read after the
    // reload (high) already belongs to the next wrap.
    if (pending != 0u && v > SYST_RELOAD / 2u) {
        ++w;
    }
    return (uint64_t)w * TICKS_PER_WRAP + (uint64_t)(SYST_RELOAD - v);
}

uint64_t sc_icount_ticks_to_instructions(uint64_t ticks)
{
    return (ticks * TICKS_NUM + TICKS_DEN / 2u) / TICKS_DEN;
}

__attribute__((noinline)) static void empty_call(void *arg)
{
    (void)arg;
}

// Not inlined, and the callee read through a volatile, so the empty-call calibration and
// every later measurement execute exactly the same instruction sequence around fn.
__attribute__((noinline)) static uint64_t measure_raw(sc_icount_fn_t fn, void *arg)
{
    volatile sc_icount_fn_t call = fn;
    const uint64_t t0 = sc_icount_ticks();
    call(arg);
    const uint64_t t1 = sc_icount_ticks();
    const uint64_t wraps = (t1 / TICKS_PER_WRAP) - (t0 / TICKS_PER_WRAP);
    const uint64_t instr = sc_icount_ticks_to_instructions(t1 - t0);
    const uint64_t handlers = wraps * SYSTICK_HANDLER_INSTR;
    return instr > handlers ? instr - handlers : 0u;
}

__attribute__((noinline)) static void calib_loop(void *arg)
{
    volatile uint32_t *n = arg;
    for (uint32_t i = 0u; i < CALIB_ITER; ++i) {
        *n = *n + 1u;
    }
}

int sc_icount_init(void)
{
    SYST_CSR = 0u;
    sc_icount_wraps = 0u;
    SYST_RVR = SYST_RELOAD;
    SYST_CVR = 0u;
    SYST_CSR = SYST_CSR_CLKSOURCE_CPU | SYST_CSR_TICKINT | SYST_CSR_ENABLE;
    __asm__ volatile("cpsie i" ::: "memory");
    g_empty_instr = measure_raw(empty_call, NULL);
    uint32_t n = 0u;
    const uint64_t loop = measure_raw(calib_loop, &n);
    if (loop < (uint64_t)CALIB_ITER * CALIB_MIN_INSTR_PER_ITER ||
        loop > (uint64_t)CALIB_ITER * CALIB_MAX_INSTR_PER_ITER) {
        return -1;
    }
    return 0;
}

uint64_t sc_icount_empty_call(void)
{
    return g_empty_instr;
}

uint64_t sc_icount_measure(sc_icount_fn_t fn, void *arg)
{
    const uint64_t raw = measure_raw(fn, arg);
    return raw > g_empty_instr ? raw - g_empty_instr : 0u;
}
