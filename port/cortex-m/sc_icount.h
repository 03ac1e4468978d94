/**
 * @file sc_icount.h
 * @brief Deterministic instruction counts for firmware benchmarks under QEMU.
 *
 * QEMU models no cycle counter (DWT CYCCNT reads 0). Run the firmware with
 * `-icount shift=7` (starcal_firmware_add_test(... ICOUNT)): every guest instruction
 * then takes 128 ns of virtual time and SysTick, clocked at 25 MHz on the mps2 boards,
 * advances 3.2 ticks per instruction, so instructions = ticks / 3.2. SysTick is 24-bit;
 * its interrupt counts the wraps, so a measurement can be any length (the handler's 5
 * instructions per wrap, one every 5.24 M instructions, are subtracted). The overhead of
 * the measurement itself (an empty call) is measured by sc_icount_init() and subtracted.
 * Without -icount, SysTick follows host time and the numbers mean nothing:
 * sc_icount_init() times a calibration loop and returns -1 when the tick rate is not
 * the -icount one.
 *
 * Example:
 * ```c
 * static void run_once(void *arg) { (void)starcal_q_mul(...); }
 * int main(void) {
 *     if (sc_icount_init() != 0) return 1;
 *     printf("q_mul: %lu instructions\n", (unsigned long)sc_icount_measure(run_once, NULL));
 *     return 0;
 * }
 * ```
 */
#ifndef SC_ICOUNT_H
#define SC_ICOUNT_H

#include <stdint.h>

/** Function measured by sc_icount_measure(). */
typedef void (*sc_icount_fn_t)(void *arg);

/**
 * @brief Start SysTick free-running (reload 2^24 - 1, processor clock, wrap interrupt)
 * and measure the empty-call overhead. Call once before measuring.
 * @return 0; -1 if the tick rate is not the -icount shift=7 rate (QEMU run without
 * -icount shift=7, or real hardware, where the helper does not apply).
 */
int sc_icount_init(void);

/** @brief SysTick ticks since sc_icount_init() (wraps included). */
uint64_t sc_icount_ticks(void);

/** @brief Ticks to instructions at -icount shift=7 (ticks / 3.2, rounded). */
uint64_t sc_icount_ticks_to_instructions(uint64_t ticks);

/** @brief Instructions of one call fn(arg), minus those of an empty call. */
uint64_t sc_icount_measure(sc_icount_fn_t fn, void *arg);

/** @brief Instructions of an empty call as measured by sc_icount_init() (the overhead
 * sc_icount_measure() subtracts). */
uint64_t sc_icount_empty_call(void);

#endif
