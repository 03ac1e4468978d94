// libFuzzer: the catalogue blob parser. The input is the blob; when it parses (CRC and
// layout consistent), queries with directions and ranges from the tail of the input must
// return statuses and in-range indices only. Odd-sized inputs get their trailing CRC
// recomputed first, so that the layout and content checks behind the CRC are fuzzed too
// (a real corruption would have to defeat the CRC to reach them).
#include <math.h>

#include "fuzz_common.h"
#include "starcal_catalog.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static uint8_t fixed[1u << 20];
    if (size >= 8u && size <= sizeof fixed && (size & 1u)) {
        memcpy(fixed, data, size);
        const uint32_t crc = starcal_catalog_crc32(fixed, size - 4u);
        for (unsigned i = 0; i < 4u; ++i) {
            fixed[size - 4u + i] = (uint8_t)(crc >> (8u * i));
        }
        data = fixed;
    }
    starcal_catalog_t cat;
    memset(&cat, 0, sizeof cat);
    if (starcal_catalog_init(&cat, data, size) != STARCAL_OK) {
        FZ_REQUIRE(cat.valid == 0);
        return 0;
    }
    starcal_catalog_info_t info;
    FZ_REQUIRE(starcal_catalog_info(&cat, &info) == STARCAL_OK);
    fz_t f = {data, size, size > 64u ? size - 64u : 0u};
    for (int q = 0; q < 4; ++q) {
        double u[3] = {fz_double(&f, 1.0), fz_double(&f, 1.0), fz_double(&f, 1.0)};
        uint16_t out[64];
        size_t n = 0;
        const starcal_status_t st =
            starcal_catalog_cone(&cat, u, fz_double(&f, 0.5), out, 64u, &n);
        if (st == STARCAL_OK) {
            FZ_REQUIRE(n <= 64u);
            for (size_t i = 0; i < n; ++i) {
                double v[3];
                FZ_REQUIRE(starcal_catalog_unit(&cat, out[i], v) == STARCAL_OK);
            }
        }
        uint32_t first = 0;
        uint32_t count = 0;
        if (starcal_catalog_pair_range(&cat, fz_double(&f, 0.3), fz_double(&f, 0.3), &first,
                                       &count) == STARCAL_OK) {
            for (uint32_t k = 0; k < count && k < 16u; ++k) {
                starcal_catalog_pair_t pr;
                double c = 0.0;
                FZ_REQUIRE(starcal_catalog_pair(&cat, first + k, &pr, &c) == STARCAL_OK);
            }
        }
        starcal_catalog_star_t s;
        (void)starcal_catalog_star(&cat, fz_u16(&f), &s);
        uint16_t idx = 0;
        (void)starcal_catalog_find_hip(&cat, fz_u32(&f), &idx);
    }
    return 0;
}
