// Little-endian reads from a byte buffer (the catalogue blob's encoding,
// docs/catalog.md), independent of the host's byte order and alignment. Private to lib/.
#ifndef STARCAL_LE_BYTES_H
#define STARCAL_LE_BYTES_H

#include <stdint.h>
#include <string.h>

static inline uint16_t starcal_le16(const uint8_t *p)
{
    return (uint16_t)((uint16_t)p[0] | (uint16_t)((uint16_t)p[1] << 8));
}

static inline uint32_t starcal_le32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) |
           ((uint32_t)p[3] << 24);
}

// An IEEE 754 binary64 stored little-endian.
static inline double starcal_le64_double(const uint8_t *p)
{
    const uint64_t lo = starcal_le32(p);
    const uint64_t hi = starcal_le32(p + 4);
    const uint64_t bits = lo | (hi << 32);
    double d;
    memcpy(&d, &bits, sizeof d);
    return d;
}

#endif
