// Levenberg–Marquardt with streamed normal equations and per-group Schur elimination.
// References: Madsen, Nielsen & Tingleff, "Methods for non-linear least squares
// problems" (2004), Alg. 3.16 and eq. 3.15 (Marquardt scaling); Triggs et al., "Bundle
// adjustment — a modern synthesis" (2000) §6.1 (Schur complement); Huber (1981) and
// Rousseeuw & Croux (1993) for the 1.4826 MAD scale.
#include "starcal_lm.h"

#include <math.h>
#include <string.h>

#include "starcal_math.h"
#include "starcal_port.h"

#define LM_MAGIC 0x4C4D3031u /* "LM01" */

enum {
    PH_EVAL = 1,   // accumulate normal equations at xt
    PH_SCALE = 2,  // histogram of |r_i| at x
    PH_REJECT = 3, // outlier rejection sweep at x
    PH_DONE = 4
};

#define LM_MU_MAX 1e32
#define LM_SINGULAR_COND 1e300
#define LM_REUSE_CONTRACTION 0.1 /* gradient-only trials while the steps shrink this fast */
#define LM_COARSE_TOL_FACTOR 100.0 /* step_sigma_tol factor of the coarse stage */
/* Iteration bound of the coarse stage: it only provides a start, so one that creeps (a
   Huber kink on a small subset: test_coarse_same_minimum crept for 100 iterations at
   ~1e-5 relative decrease each) hands over to the full-data passes from its best point.
   The 30k ACFCM benchmark's coarse stage takes 8. */
#define LM_COARSE_MAX_ITER 20u
#define LM_COST_NOISE 1e-12 /* relative rounding noise of F allowed in the minimum test */

void starcal_lm_options_default(starcal_lm_options_t *opt)
{
    if (opt == NULL) {
        return;
    }
    opt->max_iterations = 100;
    opt->gradient_tol = 1e-12;
    opt->step_tol = 1e-12;
    opt->cost_tol = 1e-14;
    opt->initial_tau = 1e-4;
    opt->loss = STARCAL_LM_LOSS_HUBER;
    opt->loss_k = 2.0;
    opt->reject_sigma = 5.0;
    opt->max_passes = 4;
    opt->step_sigma_tol = 1e-5;
    opt->reuse_h = 1;
}

static int is_finite(double v)
{
    return isfinite(v) ? 1 : 0;
}

static void bit_set(uint8_t *bits, uint32_t i)
{
    bits[i >> 3] = (uint8_t)(bits[i >> 3] | (uint8_t)(1u << (i & 7u)));
}

static int bit_get(const uint8_t *bits, uint32_t i)
{
    return (bits[i >> 3] >> (i & 7u)) & 1;
}

// Start a sweep over the blocks (the coarse runs only during the coarse stage).
static void sweep_reset(starcal_lm_t *lm)
{
    ++lm->sweep_id; // every change of x or xt is followed by a new sweep
    lm->coarse_run = 0;
    lm->next_block = lm->coarse_on ? lm->coarse[0].first : 0u;
}

// 1 when the sweep has passed its last block; in the coarse stage next_block then moves
// to the next run when it has left the current one.
static int sweep_end(starcal_lm_t *lm)
{
    if (!lm->coarse_on) {
        return (lm->next_block >= lm->prob.n_blocks) ? 1 : 0;
    }
    const starcal_lm_range_t *r = &lm->coarse[lm->coarse_run];
    if (lm->next_block < r->first + r->count) {
        return 0;
    }
    ++lm->coarse_run;
    if (lm->coarse_run >= lm->n_coarse) {
        return 1;
    }
    lm->next_block = lm->coarse[lm->coarse_run].first;
    return 0;
}

starcal_status_t starcal_lm_init(starcal_lm_t *lm, const starcal_lm_options_t *opt,
                                 const starcal_lm_problem_t *prob)
{
    if (lm == NULL || prob == NULL) {
        return STARCAL_ERR_NULL;
    }
    starcal_lm_options_t o;
    if (opt != NULL) {
        o = *opt;
    } else {
        starcal_lm_options_default(&o);
    }
    if (o.max_iterations < 1 || o.max_iterations > 10000 || o.max_passes > 20 || o.reuse_h > 1) {
        return STARCAL_ERR_CONFIG;
    }
    if (!is_finite(o.gradient_tol) || !is_finite(o.step_tol) || !is_finite(o.cost_tol) ||
        !is_finite(o.initial_tau) || !is_finite(o.loss_k) || !is_finite(o.reject_sigma) ||
        !is_finite(o.step_sigma_tol) || o.step_sigma_tol < 0.0 ||
        o.gradient_tol < 0.0 || o.step_tol < 0.0 || o.cost_tol < 0.0 ||
        !(o.initial_tau > 0.0) || o.initial_tau > 1e6 || !(o.loss_k > 0.0) ||
        o.reject_sigma < 0.0) {
        return STARCAL_ERR_CONFIG;
    }
    if (o.loss != STARCAL_LM_LOSS_NONE && o.loss != STARCAL_LM_LOSS_HUBER &&
        o.loss != STARCAL_LM_LOSS_CAUCHY) {
        return STARCAL_ERR_CONFIG;
    }
    if (prob->n_params < 1 || prob->n_params > STARCAL_LM_NMAX ||
        prob->n_local > STARCAL_LM_MAX_LOCAL || prob->n_blocks < 1 ||
        prob->n_blocks > STARCAL_MAX_LM_BLOCKS) {
        return STARCAL_ERR_RANGE;
    }
    uint32_t n_free = 0;
    for (uint32_t i = 0; i < prob->n_params; ++i) {
        const starcal_lm_param_t *p = &prob->param[i];
        if (!is_finite(p->x0) || !is_finite(p->prior_mean) || !is_finite(p->prior_sigma)) {
            return STARCAL_ERR_NONFINITE;
        }
        if (p->prior_sigma < 0.0) {
            return STARCAL_ERR_RANGE;
        }
        if (!p->fixed) {
            ++n_free;
        }
    }
    if (n_free == 0) {
        return STARCAL_ERR_LM_NO_PARAMS;
    }
    memset(lm, 0, sizeof *lm);
    lm->opt = o;
    lm->prob = *prob;
    for (uint32_t i = 0; i < prob->n_params; ++i) {
        lm->x[i] = prob->param[i].x0;
        lm->xt[i] = lm->x[i];
        const double s = prob->param[i].prior_sigma;
        lm->prior_info[i] = (s > 0.0 && !prob->param[i].fixed) ? 1.0 / (s * s) : 0.0;
    }
    lm->res.n_params = prob->n_params;
    lm->res.n_free = n_free;
    lm->phase = PH_EVAL;
    lm->trial_is_initial = 1;
    // With a robust loss the first sweep at x0 only measures F and the residual RMS for
    // the scale (pass 0 then re-evaluates with the scale's weights): skip its Jacobians.
    // A Schur group needs them to keep its cost, so only without local parameters.
    lm->first_no_j = (o.loss != STARCAL_LM_LOSS_NONE && prob->n_local == 0) ? 1u : 0u;
    lm->magic = LM_MAGIC;
    return STARCAL_OK;
}

// Indices of the free parameters into idx; returns their count.
static uint32_t free_index(const starcal_lm_t *lm, uint32_t idx[STARCAL_LM_NMAX])
{
    uint32_t nf = 0;
    for (uint32_t i = 0; i < lm->prob.n_params; ++i) {
        if (!lm->prob.param[i].fixed) {
            idx[nf++] = i;
        }
    }
    return nf;
}

// Squared norm of a block's residual.
static double block_sq(const starcal_lm_block_t *b)
{
    double t2 = 0.0;
    for (uint32_t r = 0; r < b->rows; ++r) {
        t2 += b->r[r] * b->r[r];
    }
    return t2;
}

