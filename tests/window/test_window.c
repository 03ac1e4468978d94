// Unit tests of lib/window: limits honoured exactly, bad frames refused whole without
// touching what the window holds, attitudes re-referenced to the first frame.
#include "sc_test.h"

#include <string.h>

#include "starcal_gyro.h"
#include "starcal_math.h"
#include "starcal_window.h"

#define TOL_Q 1e-15          // quaternion products of unit quaternions, a few ulps
#define TOL_PX_FLOAT 6.2e-5  // float storage of a pixel coordinate below 1024 px
#define TOL_RATE_LSB (0.5 / 32767.0) // stored rate: half a unit of 1 rad/s / 32767
#define TOL_ROUND 1e-14      // rounding of a few products of O(1) values
#define FRAME_DT_US 200000   // 5 Hz
#define TOL_GYRO_Q 1e-13     // constant-rate gyro attitude after 3 s: rounding only

static starcal_window_t g_win;
static starcal_window_t g_copy;
static starcal_gyro_t g_gyro;

static void init_default(starcal_window_t *win)
{
    starcal_window_config_t cfg;
    assert_int_equal(starcal_window_config_default(&cfg), STARCAL_OK);
    assert_int_equal(starcal_window_init(win, &cfg), STARCAL_OK);
}

// Gyro attitude q_{G(t) G_ref} of a constant rate w [rad/s] from t = 0: exp(-w t).
static void const_rate_q(const double w[3], double t_s, double q[4])
{
    const double th[3] = {-w[0] * t_s, -w[1] * t_s, -w[2] * t_s};
    starcal_q_exp(th, q);
}

static void make_stars(starcal_window_star_t *s, uint32_t n, uint32_t seed)
{
    sc_rng_t r = {0x9e3779b97f4a7c15ull ^ seed};
    for (uint32_t j = 0; j < n; ++j) {
        s[j].u_px = sc_rng_range(&r, 0.0, 1023.0);
        s[j].v_px = sc_rng_range(&r, 0.0, 1023.0);
        s[j].star = (uint16_t)((seed * 7u + j) % 9000u);
    }
}

static void test_config_validation(void **state)
{
    (void)state;
    starcal_window_config_t cfg;
    assert_int_equal(starcal_window_config_default(NULL), STARCAL_ERR_NULL);
    assert_int_equal(starcal_window_config_default(&cfg), STARCAL_OK);
    SC_ASSERT_NEAR(cfg.max_duration_s, 500.0, 0.0);
    assert_int_equal(starcal_window_init(NULL, &cfg), STARCAL_ERR_NULL);
    assert_int_equal(starcal_window_init(&g_win, NULL), STARCAL_ERR_NULL);
    starcal_window_config_t bad = cfg;
    bad.max_duration_s = 0.0;
    assert_int_equal(starcal_window_init(&g_win, &bad), STARCAL_ERR_CONFIG);
    bad.max_duration_s = 4001.0;
    assert_int_equal(starcal_window_init(&g_win, &bad), STARCAL_ERR_CONFIG);
    bad.max_duration_s = NAN;
    assert_int_equal(starcal_window_init(&g_win, &bad), STARCAL_ERR_NONFINITE);
    bad = cfg;
    bad.rate_full_scale_rad_s = -1.0;
    assert_int_equal(starcal_window_init(&g_win, &bad), STARCAL_ERR_CONFIG);
    bad = cfg;
    bad.row_time_s = 2e-3;
    assert_int_equal(starcal_window_init(&g_win, &bad), STARCAL_ERR_CONFIG);
    bad = cfg;
    bad.height_px = 0u;
    assert_int_equal(starcal_window_init(&g_win, &bad), STARCAL_ERR_CONFIG);
    // Calls on a never-initialised context are refused.
    memset(&g_copy, 0, sizeof g_copy);
    const double q[4] = {1.0, 0.0, 0.0, 0.0};
    assert_int_equal(starcal_window_add_frame(&g_copy, 0, q, NULL, NULL, 0u),
                     STARCAL_ERR_NOT_INIT);
    assert_int_equal(starcal_window_reset(&g_copy), STARCAL_ERR_NOT_INIT);
    assert_int_equal((int)starcal_window_n_frames(&g_copy), 0);
}

