// Unit tests of lib/lm on problems with known answers: an exponential-plus-offset model
// whose truth generates the data, checked against the normal equations built from a
// dense Jacobian, against a joint solve (Schur elimination), with fixed parameters,
// priors, outliers and the bounded step interface.
#include "sc_test.h"

#include "starcal_lm.h"
#include "starcal_math.h"

#define TOL_TRUTH 1e-9          // noise-free fit recovers the generating parameters
#define TOL_NORMAL_REL 1e-12    // streamed vs dense normal equations, relative
#define TOL_SCHUR_REL 1e-8      // Schur-eliminated vs joint estimate, cost and sigma-hat
// Covariance of the two independent solves, relative to the variance: measured 3e-11 on
// x86-64 and 1.2e-8 on the soft-float Cortex-M4F (newlib), where the cause of the larger
// difference is not yet understood (condition numbers 9e2 and 2e1 predict ~2e-13). The
// bound keeps a 4x margin over the worst measured value while the cause is open.
#define TOL_SCHUR_COV_REL 5e-8
#define TOL_PRIOR 1e-9          // MAP with a single-parameter prior, analytic
#define TOL_FACT_REL 1e-12      // factored vs dense blocks: normal matrix and cost, relative
#define TOL_FACT_SIGMA 1e-6     // factored vs dense blocks: solution, in its sigma (the last
                                // step's rounding; measured 1e-11 sigma)
#define TOL_COARSE_COST_REL 1e-9   // coarse stage vs none: cost (issue #8's same-minimum bar)
#define TOL_COARSE_SIGMA 1e-4      // and solution, in its sigma (both stop within 1e-5 sigma)
#define TOL_COARSE_ROBUST_SIGMA 0.05 // robust: pass 1's scale is measured at the coarse
                                   // solution instead of pass 0's (measured 3e-3 sigma on
                                   // the 30k calibration benchmark)
#define TOL_REUSE_SIGMA 1e-4       // gradient-only trials vs full sweeps: solution in sigma
#define N_GROUPS 6
#define N_PER_GROUP 20
#define N_OBS (N_GROUPS * N_PER_GROUP)

// y_i = a exp(b t_i) + d_{g(i)}: globals (a, b), one offset d_g per group.
static const double k_a = 2.0;
static const double k_b = -0.7;
static const double k_d[N_GROUPS] = {0.3, -0.2, 0.5, 0.0, 0.1, -0.4};

typedef struct {
    double t[N_OBS];
    double y[N_OBS];
    double d_est[N_GROUPS]; // caller-held local parameters (variable projection)
    int joint;              // 1: offsets are global parameters 2..2+N_GROUPS
    double inv_sigma;
} fit_t;

static fit_t g_fit;
static starcal_lm_t g_lm;
static starcal_lm_t g_lm2;

static void make_data(fit_t *f, double noise, uint64_t seed, int n_outliers)
{
    sc_rng_t rng = {seed};
    for (int i = 0; i < N_OBS; ++i) {
        const int g = i / N_PER_GROUP;
        f->t[i] = 0.1 * (double)(i % N_PER_GROUP) + 0.05 * (double)g;
        // Box-Muller-free noise: sum of 12 uniforms minus 6 (unit variance).
        double e = 0.0;
        for (int k = 0; k < 12; ++k) {
            e += sc_rng_uniform(&rng);
        }
        f->y[i] = k_a * exp(k_b * f->t[i]) + k_d[g] + noise * (e - 6.0);
    }
    for (int i = 0; i < n_outliers; ++i) {
        f->y[(i * 37 + 5) % N_OBS] += 0.5 + 0.05 * (double)i;
    }
    f->inv_sigma = 1.0;
    for (int g = 0; g < N_GROUPS; ++g) {
        f->d_est[g] = 0.0;
    }
}

// Local offset optimum for a group given (a, b): the mean of y - a exp(b t).
static void refit_group(fit_t *f, int g, const double *x)
{
    double s = 0.0;
    for (int i = g * N_PER_GROUP; i < (g + 1) * N_PER_GROUP; ++i) {
        s += f->y[i] - x[0] * exp(x[1] * f->t[i]);
    }
    f->d_est[g] = s / (double)N_PER_GROUP;
}

