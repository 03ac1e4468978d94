// Shared workload of the gyro benchmarks (host: bench_gyro.c, Cortex-M7: bench_gyro_fw.c):
// a 100 Hz sample stream of the 1 deg / 1 Hz coning motion, precomputed so that the
// timed loops contain only the library's work.
#ifndef BENCH_GYRO_COMMON_H
#define BENCH_GYRO_COMMON_H

#include <math.h>
#include <stdint.h>

#include "starcal_gyro.h"
#include "starcal_math.h"
#include "starcal_window.h"

#define BENCH_PI 3.14159265358979323846
#define BENCH_STEP_US 10000

// Rate (inc = 0) or increment (inc = 1) sample k of the coning motion.
static inline void bench_sample(int inc, uint32_t k, double v[3])
{
    const double b = BENCH_PI / 180.0;
    const double om = 2.0 * BENCH_PI;
    const double t1 = (double)k * 0.01;
    const double t0 = t1 - 0.01;
    const double s2 = sin(0.5 * b);
    if (!inc) {
        v[0] = -om * sin(b) * sin(om * t1);
        v[1] = om * sin(b) * cos(om * t1);
        v[2] = -2.0 * om * s2 * s2;
    } else {
        v[0] = sin(b) * (cos(om * t1) - cos(om * t0));
        v[1] = sin(b) * (sin(om * t1) - sin(om * t0));
        v[2] = -2.0 * om * s2 * s2 * (t1 - t0);
    }
}

// Exact q_{G(t) G(0)} of the coning motion: q_IG(t) = (cos(b/2), sin(b/2) cos(Wt),
// sin(b/2) sin(Wt), 0), q_{G_t G_0} = q_IG(t)* (x) q_IG(0).
static inline void bench_truth(double t, double q[4])
{
    const double b = BENCH_PI / 180.0;
    const double om = 2.0 * BENCH_PI;
    const double q_t_c[4] = {cos(0.5 * b), -sin(0.5 * b) * cos(om * t),
                             -sin(0.5 * b) * sin(om * t), 0.0};
    const double q_0[4] = {cos(0.5 * b), sin(0.5 * b), 0.0, 0.0};
    starcal_q_mul(q_t_c, q_0, q);
}

// The peer: zero-order hold, q <- exp(-w h) (x) q for rate w over h = 10 ms,
// renormalised every 16 samples (k is the sample index). Returns 0 on success.
static inline int bench_peer_step(double q[4], const double w[3], uint32_t k)
{
    const double th[3] = {-w[0] * 0.01, -w[1] * 0.01, -w[2] * 0.01};
    double dq[4];
    double qn[4];
    starcal_q_exp(th, dq);
    starcal_q_mul(dq, q, qn);
    if ((k & 15u) == 15u) {
        return starcal_q_normalize(qn, q) == STARCAL_OK ? 0 : -1;
    }
    for (int i = 0; i < 4; ++i) {
        q[i] = qn[i];
    }
    return 0;
}

// The measured configurations, in print order.
typedef struct {
    const char *name;
    starcal_gyro_input_t input;
    uint32_t stencil;
} bench_case_t;

static const bench_case_t k_bench_cases[] = {
    {"rate, stencil 6 (default)", STARCAL_GYRO_RATE, 6u},
    {"rate, stencil 4", STARCAL_GYRO_RATE, 4u},
    {"rate, stencil 2", STARCAL_GYRO_RATE, 2u},
    {"increment, stencil 6", STARCAL_GYRO_INCREMENT, 6u},
    {"increment, stencil 4", STARCAL_GYRO_INCREMENT, 4u},
    {"increment, stencil 2", STARCAL_GYRO_INCREMENT, 2u},
};
#define BENCH_N_CASES (sizeof k_bench_cases / sizeof k_bench_cases[0])

// 15 star images spread over a 1024 x 1024 detector.
#define BENCH_N_STARS 15
static inline void bench_stars(starcal_window_star_t s[BENCH_N_STARS])
{
    for (int j = 0; j < BENCH_N_STARS; ++j) {
        s[j].u_px = 30.0 + 60.0 * j;
        s[j].v_px = 1000.0 - 55.0 * j;
        s[j].star = (uint16_t)(j * 11);
    }
}

#endif
