/* Unit tests of the gyro-noise-aware ACF solver (acfn.c) on a synthetic linear problem
 * whose dense normal equations the test builds itself. */
#include "sc_test.h"

#include <string.h>

#include "starcal_acfn.h"
#include "starcal_math.h"

#define NF 6u            /* frames; frame 0 is the anchor */
#define NOBS 4u          /* star images per frame */
#define NX 3u            /* dense parameters; index 2 fixed, index 1 with a prior */
#define NU (NX - 1u + 3u * (NF - 1u)) /* unknowns of the dense reference system: 17 */
/* Agreement of the linear-time elimination with the dense solve (relative). */
#define TOL_ELIM 1e-9
/* The linear problem is solved by one Gauss-Newton step: converged solution = dense step. */
#define TOL_SOLVE 1e-7

typedef struct {
    double a[NF * NOBS][2][NX];
    double c[NF * NOBS][2][3];
    double y[NF * NOBS][2];
    double q[NF];
} lin_t;

static lin_t g_lin;
static starcal_acfn_t g_acfn;

static double lcg(uint64_t *s)
{
    *s = *s * 6364136223846793005ull + 1442695040888963407ull;
    return (double)(*s >> 11) / 9007199254740992.0 - 0.5;
}

static void make_lin(double qscale)
{
    uint64_t s = 7u;
    for (uint32_t i = 0; i < NF * NOBS; ++i) {
        for (int r = 0; r < 2; ++r) {
            for (uint32_t j = 0; j < NX; ++j) {
                g_lin.a[i][r][j] = 2.0 * lcg(&s);
            }
            for (int j = 0; j < 3; ++j) {
                g_lin.c[i][r][j] = 3.0 * lcg(&s);
            }
            g_lin.y[i][r] = lcg(&s);
        }
    }
    for (uint32_t k = 0; k < NF; ++k) {
        g_lin.q[k] = qscale * (0.5 + 0.1 * (double)k);
    }
}

static starcal_status_t lin_frame(void *user, uint32_t k, starcal_acfn_frame_t *out)
{
    (void)user;
    out->first_obs = k * NOBS;
    out->n_obs = NOBS;
    out->anchor = (k == 0) ? 1u : 0u;
    out->linked = (k > 0) ? 1u : 0u;
    out->q = g_lin.q[k];
    return STARCAL_OK;
}

static starcal_status_t lin_eval(void *user, uint32_t i, uint32_t k, const double *x,
                                 const double d[3], int want_j, double r[2],
                                 double jx[2][STARCAL_LM_NMAX], double jd[2][3])
{
    (void)user;
    (void)k;
    for (int p = 0; p < 2; ++p) {
        r[p] = -g_lin.y[i][p];
        for (uint32_t j = 0; j < NX; ++j) {
            r[p] += g_lin.a[i][p][j] * x[j];
            if (want_j) {
                jx[p][j] = g_lin.a[i][p][j];
            }
        }
        for (int j = 0; j < 3; ++j) {
            r[p] += g_lin.c[i][p][j] * d[j];
            if (want_j) {
                jd[p][j] = g_lin.c[i][p][j];
            }
        }
    }
    return STARCAL_OK;
}

static void lin_problem(starcal_lm_problem_t *p)
{
    memset(p, 0, sizeof *p);
    p->n_params = NX;
    p->n_blocks = NF * NOBS;
    p->param[0].x0 = 0.3;
    p->param[1].x0 = -0.2;
    p->param[1].prior_mean = 0.1;
    p->param[1].prior_sigma = 0.5;
    p->param[2].x0 = 0.7;
    p->param[2].fixed = 1;
}

/* Dense reference: unknowns u = (x0, x1, δ_1..δ_5); H u = -g at x0, δ = 0. */
static double g_h[NU * NU];
static double g_g[NU];