static starcal_status_t eval_fit(void *user, uint32_t b, const double *x, int want_j,
                                 starcal_lm_block_t *out)
{
    fit_t *f = (fit_t *)user;
    const int g = (int)b / N_PER_GROUP;
    double d;
    if (f->joint) {
        d = x[2 + g];
    } else {
        if ((int)b % N_PER_GROUP == 0) {
            refit_group(f, g, x);
        }
        d = f->d_est[g];
    }
    const double e = exp(x[1] * f->t[b]);
    out->rows = 1;
    out->group = (uint32_t)g;
    out->r[0] = (x[0] * e + d - f->y[b]) * f->inv_sigma;
    if (want_j) {
        for (int k = 0; k < STARCAL_LM_NMAX; ++k) {
            out->j[0][k] = 0.0;
        }
        out->j[0][0] = e * f->inv_sigma;
        out->j[0][1] = x[0] * f->t[b] * e * f->inv_sigma;
        if (f->joint) {
            out->j[0][2 + g] = f->inv_sigma;
        } else {
            out->jl[0][0] = f->inv_sigma;
        }
    }
    return STARCAL_OK;
}

static void setup_problem(starcal_lm_problem_t *p, int joint)
{
    for (int i = 0; i < STARCAL_LM_NMAX; ++i) {
        p->param[i].x0 = 0.0;
        p->param[i].prior_mean = 0.0;
        p->param[i].prior_sigma = 0.0;
        p->param[i].fixed = 0;
    }
    p->param[0].x0 = 1.0;
    p->param[1].x0 = -0.2;
    p->n_blocks = N_OBS;
    if (joint) {
        p->n_params = 2 + N_GROUPS;
        p->n_local = 0;
    } else {
        p->n_params = 2;
        p->n_local = 1;
    }
}

static starcal_lm_options_t plain_options(void)
{
    starcal_lm_options_t o;
    starcal_lm_options_default(&o);
    o.loss = STARCAL_LM_LOSS_NONE;
    o.reject_sigma = 0.0;
    return o;
}

static void test_noise_free_joint_recovers_truth(void **state)
{
    (void)state;
    make_data(&g_fit, 0.0, 1u, 0);
    g_fit.joint = 1;
    starcal_lm_problem_t p;
    setup_problem(&p, 1);
    const starcal_lm_options_t o = plain_options();
    assert_int_equal(starcal_lm_init(&g_lm, &o, &p), STARCAL_OK);
    assert_int_equal(starcal_lm_solve(&g_lm, eval_fit, &g_fit), STARCAL_OK);
    const starcal_lm_result_t *r = starcal_lm_result(&g_lm);
    assert_non_null(r);
    assert_true(r->stop != STARCAL_LM_STOP_MAX_ITER && r->stop != STARCAL_LM_STOP_FAILED &&
                r->stop != STARCAL_LM_STOP_DIVERGED);
    SC_ASSERT_NEAR(r->x[0], k_a, TOL_TRUTH);
    SC_ASSERT_NEAR(r->x[1], k_b, TOL_TRUTH);
    for (int g = 0; g < N_GROUPS; ++g) {
        SC_ASSERT_NEAR(r->x[2 + g], k_d[g], TOL_TRUTH);
    }
    assert_int_equal(r->rows_used, N_OBS);
}

// The streamed normal matrix at the solution equals J^T J from a dense Jacobian built
// here, row by row, from the analytic model.
static void test_streamed_equals_dense(void **state)
{
    (void)state;
    make_data(&g_fit, 0.01, 2u, 0);
    g_fit.joint = 1;
    starcal_lm_problem_t p;
    setup_problem(&p, 1);
    const starcal_lm_options_t o = plain_options();
    assert_int_equal(starcal_lm_init(&g_lm, &o, &p), STARCAL_OK);
    assert_int_equal(starcal_lm_solve(&g_lm, eval_fit, &g_fit), STARCAL_OK);
    const starcal_lm_result_t *r = starcal_lm_result(&g_lm);
    assert_non_null(r);
    const uint32_t n = p.n_params;
    static double jd[N_OBS][2 + N_GROUPS];
    for (int i = 0; i < N_OBS; ++i) {
        const double e = exp(r->x[1] * g_fit.t[i]);
        for (uint32_t k = 0; k < n; ++k) {
            jd[i][k] = 0.0;
        }
        jd[i][0] = e;
        jd[i][1] = r->x[0] * g_fit.t[i] * e;
        jd[i][2 + i / N_PER_GROUP] = 1.0;
    }
    double wr2 = 0.0;
    for (uint32_t a = 0; a < n; ++a) {
        for (uint32_t b = 0; b < n; ++b) {
            double s = 0.0;
            for (int i = 0; i < N_OBS; ++i) {
                s += jd[i][a] * jd[i][b];
            }
            SC_ASSERT_NEAR(r->h[a][b], s, TOL_NORMAL_REL * (fabs(s) + 1.0));
        }
    }
    for (int i = 0; i < N_OBS; ++i) {
        const double res = r->x[0] * exp(r->x[1] * g_fit.t[i]) + r->x[2 + i / N_PER_GROUP] -
                           g_fit.y[i];
        wr2 += res * res;
    }
    SC_ASSERT_NEAR(r->final_cost, 0.5 * wr2, TOL_NORMAL_REL * wr2 + 1e-300);
    SC_ASSERT_NEAR(r->sigma2_hat, wr2 / (double)(N_OBS - (int)n), 1e-12);
    // Correlation has a unit diagonal and is symmetric.
    for (uint32_t a = 0; a < n; ++a) {
        SC_ASSERT_NEAR(r->corr[a][a], 1.0, 1e-12);
        for (uint32_t b = 0; b < n; ++b) {
            SC_ASSERT_NEAR(r->corr[a][b], r->corr[b][a], 1e-12);
        }
    }
    assert_true(r->condition_number >= 1.0);
}