// Robust weight w and loss rho for a block with squared norm t2 (scale c, c > 0).
static void robust(const starcal_lm_t *lm, double t2, uint32_t rows, double *w, double *rho)
{
    // Threshold on the block norm scaled by sqrt(rows): for a 2-row star image and
    // loss_k = 2, c = 2.83 s, so about 2 % of Gaussian blocks are down-weighted.
    const double c = lm->opt.loss_k * lm->scale * sqrt((double)rows);
    if (lm->opt.loss == STARCAL_LM_LOSS_NONE || !(c > 0.0)) {
        *w = 1.0;
        *rho = t2;
        return;
    }
    if (lm->opt.loss == STARCAL_LM_LOSS_HUBER) {
        const double t = sqrt(t2);
        if (t <= c) {
            *w = 1.0;
            *rho = t2;
        } else {
            *w = c / t;
            *rho = 2.0 * c * t - c * c;
        }
        return;
    }
    // Cauchy
    const double z = t2 / (c * c);
    *w = 1.0 / (1.0 + z);
    *rho = c * c * starcal_log1p(z);
}

// Histogram of |r_i| over [0, hmax) in STARCAL_LM_HIST_BINS bins plus an overflow bin;
// returns the block's |r_b|²/m_b (for the largest of a sweep).
static double hist_add(uint32_t *hist, uint32_t *count, double hmax, const starcal_lm_block_t *b)
{
    for (uint32_t r = 0; r < b->rows; ++r) {
        const double a = fabs(b->r[r]);
        uint32_t k = STARCAL_LM_HIST_BINS;
        if (a < hmax) {
            k = (uint32_t)(a / hmax * (double)STARCAL_LM_HIST_BINS);
            if (k >= STARCAL_LM_HIST_BINS) {
                k = STARCAL_LM_HIST_BINS - 1u;
            }
        }
        ++hist[k];
        ++*count;
    }
    return block_sq(b) / (double)b->rows;
}

static void acc_reset(starcal_lm_t *lm)
{
    // The residual histogram of this evaluation sweep, over the range the scale sweep at
    // x would use (10 x the RMS component at x; 0 = unknown yet, no histogram).
    // Built where a pass can end without another sweep: its first evaluation and the sweep
    // renewing H (finish_pass), and in trial sweeps that build H (a pass can end there).
    const int want = (lm->trial_is_initial || lm->confirm || !lm->gonly) ? 1 : 0;
    lm->thist_max = (want && lm->rows > 0 && lm->r2_at_x > 0.0)
                        ? 10.0 * sqrt(lm->r2_at_x / (double)lm->rows)
                        : 0.0;
    if (lm->thist_max > 0.0) {
        memset(lm->thist, 0, sizeof lm->thist);
    }
    lm->thist_count = 0;
    lm->thist_t2r_max = 0.0;
    lm->thist_full = lm->coarse_on ? 0u : 1u;
    // Huber's Newton curvature in the H that drives a re-solve's steps (see fold_block).
    lm->sweep_newton = (lm->opt.reuse_h && lm->prob.n_local == 0 &&
                        lm->opt.loss == STARCAL_LM_LOSS_HUBER && !lm->confirm && !lm->gonly &&
                        (lm->pass > 0 || lm->after_coarse)) ? 1u : 0u;
    const uint32_t n = lm->prob.n_params;
    memset(lm->acc_h, 0, sizeof(double) * n * n);
    memset(lm->acc_g, 0, sizeof(double) * n);
    lm->acc_cost = 0.0;
    lm->acc_wr2 = 0.0;
    lm->acc_r2 = 0.0;
    lm->acc_rows = 0;
    lm->acc_blocks = 0;
    lm->acc_groups = 0;
    lm->acc_singular = 0;
    lm->grp_open = 0;
    lm->ch_open = 0;
}

static void grp_reset(starcal_lm_t *lm, uint32_t id)
{
    const uint32_t n = lm->prob.n_params;
    const uint32_t nl = lm->prob.n_local;
    memset(lm->grp_u, 0, sizeof(double) * nl * nl);
    memset(lm->grp_w, 0, sizeof(double) * n * nl);
    memset(lm->grp_b, 0, sizeof(double) * nl);
    memset(lm->grp_h, 0, sizeof(double) * n * n);
    memset(lm->grp_g, 0, sizeof(double) * n);
    lm->grp_cost = 0.0;
    lm->grp_wr2 = 0.0;
    lm->grp_r2 = 0.0;
    lm->grp_rows = 0;
    lm->grp_blocks = 0;
    lm->grp_id = id;
    lm->grp_open = 1;
}

// Close the open group: H += H_gg - W U^-1 W^T, g += g_g - W U^-1 b_l (Schur complement,
// Triggs et al. 2000 eq. 6.1). A group whose U is not positive definite is dropped.
static void grp_close(starcal_lm_t *lm)
{
    if (!lm->grp_open) {
        return;
    }
    lm->grp_open = 0;
    if (lm->grp_blocks == 0) {
        return;
    }
    const uint32_t n = lm->prob.n_params;
    const uint32_t nl = lm->prob.n_local;
    for (uint32_t i = 0; i < n; ++i) {
        for (uint32_t k = i + 1; k < n; ++k) {
            lm->grp_h[k * n + i] = lm->grp_h[i * n + k];
        }
    }
    double l[STARCAL_LM_MAX_LOCAL * STARCAL_LM_MAX_LOCAL];
    memcpy(l, lm->grp_u, sizeof(double) * nl * nl);
    if (starcal_mat_cholesky(nl, l) != STARCAL_OK) {
        ++lm->acc_singular;
        return;
    }
    // Z = U^-1 W^T, column by column of W^T (one row of W per global parameter).
    double z[STARCAL_LM_NMAX][STARCAL_LM_MAX_LOCAL];
    for (uint32_t i = 0; i < n; ++i) {
        starcal_mat_chol_solve(nl, l, &lm->grp_w[(size_t)i * nl], z[i]);
    }
    double ub[STARCAL_LM_MAX_LOCAL];
    starcal_mat_chol_solve(nl, l, lm->grp_b, ub);
    for (uint32_t i = 0; i < n; ++i) {
        double gi = lm->grp_g[i];
        for (uint32_t a = 0; a < nl; ++a) {
            gi -= lm->grp_w[i * nl + a] * ub[a];
        }
        lm->acc_g[i] += gi;
        for (uint32_t j = 0; j < n; ++j) {
            double hij = lm->grp_h[i * n + j];
            for (uint32_t a = 0; a < nl; ++a) {
                hij -= lm->grp_w[i * nl + a] * z[j][a];
            }
            lm->acc_h[i * n + j] += hij;
        }
    }
    lm->acc_cost += lm->grp_cost;
    lm->acc_wr2 += lm->grp_wr2;
    lm->acc_r2 += lm->grp_r2;
    lm->acc_rows += lm->grp_rows;
    lm->acc_blocks += lm->grp_blocks;
    ++lm->acc_groups;
}

// Index of entry (i, k), i <= k, of the packed upper triangle of an m x m matrix.
static uint32_t packed_index(uint32_t m, uint32_t i, uint32_t k)
{
    return i * m - (i * (i - 1u)) / 2u + (k - i);
}

