// Unit tests of lib/gyro against closed-form motions (constant rate, classical coning),
// the error order by step halving, the statuses of bad samples, time offset, bias and
// the prediction's noise model.
#include "sc_test.h"

#include <string.h>

#include "starcal_gyro.h"
#include "starcal_math.h"

#define TOL_ATT_ARCSEC 0.01   // issue #7: noise-free attitude error over 500 s at 100 Hz
#define TOL_ORDER 0.35        // measured order log2(e(h)/e(h/2)) vs the stencil's order
#define TOL_EXACT_RAD 1e-12   // identical computations / exact reproductions
#define TOL_SIGMA_REL 0.15    // Monte-Carlo sigma (200 trials) vs predicted sigma
#define TOL_RATE_MODEL 1e-8   // model rate between samples vs truth [rad/s] (6-point fit)
#define TOL_FORMULA 1e-15     // a closed-form sigma or time recomputed in the test
#define ARCSEC (STARCAL_PI / 648000.0)

// Span of the closed-form runs: the 500 s at 100 Hz. On a core without a double
// FPU (Cortex-M4F under QEMU, software double) the same checks run over 100 s (and the
// irregular-interval run over 20 s) so the firmware test stays within its time limit;
// the full spans run on the host and on the Cortex-M7.
#if defined(__ARM_FP) && !(__ARM_FP & 8)
#define LONG_SPAN_S 100.0
#define IRREGULAR_SPAN_S 20.0
#else
#define LONG_SPAN_S 500.0
#define IRREGULAR_SPAN_S 100.0
#endif

#define CONE_BETA_RAD (STARCAL_PI / 180.0) // 1 deg half-cone angle
#define CONE_OMEGA (2.0 * STARCAL_PI)      // 1 Hz coning

static starcal_gyro_t g_gyro;
static starcal_gyro_t g_copy;

// ---- closed-form motions -------------------------------------------------------------

typedef struct {
    int kind;      // 0 constant rate, 1 coning
    double w0[3];  // constant rate [rad/s]
} motion_t;

// q_{I G}(t) of the classical coning motion: the G axes precess at CONE_OMEGA about I_z
// with half-cone angle beta: q = (cos(b/2), sin(b/2) cos(Wt), sin(b/2) sin(Wt), 0).
static void cone_q_ig(double t, double q[4])
{
    q[0] = cos(0.5 * CONE_BETA_RAD);
    q[1] = sin(0.5 * CONE_BETA_RAD) * cos(CONE_OMEGA * t);
    q[2] = sin(0.5 * CONE_BETA_RAD) * sin(CONE_OMEGA * t);
    q[3] = 0.0;
}

// Exact q_{G(t) G(0)}.
static void truth_q(const motion_t *m, double t, double q[4])
{
    if (m->kind == 0) {
        const double th[3] = {-m->w0[0] * t, -m->w0[1] * t, -m->w0[2] * t};
        starcal_q_exp(th, q);
        return;
    }
    double qt[4];
    double q0[4];
    double qtc[4];
    cone_q_ig(t, qt);
    cone_q_ig(0.0, q0);
    starcal_q_conj(qt, qtc);
    starcal_q_mul(qtc, q0, q); // q_{G_t I} (x) q_{I G_0}
}

// w_G(t) = 2 q_IG* (x) dq_IG/dt (vector part), for the cone in closed form.
static void truth_w(const motion_t *m, double t, double w[3])
{
    if (m->kind == 0) {
        w[0] = m->w0[0];
        w[1] = m->w0[1];
        w[2] = m->w0[2];
        return;
    }
    const double sb = sin(CONE_BETA_RAD);
    const double s2 = sin(0.5 * CONE_BETA_RAD);
    w[0] = -CONE_OMEGA * sb * sin(CONE_OMEGA * t);
    w[1] = CONE_OMEGA * sb * cos(CONE_OMEGA * t);
    w[2] = -2.0 * CONE_OMEGA * s2 * s2;
}

// Exact integral of w_G over (t0, t1] (what an ideal increment gyro delivers).
static void truth_inc(const motion_t *m, double t0, double t1, double d[3])
{
    if (m->kind == 0) {
        for (int i = 0; i < 3; ++i) {
            d[i] = m->w0[i] * (t1 - t0);
        }
        return;
    }
    const double sb = sin(CONE_BETA_RAD);
    const double s2 = sin(0.5 * CONE_BETA_RAD);
    d[0] = sb * (cos(CONE_OMEGA * t1) - cos(CONE_OMEGA * t0));
    d[1] = sb * (sin(CONE_OMEGA * t1) - sin(CONE_OMEGA * t0));
    d[2] = -2.0 * CONE_OMEGA * s2 * s2 * (t1 - t0);
}