// Eliminating the offsets per group by a Schur complement gives the joint solve's
// (a, b) and the marginal covariance of (a, b).
static void test_schur_equals_joint(void **state)
{
    (void)state;
    make_data(&g_fit, 0.02, 3u, 0);
    g_fit.joint = 1;
    starcal_lm_problem_t p;
    setup_problem(&p, 1);
    const starcal_lm_options_t o = plain_options();
    assert_int_equal(starcal_lm_init(&g_lm, &o, &p), STARCAL_OK);
    assert_int_equal(starcal_lm_solve(&g_lm, eval_fit, &g_fit), STARCAL_OK);
    const starcal_lm_result_t *rj = starcal_lm_result(&g_lm);
    assert_non_null(rj);
    static fit_t f2;
    f2 = g_fit;
    f2.joint = 0;
    setup_problem(&p, 0);
    assert_int_equal(starcal_lm_init(&g_lm2, &o, &p), STARCAL_OK);
    assert_int_equal(starcal_lm_solve(&g_lm2, eval_fit, &f2), STARCAL_OK);
    const starcal_lm_result_t *rs = starcal_lm_result(&g_lm2);
    assert_non_null(rs);
    for (int k = 0; k < 2; ++k) {
        SC_ASSERT_NEAR(rs->x[k], rj->x[k], TOL_SCHUR_REL);
        for (int m = 0; m < 2; ++m) {
            SC_ASSERT_NEAR(rs->cov[k][m], rj->cov[k][m], TOL_SCHUR_COV_REL * fabs(rj->cov[k][k]));
        }
    }
    SC_ASSERT_NEAR(rs->final_cost, rj->final_cost, TOL_SCHUR_REL * rj->final_cost);
    SC_ASSERT_NEAR(rs->sigma2_hat, rj->sigma2_hat, TOL_SCHUR_REL * rj->sigma2_hat);
}

// Fixed parameters stay put; a prior on a linear parameter gives the analytic MAP.
static void test_fixed_and_prior(void **state)
{
    (void)state;
    make_data(&g_fit, 0.0, 4u, 0);
    g_fit.joint = 1;
    starcal_lm_problem_t p;
    setup_problem(&p, 1);
    p.param[1].x0 = k_b;
    p.param[1].fixed = 1;
    for (int g = 0; g < N_GROUPS; ++g) {
        p.param[2 + g].x0 = k_d[g];
        p.param[2 + g].fixed = 1;
    }
    // Linear in a with data weight sum e_i^2 and a prior N(mu, s): a_MAP is analytic.
    const double mu = 1.5;
    const double sig = 0.01;
    p.param[0].prior_mean = mu;
    p.param[0].prior_sigma = sig;
    starcal_lm_options_t o = plain_options();
    // Noise-free data: σ̂ comes only from the prior's pull, and the solver's default stop
    // at 1e-5 of the reported σ of a is looser than TOL_PRIOR; converge to round-off.
    o.step_sigma_tol = 0.0;
    assert_int_equal(starcal_lm_init(&g_lm, &o, &p), STARCAL_OK);
    assert_int_equal(starcal_lm_solve(&g_lm, eval_fit, &g_fit), STARCAL_OK);
    const starcal_lm_result_t *r = starcal_lm_result(&g_lm);
    assert_non_null(r);
    double see = 0.0;
    for (int i = 0; i < N_OBS; ++i) {
        const double e = exp(k_b * g_fit.t[i]);
        see += e * e;
    }
    const double a_map = (see * k_a + mu / (sig * sig)) / (see + 1.0 / (sig * sig));
    SC_ASSERT_NEAR(r->x[0], a_map, TOL_PRIOR);
    assert_true(r->x[1] == k_b);
    assert_true(r->cov[1][1] == 0.0);
    assert_int_equal(r->n_free, 1);
}