// Add the open run of factored blocks to the upper triangle of the normal equations
// (n_local == 0). With z_b = [jd_b, jv_b] and the run's packed sums U = sum_b w z zᵀ =
// [Udd Udv; . Uvv], gz = sum_b w z r = [gd; gv], and J_b = E jd_b + jv_b M:
//   sum_b w Jᵀ J = E Udd Eᵀ + E Udv M + (E Udv M)ᵀ + Mᵀ Uvv M,  sum_b w Jᵀ r = E gd + Mᵀ gv.
// Each entry (i, k) of the full sum goes to H[i][k] when i <= k (acc_finish mirrors);
// direct columns of fixed parameters are skipped, and M enters only through its nonzero
// columns (chain_open zeroed the fixed ones).
static void chain_flush(starcal_lm_t *lm)
{
    if (!lm->ch_open) {
        return;
    }
    lm->ch_open = 0;
    if (lm->gonly) {
        // Gradient-only sweep: g += E gd + Mᵀ gv.
        for (uint32_t a = 0; a < lm->ch_nd; ++a) {
            const uint32_t ia = lm->ch_col[a];
            if (!lm->prob.param[ia].fixed) {
                lm->acc_g[ia] += lm->ch_gz[a];
            }
        }
        for (uint32_t q = 0; q < lm->ch_nm; ++q) {
            const uint32_t i = lm->ch_mcol[q];
            for (uint32_t v = 0; v < lm->ch_nv; ++v) {
                lm->acc_g[i] += lm->ch_m[(size_t)v * STARCAL_LM_NMAX + i] * lm->ch_gz[lm->ch_nd + v];
            }
        }
        return;
    }
    const uint32_t n = lm->prob.n_params;
    const uint32_t nd = lm->ch_nd;
    const uint32_t nv = lm->ch_nv;
    const uint32_t m = nd + nv;
    const uint32_t nm = lm->ch_nm;
    const uint32_t *mc = lm->ch_mcol;
    const double *u = lm->ch_u;
    const double *mm = lm->ch_m;
    double *h = lm->acc_h;
    double *x = lm->ch_x;
    for (uint32_t a = 0; a < nd; ++a) {
        const uint32_t ia = lm->ch_col[a];
        if (lm->prob.param[ia].fixed) {
            continue;
        }
        lm->acc_g[ia] += lm->ch_gz[a];
        for (uint32_t b = a; b < nd; ++b) {
            const uint32_t ib = lm->ch_col[b];
            if (lm->prob.param[ib].fixed) {
                continue;
            }
            const double v = u[packed_index(m, a, b)];
            if (ia <= ib) {
                h[(size_t)ia * n + ib] += v;
            }
            if (ib <= ia && a != b) {
                h[(size_t)ib * n + ia] += v;
            }
        }
        // Row a of Udv M (its nonzero columns), added at (ia, k) and at (k, ia).
        for (uint32_t j = 0; j < nm; ++j) {
            x[j] = 0.0;
        }
        for (uint32_t v = 0; v < nv; ++v) {
            const double c = u[packed_index(m, a, nd + v)];
            const double *mv = &mm[(size_t)v * STARCAL_LM_NMAX];
            for (uint32_t j = 0; j < nm; ++j) {
                x[j] += c * mv[mc[j]];
            }
        }
        for (uint32_t j = 0; j < nm; ++j) {
            const uint32_t k = mc[j];
            if (k < ia) {
                h[(size_t)k * n + ia] += x[j];
            } else if (k > ia) {
                h[(size_t)ia * n + k] += x[j];
            } else {
                h[(size_t)ia * n + ia] += 2.0 * x[j];
            }
        }
    }
    // T = Uvv M, then H += Mᵀ T (upper triangle) and g += Mᵀ gv, over M's nonzero
    // columns (ascending, so k >= i is j >= the index of i).
    double *t = lm->ch_t;
    for (uint32_t v = 0; v < nv; ++v) {
        double *tv = &t[(size_t)v * STARCAL_LM_NMAX];
        for (uint32_t j = 0; j < nm; ++j) {
            tv[j] = 0.0;
        }
        for (uint32_t w = 0; w < nv; ++w) {
            const double c = (v <= w) ? u[packed_index(m, nd + v, nd + w)]
                                      : u[packed_index(m, nd + w, nd + v)];
            const double *mw = &mm[(size_t)w * STARCAL_LM_NMAX];
            for (uint32_t j = 0; j < nm; ++j) {
                tv[j] += c * mw[mc[j]];
            }
        }
    }
    for (uint32_t q = 0; q < nm; ++q) {
        const uint32_t i = mc[q];
        double *hrow = &h[(size_t)i * n];
        for (uint32_t v = 0; v < nv; ++v) {
            const double c = mm[(size_t)v * STARCAL_LM_NMAX + i];
            lm->acc_g[i] += c * lm->ch_gz[nd + v];
            const double *tv = &t[(size_t)v * STARCAL_LM_NMAX];
            for (uint32_t j = q; j < nm; ++j) {
                hrow[mc[j]] += c * tv[j];
            }
        }
    }
}

// Open a run for block b: copy its chain matrix with the fixed and non-finite columns
// zeroed (they never enter H or g), list its nonzero columns and clear the run's sums.
static void chain_open(starcal_lm_t *lm, const starcal_lm_block_t *b)
{
    const uint32_t n = lm->prob.n_params;
    lm->ch_open = 1;
    lm->ch_id = b->chain;
    lm->ch_nd = b->nd;
    lm->ch_nv = b->nv;
    for (uint32_t a = 0; a < b->nd; ++a) {
        lm->ch_col[a] = b->jd_col[a];
    }
    lm->ch_nm = 0;
    for (uint32_t k = 0; k < n; ++k) {
        int nz = 0;
        for (uint32_t v = 0; v < b->nv; ++v) {
            const double x = b->chain_m[(size_t)v * STARCAL_LM_NMAX + k];
            const double y = (lm->prob.param[k].fixed || !is_finite(x)) ? 0.0 : x;
            lm->ch_m[v * STARCAL_LM_NMAX + k] = y;
            nz |= (y != 0.0) ? 1 : 0;
        }
        if (nz) {
            lm->ch_mcol[lm->ch_nm++] = k;
        }
    }
    const uint32_t m = b->nd + b->nv;
    for (uint32_t i = 0; i < (m * (m + 1u)) / 2u; ++i) {
        lm->ch_u[i] = 0.0;
    }
    for (uint32_t i = 0; i < m; ++i) {
        lm->ch_gz[i] = 0.0;
    }
}

// 1 when factored block b continues the open run (same chain id, nd, nv and direct
// columns): its columns were checked when the run opened and M was read then.
static int chain_continues(const starcal_lm_t *lm, const starcal_lm_block_t *b)
{
    int same = (lm->ch_open && lm->ch_id == b->chain && lm->ch_nd == b->nd &&
                lm->ch_nv == b->nv) ? 1 : 0;
    for (uint32_t a = 0; same && a < b->nd; ++a) {
        same = (lm->ch_col[a] == b->jd_col[a]) ? 1 : 0;
    }
    return same;
}

// Fold a factored block with weight w into the open run (a new run unless `cont`, i.e.
// chain_continues() for it): U += w z zᵀ, gz += w z r over its rows (z = [jd, jv]), both
// rows in one sweep of the packed triangle.
static void chain_fold(starcal_lm_t *lm, const starcal_lm_block_t *b, double w, int cont)
{
    static const double k_zero[STARCAL_LM_FACT_DIRECT + STARCAL_LM_FACT_CHAIN] = {0.0};
    if (!cont) {
        chain_flush(lm);
        chain_open(lm, b);
    }
    const uint32_t nd = b->nd;
    const uint32_t nv = b->nv;
    const int two = (b->rows > 1u) ? 1 : 0;
    const double *d0 = b->jd[0];
    const double *d1 = two ? b->jd[1] : k_zero;
    const double *v0 = b->jv[0];
    const double *v1 = two ? b->jv[1] : k_zero;
    const double wr0 = w * b->r[0];
    const double wr1 = two ? w * b->r[1] : 0.0;
    double *u = lm->ch_u;
    double *gz = lm->ch_gz;
    if (lm->gonly) {
        for (uint32_t i = 0; i < nd; ++i) {
            gz[i] += d0[i] * wr0 + d1[i] * wr1;
        }
        for (uint32_t i = 0; i < nv; ++i) {
            gz[nd + i] += v0[i] * wr0 + v1[i] * wr1;
        }
        return;
    }
    for (uint32_t i = 0; i < nd; ++i) {
        const double a0 = w * d0[i];
        const double a1 = w * d1[i];
        gz[i] += d0[i] * wr0 + d1[i] * wr1;
        for (uint32_t k = i; k < nd; ++k) {
            *u++ += a0 * d0[k] + a1 * d1[k];
        }
        for (uint32_t k = 0; k < nv; ++k) {
            *u++ += a0 * v0[k] + a1 * v1[k];
        }
    }
    for (uint32_t i = 0; i < nv; ++i) {
        const double a0 = w * v0[i];
        const double a1 = w * v1[i];
        gz[nd + i] += v0[i] * wr0 + v1[i] * wr1;
        for (uint32_t k = i; k < nv; ++k) {
            *u++ += a0 * v0[k] + a1 * v1[k];
        }
    }
}