static void test_sizes_and_ram(void **state)
{
    (void)state;
    assert_true(sizeof(starcal_window_rec_t) <= 48u);
    assert_true(sizeof(starcal_window_obs_t) <= 12u);
    // The whole default window (frames + observations + header) within 640 KiB.
    assert_true(sizeof(starcal_window_t) <= 640u * 1024u);
}

static void test_frame_capacity_exact(void **state)
{
    (void)state;
    init_default(&g_win);
    const double w[3] = {0.0, 0.0, 0.01};
    starcal_window_star_t s[1];
    for (uint32_t k = 0; k < (uint32_t)STARCAL_MAX_WINDOW_FRAMES; ++k) {
        double q[4];
        const_rate_q(w, (double)k * 0.01, q);
        make_stars(s, 1u, k);
        assert_int_equal(starcal_window_close_reason(&g_win), STARCAL_WINDOW_OPEN);
        // 10 ms spacing keeps 2500 frames inside 500 s.
        assert_int_equal(starcal_window_add_frame(&g_win, (int64_t)k * 10000, q, w, s, 1u),
                         STARCAL_OK);
    }
    assert_int_equal((int)starcal_window_n_frames(&g_win), STARCAL_MAX_WINDOW_FRAMES);
    assert_int_equal(starcal_window_close_reason(&g_win), STARCAL_WINDOW_CLOSED_FRAMES);
    double q[4];
    const_rate_q(w, 30.0, q);
    assert_int_equal(starcal_window_add_frame(&g_win, 30000000, q, w, s, 1u),
                     STARCAL_ERR_WINDOW_CLOSED);
    assert_int_equal((int)starcal_window_n_frames(&g_win), STARCAL_MAX_WINDOW_FRAMES);
    assert_int_equal((int)starcal_window_n_obs(&g_win), STARCAL_MAX_WINDOW_FRAMES);
    // Reset reopens an empty window.
    assert_int_equal(starcal_window_reset(&g_win), STARCAL_OK);
    assert_int_equal((int)starcal_window_n_frames(&g_win), 0);
    assert_int_equal(starcal_window_close_reason(&g_win), STARCAL_WINDOW_OPEN);
}

static void test_obs_capacity_exact(void **state)
{
    (void)state;
    static starcal_window_star_t s[1000];
    const uint32_t per = 100u;
    const uint32_t n_fill = (uint32_t)STARCAL_MAX_WINDOW_OBS / per; // whole frames that fit
    const uint32_t rest = (uint32_t)STARCAL_MAX_WINDOW_OBS - n_fill * per;
    const double q[4] = {1.0, 0.0, 0.0, 0.0};

    // (a) a frame whose stars do not fit is refused and closes the window.
    init_default(&g_win);
    for (uint32_t k = 0; k < n_fill; ++k) {
        make_stars(s, per, k);
        assert_int_equal(starcal_window_add_frame(&g_win, (int64_t)k * FRAME_DT_US, q, NULL, s,
                                                  per),
                         STARCAL_OK);
    }
    if (rest == 0u) {
        // Exactly full: closed by the observation capacity, every star kept.
        assert_int_equal(starcal_window_close_reason(&g_win), STARCAL_WINDOW_CLOSED_OBS);
        assert_int_equal((int)starcal_window_n_obs(&g_win), STARCAL_MAX_WINDOW_OBS);
        // (b) one star short of full, then a frame one star too big.
        init_default(&g_win);
        for (uint32_t k = 0; k + 1u < n_fill; ++k) {
            make_stars(s, per, k);
            assert_int_equal(starcal_window_add_frame(&g_win, (int64_t)k * FRAME_DT_US, q, NULL,
                                                      s, per),
                             STARCAL_OK);
        }
        make_stars(s, per - 1u, 77u);
        assert_int_equal(starcal_window_add_frame(&g_win, (int64_t)n_fill * FRAME_DT_US, q,
                                                  NULL, s, per - 1u),
                         STARCAL_OK);
    }
    const uint32_t n_obs_before = starcal_window_n_obs(&g_win);
    const uint32_t n_frames_before = starcal_window_n_frames(&g_win);
    const uint32_t too_many = (uint32_t)STARCAL_MAX_WINDOW_OBS - n_obs_before + 1u;
    assert_true(too_many <= 1000u);
    make_stars(s, too_many, 5u);
    assert_int_equal(starcal_window_add_frame(&g_win, (int64_t)(n_fill + 5u) * FRAME_DT_US, q,
                                              NULL, s, too_many),
                     STARCAL_ERR_WINDOW_FULL);
    assert_int_equal(starcal_window_close_reason(&g_win), STARCAL_WINDOW_CLOSED_OBS);
    assert_int_equal((int)starcal_window_n_obs(&g_win), (int)n_obs_before);
    assert_int_equal((int)starcal_window_n_frames(&g_win), (int)n_frames_before);
}