// Gross outliers are rejected and the robust answer is near the clean one.
static void test_outliers_rejected(void **state)
{
    (void)state;
    make_data(&g_fit, 0.01, 5u, 0);
    g_fit.joint = 1;
    starcal_lm_problem_t p;
    setup_problem(&p, 1);
    starcal_lm_options_t o = plain_options();
    assert_int_equal(starcal_lm_init(&g_lm, &o, &p), STARCAL_OK);
    assert_int_equal(starcal_lm_solve(&g_lm, eval_fit, &g_fit), STARCAL_OK);
    const starcal_lm_result_t *clean = starcal_lm_result(&g_lm);
    assert_non_null(clean);
    const double a_clean = clean->x[0];
    const double sa = sqrt(clean->cov[0][0]);
    make_data(&g_fit, 0.01, 5u, 12);
    starcal_lm_options_default(&o);
    assert_int_equal(starcal_lm_init(&g_lm2, &o, &p), STARCAL_OK);
    assert_int_equal(starcal_lm_solve(&g_lm2, eval_fit, &g_fit), STARCAL_OK);
    const starcal_lm_result_t *rob = starcal_lm_result(&g_lm2);
    assert_non_null(rob);
    assert_int_equal(rob->blocks_rejected, 12);
    SC_ASSERT_NEAR(rob->x[0], a_clean, sa);
    assert_true(rob->scale > 0.005 && rob->scale < 0.02);
}

// step() never evaluates more than max_blocks blocks per call and reaches the same
// answer as solve().
static uint32_t g_calls;
static starcal_status_t eval_count(void *user, uint32_t b, const double *x, int want_j,
                                   starcal_lm_block_t *out)
{
    ++g_calls;
    return eval_fit(user, b, x, want_j, out);
}

static void test_bounded_step(void **state)
{
    (void)state;
    make_data(&g_fit, 0.01, 6u, 0);
    g_fit.joint = 0;
    starcal_lm_problem_t p;
    setup_problem(&p, 0);
    const starcal_lm_options_t o = plain_options();
    assert_int_equal(starcal_lm_init(&g_lm, &o, &p), STARCAL_OK);
    assert_int_equal(starcal_lm_solve(&g_lm, eval_fit, &g_fit), STARCAL_OK);
    const double a_ref = starcal_lm_result(&g_lm)->x[0];
    assert_int_equal(starcal_lm_init(&g_lm2, &o, &p), STARCAL_OK);
    assert_null(starcal_lm_result(&g_lm2));
    starcal_status_t st = STARCAL_IN_PROGRESS;
    uint32_t calls = 0;
    for (int k = 0; k < 100000 && st == STARCAL_IN_PROGRESS; ++k) {
        g_calls = 0;
        st = starcal_lm_step(&g_lm2, eval_count, &g_fit, 7u);
        assert_true(g_calls <= 7u);
        ++calls;
    }
    assert_int_equal(st, STARCAL_OK);
    assert_true(calls > 10u);
    SC_ASSERT_NEAR(starcal_lm_result(&g_lm2)->x[0], a_ref, 1e-12);
    assert_int_equal(starcal_lm_step(&g_lm2, eval_count, &g_fit, 7u), STARCAL_ERR_STATE);
}

// Two observations per block, Jacobian dense or factored (J = E jd + jv M with the chain
// M shared by a group's blocks): direct columns (a, b) carry e - t/2 and a t e, the chain
// rows are M0 = unit vector of the group offset and M1 = e_a / 2 with jv = (1, t), so the
// factored rows equal the dense ones while M overlaps a direct column.
static double g_chain[2 * STARCAL_LM_NMAX];
static int g_factored;

