// Cortex-M instruction count of starcal_centroid_run on a 1024 x 1024 16-bit frame with
// 50 stars (sigma 1.0-1.4 px) and 50 hot pixels, under QEMU -icount shift=7
// (port/cortex-m/sc_icount.h), against the floor: a plain loop reading every pixel
// once (summing them). Prints the numbers quoted in benchmarks/centroid/RESULTS.md and
// PASS when the run found the stars.
#include <math.h>
#include <stdint.h>
#include <stdio.h>

#include "sc_icount.h"
#include "starcal_centroid.h"

#define W 1024u
#define H 1024u
#define N_STARS 50u
#define N_HOT 50u

static uint16_t g_frame[W * H];
static starcal_centroid_ctx_t g_ctx;
static volatile uint32_t g_sink;

static uint64_t g_rng = 0x9E3779B97F4A7C15ull;
static uint32_t rng_u32(void)
{
    g_rng ^= g_rng >> 12;
    g_rng ^= g_rng << 25;
    g_rng ^= g_rng >> 27;
    return (uint32_t)((g_rng * 2685821657736338717ull) >> 32);
}

// Background 120 ADU with approximately Gaussian noise (sum of four uniforms, sigma 6.7).
static void render_sky(void)
{
    for (uint32_t i = 0; i < W * H; ++i) {
        const uint32_t r = rng_u32();
        const int32_t s = (int32_t)(r & 0xFFu) + (int32_t)((r >> 8) & 0xFFu) +
                          (int32_t)((r >> 16) & 0xFFu) + (int32_t)(r >> 24) - 510;
        g_frame[i] = (uint16_t)(120 + (s * 67) / 1480);
    }
}

// Stars (pixel-integrated Gaussians) and hot pixels added to the sky.
static void render_stars(double su[N_STARS], double sv[N_STARS])
{
    for (uint32_t k = 0; k < N_STARS; ++k) {
        su[k] = 20.0 + (double)(rng_u32() % 984u) + (double)(rng_u32() % 1000u) * 1e-3;
        sv[k] = 20.0 + (double)(rng_u32() % 984u) + (double)(rng_u32() % 1000u) * 1e-3;
        const double sig = 1.0 + 0.4 * (double)(rng_u32() % 1000u) * 1e-3;
        const double flux = 3000.0 + (double)(rng_u32() % 20000u);
        const double kk = 1.0 / (sqrt(2.0) * sig);
        const int cx = (int)su[k], cy = (int)sv[k];
        for (int y = cy - 7; y <= cy + 7; ++y) {
            const double ey = 0.5 * (erf((y + 0.5 - sv[k]) * kk) - erf((y - 0.5 - sv[k]) * kk));
            for (int x = cx - 7; x <= cx + 7; ++x) {
                const double ex = 0.5 * (erf((x + 0.5 - su[k]) * kk) - erf((x - 0.5 - su[k]) * kk));
                const uint32_t idx = (uint32_t)y * W + (uint32_t)x;
                const double v = (double)g_frame[idx] + flux * ex * ey;
                g_frame[idx] = (uint16_t)(v > 65535.0 ? 65535.0 : v);
            }
        }
    }
    for (uint32_t k = 0; k < N_HOT; ++k) {
        const uint32_t idx = rng_u32() % (W * H);
        g_frame[idx] = (uint16_t)(g_frame[idx] + 300u + rng_u32() % 30000u);
    }
}

static void floor_loop(void *arg)
{
    (void)arg;
    uint32_t s = 0u;
    for (uint32_t i = 0; i < W * H; ++i) {
        s += g_frame[i];
    }
    g_sink = s;
}

static starcal_centroid_result_t g_res;
static void run_centroid(void *arg)
{
    const starcal_frame_view_t *f = (const starcal_frame_view_t *)arg;
    if (starcal_centroid_run(&g_ctx, f, &g_res) != STARCAL_OK) {
        g_res.n_spots = 0u;
    }
}

int main(void)
{
    if (sc_icount_init() != 0) {
        (void)printf("icount: run under QEMU -icount shift=7\n");
        return 1;
    }
    static double su[N_STARS], sv[N_STARS];
    starcal_centroid_config_t cfg;
    starcal_centroid_config_default(&cfg);
    const starcal_frame_view_t f = {NULL, g_frame, W, H, W, 16u};
    // Profile of the per-pixel work: the sky alone (no regions: background statistics and
    // the detection pass), and again with a 4x sparser background subsample (the
    // difference is 3/4 of the background statistics' cost).
    render_sky();
    for (int k = 0; k < 2; ++k) {
        cfg.sample_step_px = (uint16_t)(k == 0 ? 4u : 8u);
        if (starcal_centroid_init(&g_ctx, &cfg) != STARCAL_OK) {
            return 1;
        }
        const uint64_t i_sky = sc_icount_measure(run_centroid, (void *)&f);
        (void)printf("sky only, background step %u: %lu instructions, %.3f per pixel, "
                     "%u regions\n", (unsigned)cfg.sample_step_px, (unsigned long)i_sky,
                     (double)i_sky / (double)(W * H), g_res.n_regions);
    }
    starcal_centroid_config_default(&cfg);
    render_stars(su, sv);
    const starcal_centroid_method_t methods[3] = {STARCAL_CENTROID_MEAN, STARCAL_CENTROID_WINDOWED,
                                                  STARCAL_CENTROID_GAUSS_FIT};
    const char *names[3] = {"mean", "windowed", "fit"};
    uint64_t i_mean = 0u;
    const uint64_t i_floor = sc_icount_measure(floor_loop, NULL);
    int ok = 1;
    (void)printf("frame %ux%u 16-bit, %u stars, %u hot pixels; context %lu bytes\n", W, H,
                 N_STARS, N_HOT, (unsigned long)starcal_centroid_context_bytes());
    (void)printf("floor (read+sum every pixel): %lu instructions, %.3f per pixel\n",
                 (unsigned long)i_floor, (double)i_floor / (double)(W * H));
    for (int m = 0; m < 3; ++m) {
        cfg.method = methods[m];
        if (starcal_centroid_init(&g_ctx, &cfg) != STARCAL_OK) {
            return 1;
        }
        const uint64_t i_run = sc_icount_measure(run_centroid, (void *)&f);
        uint32_t found = 0u;
        for (uint32_t k = 0; k < N_STARS; ++k) {
            for (uint32_t i = 0; i < g_res.n_spots; ++i) {
                const starcal_centroid_spot_t *s = starcal_centroid_spot(&g_ctx, i);
                if (fabs(s->spot.u_px - su[k]) < 1.0 && fabs(s->spot.v_px - sv[k]) < 1.0) {
                    ++found;
                    break;
                }
            }
        }
        (void)printf("centroid (%s): %lu instructions, %.3f per pixel, %.2fx floor; "
                     "%u spots, %u/%u stars, %u rejected; %.1f ms at 400 MHz and 1 IPC\n",
                     names[m], (unsigned long)i_run, (double)i_run / (double)(W * H),
                     (double)i_run / (double)i_floor, g_res.n_spots, found, N_STARS,
                     g_res.n_rejected, (double)i_run / 400e3);
        if (m == 0) {
            i_mean = i_run;
        } else {
            (void)printf("  refinement beyond the mean: %.0f instructions per spot\n",
                         ((double)i_run - (double)i_mean) / (double)g_res.n_spots);
        }
        if (found < N_STARS - 2u) {
            ok = 0;
        }
    }
    if (ok) {
        (void)printf("PASS\n");
    }
    return ok ? 0 : 1;
}