static void test_duration_limit_exact(void **state)
{
    (void)state;
    starcal_window_config_t cfg;
    assert_int_equal(starcal_window_config_default(&cfg), STARCAL_OK);
    cfg.max_duration_s = 2.0;
    assert_int_equal(starcal_window_init(&g_win, &cfg), STARCAL_OK);
    const double q[4] = {1.0, 0.0, 0.0, 0.0};
    const int64_t t0 = -123456789; // any clock origin, including negative times
    // Irregular spacing, last frame exactly at t0 + 2 s.
    const int64_t dts[] = {0, 1, 150000, 1000000, 1999999, 2000000};
    for (size_t i = 0; i < sizeof dts / sizeof dts[0]; ++i) {
        assert_int_equal(starcal_window_add_frame(&g_win, t0 + dts[i], q, NULL, NULL, 0u),
                         STARCAL_OK);
    }
    assert_int_equal(starcal_window_close_reason(&g_win), STARCAL_WINDOW_OPEN);
    assert_true(starcal_window_duration_us(&g_win) == 2000000);
    memcpy(&g_copy, &g_win, sizeof g_win);
    assert_int_equal(starcal_window_add_frame(&g_win, t0 + 2000001, q, NULL, NULL, 0u),
                     STARCAL_ERR_WINDOW_FULL);
    assert_int_equal(starcal_window_close_reason(&g_win), STARCAL_WINDOW_CLOSED_DURATION);
    assert_int_equal((int)starcal_window_n_frames(&g_win), 6);
    // Only the close reason changed.
    g_copy.reason = STARCAL_WINDOW_CLOSED_DURATION;
    assert_memory_equal(&g_copy, &g_win, sizeof g_win);
}

static void test_default_duration_500s(void **state)
{
    (void)state;
    // Default limit: frames 1 s apart from 0 to exactly 500 s are all taken.
    init_default(&g_win);
    const double q[4] = {1.0, 0.0, 0.0, 0.0};
    for (int64_t k = 0; k <= 500; ++k) {
        assert_int_equal(starcal_window_add_frame(&g_win, k * 1000000, q, NULL, NULL, 0u),
                         STARCAL_OK);
    }
    assert_int_equal(starcal_window_close_reason(&g_win), STARCAL_WINDOW_OPEN);
    assert_true(starcal_window_duration_us(&g_win) == 500000000);
    assert_int_equal(starcal_window_add_frame(&g_win, 500000001, q, NULL, NULL, 0u),
                     STARCAL_ERR_WINDOW_FULL);
    assert_int_equal(starcal_window_close_reason(&g_win), STARCAL_WINDOW_CLOSED_DURATION);
    assert_int_equal((int)starcal_window_n_frames(&g_win), 501);
}