// Rotation angle between two attitudes [rad].
static double q_err_rad(const double a[4], const double b[4])
{
    double bc[4];
    double e[4];
    double th[3];
    starcal_q_conj(b, bc);
    starcal_q_mul(a, bc, e);
    starcal_q_log(e, th);
    return starcal_v3_norm(th);
}

static void init_gyro(starcal_gyro_input_t input, uint32_t stencil)
{
    starcal_gyro_config_t cfg;
    assert_int_equal(starcal_gyro_config_default(&cfg), STARCAL_OK);
    cfg.input = input;
    cfg.stencil = stencil;
    cfg.max_gap_s = 0.2;
    assert_int_equal(starcal_gyro_init(&g_gyro, &cfg), STARCAL_OK);
}

// Sample time k [us] with step h_us; jitter > 0 makes intervals irregular (+-jitter).
static int64_t stamp_us(uint64_t k, int64_t h_us, double jitter)
{
    const double j = jitter * sin(1.7 * (double)k) * (double)h_us;
    return (int64_t)k * h_us + (k == 0u ? 0 : (int64_t)j);
}

static void feed(const motion_t *m, starcal_gyro_input_t input, uint64_t k, int64_t h_us,
                 double jitter)
{
    const int64_t t_us = stamp_us(k, h_us, jitter);
    double v[3];
    if (input == STARCAL_GYRO_RATE) {
        truth_w(m, (double)t_us * 1e-6, v);
    } else {
        const double t0 = k == 0u ? -1e-2 : (double)stamp_us(k - 1u, h_us, jitter) * 1e-6;
        truth_inc(m, t0, (double)t_us * 1e-6, v);
    }
    assert_int_equal(starcal_gyro_add(&g_gyro, t_us, v), STARCAL_OK);
}

// Integrate motion m over [0, t_end] at step h_us; return the largest attitude error
// [rad] over queries at 5 Hz frame times (offset into the sample intervals, final values)
// and at t_end.
static double run_motion(const motion_t *m, starcal_gyro_input_t input, uint32_t stencil,
                         int64_t h_us, double t_end_s, double jitter)
{
    init_gyro(input, stencil);
    const uint64_t n = (uint64_t)(t_end_s * 1e6 / (double)h_us + 0.5);
    const int64_t frame_dt_us = 200000;
    int64_t next_frame_us = 3700; // frames fall between samples
    double worst = 0.0;
    for (uint64_t k = 0; k <= n; ++k) {
        feed(m, input, k, h_us, jitter);
        int64_t t_final = 0;
        if (k < 1u || starcal_gyro_span(&g_gyro, NULL, &t_final, NULL) != STARCAL_OK) {
            continue;
        }
        while (next_frame_us <= t_final) {
            double q[4];
            double qt[4];
            assert_int_equal(starcal_gyro_attitude_at(&g_gyro, next_frame_us, 0.0, q, NULL),
                             STARCAL_OK);
            truth_q(m, (double)next_frame_us * 1e-6, qt);
            const double e = q_err_rad(q, qt);
            worst = e > worst ? e : worst;
            next_frame_us += frame_dt_us;
        }
    }
    const int64_t t_last = stamp_us(n, h_us, jitter);
    double q[4];
    double qt[4];
    assert_int_equal(starcal_gyro_attitude_at(&g_gyro, t_last, 0.0, q, NULL), STARCAL_OK);
    truth_q(m, (double)t_last * 1e-6, qt);
    const double e = q_err_rad(q, qt);
    return e > worst ? e : worst;
}

static const motion_t k_const = {0, {0.0123, -0.0174533, 0.0051}};
static const motion_t k_cone = {1, {0.0, 0.0, 0.0}};

