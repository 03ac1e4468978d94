// Unit tests of lib/centroid on frames rendered here: a pixel-integrated Gaussian PSF
// (erf differences per axis, independent of the library's fit code path) plus
// deterministic Gaussian-approximated shot and read noise. Firmware-clean: no files, no
// heap, big buffers in static storage.
#include "sc_test.h"

#include <string.h>

#include "starcal_centroid.h"

#define W_MAX 256
#define H_MAX 256
#define BUF_PIX (W_MAX * H_MAX + 64)
#define BIAS_ADU 100.0
#define SKY_E 20.0
#define READ_E 5.0

// Tolerances (px unless noted).
#define TOL_NOISELESS_FIT_PX 1e-3    // exact model, no noise: fit converges onto truth
#define TOL_NOISELESS_WIN_PX 2e-2    // windowed CoG on a pixelated Gaussian, no noise
#define TOL_FIT_RMS_PX 0.02          // sigma 1.0, SNR ~ 140: bound ~ 0.008 px
#define TOL_SAT_PX 0.15              // saturated core: fit on the wings
#define TOL_EDGE_PX 0.3              // star 0.4 px from the border, half its PSF lost
#define TOL_BLEND_PX 0.6             // two stars 2.5 px apart, resolved
#define TOL_FLUX_REL 0.03            // fitted flux vs rendered flux, high SNR
#define TOL_PATHS_PX 0.05            // sigma 1.0-1.2, SNR >= 100: ~6x the bound
#define TOL_NOISE_REL 0.1            // tile noise estimate from 256 samples

static float g_img[BUF_PIX];
static uint16_t g_f16[BUF_PIX];
static uint16_t g_f16b[BUF_PIX];
static uint8_t g_f8[BUF_PIX];
static starcal_centroid_ctx_t g_ctx;

typedef struct {
    double u, v, flux, sigma;
} star_t;