// Remove the block's curvature along its residual from the open run (see fold_block):
// U -= w zr zrᵀ, zr = (r_0 z_0 + r_1 z_1) / |r| over the packed triangle.
static void newton_downdate_factored(starcal_lm_t *lm, const starcal_lm_block_t *b, double w,
                                     double t2)
{
    const uint32_t nd = b->nd;
    const uint32_t nv = b->nv;
    double zr[STARCAL_LM_FACT_DIRECT + STARCAL_LM_FACT_CHAIN];
    const double it = 1.0 / sqrt(t2);
    for (uint32_t i = 0; i < nd + nv; ++i) {
        double v = 0.0;
        for (uint32_t r = 0; r < b->rows; ++r) {
            v += b->r[r] * ((i < nd) ? b->jd[r][i] : b->jv[r][i - nd]);
        }
        zr[i] = v * it;
    }
    double *u = lm->ch_u;
    for (uint32_t i = 0; i < nd + nv; ++i) {
        const double a = w * zr[i];
        for (uint32_t k = i; k < nd + nv; ++k) {
            *u++ -= a * zr[k];
        }
    }
}

// Shape checks of a factored block against the problem.
static int fact_ok(const starcal_lm_t *lm, const starcal_lm_block_t *b)
{
    if (b->rows > STARCAL_LM_FACT_ROWS || b->nd > STARCAL_LM_FACT_DIRECT ||
        b->nv > STARCAL_LM_FACT_CHAIN || (b->nv > 0 && b->chain_m == NULL)) {
        return 0;
    }
    for (uint32_t a = 0; a < b->nd; ++a) {
        if (b->jd_col[a] >= lm->prob.n_params) {
            return 0;
        }
    }
    return 1;
}

starcal_status_t starcal_lm_block_densify(starcal_lm_block_t *b, uint32_t n_params)
{
    if (b == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!b->factored) {
        return STARCAL_OK;
    }
    if (n_params < 1 || n_params > STARCAL_LM_NMAX || b->rows > STARCAL_LM_FACT_ROWS ||
        b->nd > STARCAL_LM_FACT_DIRECT || b->nv > STARCAL_LM_FACT_CHAIN) {
        return STARCAL_ERR_RANGE;
    }
    if (b->nv > 0 && b->chain_m == NULL) {
        return STARCAL_ERR_NULL;
    }
    for (uint32_t a = 0; a < b->nd; ++a) {
        if (b->jd_col[a] >= n_params) {
            return STARCAL_ERR_RANGE;
        }
    }
    for (uint32_t r = 0; r < b->rows; ++r) {
        for (uint32_t k = 0; k < n_params; ++k) {
            double x = 0.0;
            for (uint32_t v = 0; v < b->nv; ++v) {
                x += b->jv[r][v] * b->chain_m[(size_t)v * STARCAL_LM_NMAX + k];
            }
            b->j[r][k] = x;
        }
        for (uint32_t a = 0; a < b->nd; ++a) {
            b->j[r][b->jd_col[a]] += b->jd[r][a];
        }
    }
    b->factored = 0;
    return STARCAL_OK;
}

// Fold one evaluated block (weights applied) into the accumulators.
static void fold_block(starcal_lm_t *lm, const starcal_lm_block_t *b, int want_j)
{
    const uint32_t n = lm->prob.n_params;
    const uint32_t nl = lm->prob.n_local;
    const double t2 = block_sq(b);
    double w = 1.0;
    double rho = t2;
    robust(lm, t2, b->rows, &w, &rho);
    if (nl > 0 && (!lm->grp_open || lm->grp_id != b->group)) {
        grp_close(lm);
        grp_reset(lm, b->group);
    }
    double *h = (nl > 0) ? lm->grp_h : lm->acc_h;
    double *g = (nl > 0) ? lm->grp_g : lm->acc_g;
    // Huber beyond c: the Hessian of rho/2 is w (JᵀJ - (Jᵀr̂)(Jᵀr̂)ᵀ) (rho'' = -c/(2 t³),
    // Triggs et al. 2000 §4.3): no curvature along the block's own residual. Used for the
    // steps of a re-solve (faster than the IRLS matrix w JᵀJ, whose extra curvature slows
    // convergence to a linear rate ~ the share of down-weighted blocks); the covariance
    // and the final test use a renewing sweep with w JᵀJ (finish_pass).
    // Only for blocks of two or more rows: a one-row block would lose all its curvature
    // (measured: a robust re-solve of one-row blocks then stalls at the iteration bound).
    const int newton =
        (lm->sweep_newton && want_j && w < 1.0 && t2 > 0.0 && nl == 0 && b->rows >= 2u) ? 1 : 0;
    if (want_j && b->factored) {
        chain_fold(lm, b, w, lm->blk_cont);
        if (newton && !lm->gonly) {
            newton_downdate_factored(lm, b, w, t2);
        }
    } else if (want_j) {
        if (newton && !lm->gonly) {
            double jr[STARCAL_LM_NMAX];
            const double it = 1.0 / sqrt(t2);
            for (uint32_t i = 0; i < n; ++i) {
                double v = 0.0;
                for (uint32_t r = 0; r < b->rows; ++r) {
                    v += b->r[r] * b->j[r][i];
                }
                jr[i] = v * it;
            }
            for (uint32_t i = 0; i < n; ++i) {
                for (uint32_t k = i; k < n; ++k) {
                    h[(size_t)i * n + k] -= w * jr[i] * jr[k];
                }
            }
        }
        for (uint32_t r = 0; lm->gonly && r < b->rows; ++r) {
            for (uint32_t i = 0; i < n; ++i) {
                g[i] += b->j[r][i] * (w * b->r[r]);
            }
        }
        for (uint32_t r = 0; !lm->gonly && r < b->rows; ++r) {
            const double *jr = b->j[r];
            const double wr = w * b->r[r];
            // Upper triangle of H += w j jᵀ, g += w j r (rank-1 update per row).
            for (uint32_t i = 0; i < n; ++i) {
                const double wji = w * jr[i];
                double *hrow = &h[(size_t)i * n];
                g[i] += jr[i] * wr;
                for (uint32_t k = i; k < n; ++k) {
                    hrow[k] += wji * jr[k];
                }
            }
            if (nl > 0) {
                const double *jl = b->jl[r];
                for (uint32_t a = 0; a < nl; ++a) {
                    lm->grp_b[a] += jl[a] * wr;
                    for (uint32_t c = 0; c < nl; ++c) {
                        lm->grp_u[a * nl + c] += w * jl[a] * jl[c];
                    }
                    for (uint32_t i = 0; i < n; ++i) {
                        lm->grp_w[i * nl + a] += w * jr[i] * jl[a];
                    }
                }
            }
        }
    }
    if (nl > 0) {
        lm->grp_cost += 0.5 * rho;
        lm->grp_wr2 += w * t2;
        lm->grp_r2 += t2;
        lm->grp_rows += b->rows;
        ++lm->grp_blocks;
    } else {
        lm->acc_cost += 0.5 * rho;
        lm->acc_wr2 += w * t2;
        lm->acc_r2 += t2;
        lm->acc_rows += b->rows;
        ++lm->acc_blocks;
    }
}

// Mirror the upper triangle built by fold_block (the Schur terms are full already) and
// add the priors: residual (x_i - mu_i)/sigma_i (MAP).
static void acc_finish(starcal_lm_t *lm, const double *x)
{
    const uint32_t n = lm->prob.n_params;
    grp_close(lm);
    chain_flush(lm);
    if (lm->prob.n_local == 0) {
        for (uint32_t i = 0; i < n; ++i) {
            for (uint32_t k = i + 1; k < n; ++k) {
                lm->acc_h[k * n + i] = lm->acc_h[i * n + k];
            }
        }
    }
    for (uint32_t i = 0; i < n; ++i) {
        if (lm->prior_info[i] > 0.0) {
            const double d = x[i] - lm->prob.param[i].prior_mean;
            lm->acc_cost += 0.5 * d * d * lm->prior_info[i];
            lm->acc_g[i] += d * lm->prior_info[i];
            lm->acc_h[i * n + i] += lm->prior_info[i];
        }
    }
}