static void test_constant_rate_long_span(void **state)
{
    (void)state;
    const double e_rate = run_motion(&k_const, STARCAL_GYRO_RATE, 6u, 10000, LONG_SPAN_S, 0.0);
    const double e_inc =
        run_motion(&k_const, STARCAL_GYRO_INCREMENT, 6u, 10000, LONG_SPAN_S, 0.0);
    print_message("constant rate %.0f s: rate %.3g\", increment %.3g\"\n", LONG_SPAN_S,
                  e_rate / ARCSEC, e_inc / ARCSEC);
    assert_true(e_rate <= TOL_ATT_ARCSEC * ARCSEC);
    assert_true(e_inc <= TOL_ATT_ARCSEC * ARCSEC);
}

static void test_coning_long_span_rate_and_increment(void **state)
{
    (void)state;
    const double e_rate = run_motion(&k_cone, STARCAL_GYRO_RATE, 6u, 10000, LONG_SPAN_S, 0.0);
    const double e_inc =
        run_motion(&k_cone, STARCAL_GYRO_INCREMENT, 6u, 10000, LONG_SPAN_S, 0.0);
    print_message("coning 1 deg 1 Hz %.0f s: rate %.3g\", increment %.3g\"\n", LONG_SPAN_S,
                  e_rate / ARCSEC, e_inc / ARCSEC);
    assert_true(e_rate <= TOL_ATT_ARCSEC * ARCSEC);
    assert_true(e_inc <= TOL_ATT_ARCSEC * ARCSEC);
}

static void test_coning_irregular_intervals(void **state)
{
    (void)state;
    // Intervals vary by +-30 % around 10 ms.
    const double e_rate =
        run_motion(&k_cone, STARCAL_GYRO_RATE, 6u, 10000, IRREGULAR_SPAN_S, 0.3);
    const double e_inc =
        run_motion(&k_cone, STARCAL_GYRO_INCREMENT, 6u, 10000, IRREGULAR_SPAN_S, 0.3);
    print_message("coning, irregular %.0f s: rate %.3g\", increment %.3g\"\n",
                  IRREGULAR_SPAN_S, e_rate / ARCSEC, e_inc / ARCSEC);
    assert_true(e_rate <= TOL_ATT_ARCSEC * ARCSEC);
    assert_true(e_inc <= TOL_ATT_ARCSEC * ARCSEC);
}

// Halving the step divides the error by 2^p, p = the stencil's order.
static void check_order(starcal_gyro_input_t input, uint32_t stencil)
{
    const double t_end = 20.0;
    const double e1 = run_motion(&k_cone, input, stencil, 20000, t_end, 0.0);
    const double e2 = run_motion(&k_cone, input, stencil, 10000, t_end, 0.0);
    const double p = log(e1 / e2) / log(2.0);
    print_message("%s stencil %u: e(20 ms) %.3g\", e(10 ms) %.3g\", ratio %.1f, order %.2f\n",
                  input == STARCAL_GYRO_RATE ? "rate" : "increment", (unsigned)stencil,
                  e1 / ARCSEC, e2 / ARCSEC, e1 / e2, p);
    SC_ASSERT_NEAR(p, (double)stencil, TOL_ORDER);
}

static void test_error_order_by_step_halving(void **state)
{
    (void)state;
    check_order(STARCAL_GYRO_RATE, 2u);
    check_order(STARCAL_GYRO_RATE, 4u);
    check_order(STARCAL_GYRO_RATE, 6u);
    check_order(STARCAL_GYRO_INCREMENT, 2u);
    check_order(STARCAL_GYRO_INCREMENT, 4u);
    check_order(STARCAL_GYRO_INCREMENT, 6u);
}

static void test_increment_reproduced_exactly(void **state)
{
    (void)state;
    // Constant rate about a fixed axis: every increment is the exact rotation, so the
    // integrated attitude is exp(-w t) to rounding, for any stencil.
    const uint32_t stencils[] = {2u, 4u, 6u};
    for (size_t s = 0; s < 3u; ++s) {
        init_gyro(STARCAL_GYRO_INCREMENT, stencils[s]);
        const double w[3] = {0.3, -0.2, 0.1};
        for (int k = 0; k <= 300; ++k) {
            const double d[3] = {w[0] * 0.01, w[1] * 0.01, w[2] * 0.01};
            assert_int_equal(starcal_gyro_add(&g_gyro, (int64_t)k * 10000, d), STARCAL_OK);
        }
        double q[4];
        assert_int_equal(starcal_gyro_attitude_at(&g_gyro, 3000000, 0.0, q, NULL), STARCAL_OK);
        const motion_t m = {0, {w[0], w[1], w[2]}};
        double qt[4];
        truth_q(&m, 3.0, qt);
        assert_true(q_err_rad(q, qt) <= TOL_EXACT_RAD);
    }
}