static void test_bad_frames_refused_whole(void **state)
{
    (void)state;
    init_default(&g_win);
    starcal_window_star_t s[20];
    const double w[3] = {0.01, -0.02, 0.005};
    for (uint32_t k = 0; k < 10u; ++k) {
        double q[4];
        const_rate_q(w, (double)k * 0.2, q);
        make_stars(s, 20u, k);
        assert_int_equal(starcal_window_add_frame(&g_win, (int64_t)k * FRAME_DT_US, q, w, s,
                                                  20u),
                         STARCAL_OK);
    }
    memcpy(&g_copy, &g_win, sizeof g_win);
    const int64_t t_next = 10 * FRAME_DT_US;
    double q[4];
    const_rate_q(w, 2.0, q);
    make_stars(s, 20u, 99u);

    // Duplicate and earlier times.
    assert_int_equal(starcal_window_add_frame(&g_win, 9 * FRAME_DT_US, q, w, s, 20u),
                     STARCAL_ERR_WINDOW_TIME);
    assert_int_equal(starcal_window_add_frame(&g_win, 3 * FRAME_DT_US, q, w, s, 20u),
                     STARCAL_ERR_WINDOW_TIME);
    // Non-finite and non-unit attitudes.
    double qb[4] = {q[0], q[1], NAN, q[3]};
    assert_int_equal(starcal_window_add_frame(&g_win, t_next, qb, w, s, 20u),
                     STARCAL_ERR_NONFINITE);
    qb[2] = INFINITY;
    assert_int_equal(starcal_window_add_frame(&g_win, t_next, qb, w, s, 20u),
                     STARCAL_ERR_NONFINITE);
    const double q_long[4] = {q[0] * 1.001, q[1] * 1.001, q[2] * 1.001, q[3] * 1.001};
    assert_int_equal(starcal_window_add_frame(&g_win, t_next, q_long, w, s, 20u),
                     STARCAL_ERR_RANGE);
    // Rates: non-finite, above full scale.
    const double w_nan[3] = {0.0, NAN, 0.0};
    assert_int_equal(starcal_window_add_frame(&g_win, t_next, q, w_nan, s, 20u),
                     STARCAL_ERR_NONFINITE);
    const double w_big[3] = {0.0, 1.5, 0.0};
    assert_int_equal(starcal_window_add_frame(&g_win, t_next, q, w_big, s, 20u),
                     STARCAL_ERR_RANGE);
    // A bad star anywhere (here the last one) refuses the whole frame.
    s[19].v_px = NAN;
    assert_int_equal(starcal_window_add_frame(&g_win, t_next, q, w, s, 20u),
                     STARCAL_ERR_NONFINITE);
    s[19].v_px = -INFINITY;
    assert_int_equal(starcal_window_add_frame(&g_win, t_next, q, w, s, 20u),
                     STARCAL_ERR_NONFINITE);
    s[19].v_px = 1e6;
    assert_int_equal(starcal_window_add_frame(&g_win, t_next, q, w, s, 20u),
                     STARCAL_ERR_RANGE);
    s[19].v_px = 10.0;
    // NULL pointers.
    assert_int_equal(starcal_window_add_frame(NULL, t_next, q, w, s, 20u), STARCAL_ERR_NULL);
    assert_int_equal(starcal_window_add_frame(&g_win, t_next, NULL, w, s, 20u),
                     STARCAL_ERR_NULL);
    assert_int_equal(starcal_window_add_frame(&g_win, t_next, q, w, NULL, 20u),
                     STARCAL_ERR_NULL);
    assert_int_equal(starcal_window_add_frame(&g_win, t_next, q, w, s, 70000u),
                     STARCAL_ERR_RANGE);
    // Nothing changed, byte for byte.
    assert_memory_equal(&g_copy, &g_win, sizeof g_win);
    // The window still takes the good frame afterwards.
    assert_int_equal(starcal_window_add_frame(&g_win, t_next, q, w, s, 20u), STARCAL_OK);
    assert_int_equal((int)starcal_window_n_frames(&g_win), 11);
    // Closing: the first reason sticks, other reasons are not the caller's to give.
    assert_int_equal(starcal_window_close(&g_win, STARCAL_WINDOW_CLOSED_FRAMES),
                     STARCAL_ERR_RANGE);
    assert_int_equal(starcal_window_close(&g_win, STARCAL_WINDOW_CLOSED_GYRO_GAP), STARCAL_OK);
    assert_int_equal(starcal_window_close(&g_win, STARCAL_WINDOW_CLOSED_CALLER), STARCAL_OK);
    assert_int_equal(starcal_window_close_reason(&g_win), STARCAL_WINDOW_CLOSED_GYRO_GAP);
    assert_int_equal(starcal_window_add_frame(&g_win, t_next + FRAME_DT_US, q, w, s, 20u),
                     STARCAL_ERR_WINDOW_CLOSED);
}