// Scaled gradient max-norm: max |g_i| / sqrt(D_ii) over free parameters.
static double grad_norm(const starcal_lm_t *lm)
{
    const uint32_t n = lm->prob.n_params;
    double m = 0.0;
    for (uint32_t i = 0; i < n; ++i) {
        if (lm->prob.param[i].fixed) {
            continue;
        }
        const double d = lm->hmat[i * n + i];
        const double v = (d > 0.0) ? fabs(lm->gvec[i]) / sqrt(d) : fabs(lm->gvec[i]);
        if (v > m) {
            m = v;
        }
    }
    return m;
}

// Solve (H + mu D) h = -g over the free parameters (MNT eq. 3.15 with D = diag(H)).
// Returns STARCAL_OK or STARCAL_ERR_MATH_NOT_POSDEF.
static starcal_status_t solve_step(starcal_lm_t *lm)
{
    const uint32_t n = lm->prob.n_params;
    uint32_t idx[STARCAL_LM_NMAX];
    const uint32_t nf = free_index(lm, idx);
    double dmax = 0.0;
    for (uint32_t a = 0; a < nf; ++a) {
        const double d = lm->hmat[idx[a] * n + idx[a]];
        if (d > dmax) {
            dmax = d;
        }
    }
    double *a_m = lm->work;
    double rhs[STARCAL_LM_NMAX];
    for (uint32_t a = 0; a < nf; ++a) {
        for (uint32_t b = 0; b < nf; ++b) {
            a_m[a * nf + b] = lm->hmat[idx[a] * n + idx[b]];
        }
        // Marquardt scaling with a floor so a column without information still damps.
        double d = lm->hmat[idx[a] * n + idx[a]];
        if (d < 1e-12 * dmax) {
            d = 1e-12 * dmax;
        }
        if (!(d > 0.0)) {
            d = 1.0;
        }
        a_m[a * nf + a] += lm->mu * d;
        rhs[a] = -lm->gvec[idx[a]];
    }
    const starcal_status_t st = starcal_mat_cholesky(nf, a_m);
    if (st != STARCAL_OK) {
        return STARCAL_ERR_MATH_NOT_POSDEF;
    }
    double hs[STARCAL_LM_NMAX];
    starcal_mat_chol_solve(nf, a_m, rhs, hs);
    for (uint32_t i = 0; i < n; ++i) {
        lm->hstep[i] = 0.0;
    }
    for (uint32_t a = 0; a < nf; ++a) {
        if (!is_finite(hs[a])) {
            return STARCAL_ERR_MATH_NOT_POSDEF;
        }
        lm->hstep[idx[a]] = hs[a];
    }
    return STARCAL_OK;
}

static double diag_or_one(const starcal_lm_t *lm, uint32_t i)
{
    const uint32_t n = lm->prob.n_params;
    const double d = lm->hmat[i * n + i];
    return (d > 0.0) ? d : 1.0;
}

static void finish_pass(starcal_lm_t *lm, starcal_lm_stop_t why);
static void start_scale(starcal_lm_t *lm);

// Squared Mahalanobis length hᵀ (H_data / σ̂² + H_prior) h of a step h (n_params entries,
// 0 on fixed parameters) in the metric of the covariance finalize reports, with H = hmat
// and σ̂² = sum w r² / (rows - n_free); -1 when σ̂² is not positive or the value not finite.
static double step_sigma2(const starcal_lm_t *lm, const double *h)
{
    const uint32_t n = lm->prob.n_params;
    uint32_t idx[STARCAL_LM_NMAX];
    const uint32_t nf = free_index(lm, idx);
    const double dof = (double)lm->rows - (double)nf - (double)lm->groups * lm->prob.n_local;
    const double s2 = (dof > 0.0) ? lm->wr2_at_x / dof : 0.0;
    if (!(s2 > 0.0) || !is_finite(s2)) {
        return -1.0;
    }
    double q = 0.0;
    for (uint32_t a = 0; a < nf; ++a) {
        double hh = 0.0;
        for (uint32_t b = 0; b < nf; ++b) {
            hh += lm->hmat[idx[a] * n + idx[b]] * h[idx[b]];
        }
        const double pi = lm->prior_info[idx[a]];
        // hᵀ H h split into the data part (scaled by 1/σ̂²) and the prior part.
        q += h[idx[a]] * ((hh - pi * h[idx[a]]) / s2 + pi * h[idx[a]]);
    }
    return is_finite(q) ? q : -1.0;
}

// 1 when the undamped Gauss–Newton step at x, H h = -g, is shorter than step_sigma_tol
// standard deviations: hᵀ (H_data / σ̂² + H_prior) h <= tol², with H_data = H - H_prior and
// σ̂² = sum w r² / (rows - n_free) as in finalize (Newton decrement, Boyd & Vandenberghe
// 2004 §9.5.1, in the covariance's metric). 0 when the test is off, σ̂² is not positive or
// H is not positive definite (the other tests then decide).
static int gn_step_negligible(starcal_lm_t *lm)
{
    // The coarse stage only provides the start (and the point of pass 1's scale) of the
    // full-data passes: LM_COARSE_TOL_FACTOR times looser.
    const double tol = lm->opt.step_sigma_tol * (lm->coarse_on ? LM_COARSE_TOL_FACTOR : 1.0);
    const uint32_t n = lm->prob.n_params;
    uint32_t idx[STARCAL_LM_NMAX];
    const uint32_t nf = free_index(lm, idx);
    const double dof = (double)lm->rows - (double)nf - (double)lm->groups * lm->prob.n_local;
    const double s2 = (dof > 0.0) ? lm->wr2_at_x / dof : 0.0;
    if (!(tol > 0.0) || !(s2 > 0.0) || !is_finite(s2)) {
        return 0;
    }
    double *a_m = lm->work;
    double rhs[STARCAL_LM_NMAX];
    for (uint32_t a = 0; a < nf; ++a) {
        for (uint32_t b = 0; b < nf; ++b) {
            a_m[a * nf + b] = lm->hmat[idx[a] * n + idx[b]];
        }
        rhs[a] = -lm->gvec[idx[a]];
    }
    if (starcal_mat_cholesky(nf, a_m) != STARCAL_OK) {
        return 0;
    }
    double h[STARCAL_LM_NMAX];
    starcal_mat_chol_solve(nf, a_m, rhs, h);
    double hf[STARCAL_LM_NMAX] = {0.0};
    for (uint32_t a = 0; a < nf; ++a) {
        hf[idx[a]] = h[a];
    }
    const double q = step_sigma2(lm, hf);
    return (q >= 0.0 && q <= tol * tol) ? 1 : 0;
}

// Compute the next trial step, raising mu while the damped matrix is not positive
// definite. Ends the pass on a tiny step or on divergence.
static void next_trial(starcal_lm_t *lm)
{
    const uint32_t n = lm->prob.n_params;
    for (uint32_t tries = 0; tries < 200; ++tries) {
        if (lm->iter_in_pass >= lm->opt.max_iterations ||
            (lm->coarse_on && lm->iter_in_pass >= LM_COARSE_MAX_ITER)) {
            finish_pass(lm, STARCAL_LM_STOP_MAX_ITER);
            return;
        }
        if (lm->mu > LM_MU_MAX || !is_finite(lm->mu)) {
            finish_pass(lm, STARCAL_LM_STOP_DIVERGED);
            return;
        }
        if (solve_step(lm) != STARCAL_OK) {
            lm->mu *= lm->nu;
            lm->nu *= 2.0;
            continue;
        }
        double hn = 0.0;
        double xn = 0.0;
        for (uint32_t i = 0; i < n; ++i) {
            const double d = sqrt(diag_or_one(lm, i));
            hn += (d * lm->hstep[i]) * (d * lm->hstep[i]);
            xn += (d * lm->x[i]) * (d * lm->x[i]);
        }
        hn = sqrt(hn);
        xn = sqrt(xn);
        if (hn <= lm->opt.step_tol * (xn + lm->opt.step_tol)) {
            finish_pass(lm, STARCAL_LM_STOP_STEP);
            return;
        }
        for (uint32_t i = 0; i < n; ++i) {
            lm->xt[i] = lm->x[i] + lm->hstep[i];
        }
        lm->trial_is_initial = 0;
        // Re-solves on all blocks (robust passes, the pass after a coarse stage) start
        // near the minimum, where H changes little between the steps: their trials
        // accumulate only F and g (quasi-Newton with the pass's H; the gain ratio still
        // guards each step), and a full sweep at the final x renews H before the pass
        // ends (finish_pass), so the covariance and the last step test use H at x.
        // A step that is not at least LM_REUSE_CONTRACTION times shorter than the previous
        // one while H is stale shows H changing faster than that: build it again.
        const int shrinking = (hn <= LM_REUSE_CONTRACTION * lm->last_hn) ? 1 : 0;
        const int contracting = (!lm->h_stale || shrinking) ? 1 : 0;
        // The coarse stage (from x0) also, once its steps shrink that fast: its last H is
        // not used after it (the full-data pass builds its own), so no renewing sweep.
        lm->gonly = (lm->opt.reuse_h && lm->prob.n_local == 0 &&
                     (((lm->pass > 0 || lm->after_coarse) && contracting) ||
                      (lm->coarse_on && shrinking))) ? 1u : 0u;
        lm->last_hn = hn;
        lm->phase = PH_EVAL;
        sweep_reset(lm);
        acc_reset(lm);
        return;
    }
    finish_pass(lm, STARCAL_LM_STOP_DIVERGED);
}