static void test_time_offset_and_rows(void **state)
{
    (void)state;
    starcal_gyro_config_t cfg;
    assert_int_equal(starcal_gyro_config_default(&cfg), STARCAL_OK);
    cfg.time_offset_s = 0.0123456; // camera time = gyro stamp + offset
    assert_int_equal(starcal_gyro_init(&g_gyro, &cfg), STARCAL_OK);
    for (uint64_t k = 0; k <= 100u; ++k) {
        double v[3];
        truth_w(&k_cone, (double)k * 0.01, v);
        assert_int_equal(starcal_gyro_add(&g_gyro, (int64_t)k * 10000, v), STARCAL_OK);
    }
    // A frame at camera time 0.5 s is gyro time 0.5 - offset; rows add dt_s.
    const double rows_dt[] = {-0.015, -0.0001234, 0.0, 0.0077};
    for (size_t i = 0; i < 4u; ++i) {
        double q[4];
        double w[3];
        assert_int_equal(starcal_gyro_attitude_at(&g_gyro, 500000, rows_dt[i], q, w),
                         STARCAL_OK);
        const double t_g = 0.5 - cfg.time_offset_s + rows_dt[i];
        double qt[4];
        double wt[3];
        truth_q(&k_cone, t_g, qt);
        truth_w(&k_cone, t_g, wt);
        assert_true(q_err_rad(q, qt) <= TOL_ATT_ARCSEC * ARCSEC);
        for (int ax = 0; ax < 3; ++ax) {
            SC_ASSERT_NEAR(w[ax], wt[ax], TOL_RATE_MODEL);
        }
    }
    // Span in camera time.
    int64_t t0 = 0;
    int64_t t1 = 0;
    assert_int_equal(starcal_gyro_span(&g_gyro, &t0, NULL, &t1), STARCAL_OK);
    assert_true(t0 == 12346 && t1 == 1000000 + 12346);
    double q[4];
    assert_int_equal(starcal_gyro_attitude_at(&g_gyro, 1000000 + 12346 + 1, 0.0, q, NULL),
                     STARCAL_ERR_GYRO_OUT_OF_SPAN);
    assert_int_equal(starcal_gyro_attitude_at(&g_gyro, 12345, 0.0, q, NULL),
                     STARCAL_ERR_GYRO_OUT_OF_SPAN);
    assert_int_equal(starcal_gyro_attitude_at(&g_gyro, 1000000, 2.0, q, NULL),
                     STARCAL_ERR_RANGE);
    assert_int_equal(starcal_gyro_attitude_at(&g_gyro, 1000000, NAN, q, NULL),
                     STARCAL_ERR_NONFINITE);
}

static void test_bias_subtraction(void **state)
{
    (void)state;
    const double b[3] = {3e-5, -2e-5, 1e-5};
    for (int inc = 0; inc < 2; ++inc) {
        starcal_gyro_config_t cfg;
        assert_int_equal(starcal_gyro_config_default(&cfg), STARCAL_OK);
        cfg.input = inc ? STARCAL_GYRO_INCREMENT : STARCAL_GYRO_RATE;
        for (int ax = 0; ax < 3; ++ax) {
            cfg.bias_rad_s[ax] = b[ax];
        }
        assert_int_equal(starcal_gyro_init(&g_gyro, &cfg), STARCAL_OK);
        for (uint64_t k = 0; k <= 1000u; ++k) {
            const double t = (double)k * 0.01;
            double v[3];
            if (inc) {
                truth_inc(&k_cone, t - 0.01, t, v);
                for (int ax = 0; ax < 3; ++ax) {
                    v[ax] += b[ax] * 0.01;
                }
            } else {
                truth_w(&k_cone, t, v);
                for (int ax = 0; ax < 3; ++ax) {
                    v[ax] += b[ax];
                }
            }
            assert_int_equal(starcal_gyro_add(&g_gyro, (int64_t)k * 10000, v), STARCAL_OK);
        }
        double q[4];
        double qt[4];
        assert_int_equal(starcal_gyro_attitude_at(&g_gyro, 10000000, 0.0, q, NULL), STARCAL_OK);
        truth_q(&k_cone, 10.0, qt);
        assert_true(q_err_rad(q, qt) <= TOL_ATT_ARCSEC * ARCSEC);
    }
}

