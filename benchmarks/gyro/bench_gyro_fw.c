// Cortex-M7 instruction counts of lib/gyro and lib/window under QEMU -icount shift=7
// (port/cortex-m/sc_icount.h): instructions per gyro sample for every input kind and
// stencil, per attitude query and per window frame with 15 star images. Prints a PASS
// line when every measured call succeeded and counts are repeatable.
#include <stdint.h>
#include <stdio.h>

#include "bench_gyro_common.h"
#include "sc_icount.h"
#include "starcal_gyro.h"
#include "starcal_math.h"
#include "starcal_window.h"

#define N_WARM 20u    // samples before measuring (the stencil is full, steady state)
#define N_MEASURE 100u
#define N_TOTAL (N_WARM + 2u * N_MEASURE)

static double g_v[N_TOTAL][3];
static starcal_gyro_t g_gyro;
static starcal_window_t g_win;
static int g_ok = 1;

typedef struct {
    uint32_t first;
} add_arg_t;

static void add_block(void *arg)
{
    const add_arg_t *a = (const add_arg_t *)arg;
    for (uint32_t k = a->first; k < a->first + N_MEASURE; ++k) {
        if (starcal_gyro_add(&g_gyro, (int64_t)k * BENCH_STEP_US, g_v[k]) != STARCAL_OK) {
            g_ok = 0;
        }
    }
}

static void query_block(void *arg)
{
    (void)arg;
    for (uint32_t i = 0; i < N_MEASURE; ++i) {
        double q[4];
        const int64_t t = (int64_t)(N_WARM + 2u * N_MEASURE - 60u) * BENCH_STEP_US +
                          (int64_t)i * 3331;
        if (starcal_gyro_attitude_at(&g_gyro, t, 0.0, q, NULL) != STARCAL_OK) {
            g_ok = 0;
        }
    }
}

// The peer (bench_peer_step) over one block of samples.
static double g_q_peer[4] = {1.0, 0.0, 0.0, 0.0};

static void peer_block(void *arg)
{
    (void)arg;
    for (uint32_t k = N_WARM; k < N_WARM + N_MEASURE; ++k) {
        if (bench_peer_step(g_q_peer, g_v[k], k) != 0) {
            g_ok = 0;
        }
    }
}

static starcal_window_star_t g_stars[BENCH_N_STARS];
static uint32_t g_frame;

static void window_block(void *arg)
{
    (void)arg;
    const double q[4] = {1.0, 0.0, 0.0, 0.0};
    const double w[3] = {0.01, 0.0, -0.01};
    for (uint32_t i = 0; i < N_MEASURE; ++i) {
        if (starcal_window_add_frame(&g_win, (int64_t)g_frame * 200000, q, w, g_stars,
                                     BENCH_N_STARS) != STARCAL_OK) {
            g_ok = 0;
        }
        ++g_frame;
    }
}

static uint64_t measure_case(starcal_gyro_input_t input, uint32_t stencil, uint64_t *again)
{
    starcal_gyro_config_t cfg;
    if (starcal_gyro_config_default(&cfg) != STARCAL_OK) {
        g_ok = 0;
    }
    cfg.input = input;
    cfg.stencil = stencil;
    if (starcal_gyro_init(&g_gyro, &cfg) != STARCAL_OK) {
        g_ok = 0;
    }
    for (uint32_t k = 0; k < N_TOTAL; ++k) {
        bench_sample(input == STARCAL_GYRO_INCREMENT, k, g_v[k]);
    }
    for (uint32_t k = 0; k < N_WARM; ++k) {
        if (starcal_gyro_add(&g_gyro, (int64_t)k * BENCH_STEP_US, g_v[k]) != STARCAL_OK) {
            g_ok = 0;
        }
    }
    add_arg_t a1 = {N_WARM};
    add_arg_t a2 = {N_WARM + N_MEASURE};
    const uint64_t i1 = sc_icount_measure(add_block, &a1);
    *again = sc_icount_measure(add_block, &a2);
    return i1;
}

int main(void)
{
    if (sc_icount_init() != 0) {
        (void)printf("icount: run QEMU with -icount shift=7\n");
        return 1;
    }
    const bench_case_t *cases = k_bench_cases;
    int repeatable = 1;
    for (uint32_t k = 0; k < N_TOTAL; ++k) {
        bench_sample(0, k, g_v[k]);
    }
    const uint64_t peer = sc_icount_measure(peer_block, NULL) / N_MEASURE;
    (void)printf("m7 peer (zero-order hold: q_exp + q_mul per sample): %lu instructions/sample\n",
                 (unsigned long)peer);
    for (size_t c = 0; c < BENCH_N_CASES; ++c) {
        uint64_t again = 0;
        const uint64_t n = measure_case(cases[c].input, cases[c].stencil, &again);
        (void)printf("m7 gyro add, %-26s %lu instructions/sample (second block %lu), "
                     "%.2f x peer\n",
                     cases[c].name, (unsigned long)(n / N_MEASURE),
                     (unsigned long)(again / N_MEASURE),
                     (double)(n / N_MEASURE) / (double)(peer > 0u ? peer : 1u));
        // Data-dependent branches (series vs trig in q_exp) may differ a little.
        const uint64_t d = n > again ? n - again : again - n;
        repeatable &= d * 20u <= n;
        if (c == 0u) {
            const uint64_t nq = sc_icount_measure(query_block, NULL);
            (void)printf("m7 gyro attitude_at query (rate, stencil 6): %lu instructions/query\n",
                         (unsigned long)(nq / N_MEASURE));
        }
    }
    starcal_window_config_t wcfg;
    if (starcal_window_config_default(&wcfg) != STARCAL_OK ||
        starcal_window_init(&g_win, &wcfg) != STARCAL_OK) {
        g_ok = 0;
    }
    bench_stars(g_stars);
    const uint64_t nw = sc_icount_measure(window_block, NULL);
    (void)printf("m7 window add_frame with 15 star images: %lu instructions/frame\n",
                 (unsigned long)(nw / N_MEASURE));
    (void)printf("m7 sizes: frame record %u B, star image %u B, window %lu B, gyro %lu B\n",
                 (unsigned)sizeof(starcal_window_rec_t), (unsigned)sizeof(starcal_window_obs_t),
                 (unsigned long)sizeof(starcal_window_t), (unsigned long)sizeof(starcal_gyro_t));
    if (g_ok && repeatable) {
        (void)printf("PASS bench_gyro_fw\n");
        return 0;
    }
    (void)printf("bench_gyro_fw FAIL: ok %d repeatable %d\n", g_ok, repeatable);
    return 1;
}
