// Bit-identity battery: the same program runs on the host and as Cortex-M firmware under
// QEMU and prints every result as the exact bits of the double; CTest compares the two
// outputs line by line (tests/golden/compare_golden.py). Strict C11 with
// -ffp-contract=off makes the library's arithmetic identical on both.
//
// Adding lines for a module: create tests/golden/golden_<module>.c defining
//     void sc_golden_battery_<module>(void)
// that computes fixed inputs (no files: sc_rng_t from sc_test.h or literals) and calls
// sc_golden_f64/_f64s/_i64 for every output. CMake finds the file by its name; nothing
// else to register. Keys must be unique within the battery.
//
// Results that pass through a libm transcendental (sin, cos, atan2, exp, log, ...) are
// emitted with the _libm variants: glibc and newlib implement those functions
// differently (both within about 1 ulp), so such values are compared to a tolerance
// (compare_golden.py TOL_LIBM_ABS) instead of bit for bit. Everything built from
// + - * / and sqrt (IEEE-754 exact on both) must be bit-identical.
#ifndef SC_GOLDEN_H
#define SC_GOLDEN_H

#include <stddef.h>

/** One double as `<battery>/<key> <16 hex digits of its IEEE-754 bits>`. */
void sc_golden_f64(const char *key, double v);
/** n doubles as `<key>.<i>` lines, i = 0..n-1. */
void sc_golden_f64s(const char *key, const double *v, size_t n);
/** A result that depends on libm transcendentals: `<battery>/<key> ~<16 hex digits>`. */
void sc_golden_f64_libm(const char *key, double v);
/** n such results. */
void sc_golden_f64s_libm(const char *key, const double *v, size_t n);
/** One integer (a status code, a count; 32-bit on the target) as `<battery>/<key> i<decimal>`. */
void sc_golden_i64(const char *key, long v);
/** Key buffer helper: writes "<prefix>.<i>" into buf (size >= 64) and returns buf. */
const char *sc_golden_key(char *buf, const char *prefix, unsigned i);

#endif