static void test_contents_and_rereferencing(void **state)
{
    (void)state;
    init_default(&g_win);
    // Offered attitudes are relative to an arbitrary reference: q_{G_k G_ref} =
    // q_motion(t_k) (x) q_off. The window must hold q_{G_k G_0}, i.e. C_k C_0^T.
    const double w[3] = {0.02, -0.01, 0.015};
    const double off_axis[3] = {0.3, -1.1, 2.0};
    double q_off[4];
    starcal_q_exp(off_axis, q_off);
    static starcal_window_star_t s[13];
    uint32_t expected_first = 0u;
    for (uint32_t k = 0; k < 40u; ++k) {
        const double t_s = 100.0 + 0.2 * (double)k + 0.013 * (double)(k % 3u);
        double q_m[4];
        double q_ref[4];
        const_rate_q(w, t_s, q_m);
        starcal_q_mul(q_m, q_off, q_ref);
        const uint32_t n = k % 13u;
        make_stars(s, n, k);
        assert_int_equal(starcal_window_add_frame(&g_win, (int64_t)(t_s * 1e6), q_ref, w, s, n),
                         STARCAL_OK);
        starcal_window_frame_t f;
        assert_int_equal(starcal_window_frame(&g_win, k, &f), STARCAL_OK);
        assert_int_equal((int)f.first_obs, (int)expected_first);
        assert_int_equal((int)f.n_obs, (int)n);
        assert_true(f.t_us == (int64_t)(t_s * 1e6));
        // Independent expectation from rotation matrices: C_{G_k G_0} = C_k C_0^T.
        double c_k[3][3];
        double c_0[3][3];
        double c_rel[3][3];
        double c_got[3][3];
        double q0[4];
        double qk[4];
        const_rate_q(w, 100.0, q0);
        starcal_q_mul(q0, q_off, qk);
        starcal_q_to_m3(qk, c_0);
        starcal_q_to_m3(q_ref, c_k);
        starcal_m3_mult(c_k, c_0, c_rel);
        starcal_q_to_m3(f.q_gk_g0, c_got);
        for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) {
                SC_ASSERT_NEAR(c_got[i][j], c_rel[i][j], 8.0 * TOL_Q);
            }
            SC_ASSERT_NEAR(f.w_g_rad_s[i], w[i], TOL_RATE_LSB + TOL_ROUND);
        }
        for (uint32_t j = 0; j < n; ++j) {
            starcal_window_obs_t o;
            assert_int_equal(starcal_window_obs(&g_win, expected_first + j, &o), STARCAL_OK);
            SC_ASSERT_NEAR(o.u_px, s[j].u_px, TOL_PX_FLOAT);
            SC_ASSERT_NEAR(o.v_px, s[j].v_px, TOL_PX_FLOAT);
            assert_int_equal(o.star, s[j].star);
            assert_int_equal(o.frame, (int)k);
        }
        expected_first += n;
    }
    starcal_window_frame_t f0;
    assert_int_equal(starcal_window_frame(&g_win, 0u, &f0), STARCAL_OK);
    assert_true(f0.q_gk_g0[0] == 1.0 && f0.q_gk_g0[1] == 0.0 && f0.q_gk_g0[2] == 0.0 &&
                f0.q_gk_g0[3] == 0.0);
    uint32_t n_view = 0u;
    const starcal_window_obs_t *view = starcal_window_obs_view(&g_win, &n_view);
    assert_non_null(view);
    assert_int_equal((int)n_view, (int)expected_first);
    assert_int_equal((int)starcal_window_n_obs(&g_win), (int)expected_first);
    starcal_window_frame_t f;
    assert_int_equal(starcal_window_frame(&g_win, 40u, &f), STARCAL_ERR_RANGE);
    starcal_window_obs_t o;
    assert_int_equal(starcal_window_obs(&g_win, expected_first, &o), STARCAL_ERR_RANGE);
    assert_int_equal(starcal_window_frame(&g_win, 0u, NULL), STARCAL_ERR_NULL);
}