static double gauss01(sc_rng_t *r)
{
    // Box-Muller; u1 in (0, 1].
    const double u1 = 1.0 - sc_rng_uniform(r);
    const double u2 = sc_rng_uniform(r);
    return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

static void img_clear(uint32_t w, uint32_t h, double level)
{
    for (uint32_t i = 0; i < w * h; ++i) {
        g_img[i] = (float)level;
    }
}

// Adds flux * integral of a unit Gaussian over each pixel square (erf differences).
static void img_add_star(uint32_t w, uint32_t h, const star_t *s)
{
    const double k = 1.0 / (sqrt(2.0) * s->sigma);
    const int r = (int)ceil(6.0 * s->sigma) + 1;
    const int cx = (int)floor(s->u + 0.5);
    const int cy = (int)floor(s->v + 0.5);
    for (int y = cy - r; y <= cy + r; ++y) {
        if (y < 0 || y >= (int)h) {
            continue;
        }
        const double ey = 0.5 * (erf((y + 0.5 - s->v) * k) - erf((y - 0.5 - s->v) * k));
        for (int x = cx - r; x <= cx + r; ++x) {
            if (x < 0 || x >= (int)w) {
                continue;
            }
            const double ex = 0.5 * (erf((x + 0.5 - s->u) * k) - erf((x - 0.5 - s->u) * k));
            g_img[(uint32_t)y * w + (uint32_t)x] += (float)(s->flux * ex * ey);
        }
    }
}

// Quantise to 16 bit with optional noise: sky and star shot noise and read noise, gain 1.
static void img_to_u16(uint32_t w, uint32_t h, uint32_t stride, uint16_t *out, int noise,
                       sc_rng_t *r)
{
    for (uint32_t y = 0; y < h; ++y) {
        for (uint32_t x = 0; x < w; ++x) {
            double e = (double)g_img[y * w + x];
            if (noise) {
                const double var = (e - BIAS_ADU > 0.0 ? e - BIAS_ADU : 0.0) + READ_E * READ_E;
                e += sqrt(var) * gauss01(r);
            }
            e = floor(e + 0.5);
            if (e < 0.0) {
                e = 0.0;
            }
            if (e > 65535.0) {
                e = 65535.0;
            }
            out[y * stride + x] = (uint16_t)e;
        }
    }
}

static starcal_frame_view_t view16(const uint16_t *d, uint32_t w, uint32_t h, uint32_t stride)
{
    starcal_frame_view_t f;
    memset(&f, 0, sizeof f);
    f.data16 = d;
    f.width_px = w;
    f.height_px = h;
    f.stride_px = stride;
    f.bit_depth = 16;
    return f;
}

static starcal_frame_view_t view8(const uint8_t *d, uint32_t w, uint32_t h)
{
    starcal_frame_view_t f = view16(NULL, w, h, w);
    f.data8 = d;
    f.bit_depth = 8;
    return f;
}

static void init_ctx(starcal_centroid_method_t m)
{
    starcal_centroid_config_t cfg;
    starcal_centroid_config_default(&cfg);
    cfg.method = m;
    assert_int_equal(starcal_centroid_init(&g_ctx, &cfg), STARCAL_OK);
}

// Index of the spot nearest (u, v) within r px, or -1.
static int nearest(const starcal_centroid_result_t *res, double u, double v, double r)
{
    int best = -1;
    double bd = r * r;
    for (uint32_t i = 0; i < res->n_spots; ++i) {
        const starcal_centroid_spot_t *s = starcal_centroid_spot(&g_ctx, i);
        const double d = (s->spot.u_px - u) * (s->spot.u_px - u) +
                         (s->spot.v_px - v) * (s->spot.v_px - v);
        if (d <= bd) {
            bd = d;
            best = (int)i;
        }
    }
    return best;
}

// A grid of stars with random sub-pixel phases.
static uint32_t make_grid(star_t *stars, uint32_t n_max, uint32_t w, uint32_t h, double sigma,
                          double flux, sc_rng_t *r)
{
    uint32_t n = 0;
    for (uint32_t gy = 20; gy + 20 <= h && n < n_max; gy += 36) {
        for (uint32_t gx = 20; gx + 20 <= w && n < n_max; gx += 36) {
            stars[n].u = (double)gx + sc_rng_range(r, -0.5, 0.5);
            stars[n].v = (double)gy + sc_rng_range(r, -0.5, 0.5);
            stars[n].flux = flux;
            stars[n].sigma = sigma;
            ++n;
        }
    }
    return n;
}

static void test_noiseless_exact(void **state)
{
    (void)state;
    sc_rng_t r = {0x1234567ull};
    star_t stars[64];
    const uint32_t w = 256, h = 256;
    const starcal_centroid_method_t methods[2] = {STARCAL_CENTROID_GAUSS_FIT,
                                                  STARCAL_CENTROID_WINDOWED};
    const double tol[2] = {TOL_NOISELESS_FIT_PX, TOL_NOISELESS_WIN_PX};
    for (int m = 0; m < 2; ++m) {
        const uint32_t n = make_grid(stars, 64, w, h, 1.0, 20000.0, &r);
        img_clear(w, h, BIAS_ADU);
        for (uint32_t i = 0; i < n; ++i) {
            img_add_star(w, h, &stars[i]);
        }
        img_to_u16(w, h, w, g_f16, 0, &r);
        init_ctx(methods[m]);
        const starcal_frame_view_t f = view16(g_f16, w, h, w);
        starcal_centroid_result_t res;
        assert_int_equal(starcal_centroid_run(&g_ctx, &f, &res), STARCAL_OK);
        assert_int_equal(res.n_spots, n);
        for (uint32_t i = 0; i < n; ++i) {
            const int k = nearest(&res, stars[i].u, stars[i].v, 1.0);
            assert_true(k >= 0);
            const starcal_centroid_spot_t *s = starcal_centroid_spot(&g_ctx, (uint32_t)k);
            assert_int_equal(s->method, (int)methods[m]);
            SC_ASSERT_NEAR(s->spot.u_px, stars[i].u, tol[m]);
            SC_ASSERT_NEAR(s->spot.v_px, stars[i].v, tol[m]);
            if (m == 0) {
                SC_ASSERT_NEAR(s->sigma_px, 1.0, 0.01);
                SC_ASSERT_NEAR(s->spot.flux, stars[i].flux, TOL_FLUX_REL * stars[i].flux);
            }
        }
    }
}

// Noisy frame: fit RMS within tolerance and better than the thresholded baseline.
static void test_noisy_accuracy(void **state)
{
    (void)state;
    sc_rng_t r = {0xfeedull};
    star_t stars[64];
    const uint32_t w = 256, h = 256;
    const uint32_t n = make_grid(stars, 64, w, h, 1.0, 8000.0, &r);
    img_clear(w, h, BIAS_ADU + SKY_E);
    for (uint32_t i = 0; i < n; ++i) {
        img_add_star(w, h, &stars[i]);
    }
    img_to_u16(w, h, w, g_f16, 1, &r);
    double se[3] = {0.0, 0.0, 0.0};
    const starcal_centroid_method_t methods[3] = {
        STARCAL_CENTROID_MEAN, STARCAL_CENTROID_WINDOWED, STARCAL_CENTROID_GAUSS_FIT};
    for (int m = 0; m < 3; ++m) {
        init_ctx(methods[m]);
        const starcal_frame_view_t f = view16(g_f16, w, h, w);
        starcal_centroid_result_t res;
        assert_int_equal(starcal_centroid_run(&g_ctx, &f, &res), STARCAL_OK);
        assert_int_equal(res.n_spots, n);
        assert_int_equal(res.n_rejected, 0);
        for (uint32_t i = 0; i < n; ++i) {
            const int k = nearest(&res, stars[i].u, stars[i].v, 1.0);
            assert_true(k >= 0);
            const starcal_centroid_spot_t *s = starcal_centroid_spot(&g_ctx, (uint32_t)k);
            const double du = s->spot.u_px - stars[i].u, dv = s->spot.v_px - stars[i].v;
            se[m] += du * du + dv * dv;
        }
        // Background and noise estimate of the flat sky.
        SC_ASSERT_NEAR(res.bg_median_adu, BIAS_ADU + SKY_E, 0.5);
        SC_ASSERT_NEAR(res.noise_median_adu, sqrt(SKY_E + READ_E * READ_E), 0.7);
    }
    const double rms_fit = sqrt(se[2] / (2.0 * n));
    const double rms_win = sqrt(se[1] / (2.0 * n));
    const double rms_mean = sqrt(se[0] / (2.0 * n));
    print_message("per-axis RMS: mean %.4f  windowed %.4f  fit %.4f px\n", rms_mean, rms_win,
                  rms_fit);
    assert_true(rms_fit < TOL_FIT_RMS_PX);
    assert_true(rms_fit < rms_mean);
    assert_true(rms_win < rms_mean);
}

static void test_blank_and_saturated_frames(void **state)
{
    (void)state;
    const uint32_t w = 128, h = 96;
    for (uint32_t i = 0; i < w * h; ++i) {
        g_f16[i] = 500;
    }
    init_ctx(STARCAL_CENTROID_GAUSS_FIT);
    starcal_frame_view_t f = view16(g_f16, w, h, w);
    starcal_centroid_result_t res;
    assert_int_equal(starcal_centroid_run(&g_ctx, &f, &res), STARCAL_OK);
    assert_int_equal(res.n_spots, 0);
    assert_int_equal(res.n_rejected, 0);
    assert_int_equal(res.flags, 0);
    for (uint32_t i = 0; i < w * h; ++i) {
        g_f16[i] = 65535;
    }
    assert_int_equal(starcal_centroid_run(&g_ctx, &f, &res), STARCAL_OK);
    assert_int_equal(res.n_spots, 0);
    assert_true((res.flags & STARCAL_CENTROID_FRAME_SATURATED) != 0u);
    // 12-bit data at its own full scale.
    for (uint32_t i = 0; i < w * h; ++i) {
        g_f16[i] = 4095;
    }
    f.bit_depth = 12;
    assert_int_equal(starcal_centroid_run(&g_ctx, &f, &res), STARCAL_OK);
    assert_int_equal(res.n_spots, 0);
    assert_true((res.flags & STARCAL_CENTROID_FRAME_SATURATED) != 0u);
}

static void test_saturated_star(void **state)
{
    (void)state;
    sc_rng_t r = {77ull};
    const uint32_t w = 96, h = 96;
    const star_t s = {47.3, 40.8, 3.0e6, 1.2};
    img_clear(w, h, BIAS_ADU + SKY_E);
    img_add_star(w, h, &s);
    img_to_u16(w, h, w, g_f16, 1, &r);
    init_ctx(STARCAL_CENTROID_GAUSS_FIT);
    const starcal_frame_view_t f = view16(g_f16, w, h, w);
    starcal_centroid_result_t res;
    assert_int_equal(starcal_centroid_run(&g_ctx, &f, &res), STARCAL_OK);
    assert_int_equal(res.n_spots, 1);
    const starcal_centroid_spot_t *sp = starcal_centroid_spot(&g_ctx, 0);
    assert_true((sp->spot.flags & STARCAL_SPOT_SATURATED) != 0u);
    assert_true((sp->spot.flags & STARCAL_SPOT_BLENDED) == 0u);
    SC_ASSERT_NEAR(sp->spot.u_px, s.u, TOL_SAT_PX);
    SC_ASSERT_NEAR(sp->spot.v_px, s.v, TOL_SAT_PX);
}

static void test_border_stars(void **state)
{
    (void)state;
    sc_rng_t r = {99ull};
    const uint32_t w = 80, h = 64;
    const star_t s[4] = {{0.4, 30.2, 20000.0, 1.0},
                         {50.3, 63.0, 20000.0, 1.0},
                         {79.0, 0.0, 20000.0, 1.0},
                         {40.2, 20.7, 20000.0, 1.0}};
    img_clear(w, h, BIAS_ADU + SKY_E);
    for (int i = 0; i < 4; ++i) {
        img_add_star(w, h, &s[i]);
    }
    img_to_u16(w, h, w, g_f16, 1, &r);
    init_ctx(STARCAL_CENTROID_GAUSS_FIT);
    const starcal_frame_view_t f = view16(g_f16, w, h, w);
    starcal_centroid_result_t res;
    assert_int_equal(starcal_centroid_run(&g_ctx, &f, &res), STARCAL_OK);
    assert_int_equal(res.n_spots, 4);
    for (int i = 0; i < 4; ++i) {
        const int k = nearest(&res, s[i].u, s[i].v, 1.0);
        assert_true(k >= 0);
        const starcal_centroid_spot_t *sp = starcal_centroid_spot(&g_ctx, (uint32_t)k);
        SC_ASSERT_NEAR(sp->spot.u_px, s[i].u, TOL_EDGE_PX);
        SC_ASSERT_NEAR(sp->spot.v_px, s[i].v, TOL_EDGE_PX);
        const int on_edge = (i < 3);
        assert_int_equal((sp->spot.flags & STARCAL_SPOT_EDGE) != 0u, on_edge);
    }
}

// Two stars closer than 3 px: either resolved into two spots near the truths or one
// spot flagged BLENDED; never a silently wrong single spot.
static void test_close_pair(void **state)
{
    (void)state;
    sc_rng_t r = {5ull};
    const uint32_t w = 64, h = 64;
    const double seps[3] = {2.9, 2.5, 1.5};
    for (int k = 0; k < 3; ++k) {
        const star_t a = {30.2, 31.1, 20000.0, 0.8};
        const star_t b = {30.2 + seps[k], 31.1, 15000.0, 0.8};
        img_clear(w, h, BIAS_ADU + SKY_E);
        img_add_star(w, h, &a);
        img_add_star(w, h, &b);
        img_to_u16(w, h, w, g_f16, 1, &r);
        init_ctx(STARCAL_CENTROID_GAUSS_FIT);
        const starcal_frame_view_t f = view16(g_f16, w, h, w);
        starcal_centroid_result_t res;
        assert_int_equal(starcal_centroid_run(&g_ctx, &f, &res), STARCAL_OK);
        assert_true(res.n_spots >= 1u && res.n_spots <= 2u);
        if (res.n_spots == 2u) {
            assert_true(nearest(&res, a.u, a.v, TOL_BLEND_PX) >= 0);
            assert_true(nearest(&res, b.u, b.v, TOL_BLEND_PX) >= 0);
        } else {
            const starcal_centroid_spot_t *sp = starcal_centroid_spot(&g_ctx, 0);
            if (seps[k] >= 2.5) {
                assert_true((sp->spot.flags & STARCAL_SPOT_BLENDED) != 0u);
                assert_true(sp->n_peaks >= 2u);
            }
        }
    }
}

// 500 hot pixels (300..30000 ADU above sky, single pixels) among 20 stars.
static void test_hot_pixels(void **state)
{
    (void)state;
    sc_rng_t r = {2024ull};
    const uint32_t w = 256, h = 256;
    star_t stars[20];
    const uint32_t n = make_grid(stars, 20, w, h, 0.9, 6000.0, &r);
    img_clear(w, h, BIAS_ADU + SKY_E);
    for (uint32_t i = 0; i < n; ++i) {
        img_add_star(w, h, &stars[i]);
    }
    img_to_u16(w, h, w, g_f16, 1, &r);
    uint32_t placed = 0;
    for (uint32_t guard = 0; guard < 100000u && placed < 500u; ++guard) {
        const uint32_t x = (uint32_t)sc_rng_range(&r, 0.0, (double)w);
        const uint32_t y = (uint32_t)sc_rng_range(&r, 0.0, (double)h);
        int near_star = 0;
        for (uint32_t i = 0; i < n; ++i) {
            if (fabs(stars[i].u - x) < 8.0 && fabs(stars[i].v - y) < 8.0) {
                near_star = 1;
            }
        }
        const uint32_t idx = y * w + x;
        // Keep hot pixels apart (two adjacent hot pixels are a different defect).
        int crowded = 0;
        for (int dy = -1; dy <= 1; ++dy) {
            for (int dx = -1; dx <= 1; ++dx) {
                const int xx = (int)x + dx, yy = (int)y + dy;
                if (xx >= 0 && yy >= 0 && xx < (int)w && yy < (int)h &&
                    g_f16[(uint32_t)yy * w + (uint32_t)xx] > 400) {
                    crowded = 1;
                }
            }
        }
        if (near_star || crowded) {
            continue;
        }
        const double amp = 300.0 * pow(100.0, sc_rng_uniform(&r));
        g_f16[idx] = (uint16_t)(g_f16[idx] + (uint16_t)amp);
        ++placed;
    }
    assert_int_equal(placed, 500);
    init_ctx(STARCAL_CENTROID_GAUSS_FIT);
    const starcal_frame_view_t f = view16(g_f16, w, h, w);
    starcal_centroid_result_t res;
    assert_int_equal(starcal_centroid_run(&g_ctx, &f, &res), STARCAL_OK);
    uint32_t found = 0;
    for (uint32_t i = 0; i < n; ++i) {
        if (nearest(&res, stars[i].u, stars[i].v, 1.0) >= 0) {
            ++found;
        }
    }
    assert_int_equal(found, n);
    assert_true(res.n_spots <= n + 2u);
    assert_true(res.rejected_by_reason[STARCAL_CENTROID_REJ_HOT_PIXEL] >= 490u);
    const starcal_centroid_reject_t *rj = starcal_centroid_rejected(&g_ctx, 0);
    assert_non_null(rj);
    assert_int_equal(rj->n_pix, 1);
}

static void test_cosmic_and_trail(void **state)
{
    (void)state;
    sc_rng_t r = {31ull};
    const uint32_t w = 128, h = 96;
    img_clear(w, h, BIAS_ADU + SKY_E);
    // Trail: a star smeared along a 25 px diagonal-ish path.
    for (int k = 0; k < 50; ++k) {
        const star_t s = {20.0 + 0.5 * k, 20.0 + 0.2 * k, 400.0, 1.0};
        img_add_star(w, h, &s);
    }
    const star_t ok = {90.4, 60.6, 15000.0, 1.0};
    img_add_star(w, h, &ok);
    img_to_u16(w, h, w, g_f16, 1, &r);
    // Cosmic-ray track: 4 sharp pixels in a row, nothing around.
    for (uint32_t x = 60; x < 64; ++x) {
        g_f16[80u * w + x] = (uint16_t)(g_f16[80u * w + x] + 3000u);
    }
    init_ctx(STARCAL_CENTROID_GAUSS_FIT);
    const starcal_frame_view_t f = view16(g_f16, w, h, w);
    starcal_centroid_result_t res;
    assert_int_equal(starcal_centroid_run(&g_ctx, &f, &res), STARCAL_OK);
    assert_int_equal(res.n_spots, 1);
    assert_true(nearest(&res, ok.u, ok.v, 0.2) == 0);
    assert_int_equal(res.rejected_by_reason[STARCAL_CENTROID_REJ_TRAIL], 1);
    assert_int_equal(res.rejected_by_reason[STARCAL_CENTROID_REJ_COSMIC], 1);
}

// Fragment joining. (a) A faint, wide, trailed image (sigma JOIN_TRAIL_SIGMA px smeared over 8 x 4 px,
// flux JOIN_TRAIL_FLUX: its peak about at the 5-sigma threshold, like feb16's trails) in JOIN_SEEDS
// noise realisations: the noise breaks it into separate regions (measured: 12 of 20
// frames give >= 2 spots with join_gap_px 0, the default), and join_gap_px
// TRAIL_JOIN_GAP_PX makes it one spot (measured: 19 of 20; the other one's fragments are
// farther apart) within TOL_JOIN_TRAIL_PX of the trail's middle (measured: <= 0.45 px); a
// star 30 px away gives the identical spot either way. (b) Three stars 5 px apart in a
// chain (2 px columns between their boxes): joined at gap 2, then split again by the
// deblending (clear dips between their peaks), so they stay three spots at their centres.
#define TRAIL_JOIN_GAP_PX 3u
#define JOIN_SEEDS 20u
#define JOIN_TRAIL_U 40.0 // the trail's middle [px]
#define JOIN_TRAIL_V 43.0
#define JOIN_TRAIL_FLUX 2600.0 // [ADU]
#define JOIN_TRAIL_SIGMA 2.5 // [px]
#define JOIN_MIN_FRAGMENTED 8u  // of JOIN_SEEDS frames fragmented without joining (12)
#define JOIN_MIN_SINGLE 18u      // ... and one spot with it (19)
#define TOL_JOIN_TRAIL_PX 1.0    // the joined spot vs the trail's middle (<= 0.45 measured)
static void render_join_frame(uint32_t w, uint32_t h, int chain, uint64_t seed)
{
    sc_rng_t r = {seed};
    img_clear(w, h, BIAS_ADU + SKY_E);
    if (chain) {
        for (int i = 0; i < 3; ++i) {
            const star_t s = {40.0 + 5.0 * i, 40.0 + 1.0 * i, 2000.0, 0.5};
            img_add_star(w, h, &s);
        }
    } else {
        for (int k = 0; k <= 40; ++k) {
            const star_t s = {36.0 + 0.2 * k, 41.0 + 0.1 * k, JOIN_TRAIL_FLUX / 41.0, JOIN_TRAIL_SIGMA}; // 8 x 4 px
            img_add_star(w, h, &s);
        }
    }
    const star_t lone = {80.3, 70.6, 15000.0, 1.0};
    img_add_star(w, h, &lone);
    img_to_u16(w, h, w, g_f16, 1, &r);
}

static uint32_t spots_in_box(const starcal_centroid_result_t *res, double u0, double u1,
                             double v0, double v1)
{
    uint32_t n = 0;
    for (uint32_t i = 0; i < res->n_spots; ++i) {
        const starcal_centroid_spot_t *s = starcal_centroid_spot(&g_ctx, i);
        n += (s->spot.u_px >= u0 && s->spot.u_px <= u1 && s->spot.v_px >= v0 &&
              s->spot.v_px <= v1)
                 ? 1u
                 : 0u;
    }
    return n;
}

static void run_join(uint16_t gap, starcal_centroid_result_t *res)
{
    starcal_centroid_config_t cfg;
    starcal_centroid_config_default(&cfg);
    cfg.join_gap_px = gap;
    assert_int_equal(starcal_centroid_init(&g_ctx, &cfg), STARCAL_OK);
    const starcal_frame_view_t f = view16(g_f16, 128, 96, 128);
    assert_int_equal(starcal_centroid_run(&g_ctx, &f, res), STARCAL_OK);
}

static void test_join_fragments(void **state)
{
    (void)state;
    starcal_centroid_config_t cfg;
    starcal_centroid_config_default(&cfg);
    assert_int_equal(cfg.join_gap_px, 0);
    uint32_t n_fragmented = 0, n_single = 0;
    for (uint64_t seed = 1; seed <= JOIN_SEEDS; ++seed) {
        render_join_frame(128, 96, 0, seed);
        starcal_centroid_result_t res;
        run_join(0u, &res);
        n_fragmented += spots_in_box(&res, 26.0, 54.0, 31.0, 55.0) >= 2u ? 1u : 0u;
        int li = nearest(&res, 80.3, 70.6, 0.2);
        assert_true(li >= 0);
        const starcal_spot_t lone0 = starcal_centroid_spot(&g_ctx, (uint32_t)li)->spot;
        run_join(TRAIL_JOIN_GAP_PX, &res);
        // The star far from the trail is untouched: the same spot to the bit.
        li = nearest(&res, 80.3, 70.6, 0.2);
        assert_true(li >= 0);
        const starcal_centroid_spot_t *ls = starcal_centroid_spot(&g_ctx, (uint32_t)li);
        assert_int_equal(ls->n_joined, 1);
        assert_true(ls->spot.u_px == lone0.u_px && ls->spot.v_px == lone0.v_px);
        if (spots_in_box(&res, 26.0, 54.0, 31.0, 55.0) == 1u) {
            ++n_single;
            const int ti = nearest(&res, JOIN_TRAIL_U, JOIN_TRAIL_V, TOL_JOIN_TRAIL_PX);
            assert_true(ti >= 0);
        }
    }
    assert_true(n_fragmented >= JOIN_MIN_FRAGMENTED);
    assert_true(n_single >= JOIN_MIN_SINGLE);
    render_join_frame(128, 96, 1, 41ull);
    for (uint16_t gap = 0; gap <= 2u; ++gap) {
        starcal_centroid_result_t res;
        run_join(gap, &res);
        assert_int_equal(res.n_spots, 4);
        assert_int_equal(res.n_joined, gap == 2u ? 2 : 0);
        for (int i = 0; i < 3; ++i) {
            assert_true(nearest(&res, 40.0 + 5.0 * i, 40.0 + 1.0 * i, 0.2) >= 0);
        }
    }
}

static void test_capacity_overflow(void **state)
{
    (void)state;
    sc_rng_t r = {8ull};
    const uint32_t w = 256, h = 256;
    const uint32_t n = STARCAL_MAX_SPOTS + 40u;
    assert_true(n <= 24u * 24u);
    img_clear(w, h, BIAS_ADU + SKY_E);
    for (uint32_t i = 0; i < n; ++i) {
        const star_t s = {6.0 + 10.0 * (double)(i % 24u) + 0.3, 6.0 + 10.0 * (double)(i / 24u),
                          2000.0 + 100.0 * (double)i, 0.9};
        img_add_star(w, h, &s);
    }
    img_to_u16(w, h, w, g_f16, 1, &r);
    init_ctx(STARCAL_CENTROID_GAUSS_FIT);
    const starcal_frame_view_t f = view16(g_f16, w, h, w);
    starcal_centroid_result_t res;
    assert_int_equal(starcal_centroid_run(&g_ctx, &f, &res), STARCAL_OK);
    assert_int_equal(res.n_spots, STARCAL_MAX_SPOTS);
    assert_int_equal(res.n_accepted, n);
    assert_true((res.flags & STARCAL_CENTROID_OVERFLOW_SPOTS) != 0u);
    // Kept are the brightest (the last STARCAL_MAX_SPOTS rendered), brightest first.
    for (uint32_t i = 0; i < res.n_spots; ++i) {
        const starcal_centroid_spot_t *sp = starcal_centroid_spot(&g_ctx, i);
        const uint32_t col = (uint32_t)floor((sp->spot.u_px - 6.0) / 10.0 + 0.5);
        const uint32_t row = (uint32_t)floor((sp->spot.v_px - 6.0) / 10.0 + 0.5);
        assert_true(row * 24u + col >= n - STARCAL_MAX_SPOTS);
        if (i > 0) {
            assert_true(starcal_centroid_spot(&g_ctx, i - 1)->spot.flux >= sp->spot.flux);
        }
    }
    // Plain-spot copy with guard entries and a too-small caller buffer.
    static starcal_spot_t out[STARCAL_MAX_SPOTS + 2];
    memset(out, 0xA5, sizeof out);
    uint32_t n_out = 0;
    assert_int_equal(starcal_centroid_get_spots(&g_ctx, &out[1], 10u, &n_out),
                     STARCAL_ERR_CAPACITY);
    assert_int_equal(n_out, 10);
    const uint8_t *g0 = (const uint8_t *)&out[0];
    const uint8_t *g11 = (const uint8_t *)&out[11];
    for (size_t b = 0; b < sizeof(starcal_spot_t); ++b) {
        assert_int_equal(g0[b], 0xA5);
        assert_int_equal(g11[b], 0xA5);
    }
    assert_int_equal(starcal_centroid_get_spots(&g_ctx, out, STARCAL_MAX_SPOTS, &n_out),
                     STARCAL_OK);
    assert_int_equal(n_out, STARCAL_MAX_SPOTS);
}

static void test_tiny_frames(void **state)
{
    (void)state;
    init_ctx(STARCAL_CENTROID_GAUSS_FIT);
    starcal_centroid_result_t res;
    const uint16_t vals[3] = {0, 1234, 65535};
    for (int k = 0; k < 3; ++k) {
        g_f16[0] = vals[k];
        const starcal_frame_view_t f = view16(g_f16, 1, 1, 1);
        assert_int_equal(starcal_centroid_run(&g_ctx, &f, &res), STARCAL_OK);
        assert_int_equal(res.n_spots, 0);
    }
    g_f8[0] = 255;
    const starcal_frame_view_t f8 = view8(g_f8, 1, 1);
    assert_int_equal(starcal_centroid_run(&g_ctx, &f8, &res), STARCAL_OK);
    assert_int_equal(res.n_spots, 0);
    // 1 x N and N x 1 strips with a bright pixel pair.
    for (uint32_t i = 0; i < 64; ++i) {
        g_f16[i] = 100;
    }
    g_f16[30] = 5000;
    g_f16[31] = 4000;
    starcal_frame_view_t row = view16(g_f16, 64, 1, 64);
    assert_int_equal(starcal_centroid_run(&g_ctx, &row, &res), STARCAL_OK);
    starcal_frame_view_t col = view16(g_f16, 1, 64, 1);
    assert_int_equal(starcal_centroid_run(&g_ctx, &col, &res), STARCAL_OK);
}

// Largest width and largest height (the 4096 x 4096 frame runs in the host test).
static void test_max_dimensions(void **state)
{
    (void)state;
    sc_rng_t r = {3ull};
    const uint32_t big = STARCAL_CENTROID_MAX_DIM;
    const uint32_t thin = 16;
    assert_true(big * thin <= BUF_PIX);
    init_ctx(STARCAL_CENTROID_GAUSS_FIT);
    starcal_centroid_result_t res;
    for (int orient = 0; orient < 2; ++orient) {
        const uint32_t w = orient ? thin : big, h = orient ? big : thin;
        for (uint32_t i = 0; i < w * h; ++i) {
            g_f16[i] = (uint16_t)(120.0 + 5.0 * gauss01(&r));
        }
        // One sharp-free 3x3 star near the far end.
        const uint32_t cx = orient ? 8u : big - 9u, cy = orient ? big - 9u : 8u;
        for (int dy = -1; dy <= 1; ++dy) {
            for (int dx = -1; dx <= 1; ++dx) {
                const uint32_t v = (dx == 0 && dy == 0) ? 3000u : (dx == 0 || dy == 0) ? 1500u : 800u;
                g_f16[(cy + (uint32_t)dy) * w + cx + (uint32_t)dx] = (uint16_t)v;
            }
        }
        const starcal_frame_view_t f = view16(g_f16, w, h, w);
        assert_int_equal(starcal_centroid_run(&g_ctx, &f, &res), STARCAL_OK);
        assert_int_equal(res.n_spots, 1);
        const starcal_centroid_spot_t *sp = starcal_centroid_spot(&g_ctx, 0);
        SC_ASSERT_NEAR(sp->spot.u_px, (double)cx, 0.05);
        SC_ASSERT_NEAR(sp->spot.v_px, (double)cy, 0.05);
    }
    starcal_frame_view_t f = view16(g_f16, big + 1u, 1, big + 1u);
    assert_int_equal(starcal_centroid_run(&g_ctx, &f, &res), STARCAL_ERR_CENTROID_FRAME);
    f = view16(g_f16, 1, big + 1u, 1);
    assert_int_equal(starcal_centroid_run(&g_ctx, &f, &res), STARCAL_ERR_CENTROID_FRAME);
}

// A frame inside a wider buffer (bright padding) gives the same spots as a tight one.
static void test_stride(void **state)
{
    (void)state;
    sc_rng_t r = {11ull};
    const uint32_t w = 100, h = 80, stride = 131;
    star_t stars[6];
    for (int i = 0; i < 6; ++i) {
        stars[i].u = 10.0 + 15.0 * i + 0.37;
        stars[i].v = 12.0 + 10.0 * i + 0.61;
        stars[i].flux = 9000.0;
        stars[i].sigma = 1.1;
    }
    stars[5].u = 99.2; // at the right border, next to the padding
    img_clear(w, h, BIAS_ADU + SKY_E);
    for (int i = 0; i < 6; ++i) {
        img_add_star(w, h, &stars[i]);
    }
    for (uint32_t i = 0; i < stride * h; ++i) {
        g_f16b[i] = 60000;
    }
    sc_rng_t r2 = r;
    img_to_u16(w, h, w, g_f16, 1, &r);
    img_to_u16(w, h, stride, g_f16b, 1, &r2);
    init_ctx(STARCAL_CENTROID_GAUSS_FIT);
    starcal_centroid_result_t ra, rb;
    const starcal_frame_view_t fa = view16(g_f16, w, h, w);
    assert_int_equal(starcal_centroid_run(&g_ctx, &fa, &ra), STARCAL_OK);
    static starcal_spot_t sa[STARCAL_MAX_SPOTS];
    static starcal_spot_t sb[STARCAL_MAX_SPOTS];
    uint32_t na = 0, nb = 0;
    assert_int_equal(starcal_centroid_get_spots(&g_ctx, sa, STARCAL_MAX_SPOTS, &na), STARCAL_OK);
    const starcal_frame_view_t fb = view16(g_f16b, w, h, stride);
    assert_int_equal(starcal_centroid_run(&g_ctx, &fb, &rb), STARCAL_OK);
    assert_int_equal(starcal_centroid_get_spots(&g_ctx, sb, STARCAL_MAX_SPOTS, &nb), STARCAL_OK);
    assert_int_equal(na, 6);
    assert_int_equal(nb, na);
    assert_memory_equal(sa, sb, na * sizeof sa[0]);
}

static void test_8bit_frame(void **state)
{
    (void)state;
    sc_rng_t r = {4ull};
    const uint32_t w = 64, h = 48;
    const star_t s = {31.3, 22.6, 1500.0, 1.0};
    img_clear(w, h, 10.0);
    img_add_star(w, h, &s);
    for (uint32_t i = 0; i < w * h; ++i) {
        double v = floor((double)g_img[i] + 1.5 * gauss01(&r) + 0.5);
        g_f8[i] = (uint8_t)(v < 0.0 ? 0.0 : (v > 255.0 ? 255.0 : v));
    }
    init_ctx(STARCAL_CENTROID_GAUSS_FIT);
    const starcal_frame_view_t f = view8(g_f8, w, h);
    starcal_centroid_result_t res;
    assert_int_equal(starcal_centroid_run(&g_ctx, &f, &res), STARCAL_OK);
    assert_int_equal(res.n_spots, 1);
    const starcal_centroid_spot_t *sp = starcal_centroid_spot(&g_ctx, 0);
    SC_ASSERT_NEAR(sp->spot.u_px, s.u, 0.1);
    SC_ASSERT_NEAR(sp->spot.v_px, s.v, 0.1);
}

// The scalar paths behind the fast ones: a 16-bit sky above half scale (threshold >
// 0x7FFF: no word-parallel skip), a background step of 5000 ADU between tile columns
// and a 150-ADU read noise (samples outside the tile histogram: quickselect and the
// sample-sum clipping), an 8-bit sky at 200 ADU (threshold > 0x7F). Every star is found
// where it was rendered and the noise level is estimated.
static void test_scalar_paths(void **state)
{
    (void)state;
    sc_rng_t r = {0xabcdull};
    const uint32_t w = 256, h = 128;
    const double xs[4] = {40.3, 80.6, 176.2, 215.7}, ys[2] = {32.4, 95.8};
    for (int c = 0; c < 3; ++c) {
        const double sky = c == 0 ? 40000.0 : 1000.0;
        const double read = c == 2 ? 150.0 : READ_E;
        const double flux = c == 2 ? 2e5 : 20000.0;
        img_clear(w, h, sky);
        if (c == 1) {
            for (uint32_t y = 0; y < h; ++y) {
                for (uint32_t x = 128; x < w; ++x) {
                    g_img[y * w + x] += 5000.0f;
                }
            }
        }
        star_t stars[8];
        for (int k = 0; k < 8; ++k) {
            stars[k].u = xs[k % 4];
            stars[k].v = ys[k / 4];
            stars[k].flux = flux;
            stars[k].sigma = c == 2 ? 1.2 : 1.0;
            img_add_star(w, h, &stars[k]);
        }
        for (uint32_t i = 0; i < w * h; ++i) {
            const double e = (double)g_img[i];
            const double v = floor(e + sqrt(e - sky + read * read + (c == 2 ? 0.0 : 20.0)) *
                                           gauss01(&r) + 0.5);
            g_f16[i] = (uint16_t)(v < 0.0 ? 0.0 : (v > 65535.0 ? 65535.0 : v));
        }
        init_ctx(STARCAL_CENTROID_GAUSS_FIT);
        const starcal_frame_view_t f = view16(g_f16, w, h, w);
        starcal_centroid_result_t res;
        assert_int_equal(starcal_centroid_run(&g_ctx, &f, &res), STARCAL_OK);
        assert_int_equal(res.n_spots, 8);
        for (int k = 0; k < 8; ++k) {
            const int i = nearest(&res, stars[k].u, stars[k].v, 1.0);
            assert_true(i >= 0);
            const starcal_centroid_spot_t *sp = starcal_centroid_spot(&g_ctx, (uint32_t)i);
            SC_ASSERT_NEAR(sp->spot.u_px, stars[k].u, TOL_PATHS_PX);
            SC_ASSERT_NEAR(sp->spot.v_px, stars[k].v, TOL_PATHS_PX);
        }
        if (c == 2) {
            SC_ASSERT_NEAR(res.noise_median_adu, read, TOL_NOISE_REL * read);
        }
    }
    // 8-bit sky at 200 ADU (noise 1.5 ADU), a star 40 ADU high.
    const star_t s8 = {31.3, 22.6, 250.0, 1.0};
    img_clear(64, 48, 200.0);
    img_add_star(64, 48, &s8);
    for (uint32_t i = 0; i < 64u * 48u; ++i) {
        const double v = floor((double)g_img[i] + 1.5 * gauss01(&r) + 0.5);
        g_f8[i] = (uint8_t)(v < 0.0 ? 0.0 : (v > 255.0 ? 255.0 : v));
    }
    init_ctx(STARCAL_CENTROID_GAUSS_FIT);
    const starcal_frame_view_t f8 = view8(g_f8, 64, 48);
    starcal_centroid_result_t res8;
    assert_int_equal(starcal_centroid_run(&g_ctx, &f8, &res8), STARCAL_OK);
    assert_int_equal(res8.n_spots, 1);
    const starcal_centroid_spot_t *sp8 = starcal_centroid_spot(&g_ctx, 0);
    SC_ASSERT_NEAR(sp8->spot.u_px, s8.u, 0.1);
    SC_ASSERT_NEAR(sp8->spot.v_px, s8.v, 0.1);
}

static void test_bad_input(void **state)
{
    (void)state;
    starcal_centroid_config_t cfg;
    starcal_centroid_config_default(&cfg);
    static starcal_centroid_ctx_t fresh;
    memset(&fresh, 0, sizeof fresh);
    starcal_centroid_result_t res;
    starcal_frame_view_t f = view16(g_f16, 8, 8, 8);
    assert_int_equal(starcal_centroid_init(NULL, &cfg), STARCAL_ERR_NULL);
    assert_int_equal(starcal_centroid_init(&fresh, NULL), STARCAL_ERR_NULL);
    assert_int_equal(starcal_centroid_run(&fresh, &f, &res), STARCAL_ERR_NOT_INIT);
    // Invalid configurations leave the context untouched (still not initialised).
    starcal_centroid_config_t bad = cfg;
    bad.k_sigma = NAN;
    assert_int_equal(starcal_centroid_init(&fresh, &bad), STARCAL_ERR_NONFINITE);
    bad = cfg;
    bad.tile_px = 2;
    assert_int_equal(starcal_centroid_init(&fresh, &bad), STARCAL_ERR_CONFIG);
    bad = cfg;
    bad.fit_half_px = STARCAL_CENTROID_MAX_FIT_HALF + 1;
    assert_int_equal(starcal_centroid_init(&fresh, &bad), STARCAL_ERR_CONFIG);
    bad = cfg;
    bad.method = (starcal_centroid_method_t)7;
    assert_int_equal(starcal_centroid_init(&fresh, &bad), STARCAL_ERR_CONFIG);
    bad = cfg;
    bad.join_gap_px = STARCAL_CENTROID_MAX_JOIN_GAP + 1u;
    assert_int_equal(starcal_centroid_init(&fresh, &bad), STARCAL_ERR_CONFIG);
    bad = cfg;
    bad.max_pixels = STARCAL_CENTROID_MAX_SPOT_PIXELS + 1u;
    assert_int_equal(starcal_centroid_init(&fresh, &bad), STARCAL_ERR_CONFIG);
    bad = cfg;
    bad.sample_step_px = 1; // 64 x 64 samples > capacity
    assert_int_equal(starcal_centroid_init(&fresh, &bad),
                     64 * 64 > STARCAL_CENTROID_MAX_TILE_SAMPLES ? STARCAL_ERR_CONFIG
                                                                 : STARCAL_OK);
    memset(&fresh, 0, sizeof fresh);
    assert_int_equal(starcal_centroid_run(&fresh, &f, &res), STARCAL_ERR_NOT_INIT);
    assert_int_equal(starcal_centroid_init(&fresh, &cfg), STARCAL_OK);
    assert_int_equal(starcal_centroid_run(NULL, &f, &res), STARCAL_ERR_NULL);
    assert_int_equal(starcal_centroid_run(&fresh, NULL, &res), STARCAL_ERR_NULL);
    uint32_t n = 0;
    starcal_spot_t one;
    assert_int_equal(starcal_centroid_get_spots(&fresh, &one, 1, &n), STARCAL_ERR_STATE);
    starcal_frame_view_t b = f;
    b.data8 = g_f8; // two pointers
    assert_int_equal(starcal_centroid_run(&fresh, &b, &res), STARCAL_ERR_CENTROID_FRAME);
    b = f;
    b.data16 = NULL; // none
    assert_int_equal(starcal_centroid_run(&fresh, &b, &res), STARCAL_ERR_CENTROID_FRAME);
    b = f;
    b.stride_px = 7;
    assert_int_equal(starcal_centroid_run(&fresh, &b, &res), STARCAL_ERR_CENTROID_FRAME);
    b = f;
    b.width_px = 0;
    assert_int_equal(starcal_centroid_run(&fresh, &b, &res), STARCAL_ERR_CENTROID_FRAME);
    b = f;
    b.bit_depth = 8; // 16-bit pointer with depth 8
    assert_int_equal(starcal_centroid_run(&fresh, &b, &res), STARCAL_ERR_CENTROID_FRAME);
    b = f;
    b.bit_depth = 17;
    assert_int_equal(starcal_centroid_run(&fresh, &b, &res), STARCAL_ERR_CENTROID_FRAME);
    // A failed run leaves no stale results readable.
    assert_null(starcal_centroid_spot(&fresh, 0));
    assert_int_equal(starcal_centroid_get_spots(&fresh, &one, 1, &n), STARCAL_ERR_STATE);
    // More tiles than the capacity: tiles are enlarged, the run succeeds.
    starcal_centroid_config_t small = cfg;
    small.tile_px = 4;
    small.sample_step_px = 1;
    assert_int_equal(starcal_centroid_init(&fresh, &small), STARCAL_OK);
    const uint32_t side = 4u * 64u;
    for (uint32_t i = 0; i < side * side; ++i) {
        g_f16[i] = 100;
    }
    g_f16[100u * side + 100u] = 4000;
    g_f16[100u * side + 101u] = 3000;
    g_f16[101u * side + 100u] = 3000;
    g_f16[101u * side + 101u] = 2500;
    b = view16(g_f16, side, side, side);
    assert_int_equal(starcal_centroid_run(&fresh, &b, &res), STARCAL_OK);
    assert_int_equal(res.n_spots, 1);
    assert_true(starcal_centroid_context_bytes() == sizeof(starcal_centroid_ctx_t));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_noiseless_exact),
        cmocka_unit_test(test_noisy_accuracy),
        cmocka_unit_test(test_blank_and_saturated_frames),
        cmocka_unit_test(test_saturated_star),
        cmocka_unit_test(test_border_stars),
        cmocka_unit_test(test_close_pair),
        cmocka_unit_test(test_hot_pixels),
        cmocka_unit_test(test_cosmic_and_trail),
        cmocka_unit_test(test_join_fragments),
        cmocka_unit_test(test_capacity_overflow),
        cmocka_unit_test(test_tiny_frames),
        cmocka_unit_test(test_max_dimensions),
        cmocka_unit_test(test_stride),
        cmocka_unit_test(test_8bit_frame),
        cmocka_unit_test(test_scalar_paths),
        cmocka_unit_test(test_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
