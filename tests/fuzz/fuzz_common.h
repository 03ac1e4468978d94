// Shared helpers of the libFuzzer targets (tests/fuzz, issue #10): a byte reader that
// never reads past the input (missing bytes are 0) and the small embedded catalogue.
#ifndef STARCAL_FUZZ_COMMON_H
#define STARCAL_FUZZ_COMMON_H

#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct fz {
    const uint8_t *p;
    size_t n;
    size_t i;
} fz_t;

static inline uint8_t fz_u8(fz_t *f)
{
    return f->i < f->n ? f->p[f->i++] : 0u;
}
static inline uint16_t fz_u16(fz_t *f)
{
    const uint16_t lo = fz_u8(f);
    return (uint16_t)(lo | (uint16_t)(fz_u8(f) << 8));
}
static inline uint32_t fz_u32(fz_t *f)
{
    const uint32_t lo = fz_u16(f);
    return lo | ((uint32_t)fz_u16(f) << 16);
}
static inline uint64_t fz_u64(fz_t *f)
{
    const uint64_t lo = fz_u32(f);
    return lo | ((uint64_t)fz_u32(f) << 32);
}
// Raw IEEE bits (NaN, Inf, denormals, huge values all reachable).
static inline double fz_raw_double(fz_t *f)
{
    const uint64_t b = fz_u64(f);
    double d;
    memcpy(&d, &b, sizeof d);
    return d;
}
// Mostly plausible values with hostile ones mixed in: the selector byte picks.
static inline double fz_double(fz_t *f, double scale)
{
    const uint8_t sel = fz_u8(f);
    if (sel < 200u) {
        return scale * ((double)(int16_t)fz_u16(f) / 32768.0);
    }
    return fz_raw_double(f);
}
static inline int fz_done(const fz_t *f)
{
    return f->i >= f->n;
}

// A failed property: abort so that libFuzzer records the input as a crash.
#define FZ_REQUIRE(cond)                                                                  \
    do {                                                                                  \
        if (!(cond)) {                                                                    \
            abort();                                                                      \
        }                                                                                 \
    } while (0)

#endif