static void test_row_attitude(void **state)
{
    (void)state;
    starcal_window_config_t cfg;
    assert_int_equal(starcal_window_config_default(&cfg), STARCAL_OK);
    cfg.row_time_s = 30e-6;
    cfg.height_px = 1024u;
    cfg.rate_full_scale_rad_s = 0.5;
    assert_int_equal(starcal_window_init(&g_win, &cfg), STARCAL_OK);
    // Constant rate: the exact gyro attitude at any time is exp(-w t), so the row at v has
    // q_{G(t_k + dt) G_0} = exp(-w (t_k + dt - t_0)).
    const double w[3] = {0.0123, -0.0174, 0.0051};
    for (uint32_t k = 0; k < 5u; ++k) {
        double q[4];
        const_rate_q(w, 0.2 * (double)k, q);
        assert_int_equal(starcal_window_add_frame(&g_win, (int64_t)k * FRAME_DT_US, q, w,
                                                  NULL, 0u),
                         STARCAL_OK);
    }
    // Quantisation of the stored rate: <= half a unit per axis, times |dt|.
    const double lsb = cfg.rate_full_scale_rad_s / 32767.0;
    const double rows[] = {0.0, 100.25, 511.5, 800.0, 1023.0};
    for (size_t i = 0; i < sizeof rows / sizeof rows[0]; ++i) {
        double q_row[4];
        double dt = 0.0;
        assert_int_equal(starcal_window_row_attitude(&g_win, 3u, rows[i], q_row, &dt),
                         STARCAL_OK);
        SC_ASSERT_NEAR(dt, (rows[i] - 511.5) * 30e-6, TOL_ROUND);
        double q_exp[4];
        const_rate_q(w, 0.6 + dt, q_exp);
        double q_err[4];
        double q_exp_c[4];
        double th[3];
        starcal_q_conj(q_exp, q_exp_c);
        starcal_q_mul(q_row, q_exp_c, q_err);
        starcal_q_log(q_err, th);
        const double tol = 0.5 * lsb * sqrt(3.0) * fabs(dt) + TOL_ROUND;
        assert_true(starcal_v3_norm(th) <= tol);
    }
    double q_row[4];
    assert_int_equal(starcal_window_row_attitude(&g_win, 5u, 0.0, q_row, NULL),
                     STARCAL_ERR_RANGE);
    assert_int_equal(starcal_window_row_attitude(&g_win, 0u, NAN, q_row, NULL),
                     STARCAL_ERR_NONFINITE);
}

