// Host benchmark of lib/gyro and lib/window: ns per gyro sample (median of repeated
// runs) and the coning attitude error after 500 s for every input kind and stencil,
// against a zero-order-hold peer (one q_exp and one q_mul per sample, the least any
// quaternion integrator does) timed in the same run; ns per attitude query and per window frame; bytes per frame, per star image and the
// window's RAM at the default capacity.
// usage: bench_gyro [repetitions (default 11)]
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "bench_gyro_common.h"
#include "starcal_gyro.h"
#include "starcal_math.h"
#include "starcal_window.h"

#define N_SAMPLES 100000u // 1000 s at 100 Hz
#define MAX_REPS 101

static double g_rate[N_SAMPLES][3];
static double g_inc[N_SAMPLES][3];
static starcal_gyro_t g_gyro;
static starcal_window_t g_win;
static volatile double g_sink;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a;
    const double y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof v[0], cmp_double);
    return v[n / 2];
}

// One pass of the library over the stream; returns ns per sample.
static double run_lib(starcal_gyro_input_t input, uint32_t stencil)
{
    starcal_gyro_config_t cfg;
    if (starcal_gyro_config_default(&cfg) != STARCAL_OK) {
        exit(1);
    }
    cfg.input = input;
    cfg.stencil = stencil;
    if (starcal_gyro_init(&g_gyro, &cfg) != STARCAL_OK) {
        exit(1);
    }
    const double(*src)[3] = input == STARCAL_GYRO_RATE ? g_rate : g_inc;
    const double t0 = now_s();
    for (uint32_t k = 0; k < N_SAMPLES; ++k) {
        if (starcal_gyro_add(&g_gyro, (int64_t)k * BENCH_STEP_US, src[k]) != STARCAL_OK) {
            exit(1);
        }
    }
    const double t1 = now_s();
    return (t1 - t0) * 1e9 / (double)N_SAMPLES;
}

// The peer (bench_peer_step) over the whole stream; returns ns per sample.
static double run_peer(void)
{
    double q[4] = {1.0, 0.0, 0.0, 0.0};
    const double t0 = now_s();
    for (uint32_t k = 0; k < N_SAMPLES; ++k) {
        if (bench_peer_step(q, g_rate[k], k) != 0) {
            exit(1);
        }
    }
    const double t1 = now_s();
    g_sink = q[0];
    return (t1 - t0) * 1e9 / (double)N_SAMPLES;
}

// Attitude error [arcsec] after 500 s (50,001 samples) of the stream.
static double accuracy_500s(starcal_gyro_input_t input, uint32_t stencil)
{
    starcal_gyro_config_t cfg;
    if (starcal_gyro_config_default(&cfg) != STARCAL_OK) {
        exit(1);
    }
    cfg.input = input;
    cfg.stencil = stencil;
    if (starcal_gyro_init(&g_gyro, &cfg) != STARCAL_OK) {
        exit(1);
    }
    const double(*src)[3] = input == STARCAL_GYRO_RATE ? g_rate : g_inc;
    for (uint32_t k = 0; k <= 50000u; ++k) {
        if (starcal_gyro_add(&g_gyro, (int64_t)k * BENCH_STEP_US, src[k]) != STARCAL_OK) {
            exit(1);
        }
    }
    double q[4];
    double qt[4];
    double qtc[4];
    double e[4];
    double th[3];
    if (starcal_gyro_attitude_at(&g_gyro, 500000000, 0.0, q, NULL) != STARCAL_OK) {
        exit(1);
    }
    bench_truth(500.0, qt);
    starcal_q_conj(qt, qtc);
    starcal_q_mul(q, qtc, e);
    starcal_q_log(e, th);
    return starcal_v3_norm(th) / STARCAL_RAD_PER_ARCSEC;
}

// ns per attitude query (after a full stream in the gyro), queries spread over the span.
static double run_queries(void)
{
    int64_t t_first = 0;
    int64_t t_last = 0;
    if (starcal_gyro_span(&g_gyro, &t_first, NULL, &t_last) != STARCAL_OK) {
        exit(1);
    }
    const uint32_t n = 100000u;
    double acc = 0.0;
    const double t0 = now_s();
    for (uint32_t i = 0; i < n; ++i) {
        const int64_t t = t_first + (int64_t)((uint64_t)i * 7919u % (uint64_t)(t_last - t_first));
        double q[4];
        if (starcal_gyro_attitude_at(&g_gyro, t, 0.0, q, NULL) != STARCAL_OK) {
            exit(1);
        }
        acc += q[0];
    }
    const double t1 = now_s();
    g_sink = acc;
    return (t1 - t0) * 1e9 / (double)n;
}

