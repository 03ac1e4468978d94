// libFuzzer: a sequence fuzzer driving the public starcal_sensor API in any order with
// hostile arguments (the small embedded catalogue, a 1024² camera). Each op byte picks a
// call: feed_gyro (time step and rate from the input: NaN/Inf/huge/backwards/far-future
// reachable), feed_spots (0..80 spots, raw coordinates), feed_image (a small frame),
// start (method, mounting mode), close, step, result, summary, accept, restore, save,
// load (of input bytes or of a saved blob with one flipped bit). Property checked after
// every call: the installed model (save bytes) changes only when accept, restore or load
// returned STARCAL_OK, and every call returns a documented status.
#include "fuzz_common.h"
#include "starcal_sensor.h"

#include "../catalog/test_catalog_blob.inc"

static starcal_sensor_t g_s;
static starcal_catalog_t g_cat;
static starcal_spot_t g_spots[80];
static uint16_t g_px[64 * 64];

static void snapshot(uint8_t out[STARCAL_CALIB_BLOB_SIZE])
{
    size_t len = 0;
    FZ_REQUIRE(starcal_sensor_save(&g_s, out, STARCAL_CALIB_BLOB_SIZE, &len) == STARCAL_OK);
    FZ_REQUIRE(len == STARCAL_CALIB_BLOB_SIZE);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (starcal_catalog_init(&g_cat, starcal_test_catalog_blob, starcal_test_catalog_blob_len) !=
        STARCAL_OK) {
        abort();
    }
    starcal_camera_t cam;
    const starcal_camera_params_t p = {511.5, 511.5, 25.5, 0.0, 0.0, 0.0, 0.0};
    FZ_REQUIRE(starcal_camera_init(&cam, 1024u, 1024u, 0.00645, 0.00645, &p) == STARCAL_OK);
    const double q_sg[4] = {1.0, 0.0, 0.0, 0.0};
    starcal_sensor_config_t cfg;
    FZ_REQUIRE(starcal_sensor_config_default(&cfg, &cam, q_sg) == STARCAL_OK);
    fz_t f = {data, size, 0};
    const uint8_t c0 = fz_u8(&f);
    cfg.has_gyro = (uint8_t)(c0 & 1u);
    if (c0 & 2u) cfg.window.max_duration_s = 1.0 + (double)(c0 >> 2);
    if (starcal_sensor_init(&g_s, &cfg, &g_cat) != STARCAL_OK) {
        abort();
    }
    uint8_t model[STARCAL_CALIB_BLOB_SIZE];
    uint8_t now[STARCAL_CALIB_BLOB_SIZE];
    snapshot(model);
    int64_t t_us = 1000000;
#ifdef FZ_FEED_ONLY
    // The feed path: collecting from the start, then only gyro samples, spot lists and
    // images; the window is closed and solved (bounded) at the end.
    {
        starcal_calib_config_t cc;
        starcal_calib_config_default(&cc);
        cc.method = cfg.has_gyro ? STARCAL_CALIB_ACFCM : STARCAL_CALIB_BA;
        FZ_REQUIRE(starcal_sensor_start(&g_s, &cc) == STARCAL_OK);
    }
#endif
    for (uint32_t op_i = 0; op_i < 400u && !fz_done(&f); ++op_i) {
#ifdef FZ_FEED_ONLY
        const uint8_t op = fz_u8(&f) % 5u;
#else
        const uint8_t op = fz_u8(&f) % 13u;
#endif
        starcal_status_t st = STARCAL_OK;
        int may_change = 0;
        switch (op) {
        case 0:
        case 1: {  // gyro sample
            const uint8_t dt = fz_u8(&f);
            if (dt == 255u) {
                t_us = (int64_t)fz_u64(&f);
            } else {
                t_us += (int64_t)dt * 1000 - 20000;
            }
            const double w[3] = {fz_double(&f, 0.1), fz_double(&f, 0.1), fz_double(&f, 0.1)};
            st = starcal_sensor_feed_gyro(&g_s, t_us, w);
            break;
        }
        case 2:
        case 3: {  // spot list
            const uint32_t n = fz_u8(&f) % 81u;
            for (uint32_t i = 0; i < n; ++i) {
                g_spots[i].u_px = fz_double(&f, 1024.0);
                g_spots[i].v_px = fz_double(&f, 1024.0);
                g_spots[i].flux = (float)fz_double(&f, 1e5);
                g_spots[i].peak = 0.0f;
                g_spots[i].n_pix = 0u;
                g_spots[i].flags = 0u;
            }
            starcal_sensor_frame_info_t info;
            st = starcal_sensor_feed_spots(&g_s, t_us + (int64_t)(int8_t)fz_u8(&f) * 10000,
                                           n ? g_spots : NULL, n, &info);
            break;
        }
        case 4: {  // small image
            const uint32_t w = 1u + fz_u8(&f) % 64u;
            const uint32_t h = 1u + fz_u8(&f) % 64u;
            const uint16_t fill = fz_u16(&f);
            for (uint32_t i = 0; i < w * h; ++i) {
                g_px[i] = (uint16_t)((fill + (uint16_t)(fz_u8(&f) * 16u)) & 0x0FFFu);
            }
            starcal_frame_view_t v;
            memset(&v, 0, sizeof v);
            v.data16 = g_px;
            v.width_px = w;
            v.height_px = h;
            v.stride_px = w;
            v.bit_depth = 12u;
            starcal_sensor_frame_info_t info;
            st = starcal_sensor_feed_image(&g_s, t_us, &v, &info);
            break;
        }
        case 5: {  // start
            starcal_calib_config_t cc;
            starcal_calib_config_default(&cc);
            const uint8_t m = fz_u8(&f);
            cc.method = (starcal_calib_method_t)(m % 6u);
            cc.mounting_mode = (starcal_calib_mounting_mode_t)((m >> 3) % 4u);
            if (m & 0x80u) cc.centroid_sigma_px = fz_raw_double(&f);
            st = starcal_sensor_start(&g_s, &cc);
            break;
        }
        case 6:
            st = starcal_sensor_close(&g_s);
            break;
        case 7: {
            // Bounded: a few steps per op (the solver's own iteration limit ends it).
            const uint32_t max_obs = fz_u16(&f);
            for (int k = 0; k < 8; ++k) {
                st = starcal_sensor_step(&g_s, max_obs);
                if (st != STARCAL_IN_PROGRESS) break;
            }
            break;
        }
        case 8: {
            starcal_calib_result_t r;
            starcal_sensor_summary_t sm;
            st = starcal_sensor_result(&g_s, &r);
            FZ_REQUIRE(starcal_sensor_summary(&g_s, &sm) == STARCAL_OK);
            break;
        }
        case 9:
            st = starcal_sensor_accept(&g_s);
            may_change = 1;
            break;
        case 10:
            st = starcal_sensor_restore(&g_s, (starcal_calib_restore_which_t)(fz_u8(&f) % 3u));
            may_change = 1;
            break;
        case 11: {  // load a saved blob with an optional single-bit flip
            uint8_t b[STARCAL_CALIB_BLOB_SIZE];
            snapshot(b);
            const uint16_t bit = fz_u16(&f);
            if (bit < STARCAL_CALIB_BLOB_SIZE * 8u) {
                b[bit / 8u] ^= (uint8_t)(1u << (bit % 8u));
            }
            st = starcal_sensor_load(&g_s, b, sizeof b);
            if (bit < STARCAL_CALIB_BLOB_SIZE * 8u) {
                FZ_REQUIRE(st != STARCAL_OK);  // every single-bit flip is detected
            }
            may_change = 1;
            break;
        }
        default: {  // load raw input bytes
            const size_t len = fz_u8(&f);
            const size_t avail = size - f.i < len ? size - f.i : len;
            st = starcal_sensor_load(&g_s, data + f.i, avail);
            f.i += avail;
            may_change = 1;
            break;
        }
        }
        FZ_REQUIRE(st <= STARCAL_IN_PROGRESS && st > -1200);
        snapshot(now);
        if (!(may_change && st == STARCAL_OK)) {
            FZ_REQUIRE(memcmp(now, model, sizeof model) == 0);
        }
        memcpy(model, now, sizeof model);
    }
#ifdef FZ_FEED_ONLY
    starcal_status_t st = starcal_sensor_close(&g_s);
    for (int k = 0; k < 200 && (st == STARCAL_OK || st == STARCAL_IN_PROGRESS); ++k) {
        st = starcal_sensor_step(&g_s, 5000u);
    }
    snapshot(now);
    FZ_REQUIRE(memcmp(now, model, sizeof model) == 0);
#endif
    return 0;
}