static starcal_status_t eval_pairs(void *user, uint32_t b, const double *x, int want_j,
                                   starcal_lm_block_t *out)
{
    fit_t *f = (fit_t *)user;
    const uint32_t i0 = 2u * b;
    const int g = (int)i0 / N_PER_GROUP;
    if (!f->joint && (int)i0 % N_PER_GROUP == 0) {
        refit_group(f, g, x);
    }
    const double d = f->joint ? x[2 + g] : f->d_est[g];
    const double s = f->inv_sigma;
    out->rows = 2;
    out->group = (uint32_t)g;
    for (uint32_t r = 0; r < 2; ++r) {
        const double t = f->t[i0 + r];
        const double e = exp(x[1] * t);
        out->r[r] = (x[0] * e + d - f->y[i0 + r]) * s;
        if (!want_j) {
            continue;
        }
        out->jl[r][0] = s;
        if (!g_factored) {
            for (int k = 0; k < STARCAL_LM_NMAX; ++k) {
                out->j[r][k] = 0.0;
            }
            out->j[r][0] = e * s;
            out->j[r][1] = x[0] * t * e * s;
            if (f->joint) {
                out->j[r][2 + g] = s;
            }
            continue;
        }
        out->jd[r][0] = (e - 0.5 * t) * s;
        out->jd[r][1] = x[0] * t * e * s;
        out->jv[r][0] = s;
        out->jv[r][1] = t * s;
    }
    if (want_j && g_factored) {
        for (int k = 0; k < 2 * STARCAL_LM_NMAX; ++k) {
            g_chain[k] = 0.0;
        }
        if (f->joint) {
            g_chain[2 + g] = 1.0;
        }
        g_chain[STARCAL_LM_NMAX + 0] = 0.5;
        out->factored = 1;
        out->nd = 2;
        out->nv = 2;
        out->jd_col[0] = 0;
        out->jd_col[1] = 1;
        out->chain = (uint32_t)g;
        out->chain_m = g_chain;
    }
    return STARCAL_OK;
}

static uint32_t g_reuse = 1u; // reuse_h of solve_pairs' robust solves (the default)

// max_iter 0: default robust options; otherwise plain least squares stopped after
// max_iter iterations (one step from x0 tests the normal equations at x0).
static void solve_pairs(starcal_lm_t *lm, int factored, int joint, int fix_b, uint32_t max_iter)
{
    g_factored = factored;
    g_fit.joint = joint;
    starcal_lm_problem_t p;
    setup_problem(&p, joint);
    p.n_blocks = N_OBS / 2;
    p.param[1].fixed = (uint8_t)fix_b;
    p.param[1].x0 = fix_b ? k_b : -0.2;
    starcal_lm_options_t o;
    starcal_lm_options_default(&o); // Huber + rejection: weights below 1 on the outliers
    o.reuse_h = g_reuse;
    if (max_iter > 0u) {
        o = plain_options();
        o.max_iterations = max_iter;
    }
    assert_int_equal(starcal_lm_init(lm, &o, &p), STARCAL_OK);
    assert_int_equal(starcal_lm_solve(lm, eval_pairs, &g_fit), STARCAL_OK);
}

static void expect_same_solve(const starcal_lm_t *a, const starcal_lm_t *b, double tol_x_sigma,
                              double tol_h_rel)
{
    const starcal_lm_result_t *ra = starcal_lm_result(a);
    const starcal_lm_result_t *rb = starcal_lm_result(b);
    assert_non_null(ra);
    assert_non_null(rb);
    assert_int_equal(ra->iterations, rb->iterations);
    assert_int_equal(ra->blocks_rejected, rb->blocks_rejected);
    SC_ASSERT_NEAR(rb->final_cost, ra->final_cost, TOL_FACT_REL * ra->final_cost);
    for (uint32_t i = 0; i < ra->n_params; ++i) {
        SC_ASSERT_NEAR(rb->x[i], ra->x[i], tol_x_sigma * sqrt(ra->cov[i][i]) + 1e-300);
        for (uint32_t k = 0; k < ra->n_params; ++k) {
            SC_ASSERT_NEAR(rb->h[i][k], ra->h[i][k], tol_h_rel * (fabs(ra->h[i][i]) + 1.0));
        }
    }
}

// Factored blocks give the dense blocks' normal equations (one step from x0: the same
// step to rounding) and the same robust solve: joint (runs expanded through the chain),
// with a fixed direct column, and with local parameters (blocks expanded to dense rows).
// After a full solve the two end at points 1e-11 apart, where H differs by its slope.
static void test_factored_equals_dense(void **state)
{
    (void)state;
    make_data(&g_fit, 0.01, 5u, 3);
    for (int fix_b = 0; fix_b < 2; ++fix_b) {
        solve_pairs(&g_lm, 0, 1, fix_b, 1u);
        solve_pairs(&g_lm2, 1, 1, fix_b, 1u);
        expect_same_solve(&g_lm, &g_lm2, TOL_FACT_REL, TOL_FACT_REL);
        solve_pairs(&g_lm, 0, 1, fix_b, 0u);
        solve_pairs(&g_lm2, 1, 1, fix_b, 0u);
        expect_same_solve(&g_lm, &g_lm2, TOL_FACT_SIGMA, TOL_FACT_SIGMA);
        assert_true(starcal_lm_result(&g_lm)->blocks_rejected > 0u);
    }
    solve_pairs(&g_lm, 0, 0, 0, 1u);
    solve_pairs(&g_lm2, 1, 0, 0, 1u);
    expect_same_solve(&g_lm, &g_lm2, TOL_FACT_REL, TOL_FACT_REL);
}