// ns per window frame with 15 star images: fill a default window (2500 frames).
static double run_window(void)
{
    starcal_window_config_t cfg;
    if (starcal_window_config_default(&cfg) != STARCAL_OK ||
        starcal_window_init(&g_win, &cfg) != STARCAL_OK) {
        exit(1);
    }
    starcal_window_star_t stars[BENCH_N_STARS];
    bench_stars(stars);
    const double q[4] = {0.9999, 0.01, -0.002, 0.0099};
    const double qn = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    const double qu[4] = {q[0] / qn, q[1] / qn, q[2] / qn, q[3] / qn};
    const double w[3] = {0.01, 0.0, -0.01};
    const double t0 = now_s();
    for (uint32_t k = 0; k < (uint32_t)STARCAL_MAX_WINDOW_FRAMES; ++k) {
        if (starcal_window_add_frame(&g_win, (int64_t)k * 200000, qu, w, stars, BENCH_N_STARS) !=
            STARCAL_OK) {
            exit(1);
        }
    }
    const double t1 = now_s();
    return (t1 - t0) * 1e9 / (double)STARCAL_MAX_WINDOW_FRAMES;
}

int main(int argc, char **argv)
{
    int reps = argc > 1 ? atoi(argv[1]) : 11;
    reps = reps < 1 ? 1 : (reps > MAX_REPS ? MAX_REPS : reps);
    for (uint32_t k = 0; k < N_SAMPLES; ++k) {
        bench_sample(0, k, g_rate[k]);
        bench_sample(1, k, g_inc[k]);
    }
    const bench_case_t *cases = k_bench_cases;
    const int n_cases = (int)BENCH_N_CASES;
    static double t_case[BENCH_N_CASES][MAX_REPS];
    static double ratio[BENCH_N_CASES][MAX_REPS];
    double t_peer[MAX_REPS];
    double t_query[MAX_REPS];
    double t_win[MAX_REPS];
    for (int r = 0; r < reps; ++r) {
        // Interleaved: peer, then each case, so a drift of the machine's speed hits both.
        for (int c = 0; c < n_cases; ++c) {
            const double p = run_peer();
            t_case[c][r] = run_lib(cases[c].input, cases[c].stencil);
            ratio[c][r] = t_case[c][r] / p;
            if (c == 0) {
                t_peer[r] = p;
                t_query[r] = run_queries();
            }
        }
        t_win[r] = run_window();
    }
    (void)printf("bench_gyro: %u samples of 100 Hz coning per run, %d runs, medians\n",
                 N_SAMPLES, reps);
    (void)printf("peer (zero-order hold: q_exp + q_mul per sample): %.1f ns/sample\n",
                 median(t_peer, reps));
    for (int c = 0; c < n_cases; ++c) {
        (void)printf("gyro add, %-26s %.1f ns/sample  (%.2f x peer, paired); coning error "
                     "after 500 s %.3g arcsec\n",
                     cases[c].name, median(t_case[c], reps), median(ratio[c], reps),
                     accuracy_500s(cases[c].input, cases[c].stencil));
    }
    (void)printf("gyro attitude_at query (rate, stencil 6): %.1f ns/query\n",
                 median(t_query, reps));
    (void)printf("window add_frame with 15 star images: %.1f ns/frame\n", median(t_win, reps));
    (void)printf("bytes per window frame: %zu\n", sizeof(starcal_window_rec_t));
    (void)printf("bytes per star image: %zu\n", sizeof(starcal_window_obs_t));
    (void)printf("window context at default capacity (%d frames, %d star images): %zu bytes "
                 "= %.1f KiB (goal <= 640 KiB)\n",
                 STARCAL_MAX_WINDOW_FRAMES, STARCAL_MAX_WINDOW_OBS, sizeof(starcal_window_t),
                 (double)sizeof(starcal_window_t) / 1024.0);
    (void)printf("gyro context (history %d samples): %zu bytes\n", STARCAL_GYRO_HISTORY,
                 sizeof(starcal_gyro_t));
    return 0;
}