// Fills g_gyro with 1 s of coning rates (101 samples) and returns the attitude at 0.555 s.
static void fill_one_second(starcal_gyro_input_t input, double q_mid[4])
{
    init_gyro(input, 6u);
    for (uint64_t k = 0; k <= 100u; ++k) {
        feed(&k_cone, input, k, 10000, 0.0);
    }
    assert_int_equal(starcal_gyro_attitude_at(&g_gyro, 555000, 0.0, q_mid, NULL), STARCAL_OK);
}

static void test_bad_rate_samples(void **state)
{
    (void)state;
    double q_mid[4];
    fill_one_second(STARCAL_GYRO_RATE, q_mid);
    memcpy(&g_copy, &g_gyro, sizeof g_gyro);
    const double ok[3] = {0.001, 0.002, 0.003};
    const double nan_v[3] = {0.001, NAN, 0.003};
    const double inf_v[3] = {INFINITY, 0.0, 0.0};
    assert_int_equal(starcal_gyro_add(&g_gyro, 1010000, nan_v), STARCAL_ERR_NONFINITE);
    assert_int_equal(starcal_gyro_add(&g_gyro, 1010000, inf_v), STARCAL_ERR_NONFINITE);
    assert_int_equal(starcal_gyro_add(&g_gyro, 1000000, ok), STARCAL_ERR_GYRO_TIME); // duplicate
    assert_int_equal(starcal_gyro_add(&g_gyro, 990000, ok), STARCAL_ERR_GYRO_TIME);  // earlier
    assert_int_equal(starcal_gyro_add(&g_gyro, 1010000, NULL), STARCAL_ERR_NULL);
    assert_int_equal(starcal_gyro_add(&g_gyro, INT64_MAX, ok), STARCAL_ERR_RANGE);
    double q_far[4];
    assert_int_equal(starcal_gyro_attitude_at(&g_gyro, INT64_MIN, 0.0, q_far, NULL),
                     STARCAL_ERR_RANGE);
    // Refused samples change nothing but the refusal counter.
    g_copy.n_refused = g_gyro.n_refused;
    assert_memory_equal(&g_copy, &g_gyro, sizeof g_gyro);
    assert_int_equal((int)starcal_gyro_segment(&g_gyro), 0);

    // A skipped rate sample widens the interval; the segment continues.
    double v[3];
    truth_w(&k_cone, 1.02, v);
    assert_int_equal(starcal_gyro_add(&g_gyro, 1020000, v), STARCAL_OK);
    double q[4];
    assert_int_equal(starcal_gyro_attitude_at(&g_gyro, 555000, 0.0, q, NULL), STARCAL_OK);
    assert_true(q_err_rad(q, q_mid) <= TOL_EXACT_RAD);

    // Saturation: refused, the segment ends but stays readable until the next sample.
    const double sat[3] = {0.0, 11.0, 0.0};
    assert_int_equal(starcal_gyro_add(&g_gyro, 1030000, sat), STARCAL_ERR_GYRO_SATURATED);
    assert_int_equal(starcal_gyro_attitude_at(&g_gyro, 555000, 0.0, q, NULL), STARCAL_OK);
    assert_true(q_err_rad(q, q_mid) <= TOL_EXACT_RAD);
    int64_t t_last = 0;
    int64_t t_final = 0;
    assert_int_equal(starcal_gyro_span(&g_gyro, NULL, &t_final, &t_last), STARCAL_OK);
    assert_true(t_last == 1020000 && t_final == 1020000);
    // The next sample starts segment 1 at the identity.
    truth_w(&k_cone, 1.04, v);
    assert_int_equal(starcal_gyro_add(&g_gyro, 1040000, v), STARCAL_OK);
    assert_int_equal((int)starcal_gyro_segment(&g_gyro), 1);
    assert_int_equal(starcal_gyro_attitude_at(&g_gyro, 555000, 0.0, q, NULL),
                     STARCAL_ERR_GYRO_OUT_OF_SPAN);
    truth_w(&k_cone, 1.05, v);
    assert_int_equal(starcal_gyro_add(&g_gyro, 1050000, v), STARCAL_OK);
    assert_int_equal(starcal_gyro_attitude_at(&g_gyro, 1040000, 0.0, q, NULL), STARCAL_OK);
    const double id[4] = {1.0, 0.0, 0.0, 0.0};
    assert_true(q_err_rad(q, id) <= TOL_EXACT_RAD);
}