static starcal_status_t eval_bad_factored(void *user, uint32_t b, const double *x,
                                          int want_j, starcal_lm_block_t *out)
{
    const starcal_status_t st = eval_pairs(user, b, x, want_j, out);
    if (want_j) {
        out->factored = 1;
        out->nd = STARCAL_LM_FACT_DIRECT + 1u;
    }
    return st;
}

// A malformed factored block ends the solve with a status; densify checks its input.
static void test_factored_bad_block(void **state)
{
    (void)state;
    make_data(&g_fit, 0.01, 6u, 0);
    g_fit.joint = 1;
    g_factored = 1;
    starcal_lm_problem_t p;
    setup_problem(&p, 1);
    p.n_blocks = N_OBS / 2;
    const starcal_lm_options_t o = plain_options();
    assert_int_equal(starcal_lm_init(&g_lm, &o, &p), STARCAL_OK);
    assert_int_equal(starcal_lm_solve(&g_lm, eval_bad_factored, &g_fit), STARCAL_ERR_RANGE);
    assert_int_equal(starcal_lm_result(&g_lm)->stop, STARCAL_LM_STOP_FAILED);
    static starcal_lm_block_t blk;
    const double x[STARCAL_LM_NMAX] = {1.0, -0.2, 0.0};
    assert_int_equal(eval_pairs(&g_fit, 0u, x, 1, &blk), STARCAL_OK);
    assert_int_equal(starcal_lm_block_densify(NULL, 8u), STARCAL_ERR_NULL);
    assert_int_equal(starcal_lm_block_densify(&blk, 0u), STARCAL_ERR_RANGE);
    blk.jd_col[1] = 8u;
    assert_int_equal(starcal_lm_block_densify(&blk, 8u), STARCAL_ERR_RANGE);
    blk.jd_col[1] = 1u;
    blk.chain_m = NULL;
    assert_int_equal(starcal_lm_block_densify(&blk, 8u), STARCAL_ERR_NULL);
    blk.chain_m = g_chain;
    assert_int_equal(starcal_lm_block_densify(&blk, 8u), STARCAL_OK);
    assert_int_equal(blk.factored, 0u);
    // Expanded rows equal the analytic Jacobian: (e, a t e, 1 at the group offset).
    const double t = g_fit.t[0];
    const double e = exp(x[1] * t);
    SC_ASSERT_NEAR(blk.j[0][0], e, 1e-15);
    SC_ASSERT_NEAR(blk.j[0][1], x[0] * t * e, 1e-15);
    SC_ASSERT_NEAR(blk.j[0][2], 1.0, 1e-15);
    SC_ASSERT_NEAR(blk.j[0][3], 0.0, 1e-15);
}

// Pass 0 on the first 5 blocks of each group (a quarter), then the full-data passes.
static starcal_lm_range_t g_runs[N_GROUPS];

static void coarse_runs_quarter(void)
{
    for (uint32_t g = 0; g < N_GROUPS; ++g) {
        g_runs[g].first = g * N_PER_GROUP;
        g_runs[g].count = N_PER_GROUP / 4u;
    }
}

static void expect_same_minimum(const starcal_lm_result_t *ra, const starcal_lm_result_t *rb,
                                double tol_sigma)
{
    SC_ASSERT_NEAR(rb->final_cost, ra->final_cost, TOL_COARSE_COST_REL * ra->final_cost);
    assert_int_equal(rb->rows_used, ra->rows_used);
    assert_int_equal(rb->blocks_rejected, ra->blocks_rejected);
    for (uint32_t i = 0; i < ra->n_params; ++i) {
        SC_ASSERT_NEAR(rb->x[i], ra->x[i], tol_sigma * sqrt(ra->cov[i][i]));
    }
}