static void take_acc(starcal_lm_t *lm)
{
    const uint32_t n = lm->prob.n_params;
    memcpy(lm->x, lm->xt, sizeof(double) * n);
    if (!lm->gonly) {
        memcpy(lm->hmat, lm->acc_h, sizeof(double) * n * n);
    }
    lm->h_stale = lm->gonly;
    if (!lm->gonly) {
        lm->h_newton = lm->sweep_newton;
    }
    // The sweep's residual histogram is the one a scale sweep at the new x would build
    // (same blocks, same residuals; its range from the previous x, which after convergence
    // differs from x's by round-off): keep it for the next pass's scale.
    lm->xhist_valid = (lm->thist_max > 0.0 && lm->thist_full) ? 1u : 0u;
    if (lm->xhist_valid) {
        memcpy(lm->hist, lm->thist, sizeof lm->hist);
        lm->hist_max = lm->thist_max;
        lm->hist_count = lm->thist_count;
        lm->hist_t2r_max = lm->thist_t2r_max;
    }
    memcpy(lm->gvec, lm->acc_g, sizeof(double) * n);
    lm->cost = lm->acc_cost;
    lm->r2_at_x = lm->acc_r2;
    lm->wr2_at_x = lm->acc_wr2;
    lm->rows = lm->acc_rows;
    lm->blocks = lm->acc_blocks;
    lm->groups = lm->acc_groups;
    lm->singular = lm->acc_singular;
}

// Called when a full evaluation pass over the blocks has finished.
static void eval_done(starcal_lm_t *lm)
{
    const uint32_t n = lm->prob.n_params;
    acc_finish(lm, lm->xt);
    if (lm->confirm) {
        // Full sweep at x after gradient-only steps: fresh H (and the same F and g).
        lm->confirm = 0;
        if (!is_finite(lm->acc_cost) || lm->acc_rows == 0) {
            finish_pass(lm, STARCAL_LM_STOP_FAILED);
            return;
        }
        take_acc(lm);
        if (lm->confirm_why == STARCAL_LM_STOP_STEP && !gn_step_negligible(lm)) {
            next_trial(lm);
            return;
        }
        finish_pass(lm, lm->confirm_why);
        return;
    }
    if (lm->trial_is_initial) {
        if (!is_finite(lm->acc_cost) || lm->acc_rows == 0) {
            take_acc(lm);
            finish_pass(lm, STARCAL_LM_STOP_FAILED);
            return;
        }
        take_acc(lm);
        const int had_j = !lm->first_no_j;
        lm->first_no_j = 0;
        if (lm->pass == 0 && !lm->pass0_scaled && !lm->after_coarse) {
            lm->res.initial_cost = lm->cost;
            if (lm->opt.loss != STARCAL_LM_LOSS_NONE && lm->r2_at_x > 0.0) {
                // Robust scale at x0 before the first solve.
                lm->pass0_scaled = 1;
                start_scale(lm);
                return;
            }
        }
        if (!had_j) {
            // The first sweep built no normal equations (see first_no_j): build them.
            lm->phase = PH_EVAL;
            sweep_reset(lm);
            acc_reset(lm);
            return;
        }
        // MNT Alg. 3.16: mu0 = tau max(a_ii); with Marquardt scaling the factor is tau.
        // A robust re-solve (pass > 0) starts at the previous pass's minimum, where that
        // pass's final damping (when smaller) is the better start: from tau the damping
        // only falls by 1/3 per step and the ill-conditioned directions need ~8 steps to
        // open up again. This changes the path, not the minimum the pass converges to.
        lm->mu = lm->opt.initial_tau;
        if ((lm->pass > 0 || lm->after_coarse) && lm->mu_last > 0.0 && lm->mu_last < lm->mu) {
            lm->mu = lm->mu_last;
        }
        lm->nu = 2.0;
        lm->iter_in_pass = 0;
        if (grad_norm(lm) <= lm->opt.gradient_tol) {
            finish_pass(lm, STARCAL_LM_STOP_GRADIENT);
            return;
        }
        if (gn_step_negligible(lm)) {
            finish_pass(lm, STARCAL_LM_STOP_STEP);
            return;
        }
        next_trial(lm);
        return;
    }
    // Trial point evaluated: gain ratio (MNT eq. 2.18 / Alg. 3.16).
    ++lm->iter_in_pass;
    ++lm->res.iterations;
    double pred = 0.0;
    for (uint32_t i = 0; i < n; ++i) {
        const double d = diag_or_one(lm, i);
        pred += lm->hstep[i] * (lm->mu * d * lm->hstep[i] - lm->gvec[i]);
    }
    pred *= 0.5;
    const double fnew = lm->acc_cost;
    const double actual = lm->cost - fnew;
    if (is_finite(fnew) && lm->acc_rows > 0 && pred > 0.0 && actual > 0.0) {
        const double rho = actual / pred;
        const double fold = lm->cost;
        take_acc(lm);
        const double t = 2.0 * rho - 1.0;
        double f = 1.0 - t * t * t;
        if (f < 1.0 / 3.0) {
            f = 1.0 / 3.0;
        }
        lm->mu *= f;
        lm->nu = 2.0;
        if (actual <= lm->opt.cost_tol * fold) {
            finish_pass(lm, STARCAL_LM_STOP_COST);
            return;
        }
        if (grad_norm(lm) <= lm->opt.gradient_tol) {
            finish_pass(lm, STARCAL_LM_STOP_GRADIENT);
            return;
        }
        if (gn_step_negligible(lm)) {
            finish_pass(lm, STARCAL_LM_STOP_STEP);
            return;
        }
    } else {
        // A trial that does not decrease F: if the predicted decrease is itself at
        // rounding level of F, we are at the minimum. The change |F(x+h) - F(x)| is then
        // rounding noise of the sum over the blocks (measured up to 1.3e-13 F on 5,000
        // blocks), bounded here by LM_COST_NOISE F.
        if (is_finite(fnew) && fabs(actual) <= LM_COST_NOISE * lm->cost &&
            pred <= 1e-15 * lm->cost) {
            finish_pass(lm, STARCAL_LM_STOP_COST);
            return;
        }
        lm->mu *= lm->nu;
        lm->nu *= 2.0;
    }
    next_trial(lm);
}

static void finalize(starcal_lm_t *lm);
static void reject_done(starcal_lm_t *lm);
static void scale_done(starcal_lm_t *lm);

static void start_scale(starcal_lm_t *lm)
{
    lm->rms_component = sqrt(lm->r2_at_x / (double)(lm->rows > 0 ? lm->rows : 1));
    if (lm->xhist_valid) {
        // The last evaluation sweep at x (all blocks) built the histogram: no scale sweep.
        lm->xhist_valid = 0;
        scale_done(lm);
        return;
    }
    lm->hist_max = 10.0 * lm->rms_component;
    memset(lm->hist, 0, sizeof lm->hist);
    lm->hist_count = 0;
    lm->hist_t2r_max = 0.0;
    lm->phase = PH_SCALE;
    sweep_reset(lm);
}

