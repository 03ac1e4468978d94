// Instruction counts of the existing lib kernels under QEMU -icount shift=7 (M7 and M4F),
// measured with port/cortex-m/sc_icount.h. Each figure is one call on fixed inputs,
// minus the empty-call overhead; the counts are deterministic. Prints PASS when every
// kernel returned STARCAL_OK.
#include <math.h>
#include <stdint.h>
#include <stdio.h>

#include "sc_icount.h"
#include "starcal_camera.h"
#include "starcal_math.h"

#define CHOL_N STARCAL_MAX_DENSE

static starcal_camera_t g_cam;
static double g_q_a[4] = {0.5, 0.5, -0.5, 0.5};
static double g_q_b[4] = {0.8, 0.0, 0.6, 0.0};
static double g_q_out[4];
static double g_theta[3] = {0.1, -0.2, 0.3};
static double g_s[3] = {0.1, -0.05, 1.0};
static double g_uv[2];
static double g_jp[2][7];
static double g_js[2][3];
static double g_a[CHOL_N * CHOL_N];
static double g_l[CHOL_N * CHOL_N];
static double g_b[CHOL_N];
static double g_x[CHOL_N];
static starcal_status_t g_status;
static int g_failures;

static void note(starcal_status_t st)
{
    if (st != STARCAL_OK) {
        ++g_failures;
    }
}

static void k_q_mul(void *arg)
{
    (void)arg;
    starcal_q_mul(g_q_a, g_q_b, g_q_out);
}

static void k_q_exp(void *arg)
{
    (void)arg;
    starcal_q_exp(g_theta, g_q_out);
}

static void k_q_log(void *arg)
{
    (void)arg;
    starcal_q_log(g_q_a, g_theta);
}

static void k_project(void *arg)
{
    (void)arg;
    g_status = starcal_camera_project(&g_cam, g_s, g_uv, NULL, NULL);
}

static void k_project_jac(void *arg)
{
    (void)arg;
    g_status = starcal_camera_project(&g_cam, g_s, g_uv, g_jp, g_js);
}

static void k_unproject(void *arg)
{
    (void)arg;
    g_status = starcal_camera_unproject(&g_cam, 900.25, 120.75, g_s);
}

static void k_cholesky(void *arg)
{
    (void)arg;
    for (int i = 0; i < CHOL_N * CHOL_N; ++i) {
        g_l[i] = g_a[i];
    }
    g_status = starcal_mat_cholesky(CHOL_N, g_l);
}

static void k_chol_solve(void *arg)
{
    (void)arg;
    starcal_mat_chol_solve(CHOL_N, g_l, g_b, g_x);
}

// lib's elementary functions (lib/src/elem.c) and newlib's libm on the same arguments
// (volatile, so the compiler cannot fold them): small (no reduction) and reduced.
static volatile double g_arg_small = 0.6;
static volatile double g_arg_big = 2.5;
static volatile double g_arg_y = 0.3;
static volatile double g_arg_neg = -1.3;
static volatile double g_sink;

static void k_elem_sin_small(void *arg)
{
    (void)arg;
    g_sink = starcal_sin(g_arg_small);
}

static void k_libm_sin_small(void *arg)
{
    (void)arg;
    g_sink = sin(g_arg_small);
}

static void k_elem_sin_big(void *arg)
{
    (void)arg;
    g_sink = starcal_sin(g_arg_big);
}

static void k_libm_sin_big(void *arg)
{
    (void)arg;
    g_sink = sin(g_arg_big);
}

static void k_elem_sincos(void *arg)
{
    (void)arg;
    double s;
    double c;
    starcal_sincos(g_arg_big, &s, &c);
    g_sink = s + c;
}

static void k_elem_atan2(void *arg)
{
    (void)arg;
    g_sink = starcal_atan2(g_arg_y, g_arg_small);
}

static void k_libm_atan2(void *arg)
{
    (void)arg;
    g_sink = atan2(g_arg_y, g_arg_small);
}

static void k_elem_asin(void *arg)
{
    (void)arg;
    g_sink = starcal_asin(g_arg_small);
}

static void k_libm_asin(void *arg)
{
    (void)arg;
    g_sink = asin(g_arg_small);
}

static void k_elem_exp(void *arg)
{
    (void)arg;
    g_sink = starcal_exp(g_arg_neg);
}

static void k_libm_exp(void *arg)
{
    (void)arg;
    g_sink = exp(g_arg_neg);
}

static void k_elem_log1p(void *arg)
{
    (void)arg;
    g_sink = starcal_log1p(g_arg_y);
}

static void k_libm_log1p(void *arg)
{
    (void)arg;
    g_sink = log1p(g_arg_y);
}

static void k_elem_erf(void *arg)
{
    (void)arg;
    g_sink = starcal_erf(g_arg_small);
}

static void k_libm_erf(void *arg)
{
    (void)arg;
    g_sink = erf(g_arg_small);
}

static void report(const char *name, sc_icount_fn_t fn)
{
    g_status = STARCAL_OK;
    const uint64_t n = sc_icount_measure(fn, NULL);
    note(g_status);
    (void)printf("kernel %-34s %8lu instructions\n", name, (unsigned long)n);
}

int main(void)
{
    if (sc_icount_init() != 0) {
        (void)printf("run under QEMU -icount shift=7\n");
        return 1;
    }
    const starcal_camera_params_t p = {516.5, 506.5, 25.6, 2e-4, -4e-7, 2e-4, 2e-4};
    note(starcal_camera_init(&g_cam, 1024u, 1024u, 0.00645, 0.00645, &p));
    // SPD test matrix: diagonally dominant, a_ij = 1/(1+|i-j|), a_ii = n.
    for (int i = 0; i < CHOL_N; ++i) {
        g_b[i] = (double)(i + 1);
        for (int j = 0; j < CHOL_N; ++j) {
            const int d = (i > j) ? i - j : j - i;
            g_a[i * CHOL_N + j] = (i == j) ? (double)CHOL_N : 1.0 / (double)(1 + d);
        }
    }
    report("starcal_q_mul", k_q_mul);
    report("starcal_q_exp", k_q_exp);
    report("starcal_q_log", k_q_log);
    report("starcal_camera_project", k_project);
    report("starcal_camera_project + Jacobians", k_project_jac);
    report("starcal_camera_unproject", k_unproject);
    report("copy 24x24 + starcal_mat_cholesky(24)", k_cholesky);
    report("starcal_mat_chol_solve(24)", k_chol_solve);
    report("starcal_sin(0.6)", k_elem_sin_small);
    report("newlib sin(0.6)", k_libm_sin_small);
    report("starcal_sin(2.5)", k_elem_sin_big);
    report("newlib sin(2.5)", k_libm_sin_big);
    report("starcal_sincos(2.5)", k_elem_sincos);
    report("starcal_atan2(0.3, 0.6)", k_elem_atan2);
    report("newlib atan2(0.3, 0.6)", k_libm_atan2);
    report("starcal_asin(0.6)", k_elem_asin);
    report("newlib asin(0.6)", k_libm_asin);
    report("starcal_exp(-1.3)", k_elem_exp);
    report("newlib exp(-1.3)", k_libm_exp);
    report("starcal_log1p(0.3)", k_elem_log1p);
    report("newlib log1p(0.3)", k_libm_log1p);
    report("starcal_erf(0.6)", k_elem_erf);
    report("newlib erf(0.6)", k_libm_erf);
    if (g_failures != 0) {
        (void)printf("FAIL: %d kernel(s) did not return STARCAL_OK\n", g_failures);
        return 1;
    }
    (void)printf("PASS kernels\n");
    return 0;
}
