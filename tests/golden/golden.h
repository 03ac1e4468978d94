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
// Every value must be bit-identical: lib computes its transcendentals with its own
// elementary functions (lib/src/elem.c: +, -, *, /, sqrt, floor only), not with libm,
// whose glibc and newlib versions differ in the last bit. (Values once marked `~` as libm
// results and compared to a tolerance; compare_golden.py now refuses any such line.)
#ifndef SC_GOLDEN_H
#define SC_GOLDEN_H

#include <stddef.h>

/** One double as `<battery>/<key> <16 hex digits of its IEEE-754 bits>`. */
void sc_golden_f64(const char *key, double v);
/** n doubles as `<key>.<i>` lines, i = 0..n-1. */
void sc_golden_f64s(const char *key, const double *v, size_t n);
/** One integer (a status code, a count; 32-bit on the target) as `<battery>/<key> i<decimal>`. */
void sc_golden_i64(const char *key, long v);
/** Key buffer helper: writes "<prefix>.<i>" into buf (size >= 64) and returns buf. */
const char *sc_golden_key(char *buf, const char *prefix, unsigned i);

#endif