// The pipeline of a correlation window: gyro samples in, frames added at their final
// gyro attitude. Bad gyro samples (NaN, duplicate, saturated) and a gap never touch the
// frames already in the window; the gap closes it (broken, not bridged).
static void test_gyro_faults_never_corrupt_window(void **state)
{
    (void)state;
    starcal_gyro_config_t gcfg;
    assert_int_equal(starcal_gyro_config_default(&gcfg), STARCAL_OK);
    assert_int_equal(starcal_gyro_init(&g_gyro, &gcfg), STARCAL_OK);
    init_default(&g_win);
    const double w[3] = {0.01, -0.02, 0.015};
    starcal_window_star_t s[15];
    int64_t next_frame_us = 50000;
    uint32_t k_frame = 0u;
    for (int64_t k = 0; k <= 300; ++k) { // 3 s at 100 Hz
        assert_int_equal(starcal_gyro_add(&g_gyro, k * 10000, w), STARCAL_OK);
        int64_t t_final = 0;
        if (starcal_gyro_span(&g_gyro, NULL, &t_final, NULL) != STARCAL_OK) {
            continue;
        }
        while (next_frame_us <= t_final) {
            double q[4];
            double wq[3];
            assert_int_equal(starcal_gyro_attitude_at(&g_gyro, next_frame_us, 0.0, q, wq),
                             STARCAL_OK);
            make_stars(s, 15u, k_frame);
            assert_int_equal(starcal_window_add_frame(&g_win, next_frame_us, q, wq, s, 15u),
                             STARCAL_OK);
            ++k_frame;
            next_frame_us += FRAME_DT_US;
        }
    }
    assert_int_equal((int)starcal_window_n_frames(&g_win), 15);
    memcpy(&g_copy, &g_win, sizeof g_win);
    const double nan_w[3] = {NAN, 0.0, 0.0};
    const double sat_w[3] = {0.0, 0.0, 50.0};
    assert_int_equal(starcal_gyro_add(&g_gyro, 3010000, nan_w), STARCAL_ERR_NONFINITE);
    assert_int_equal(starcal_gyro_add(&g_gyro, 3000000, w), STARCAL_ERR_GYRO_TIME);
    assert_int_equal(starcal_gyro_add(&g_gyro, 2990000, w), STARCAL_ERR_GYRO_TIME);
    assert_int_equal(starcal_gyro_add(&g_gyro, 3010000, w), STARCAL_OK);
    assert_int_equal(starcal_gyro_add(&g_gyro, 3020000, sat_w), STARCAL_ERR_GYRO_SATURATED);
    // The ended segment ends at its last sample, 3.01 s: later times are not covered.
    double q[4];
    assert_int_equal(starcal_gyro_attitude_at(&g_gyro, 3050000, 0.0, q, NULL),
                     STARCAL_ERR_GYRO_OUT_OF_SPAN);
    // A gap after the restart: the caller closes the window for the gyro break.
    assert_int_equal(starcal_gyro_add(&g_gyro, 3030000, w), STARCAL_OK);
    assert_int_equal((int)starcal_gyro_segment(&g_gyro), 1);
    assert_int_equal(starcal_gyro_add(&g_gyro, 4030000, w), STARCAL_ERR_GYRO_GAP);
    assert_int_equal(starcal_window_close(&g_win, STARCAL_WINDOW_CLOSED_GYRO_GAP), STARCAL_OK);
    // Nothing in the window moved but its close reason.
    g_copy.reason = STARCAL_WINDOW_CLOSED_GYRO_GAP;
    assert_memory_equal(&g_copy, &g_win, sizeof g_win);
    // Its frames still hold exp(-w (t_k - t_0)) relative to frame 0.
    for (uint32_t k = 0; k < starcal_window_n_frames(&g_win); ++k) {
        starcal_window_frame_t f;
        assert_int_equal(starcal_window_frame(&g_win, k, &f), STARCAL_OK);
        double qt[4];
        const_rate_q(w, (double)(f.t_us - 50000) * 1e-6, qt);
        for (int i = 0; i < 4; ++i) {
            SC_ASSERT_NEAR(f.q_gk_g0[i], qt[i], TOL_GYRO_Q);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_config_validation),
        cmocka_unit_test(test_sizes_and_ram),
        cmocka_unit_test(test_frame_capacity_exact),
        cmocka_unit_test(test_obs_capacity_exact),
        cmocka_unit_test(test_duration_limit_exact),
        cmocka_unit_test(test_default_duration_500s),
        cmocka_unit_test(test_bad_frames_refused_whole),
        cmocka_unit_test(test_contents_and_rereferencing),
        cmocka_unit_test(test_row_attitude),
        cmocka_unit_test(test_gyro_faults_never_corrupt_window),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