static void test_gap_breaks_segment(void **state)
{
    (void)state;
    double q_mid[4];
    fill_one_second(STARCAL_GYRO_RATE, q_mid);
    double v[3];
    truth_w(&k_cone, 1.25, v);
    // 250 ms > max_gap 200 ms: refused, segment ended, old span still readable.
    assert_int_equal(starcal_gyro_add(&g_gyro, 1250000, v), STARCAL_ERR_GYRO_GAP);
    double q[4];
    assert_int_equal(starcal_gyro_attitude_at(&g_gyro, 555000, 0.0, q, NULL), STARCAL_OK);
    assert_true(q_err_rad(q, q_mid) <= TOL_EXACT_RAD);
    assert_int_equal((int)starcal_gyro_segment(&g_gyro), 0);
    // Re-submitting the sample starts the new segment.
    assert_int_equal(starcal_gyro_add(&g_gyro, 1250000, v), STARCAL_OK);
    assert_int_equal((int)starcal_gyro_segment(&g_gyro), 1);
    // Exactly max_gap is not a gap.
    truth_w(&k_cone, 1.45, v);
    assert_int_equal(starcal_gyro_add(&g_gyro, 1450000, v), STARCAL_OK);
    assert_int_equal((int)starcal_gyro_segment(&g_gyro), 1);
}

static void test_bad_increment_samples_end_segment(void **state)
{
    (void)state;
    double q_mid[4];
    fill_one_second(STARCAL_GYRO_INCREMENT, q_mid);
    double ok[3];
    truth_inc(&k_cone, 1.0, 1.01, ok);
    const double nan_v[3] = {NAN, 0.0, 0.0};
    assert_int_equal(starcal_gyro_add(&g_gyro, 1010000, nan_v), STARCAL_ERR_NONFINITE);
    double q[4];
    assert_int_equal(starcal_gyro_attitude_at(&g_gyro, 555000, 0.0, q, NULL), STARCAL_OK);
    assert_true(q_err_rad(q, q_mid) <= TOL_EXACT_RAD);
    assert_int_equal(starcal_gyro_add(&g_gyro, 1010000, ok), STARCAL_OK);
    assert_int_equal((int)starcal_gyro_segment(&g_gyro), 1);
    // Saturation for increments is |d|/h above the limit.
    truth_inc(&k_cone, 1.01, 1.02, ok);
    assert_int_equal(starcal_gyro_add(&g_gyro, 1020000, ok), STARCAL_OK);
    const double big[3] = {0.0, 0.0, 0.11}; // 11 rad/s over 10 ms
    assert_int_equal(starcal_gyro_add(&g_gyro, 1030000, big), STARCAL_ERR_GYRO_SATURATED);
    // Duplicate stamp: refused and the segment ends.
    truth_inc(&k_cone, 1.02, 1.03, ok);
    assert_int_equal(starcal_gyro_add(&g_gyro, 1030000, ok), STARCAL_OK);
    assert_int_equal((int)starcal_gyro_segment(&g_gyro), 2);
    assert_int_equal(starcal_gyro_add(&g_gyro, 1030000, ok), STARCAL_ERR_GYRO_TIME);
    assert_int_equal(starcal_gyro_add(&g_gyro, 1040000, ok), STARCAL_OK);
    assert_int_equal((int)starcal_gyro_segment(&g_gyro), 3);
}

static void test_history_limit(void **state)
{
    (void)state;
    init_gyro(STARCAL_GYRO_RATE, 6u);
    const uint64_t n = 4u * (uint64_t)STARCAL_GYRO_HISTORY;
    for (uint64_t k = 0; k < n; ++k) {
        feed(&k_cone, STARCAL_GYRO_RATE, k, 10000, 0.0);
    }
    int64_t t0 = 0;
    int64_t t1 = 0;
    assert_int_equal(starcal_gyro_span(&g_gyro, &t0, NULL, &t1), STARCAL_OK);
    assert_true(t1 == (int64_t)(n - 1u) * 10000);
    assert_true(t0 == (int64_t)(n - (uint64_t)STARCAL_GYRO_HISTORY + 2u) * 10000);
    double q[4];
    double qt[4];
    assert_int_equal(starcal_gyro_attitude_at(&g_gyro, t0, 0.0, q, NULL), STARCAL_OK);
    truth_q(&k_cone, (double)t0 * 1e-6, qt);
    assert_true(q_err_rad(q, qt) <= TOL_ATT_ARCSEC * ARCSEC);
    assert_int_equal(starcal_gyro_attitude_at(&g_gyro, t0 - 1, 0.0, q, NULL),
                     STARCAL_ERR_GYRO_OUT_OF_SPAN);
}