static void dense_normal(const starcal_lm_problem_t *p)
{
    memset(g_h, 0, sizeof g_h);
    memset(g_g, 0, sizeof g_g);
    const double x[NX] = {p->param[0].x0, p->param[1].x0, p->param[2].x0};
    for (uint32_t i = 0; i < NF * NOBS; ++i) {
        const uint32_t k = i / NOBS;
        for (int rr = 0; rr < 2; ++rr) {
            double row[NU];
            memset(row, 0, sizeof row);
            double r = -g_lin.y[i][rr];
            for (uint32_t j = 0; j < NX; ++j) {
                r += g_lin.a[i][rr][j] * x[j];
            }
            row[0] = g_lin.a[i][rr][0];
            row[1] = g_lin.a[i][rr][1];
            if (k > 0) {
                for (int j = 0; j < 3; ++j) {
                    row[2u + 3u * (k - 1u) + (uint32_t)j] = g_lin.c[i][rr][j];
                }
            }
            for (uint32_t a = 0; a < NU; ++a) {
                g_g[a] += row[a] * r;
                for (uint32_t b = 0; b < NU; ++b) {
                    g_h[a * NU + b] += row[a] * row[b];
                }
            }
        }
    }
    const double pi = 1.0 / (p->param[1].prior_sigma * p->param[1].prior_sigma);
    g_h[1 * NU + 1] += pi;
    g_g[1] += pi * (x[1] - p->param[1].prior_mean);
    /* random-walk prior between frames k-1 and k (δ_0 = 0 at δ = 0: gradient 0) */
    for (uint32_t k = 1; k < NF; ++k) {
        const double w = 1.0 / g_lin.q[k];
        for (int c = 0; c < 3; ++c) {
            const uint32_t ik = 2u + 3u * (k - 1u) + (uint32_t)c;
            g_h[ik * NU + ik] += w;
            if (k > 1) {
                const uint32_t ip = ik - 3u;
                g_h[ip * NU + ip] += w;
                g_h[ik * NU + ip] -= w;
                g_h[ip * NU + ik] -= w;
            }
        }
    }
}

static void check_elimination(double qscale)
{
    make_lin(qscale);
    starcal_lm_problem_t p;
    lin_problem(&p);
    assert_int_equal(starcal_acfn_init(&g_acfn, NULL, &p, NF), STARCAL_OK);
    double dx[STARCAL_LM_NMAX];
    double dd[3 * NF];
    static double s[STARCAL_LM_NMAX * STARCAL_LM_NMAX];
    assert_int_equal(starcal_acfn_debug_step(&g_acfn, lin_frame, lin_eval, NULL, dx, dd, s), STARCAL_OK);
    dense_normal(&p);
    /* Schur complement on x of the dense system, before factorising H. */
    static double hdd[(NU - 2u) * (NU - 2u)];
    const uint32_t m = NU - 2u;
    for (uint32_t a = 0; a < m; ++a) {
        for (uint32_t b = 0; b < m; ++b) {
            hdd[a * m + b] = g_h[(a + 2u) * NU + b + 2u];
        }
    }
    assert_int_equal(starcal_mat_cholesky(m, hdd), STARCAL_OK);
    for (uint32_t i = 0; i < 2; ++i) {
        for (uint32_t j = 0; j < 2; ++j) {
            double col[NU - 2u];
            double sol[NU - 2u];
            for (uint32_t a = 0; a < m; ++a) {
                col[a] = g_h[(a + 2u) * NU + j];
            }
            starcal_mat_chol_solve(m, hdd, col, sol);
            double v = g_h[i * NU + j];
            for (uint32_t a = 0; a < m; ++a) {
                v -= g_h[i * NU + a + 2u] * sol[a];
            }
            SC_ASSERT_NEAR(s[i * NX + j], v, TOL_ELIM * fabs(g_h[i * NU + i]));
        }
    }
    static double hf[NU * NU];
    memcpy(hf, g_h, sizeof hf);
    assert_int_equal(starcal_mat_cholesky(NU, hf), STARCAL_OK);
    double u[NU];
    starcal_mat_chol_solve(NU, hf, g_g, u);
    double umax = 0.0;
    for (uint32_t a = 0; a < NU; ++a) {
        umax = fmax(umax, fabs(u[a]));
    }
    SC_ASSERT_NEAR(dx[0], -u[0], TOL_ELIM * umax);
    SC_ASSERT_NEAR(dx[1], -u[1], TOL_ELIM * umax);
    SC_ASSERT_NEAR(dx[2], 0.0, 0.0);
    for (int c = 0; c < 3; ++c) {
        SC_ASSERT_NEAR(dd[c], 0.0, 0.0); /* anchor */
    }
    for (uint32_t a = 0; a < 3u * (NF - 1u); ++a) {
        SC_ASSERT_NEAR(dd[3u + a], -u[2u + a], TOL_ELIM * umax);
    }
}

static void test_elimination_matches_dense(void **state)
{
    (void)state;
    check_elimination(1.0);
    check_elimination(1e-6); /* tight random walk: information-filter form, no cancellation */
    check_elimination(1e6);  /* loose random walk */
}