// A coarse stage ends at the full-data minimum: plain least squares equals the solve
// without it; with the robust passes the same blocks are rejected and the answer agrees
// within a small fraction of sigma.
static void test_coarse_same_minimum(void **state)
{
    (void)state;
    coarse_runs_quarter();
    for (int robust = 0; robust < 2; ++robust) {
        make_data(&g_fit, 0.01, 6u, robust ? 5 : 0);
        g_fit.joint = 1;
        starcal_lm_problem_t p;
        setup_problem(&p, 1);
        starcal_lm_options_t o = plain_options();
        if (robust) {
            starcal_lm_options_default(&o);
        }
        assert_int_equal(starcal_lm_init(&g_lm, &o, &p), STARCAL_OK);
        assert_int_equal(starcal_lm_solve(&g_lm, eval_fit, &g_fit), STARCAL_OK);
        assert_int_equal(starcal_lm_init(&g_lm2, &o, &p), STARCAL_OK);
        assert_int_equal(starcal_lm_set_coarse(&g_lm2, g_runs, N_GROUPS), STARCAL_OK);
        assert_int_equal(starcal_lm_solve(&g_lm2, eval_fit, &g_fit), STARCAL_OK);
        const starcal_lm_result_t *ra = starcal_lm_result(&g_lm);
        const starcal_lm_result_t *rb = starcal_lm_result(&g_lm2);
        assert_non_null(ra);
        assert_non_null(rb);
        assert_int_equal(ra->coarse_iterations, 0u);
        assert_true(rb->coarse_iterations > 0u);
        assert_true(rb->iterations > rb->coarse_iterations); // the full-data pass iterated
        assert_int_equal(rb->rows_used, (uint32_t)N_OBS - rb->blocks_rejected);
        expect_same_minimum(ra, rb, robust ? TOL_COARSE_ROBUST_SIGMA : TOL_COARSE_SIGMA);
        if (robust) {
            assert_int_equal(rb->blocks_rejected, 5u);
        }
    }
}

// Gradient-only trials (reuse_h, the default) reach the minimum of full sweeps.
static void test_reuse_h_same_minimum(void **state)
{
    (void)state;
    make_data(&g_fit, 0.01, 7u, 4);
    g_fit.joint = 1;
    starcal_lm_problem_t p;
    setup_problem(&p, 1);
    starcal_lm_options_t o;
    starcal_lm_options_default(&o);
    o.reuse_h = 0;
    assert_int_equal(starcal_lm_init(&g_lm, &o, &p), STARCAL_OK);
    assert_int_equal(starcal_lm_solve(&g_lm, eval_fit, &g_fit), STARCAL_OK);
    o.reuse_h = 1;
    assert_int_equal(starcal_lm_init(&g_lm2, &o, &p), STARCAL_OK);
    assert_int_equal(starcal_lm_solve(&g_lm2, eval_fit, &g_fit), STARCAL_OK);
    const starcal_lm_result_t *ra = starcal_lm_result(&g_lm);
    const starcal_lm_result_t *rb = starcal_lm_result(&g_lm2);
    assert_non_null(ra);
    assert_non_null(rb);
    assert_int_equal(rb->blocks_rejected, 4u);
    expect_same_minimum(ra, rb, TOL_REUSE_SIGMA);
    // The covariance comes from H at the solution in both (a renewing sweep after the
    // gradient-only steps): equal to the solution's rounding and distance.
    for (uint32_t i = 0; i < ra->n_params; ++i) {
        SC_ASSERT_NEAR(rb->cov[i][i], ra->cov[i][i], TOL_REUSE_SIGMA * ra->cov[i][i]);
    }
    // Two-row blocks, factored: the re-solve's steps also use Huber's Newton curvature
    // for the down-weighted blocks; same minimum and the same covariance.
    make_data(&g_fit, 0.01, 5u, 3);
    g_reuse = 0u;
    solve_pairs(&g_lm, 1, 1, 0, 0u);
    g_reuse = 1u;
    solve_pairs(&g_lm2, 1, 1, 0, 0u);
    ra = starcal_lm_result(&g_lm);
    rb = starcal_lm_result(&g_lm2);
    assert_non_null(ra);
    assert_non_null(rb);
    assert_true(ra->blocks_rejected > 0u);
    expect_same_minimum(ra, rb, TOL_REUSE_SIGMA);
    for (uint32_t i = 0; i < ra->n_params; ++i) {
        SC_ASSERT_NEAR(rb->cov[i][i], ra->cov[i][i], TOL_REUSE_SIGMA * ra->cov[i][i]);
    }
}