// Start a pass at x: one sweep over the blocks evaluates F (and H, g) there as the pass's
// initial trial.
static void eval_at_x(starcal_lm_t *lm)
{
    lm->phase = PH_EVAL;
    lm->trial_is_initial = 1;
    sweep_reset(lm);
    memcpy(lm->xt, lm->x, sizeof(double) * lm->prob.n_params);
    acc_reset(lm);
}

static void finish_pass(starcal_lm_t *lm, starcal_lm_stop_t why)
{
    lm->gonly = 0;
    lm->sweep_newton = 0;
    if ((lm->h_stale || lm->h_newton) && why != STARCAL_LM_STOP_FAILED && !lm->coarse_on) {
        // H is from an earlier point: one full sweep at x first (see eval_done).
        lm->confirm = 1;
        lm->confirm_why = why;
        lm->phase = PH_EVAL;
        lm->trial_is_initial = 0;
        sweep_reset(lm);
        memcpy(lm->xt, lm->x, sizeof(double) * lm->prob.n_params);
        acc_reset(lm);
        return;
    }
    lm->res.stop = why;
    lm->mu_last = lm->mu;
    const int robust_on =
        (lm->opt.loss != STARCAL_LM_LOSS_NONE || lm->opt.reject_sigma > 0.0) ? 1 : 0;
    if (lm->coarse_on && why != STARCAL_LM_STOP_FAILED) {
        // End of the coarse stage (however it stopped: x is its best point): continue on
        // all blocks from x, with the robust passes (scale at x, rejection, re-solve) or,
        // for plain least squares, a re-solve of pass 0.
        lm->coarse_on = 0;
        lm->after_coarse = 1;
        lm->res.coarse_iterations = lm->res.iterations;
        if (robust_on) {
            ++lm->pass;
            start_scale(lm);
            return;
        }
        eval_at_x(lm);
        return;
    }
    lm->coarse_on = 0;
    if (why == STARCAL_LM_STOP_FAILED || why == STARCAL_LM_STOP_DIVERGED ||
        why == STARCAL_LM_STOP_MAX_ITER || !robust_on ||
        lm->pass >= lm->opt.max_passes || !(lm->r2_at_x > 0.0)) {
        finalize(lm);
        return;
    }
    ++lm->pass;
    start_scale(lm);
}

// Median of |r_i| from the histogram (linear within the bin) -> s = 1.4826 MAD.
static void scale_done(starcal_lm_t *lm)
{
    const uint32_t half = (lm->hist_count + 1u) / 2u;
    uint32_t cum = 0;
    double med = lm->hist_max;
    const double bw = lm->hist_max / (double)STARCAL_LM_HIST_BINS;
    for (uint32_t k = 0; k < STARCAL_LM_HIST_BINS; ++k) {
        if (cum + lm->hist[k] >= half && lm->hist[k] > 0) {
            const double frac = (double)(half - cum) / (double)lm->hist[k];
            med = bw * ((double)k + frac);
            break;
        }
        cum += lm->hist[k];
    }
    lm->scale = 1.4826 * med;
    lm->new_rejects = 0;
    sweep_reset(lm);
    const double lim = lm->opt.reject_sigma * lm->scale;
    if (lm->pass > 0 && lm->opt.reject_sigma > 0.0 && lm->scale > 0.0 &&
        !(lm->hist_t2r_max <= lim * lim)) {
        lm->phase = PH_REJECT;
    } else if (lm->pass > 0 && lm->opt.reject_sigma > 0.0 && lm->scale > 0.0) {
        // The scale sweep saw every block's |r_b|²/m_b at x: none is above the rejection
        // bound, so the rejection sweep (same x, same test) would reject nothing.
        reject_done(lm);
    } else {
        lm->phase = PH_EVAL;
        lm->trial_is_initial = 1;
        memcpy(lm->xt, lm->x, sizeof(double) * lm->prob.n_params);
        acc_reset(lm);
    }
}

static void reject_done(starcal_lm_t *lm)
{
    // Pass 0 ran with the scale measured at x0, which depends on the starting point; pass
    // 1 always re-solves with the scale at the solution so that the answer does not.
    if (lm->new_rejects == 0 && lm->pass >= 2) {
        // Nothing new since the last robust solve: x is that solve's answer.
        finalize(lm);
        return;
    }
    eval_at_x(lm);
}

// Covariance (H_data / sigma2 + H_prior)^-1, correlation and the condition number of
// the scaled normal matrix D^-1/2 H D^-1/2 over the free parameters.
static void finalize(starcal_lm_t *lm)
{
    starcal_lm_result_t *res = &lm->res;
    const uint32_t n = lm->prob.n_params;
    uint32_t idx[STARCAL_LM_NMAX];
    const uint32_t nf = free_index(lm, idx);
    memcpy(res->x, lm->x, sizeof(double) * n);
    res->final_cost = lm->cost;
    res->passes = lm->pass;
    res->scale = lm->scale;
    res->rows_used = lm->rows;
    res->blocks_used = lm->blocks;
    res->groups_singular = lm->singular;
    res->blocks_rejected = lm->n_rejected;
    res->gradient_max_norm = grad_norm(lm);
    const double dof = (double)lm->rows - (double)nf - (double)lm->groups * lm->prob.n_local;
    res->sigma2_hat = (dof > 0.0) ? lm->wr2_at_x / dof : 0.0;
    for (uint32_t i = 0; i < n; ++i) {
        for (uint32_t k = 0; k < n; ++k) {
            res->h[i][k] = lm->hmat[i * n + k];
            res->cov[i][k] = 0.0;
            res->corr[i][k] = 0.0;
        }
    }
    const double s2 = (res->sigma2_hat > 0.0) ? res->sigma2_hat : 1.0;
    double *a_m = lm->work;
    for (uint32_t a = 0; a < nf; ++a) {
        for (uint32_t b = 0; b < nf; ++b) {
            double v = lm->hmat[idx[a] * n + idx[b]];
            if (a == b) {
                v = (v - lm->prior_info[idx[a]]) / s2 + lm->prior_info[idx[a]];
            } else {
                v /= s2;
            }
            a_m[a * nf + b] = v;
        }
    }
    // Condition number of the scaled information matrix.
    double *sc = lm->work2;
    double dsq[STARCAL_LM_NMAX];
    for (uint32_t a = 0; a < nf; ++a) {
        const double d = a_m[a * nf + a];
        dsq[a] = (d > 0.0) ? sqrt(d) : 0.0;
    }
    int any_zero = 0;
    for (uint32_t a = 0; a < nf; ++a) {
        for (uint32_t b = 0; b < nf; ++b) {
            const double den = dsq[a] * dsq[b];
            sc[a * nf + b] = (den > 0.0) ? a_m[a * nf + b] / den : 0.0;
        }
        if (!(dsq[a] > 0.0)) {
            any_zero = 1;
        }
    }
    double *evecs = lm->evecs;
    res->condition_number = LM_SINGULAR_COND;
    res->weakest_param = (nf > 0u) ? idx[0] : 0u; // init rejects all-fixed problems
    // A Jacobi run that hits its sweep bound still returns its best estimate, which is
    // good enough for a condition number.
    const starcal_status_t est = starcal_mat_sym_eig(nf, sc, lm->evals, evecs);
    if (est == STARCAL_OK || est == STARCAL_ERR_MATH_NOT_CONVERGED) {
        const double lmin = lm->evals[0];
        const double lmax = lm->evals[nf - 1];
        if (!any_zero && lmin > 0.0 && is_finite(lmax)) {
            res->condition_number = lmax / lmin;
        }
        double best = -1.0;
        for (uint32_t a = 0; a < nf; ++a) {
            const double v = fabs(evecs[a * nf + 0]);
            if (v > best) {
                best = v;
                res->weakest_param = idx[a];
            }
        }
    }
    if (starcal_mat_cholesky(nf, a_m) == STARCAL_OK) {
        double *inv = lm->work2;
        starcal_mat_chol_inverse(nf, a_m, inv);
        for (uint32_t a = 0; a < nf; ++a) {
            for (uint32_t b = 0; b < nf; ++b) {
                res->cov[idx[a]][idx[b]] = inv[a * nf + b];
            }
        }
        for (uint32_t a = 0; a < nf; ++a) {
            for (uint32_t b = 0; b < nf; ++b) {
                const double den = sqrt(inv[a * nf + a] * inv[b * nf + b]);
                res->corr[idx[a]][idx[b]] = (den > 0.0) ? inv[a * nf + b] / den : 0.0;
            }
        }
    } else {
        res->condition_number = LM_SINGULAR_COND;
    }
    lm->phase = PH_DONE;
}