static void test_config_validation(void **state)
{
    (void)state;
    starcal_gyro_config_t cfg;
    assert_int_equal(starcal_gyro_config_default(NULL), STARCAL_ERR_NULL);
    assert_int_equal(starcal_gyro_config_default(&cfg), STARCAL_OK);
    assert_int_equal(starcal_gyro_init(NULL, &cfg), STARCAL_ERR_NULL);
    starcal_gyro_config_t bad = cfg;
    bad.stencil = 3u;
    assert_int_equal(starcal_gyro_init(&g_gyro, &bad), STARCAL_ERR_CONFIG);
    bad = cfg;
    bad.max_gap_s = 0.0;
    assert_int_equal(starcal_gyro_init(&g_gyro, &bad), STARCAL_ERR_CONFIG);
    bad = cfg;
    bad.saturation_rad_s = NAN;
    assert_int_equal(starcal_gyro_init(&g_gyro, &bad), STARCAL_ERR_NONFINITE);
    bad = cfg;
    bad.renorm_every = 0u;
    assert_int_equal(starcal_gyro_init(&g_gyro, &bad), STARCAL_ERR_CONFIG);
    bad = cfg;
    bad.arw_rad_rt_s = -1.0;
    assert_int_equal(starcal_gyro_init(&g_gyro, &bad), STARCAL_ERR_CONFIG);
    memset(&g_copy, 0, sizeof g_copy);
    const double v[3] = {0.0, 0.0, 0.0};
    assert_int_equal(starcal_gyro_add(&g_copy, 0, v), STARCAL_ERR_NOT_INIT);
    double q[4];
    assert_int_equal(starcal_gyro_attitude_at(&g_copy, 0, 0.0, q, NULL), STARCAL_ERR_NOT_INIT);
    // One sample is no span.
    assert_int_equal(starcal_gyro_init(&g_gyro, &cfg), STARCAL_OK);
    assert_int_equal(starcal_gyro_add(&g_gyro, 0, v), STARCAL_OK);
    assert_int_equal(starcal_gyro_attitude_at(&g_gyro, 0, 0.0, q, NULL),
                     STARCAL_ERR_GYRO_OUT_OF_SPAN);
}

static void test_prediction_constant_rate(void **state)
{
    (void)state;
    starcal_gyro_config_t cfg;
    assert_int_equal(starcal_gyro_config_default(&cfg), STARCAL_OK);
    cfg.arw_rad_rt_s = 8.7e-7;     // 0.003 deg/sqrt(h)
    cfg.bias_sigma_rad_s = 4.8e-8; // 0.01 deg/h
    assert_int_equal(starcal_gyro_init(&g_gyro, &cfg), STARCAL_OK);
    for (uint64_t k = 0; k <= 100u; ++k) {
        double v[3];
        truth_w(&k_const, (double)k * 0.01, v);
        assert_int_equal(starcal_gyro_add(&g_gyro, (int64_t)k * 10000, v), STARCAL_OK);
    }
    // Next frame 0.2 s after the last one at 0.9 s: 0.1 s beyond the newest sample.
    starcal_gyro_prediction_t p;
    assert_int_equal(starcal_gyro_predict(&g_gyro, 900000, 1100000, &p), STARCAL_OK);
    SC_ASSERT_NEAR(p.extrapolated_s, 0.1, TOL_FORMULA);
    double qt[4];
    truth_q(&k_const, 1.1, qt);
    assert_true(q_err_rad(p.q_g_gref, qt) <= TOL_EXACT_RAD);
    const motion_t rel = k_const;
    double qr[4];
    truth_q(&rel, 0.2, qr);
    assert_true(q_err_rad(p.q_to_from, qr) <= TOL_EXACT_RAD);
    const double a = cfg.arw_rad_rt_s;
    const double b = cfg.bias_sigma_rad_s;
    const double expect = sqrt(a * a * 0.2 + b * b * 0.04 + a * a / 0.01 * 0.01);
    SC_ASSERT_NEAR(p.sigma_rad, expect, TOL_FORMULA);
    // Inside the span: no extrapolation term.
    assert_int_equal(starcal_gyro_predict(&g_gyro, 200000, 800000, &p), STARCAL_OK);
    SC_ASSERT_NEAR(p.extrapolated_s, 0.0, 0.0);
    SC_ASSERT_NEAR(p.sigma_rad, sqrt(a * a * 0.6 + b * b * 0.36), TOL_FORMULA);
    assert_int_equal(starcal_gyro_predict(&g_gyro, 800000, 200000, &p), STARCAL_ERR_RANGE);
    assert_int_equal(starcal_gyro_predict(&g_gyro, 800000, 20000000, &p), STARCAL_ERR_RANGE);
}

