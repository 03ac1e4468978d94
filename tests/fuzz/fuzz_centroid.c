// libFuzzer: the centroider on arbitrary frames and sizes. Header bytes choose width,
// height (1..300), stride padding, bit depth (8..16) and tile/threshold settings; the
// remaining bytes are the pixels (repeated to fill the frame). Properties: every call
// returns a status; on success every spot is finite, at most `cap` are returned, and
// every centre lies within the frame grown by the refinement window's half-size
// (STARCAL_CENTROID_MAX_FIT_HALF): the Gaussian fit of a spot cut by the frame edge may
// legitimately put the centre just outside (seed edge_spot_outside: 1.2 px beyond the
// last row, found by this fuzzer).
#include <math.h>

#include "fuzz_common.h"
#include "starcal_centroid.h"

static starcal_centroid_ctx_t g_ctx;
static uint16_t g_px[300 * 316];

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_t f = {data, size, 0};
    const uint32_t w = 1u + fz_u8(&f) % 300u;
    const uint32_t h = 1u + fz_u8(&f) % 300u;
    const uint32_t pad = fz_u8(&f) % 16u;
    const uint8_t depth = (uint8_t)(8u + fz_u8(&f) % 10u);  // 8..17: 17 is invalid
    starcal_centroid_config_t cfg;
    starcal_centroid_config_default(&cfg);
    const uint8_t k = fz_u8(&f);
    if (k & 1u) cfg.tile_px = (uint16_t)(fz_u16(&f) % 600u);
    if (k & 2u) cfg.sample_step_px = (uint16_t)(fz_u8(&f) % 20u);
    if (starcal_centroid_init(&g_ctx, &cfg) != STARCAL_OK) {
        return 0;  // refused configuration: nothing more to test
    }
    const size_t rest = size > f.i ? size - f.i : 0u;
    const uint32_t stride = w + pad;
    const uint32_t mask = depth >= 16u ? 0xFFFFu : ((1u << (depth > 16u ? 16u : depth)) - 1u);
    static uint8_t px8[300 * 316];
    for (uint32_t i = 0; i < stride * h; ++i) {
        const uint16_t v = rest ? (uint16_t)(data[f.i + (2u * i) % rest] |
                                             (data[f.i + (2u * i + 1u) % rest] << 8))
                                : 0u;
        g_px[i] = (uint16_t)(v & mask);
        px8[i] = (uint8_t)v;
    }
    starcal_frame_view_t view;
    memset(&view, 0, sizeof view);
    view.width_px = w;
    view.height_px = h;
    view.stride_px = stride;
    view.bit_depth = depth;
    if (depth == 8u) {
        view.data8 = px8;
    } else {
        view.data16 = g_px;
    }
    starcal_centroid_result_t res;
    const starcal_status_t st = starcal_centroid_run(&g_ctx, &view, &res);
    if (st != STARCAL_OK) {
        return 0;
    }
    static starcal_spot_t spots[STARCAL_MAX_SPOTS];
    uint32_t n = 0;
    const uint32_t cap = 1u + (uint32_t)(k >> 2) % STARCAL_MAX_SPOTS;
    const starcal_status_t gst = starcal_centroid_get_spots(&g_ctx, spots, cap, &n);
    FZ_REQUIRE(gst == STARCAL_OK || gst == STARCAL_ERR_CAPACITY);
    FZ_REQUIRE(n <= cap);
    for (uint32_t i = 0; i < n; ++i) {
        FZ_REQUIRE(isfinite(spots[i].u_px) && isfinite(spots[i].v_px) && isfinite(spots[i].flux));
        const double m = (double)STARCAL_CENTROID_MAX_FIT_HALF;
        FZ_REQUIRE(spots[i].u_px >= -0.5 - m && spots[i].u_px <= (double)w - 0.5 + m);
        FZ_REQUIRE(spots[i].v_px >= -0.5 - m && spots[i].v_px <= (double)h - 0.5 + m);
    }
    return 0;
}