starcal_status_t starcal_lm_set_coarse(starcal_lm_t *lm, const starcal_lm_range_t *runs,
                                       uint32_t n)
{
    if (lm == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (lm->magic != LM_MAGIC) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (lm->started) {
        return STARCAL_ERR_STATE;
    }
    if (n > 0 && runs == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (n > lm->prob.n_blocks) {
        return STARCAL_ERR_RANGE;
    }
    uint32_t next = 0;
    for (uint32_t i = 0; i < n; ++i) {
        const starcal_lm_range_t *r = &runs[i];
        if (r->count < 1 || r->first < next || r->first >= lm->prob.n_blocks ||
            r->count > lm->prob.n_blocks - r->first) {
            return STARCAL_ERR_RANGE;
        }
        next = r->first + r->count;
    }
    // The coarse stage ends in a full-data re-solve: with a robust loss that is pass 1,
    // so it needs max_passes >= 1.
    const int robust_on =
        (lm->opt.loss != STARCAL_LM_LOSS_NONE || lm->opt.reject_sigma > 0.0) ? 1 : 0;
    if (robust_on && lm->opt.max_passes == 0) {
        n = 0;
    }
    lm->coarse = runs;
    lm->n_coarse = n;
    lm->coarse_on = (n > 0) ? 1u : 0u;
    sweep_reset(lm);
    return STARCAL_OK;
}

starcal_status_t starcal_lm_step(starcal_lm_t *lm, starcal_lm_eval_fn eval, void *user,
                                 uint32_t max_blocks)
{
    if (lm == NULL || eval == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (lm->magic != LM_MAGIC) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (max_blocks == 0) {
        return STARCAL_ERR_RANGE;
    }
    if (lm->phase == PH_DONE) {
        return STARCAL_ERR_STATE;
    }
    uint32_t budget = max_blocks;
    lm->started = 1;
    // Each loop turn either evaluates one block or completes a phase; phases complete at
    // most a bounded number of times per block budget (each needs a full sweep first).
    for (uint32_t guard = 0; guard < max_blocks + 8u; ++guard) {
        if (lm->phase == PH_DONE) {
            return STARCAL_OK;
        }
        if (sweep_end(lm)) {
            const uint32_t ph = lm->phase;
            sweep_reset(lm);
            if (ph == PH_EVAL) {
                eval_done(lm);
            } else if (ph == PH_SCALE) {
                scale_done(lm);
            } else {
                reject_done(lm);
            }
            continue;
        }
        if (budget == 0) {
            return STARCAL_IN_PROGRESS;
        }
        const uint32_t b = lm->next_block++;
        if (bit_get(lm->rejected, b)) {
            continue;
        }
        --budget;
        const int want_j = (lm->phase == PH_EVAL && !lm->first_no_j) ? 1 : 0;
        const double *xe = (lm->phase == PH_EVAL) ? lm->xt : lm->x;
        lm->blk.rows = 0;
        lm->blk.group = 0;
        lm->blk.factored = 0;
        lm->blk.sweep = lm->sweep_id;
        starcal_status_t st = eval(user, b, xe, want_j, &lm->blk);
        starcal_lm_block_t *blk = &lm->blk;
        lm->blk_cont = 0;
        if (st >= 0 && want_j && blk->factored && blk->rows > 0) {
            // A block that continues the open run needs only the row check (its columns
            // and nd, nv equal the run's, checked when it opened).
            lm->blk_cont = (lm->prob.n_local == 0 && chain_continues(lm, blk)) ? 1 : 0;
            if (lm->blk_cont ? (blk->rows > STARCAL_LM_FACT_ROWS) : !fact_ok(lm, blk)) {
                st = STARCAL_ERR_RANGE;
            } else if (lm->prob.n_local > 0) {
                st = starcal_lm_block_densify(blk, lm->prob.n_params);
            }
        }
        if (st < 0) {
            lm->res.stop = STARCAL_LM_STOP_FAILED;
            finalize(lm);
            return st;
        }
        if (blk->rows == 0 || blk->rows > STARCAL_LM_MAX_BLOCK_ROWS) {
            continue;
        }
        int ok = 1;
        for (uint32_t r = 0; r < blk->rows; ++r) {
            if (!is_finite(blk->r[r])) {
                ok = 0;
            }
        }
        if (!ok) {
            continue;
        }
        if (lm->phase == PH_EVAL) {
            // Zero the columns of fixed parameters so they never enter H or g (a factored
            // block's fixed columns are skipped when its run is added, and its entries
            // are checked one by one only when their sum is not finite).
            for (uint32_t r = 0; want_j && r < blk->rows; ++r) {
                if (blk->factored) {
                    double sum = 0.0;
                    for (uint32_t a = 0; a < blk->nd; ++a) {
                        sum += blk->jd[r][a];
                    }
                    for (uint32_t v = 0; v < blk->nv; ++v) {
                        sum += blk->jv[r][v];
                    }
                    for (uint32_t a = 0; !is_finite(sum) && a < blk->nd; ++a) {
                        blk->jd[r][a] = is_finite(blk->jd[r][a]) ? blk->jd[r][a] : 0.0;
                    }
                    for (uint32_t v = 0; !is_finite(sum) && v < blk->nv; ++v) {
                        blk->jv[r][v] = is_finite(blk->jv[r][v]) ? blk->jv[r][v] : 0.0;
                    }
                    continue;
                }
                for (uint32_t i = 0; i < lm->prob.n_params; ++i) {
                    if (lm->prob.param[i].fixed || !is_finite(blk->j[r][i])) {
                        blk->j[r][i] = 0.0;
                    }
                }
            }
            fold_block(lm, blk, want_j);
            if (lm->thist_max > 0.0) {
                const double t2r = hist_add(lm->thist, &lm->thist_count, lm->thist_max, blk);
                if (t2r > lm->thist_t2r_max) {
                    lm->thist_t2r_max = t2r;
                }
            }
        } else if (lm->phase == PH_SCALE) {
            const double t2r = hist_add(lm->hist, &lm->hist_count, lm->hist_max, blk);
            if (t2r > lm->hist_t2r_max) {
                lm->hist_t2r_max = t2r;
            }
        } else {
            const double t2 = block_sq(blk);
            const double lim = lm->opt.reject_sigma * lm->scale;
            if (t2 > lim * lim * (double)blk->rows) {
                bit_set(lm->rejected, b);
                ++lm->new_rejects;
                ++lm->n_rejected;
            }
        }
    }
    return (lm->phase == PH_DONE) ? STARCAL_OK : STARCAL_IN_PROGRESS;
}

starcal_status_t starcal_lm_solve(starcal_lm_t *lm, starcal_lm_eval_fn eval, void *user)
{
    // Bounded: each call processes up to 2^20 blocks; the number of sweeps is bounded by
    // (max_passes + 1) * (max_iterations + 3) and 200 damping retries per iteration.
    for (uint32_t k = 0; k < 100000000u; ++k) {
        const starcal_status_t st = starcal_lm_step(lm, eval, user, 1u << 20);
        if (st != STARCAL_IN_PROGRESS) {
            return st;
        }
    }
    return STARCAL_ERR_STATE;
}

const starcal_lm_result_t *starcal_lm_result(const starcal_lm_t *lm)
{
    if (lm == NULL || lm->magic != LM_MAGIC || lm->phase != PH_DONE) {
        return NULL;
    }
    return &lm->res;
}

int starcal_lm_block_rejected(const starcal_lm_t *lm, uint32_t b)
{
    if (lm == NULL || lm->magic != LM_MAGIC || b >= lm->prob.n_blocks) {
        return 0;
    }
    return bit_get(lm->rejected, b);
}
