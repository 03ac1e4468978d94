// Shared test helpers. Tests use only this subset of the CMocka API so that the same
// source also builds against the firmware runner (tests/firmware/sc_cmocka_shim.h):
// cmocka_unit_test, cmocka_run_group_tests, assert_true, assert_false,
// assert_int_equal, assert_int_not_equal, assert_null, assert_non_null,
// assert_memory_equal, fail_msg, print_message — plus SC_ASSERT_NEAR below.
#ifndef SC_TEST_H
#define SC_TEST_H

#ifdef SC_FIRMWARE_TEST
#include "sc_cmocka_shim.h"
#else
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#endif

#include <math.h>

/** |a - b| <= tol, with a message naming both values; NaN fails. */
#define SC_ASSERT_NEAR(a, b, tol)                                                         \
    do {                                                                                  \
        const double sc_a_ = (a);                                                         \
        const double sc_b_ = (b);                                                         \
        const double sc_t_ = (tol);                                                       \
        if (!(fabs(sc_a_ - sc_b_) <= sc_t_)) {                                            \
            fail_msg("%s = %.17g vs %s = %.17g: |diff| %.3g > tol %.3g", #a, sc_a_, #b,   \
                     sc_b_, fabs(sc_a_ - sc_b_), sc_t_);                                  \
        }                                                                                 \
    } while (0)

/** Deterministic xorshift64* generator for property tests (no libc rand state). */
typedef struct {
    uint64_t s;
} sc_rng_t;

static inline double sc_rng_uniform(sc_rng_t *r)
{
    r->s ^= r->s >> 12;
    r->s ^= r->s << 25;
    r->s ^= r->s >> 27;
    const uint64_t x = r->s * 2685821657736338717ull;
    return (double)(x >> 11) * (1.0 / 9007199254740992.0);
}

static inline double sc_rng_range(sc_rng_t *r, double lo, double hi)
{
    return lo + (hi - lo) * sc_rng_uniform(r);
}

#endif