static void test_solve_linear_problem(void **state)
{
    (void)state;
    make_lin(0.01);
    starcal_lm_problem_t p;
    lin_problem(&p);
    dense_normal(&p);
    static double hf[NU * NU];
    memcpy(hf, g_h, sizeof hf);
    assert_int_equal(starcal_mat_cholesky(NU, hf), STARCAL_OK);
    double u[NU];
    starcal_mat_chol_solve(NU, hf, g_g, u);
    assert_int_equal(starcal_acfn_init(&g_acfn, NULL, &p, NF), STARCAL_OK);
    starcal_status_t st = STARCAL_IN_PROGRESS;
    for (int it = 0; it < 10000 && st == STARCAL_IN_PROGRESS; ++it) {
        st = starcal_acfn_step(&g_acfn, lin_frame, lin_eval, NULL, 5u); /* small budget */
    }
    assert_int_equal(st, STARCAL_OK);
    const starcal_lm_result_t *r = starcal_acfn_result(&g_acfn);
    assert_non_null(r);
    assert_int_equal(r->stop, STARCAL_LM_STOP_STEP);
    SC_ASSERT_NEAR(r->x[0], p.param[0].x0 - u[0], TOL_SOLVE);
    SC_ASSERT_NEAR(r->x[1], p.param[1].x0 - u[1], TOL_SOLVE);
    SC_ASSERT_NEAR(r->x[2], p.param[2].x0, 0.0);
    for (uint32_t k = 1; k < NF; ++k) {
        const double *d = starcal_acfn_delta(&g_acfn, k);
        for (uint32_t c = 0; c < 3; ++c) {
            SC_ASSERT_NEAR(d[c], -u[2u + 3u * (k - 1u) + c], TOL_SOLVE);
        }
    }
    /* covariance = sigma2-weighted marginal: positive, correlation symmetric */
    assert_true(r->cov[0][0] > 0.0 && r->cov[1][1] > 0.0);
    assert_true(r->cov[2][2] == 0.0);
    SC_ASSERT_NEAR(r->corr[0][1], r->corr[1][0], 1e-15);
    const starcal_acfn_stats_t *gs = starcal_acfn_stats(&g_acfn);
    assert_non_null(gs);
    assert_int_equal(gs->rows, 2u * NF * NOBS);
    assert_int_equal(gs->links, NF - 1u);
    assert_true(gs->residual_chi2_dof > 0.0 && gs->increment_chi2_dof > 0.0);
    assert_int_equal(starcal_acfn_step(&g_acfn, lin_frame, lin_eval, NULL, 5u), STARCAL_ERR_STATE);
}

static void test_bad_input(void **state)
{
    (void)state;
    make_lin(1.0);
    starcal_lm_problem_t p;
    lin_problem(&p);
    memset(&g_acfn, 0, sizeof g_acfn);
    assert_int_equal(starcal_acfn_step(&g_acfn, lin_frame, lin_eval, NULL, 5u), STARCAL_ERR_NOT_INIT);
    assert_null(starcal_acfn_result(&g_acfn));
    assert_int_equal(starcal_acfn_init(NULL, NULL, &p, NF), STARCAL_ERR_NULL);
    assert_int_equal(starcal_acfn_init(&g_acfn, NULL, NULL, NF), STARCAL_ERR_NULL);
    assert_int_equal(starcal_acfn_init(&g_acfn, NULL, &p, 1u), STARCAL_ERR_RANGE);
    assert_int_equal(starcal_acfn_init(&g_acfn, NULL, &p, STARCAL_MAX_CALIB_FRAMES + 1u), STARCAL_ERR_RANGE);
    starcal_acfn_options_t o;
    starcal_acfn_options_default(&o);
    o.max_iterations = 0;
    assert_int_equal(starcal_acfn_init(&g_acfn, &o, &p, NF), STARCAL_ERR_CONFIG);
    starcal_lm_problem_t bad = p;
    bad.param[0].x0 = NAN;
    assert_int_equal(starcal_acfn_init(&g_acfn, NULL, &bad, NF), STARCAL_ERR_NONFINITE);
    bad = p;
    bad.param[1].prior_sigma = -1.0;
    assert_int_equal(starcal_acfn_init(&g_acfn, NULL, &bad, NF), STARCAL_ERR_RANGE);
    bad = p;
    bad.param[0].fixed = bad.param[1].fixed = 1;
    assert_int_equal(starcal_acfn_init(&g_acfn, NULL, &bad, NF), STARCAL_ERR_LM_NO_PARAMS);
    assert_int_equal(starcal_acfn_init(&g_acfn, NULL, &p, NF), STARCAL_OK);
    assert_int_equal(starcal_acfn_step(&g_acfn, NULL, lin_eval, NULL, 5u), STARCAL_ERR_NULL);
    assert_int_equal(starcal_acfn_step(&g_acfn, lin_frame, lin_eval, NULL, 0u), STARCAL_ERR_RANGE);
    assert_null(starcal_acfn_delta(&g_acfn, NF));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_elimination_matches_dense),
        cmocka_unit_test(test_solve_linear_problem),
        cmocka_unit_test(test_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