static void test_set_coarse_bad_input(void **state)
{
    (void)state;
    coarse_runs_quarter();
    make_data(&g_fit, 0.01, 6u, 0);
    g_fit.joint = 1;
    starcal_lm_problem_t p;
    setup_problem(&p, 1);
    static starcal_lm_t fresh; // zeroed: never initialised
    assert_int_equal(starcal_lm_set_coarse(NULL, g_runs, 1u), STARCAL_ERR_NULL);
    assert_int_equal(starcal_lm_set_coarse(&fresh, g_runs, 1u), STARCAL_ERR_NOT_INIT);
    assert_int_equal(starcal_lm_init(&g_lm, NULL, &p), STARCAL_OK);
    assert_int_equal(starcal_lm_set_coarse(&g_lm, NULL, 1u), STARCAL_ERR_NULL);
    assert_int_equal(starcal_lm_set_coarse(&g_lm, g_runs, N_OBS + 1u), STARCAL_ERR_RANGE);
    static starcal_lm_range_t bad[2];
    bad[0].first = 10u;
    bad[0].count = 5u;
    bad[1].first = 12u; // overlaps the first run
    bad[1].count = 2u;
    assert_int_equal(starcal_lm_set_coarse(&g_lm, bad, 2u), STARCAL_ERR_RANGE);
    bad[1].first = 5u; // before it
    assert_int_equal(starcal_lm_set_coarse(&g_lm, bad, 2u), STARCAL_ERR_RANGE);
    bad[1].first = 20u;
    bad[1].count = 0u; // empty
    assert_int_equal(starcal_lm_set_coarse(&g_lm, bad, 2u), STARCAL_ERR_RANGE);
    bad[1].count = N_OBS; // past the last block
    assert_int_equal(starcal_lm_set_coarse(&g_lm, bad, 2u), STARCAL_ERR_RANGE);
    // Rejected calls left no coarse stage: the solve equals a plain one.
    assert_int_equal(starcal_lm_solve(&g_lm, eval_fit, &g_fit), STARCAL_OK);
    assert_int_equal(starcal_lm_result(&g_lm)->coarse_iterations, 0u);
    assert_int_equal(starcal_lm_init(&g_lm, NULL, &p), STARCAL_OK);
    assert_int_equal(starcal_lm_step(&g_lm, eval_fit, &g_fit, 1u), STARCAL_IN_PROGRESS);
    assert_int_equal(starcal_lm_set_coarse(&g_lm, g_runs, N_GROUPS), STARCAL_ERR_STATE);
    starcal_lm_options_t o;
    starcal_lm_options_default(&o);
    o.step_sigma_tol = -1.0;
    assert_int_equal(starcal_lm_init(&g_lm, &o, &p), STARCAL_ERR_CONFIG);
    starcal_lm_options_default(&o);
    o.reuse_h = 2u;
    assert_int_equal(starcal_lm_init(&g_lm, &o, &p), STARCAL_ERR_CONFIG);
}

static void test_bad_input(void **state)
{
    (void)state;
    starcal_lm_problem_t p;
    setup_problem(&p, 1);
    assert_int_equal(starcal_lm_init(NULL, NULL, &p), STARCAL_ERR_NULL);
    assert_int_equal(starcal_lm_init(&g_lm, NULL, NULL), STARCAL_ERR_NULL);
    p.n_params = 0;
    assert_int_equal(starcal_lm_init(&g_lm, NULL, &p), STARCAL_ERR_RANGE);
    setup_problem(&p, 1);
    p.param[0].x0 = NAN;
    assert_int_equal(starcal_lm_init(&g_lm, NULL, &p), STARCAL_ERR_NONFINITE);
    setup_problem(&p, 1);
    for (uint32_t i = 0; i < p.n_params; ++i) {
        p.param[i].fixed = 1;
    }
    assert_int_equal(starcal_lm_init(&g_lm, NULL, &p), STARCAL_ERR_LM_NO_PARAMS);
    setup_problem(&p, 1);
    starcal_lm_options_t o;
    starcal_lm_options_default(&o);
    o.max_iterations = 0;
    assert_int_equal(starcal_lm_init(&g_lm, &o, &p), STARCAL_ERR_CONFIG);
    static starcal_lm_t fresh; // zeroed: never initialised
    assert_int_equal(starcal_lm_step(&fresh, eval_fit, &g_fit, 1u), STARCAL_ERR_NOT_INIT);
    assert_int_equal(starcal_lm_init(&g_lm, NULL, &p), STARCAL_OK);
    assert_int_equal(starcal_lm_step(&g_lm, NULL, &g_fit, 1u), STARCAL_ERR_NULL);
    assert_int_equal(starcal_lm_step(&g_lm, eval_fit, &g_fit, 0u), STARCAL_ERR_RANGE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_noise_free_joint_recovers_truth),
        cmocka_unit_test(test_streamed_equals_dense),
        cmocka_unit_test(test_schur_equals_joint),
        cmocka_unit_test(test_fixed_and_prior),
        cmocka_unit_test(test_outliers_rejected),
        cmocka_unit_test(test_bounded_step),
        cmocka_unit_test(test_factored_equals_dense),
        cmocka_unit_test(test_factored_bad_block),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_coarse_same_minimum),
        cmocka_unit_test(test_reuse_h_same_minimum),
        cmocka_unit_test(test_set_coarse_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
