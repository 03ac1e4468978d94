// Golden battery of lib/gyro and lib/window: integration of a polynomial rate history
// (rate and increment input, every stencil), queries between samples, prediction, and
// the window's re-referenced attitudes and row attitudes. The per-step rotations stay
// below 1e-4 rad, where starcal_q_exp uses its series, so every value is built from
// + - * / and sqrt only. Statuses, rates, sigmas and times are compared bit for bit.
// Quaternions too. On the Cortex-M4F (software double) 3 of them (rate2.201,
// window.q_row.2 and .4) come out 1 ulp away: q_exp's series 1 - a^2/2 meets the M4F's
// faulty 1 - x for x in [2^-33, 2^-32) (golden_softdouble.c; compare_golden.py
// KNOWN_M4F_1ULP lets exactly these differ by 1 ulp there, nothing on the host or M7).
#include "golden.h"
#include "sc_test.h"
#include "starcal_gyro.h"
#include "starcal_window.h"

#define N_SAMPLES 120
#define STEP_US 10000

void sc_golden_battery_gyro(void);

static starcal_gyro_t g_gyro;
static starcal_window_t g_win;

// w(t) = (2e-3 + 1e-3 t, -3e-3 t^2, 4e-3 - 1e-3 t) rad/s, t in s.
static void rate_at(double t, double w[3])
{
    w[0] = 2e-3 + 1e-3 * t;
    w[1] = -3e-3 * t * t;
    w[2] = 4e-3 - 1e-3 * t;
}

// Exact integral of rate_at over (t0, t1].
static void inc_over(double t0, double t1, double d[3])
{
    d[0] = 2e-3 * (t1 - t0) + 0.5e-3 * (t1 * t1 - t0 * t0);
    d[1] = -1e-3 * (t1 * t1 * t1 - t0 * t0 * t0);
    d[2] = 4e-3 * (t1 - t0) - 0.5e-3 * (t1 * t1 - t0 * t0);
}

static void run_gyro(starcal_gyro_input_t input, uint32_t stencil, const char *name)
{
    starcal_gyro_config_t cfg;
    char key[64];
    sc_golden_i64(sc_golden_key(key, name, 999u), starcal_gyro_config_default(&cfg));
    cfg.input = input;
    cfg.stencil = stencil;
    cfg.time_offset_s = 0.00025;
    cfg.arw_rad_rt_s = 1e-6;
    cfg.bias_sigma_rad_s = 5e-8;
    cfg.bias_rad_s[0] = 1e-6;
    sc_golden_i64(sc_golden_key(key, name, 0u), starcal_gyro_init(&g_gyro, &cfg));
    for (unsigned k = 0; k < N_SAMPLES; ++k) {
        const double t = (double)k * 0.01;
        double v[3];
        if (input == STARCAL_GYRO_RATE) {
            rate_at(t, v);
        } else {
            inc_over(t - 0.01, t, v);
        }
        const starcal_status_t st = starcal_gyro_add(&g_gyro, (int64_t)k * STEP_US, v);
        if (st != STARCAL_OK) {
            sc_golden_i64(sc_golden_key(key, name, 1000u + k), st);
        }
    }
    // Queries: between samples, at a stamp, in the provisional tail, with a row offset.
    const int64_t t_q[] = {4321, 250000, 333333, 1000000, 1185000, 1190250};
    const double dt_q[] = {0.0, 0.0, 0.0015, -0.0021, 0.0, 0.0};
    for (unsigned i = 0; i < sizeof t_q / sizeof t_q[0]; ++i) {
        double q[4];
        double w[3];
        const starcal_status_t st = starcal_gyro_attitude_at(&g_gyro, t_q[i], dt_q[i], q, w);
        sc_golden_i64(sc_golden_key(key, name, 100u + i), st);
        if (st == STARCAL_OK) {
            sc_golden_f64s(sc_golden_key(key, name, 200u + i), q, 4u);
            sc_golden_f64s(sc_golden_key(key, name, 300u + i), w, 3u);
        }
    }
    starcal_gyro_prediction_t p;
    sc_golden_i64(sc_golden_key(key, name, 400u),
                  starcal_gyro_predict(&g_gyro, 990000, 1195000, &p));
    sc_golden_f64s(sc_golden_key(key, name, 401u), p.q_g_gref, 4u);
    sc_golden_f64s(sc_golden_key(key, name, 402u), p.q_to_from, 4u);
    sc_golden_f64(sc_golden_key(key, name, 403u), p.sigma_rad);
    sc_golden_f64(sc_golden_key(key, name, 404u), p.extrapolated_s);
}

static void run_window(void)
{
    starcal_window_config_t cfg;
    char key[64];
    sc_golden_i64("window.config", starcal_window_config_default(&cfg));
    cfg.row_time_s = 2e-5;
    sc_golden_i64("window.init", starcal_window_init(&g_win, &cfg));
    starcal_gyro_config_t gcfg;
    sc_golden_i64("window.gyro_config", starcal_gyro_config_default(&gcfg));
    sc_golden_i64("window.gyro_init", starcal_gyro_init(&g_gyro, &gcfg));
    long n_bad = 0;
    for (unsigned k = 0; k < N_SAMPLES; ++k) {
        double v[3];
        rate_at((double)k * 0.01, v);
        n_bad += starcal_gyro_add(&g_gyro, (int64_t)k * STEP_US, v) != STARCAL_OK;
    }
    sc_golden_i64("window.gyro_refused", n_bad);
    const starcal_window_star_t stars[2] = {{100.25, 900.5, 7u}, {1000.125, 3.75, 42u}};
    for (unsigned f = 0; f < 5u; ++f) {
        const int64_t t_us = 100000 + (int64_t)f * 200000;
        double q[4];
        double w[3];
        sc_golden_i64(sc_golden_key(key, "window.gyro_q", f),
                      starcal_gyro_attitude_at(&g_gyro, t_us, 0.0, q, w));
        sc_golden_i64(sc_golden_key(key, "window.add", f),
                      starcal_window_add_frame(&g_win, t_us, q, w, stars, 2u));
    }
    for (unsigned f = 0; f < 5u; ++f) {
        starcal_window_frame_t fr;
        double q_row[4];
        sc_golden_i64(sc_golden_key(key, "window.frame_status", f),
                      starcal_window_frame(&g_win, f, &fr));
        sc_golden_f64s(sc_golden_key(key, "window.q", f), fr.q_gk_g0, 4u);
        sc_golden_f64s(sc_golden_key(key, "window.w", f), fr.w_g_rad_s, 3u);
        sc_golden_i64(sc_golden_key(key, "window.row_status", f),
                      starcal_window_row_attitude(&g_win, f, 900.5, q_row, NULL));
        sc_golden_f64s(sc_golden_key(key, "window.q_row", f), q_row, 4u);
    }
    sc_golden_i64("window.duration_us", (long)starcal_window_duration_us(&g_win));
}

void sc_golden_battery_gyro(void)
{
    run_gyro(STARCAL_GYRO_RATE, 6u, "rate6");
    run_gyro(STARCAL_GYRO_RATE, 4u, "rate4");
    run_gyro(STARCAL_GYRO_RATE, 2u, "rate2");
    run_gyro(STARCAL_GYRO_INCREMENT, 6u, "inc6");
    run_gyro(STARCAL_GYRO_INCREMENT, 4u, "inc4");
    run_window();
}