// Gaussian by Box-Muller from the test's deterministic generator.
static double gauss(sc_rng_t *r)
{
    double u1 = sc_rng_uniform(r);
    const double u2 = sc_rng_uniform(r);
    u1 = u1 < 1e-300 ? 1e-300 : u1;
    return sqrt(-2.0 * log(u1)) * cos(2.0 * STARCAL_PI * u2);
}

static void test_prediction_sigma_matches_monte_carlo(void **state)
{
    (void)state;
    // White rate noise of sigma ARW/sqrt(h) per sample (CONVENTIONS §5): the attitude
    // error after dt should have the predicted per-axis sigma ARW sqrt(dt).
    starcal_gyro_config_t cfg;
    assert_int_equal(starcal_gyro_config_default(&cfg), STARCAL_OK);
    cfg.arw_rad_rt_s = 1e-4;
    const int n_trials = 200;
    const double dt = 1.0;
    sc_rng_t r = {0xabcdef12345ull};
    double sum_sq = 0.0;
    double sigma_pred = 0.0;
    for (int trial = 0; trial < n_trials; ++trial) {
        assert_int_equal(starcal_gyro_init(&g_gyro, &cfg), STARCAL_OK);
        for (uint64_t k = 0; k <= 120u; ++k) {
            double v[3];
            truth_w(&k_const, (double)k * 0.01, v);
            for (int ax = 0; ax < 3; ++ax) {
                v[ax] += gauss(&r) * cfg.arw_rad_rt_s / sqrt(0.01);
            }
            assert_int_equal(starcal_gyro_add(&g_gyro, (int64_t)k * 10000, v), STARCAL_OK);
        }
        starcal_gyro_prediction_t p;
        assert_int_equal(starcal_gyro_predict(&g_gyro, 100000, 100000 + (int64_t)(dt * 1e6), &p),
                         STARCAL_OK);
        sigma_pred = p.sigma_rad;
        double qr[4];
        truth_q(&k_const, dt, qr);
        double qrc[4];
        double e[4];
        double th[3];
        starcal_q_conj(qr, qrc);
        starcal_q_mul(p.q_to_from, qrc, e);
        starcal_q_log(e, th);
        sum_sq += th[0] * th[0] + th[1] * th[1] + th[2] * th[2];
    }
    const double sigma_mc = sqrt(sum_sq / (3.0 * (double)n_trials));
    print_message("ARW Monte Carlo: sigma %.4g rad, predicted %.4g rad\n", sigma_mc, sigma_pred);
    SC_ASSERT_NEAR(sigma_mc / sigma_pred, 1.0, TOL_SIGMA_REL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_config_validation),
        cmocka_unit_test(test_constant_rate_long_span),
        cmocka_unit_test(test_coning_long_span_rate_and_increment),
        cmocka_unit_test(test_coning_irregular_intervals),
        cmocka_unit_test(test_error_order_by_step_halving),
        cmocka_unit_test(test_increment_reproduced_exactly),
        cmocka_unit_test(test_time_offset_and_rows),
        cmocka_unit_test(test_bias_subtraction),
        cmocka_unit_test(test_bad_rate_samples),
        cmocka_unit_test(test_gap_breaks_segment),
        cmocka_unit_test(test_bad_increment_samples_end_segment),
        cmocka_unit_test(test_history_limit),
        cmocka_unit_test(test_prediction_constant_rate),
        cmocka_unit_test(test_prediction_sigma_matches_monte_carlo),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
