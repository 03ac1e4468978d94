/**
 * @file acfn.c
 * @brief Gyro-noise-aware ACF solver: MAP LM with per-frame corrections eliminated by a
 * block-tridiagonal forward/backward sweep (equations in starcal_acfn.h).
 */
#include "starcal_acfn.h"

#include <math.h>
#include <string.h>

#include "starcal_math.h"

#define ACFN_MAGIC 0x4146434Eu
enum { PH_LIN = 1, PH_REC = 2, PH_BACK = 3, PH_TRIAL = 4, PH_FINAL = 5, PH_DONE = 6 };
#define ACFN_MU_MAX 1e32
#define ACFN_MU_MIN 1e-15
#define ACFN_SIGMA2_FLOOR 1e-12

void starcal_acfn_options_default(starcal_acfn_options_t *opt)
{
    if (opt == NULL) {
        return;
    }
    opt->max_iterations = 50;
    opt->step_sigma_tol = 1e-6;
    opt->initial_mu = 1e-8;
    opt->sigma2_fixed = 0.0;
}

starcal_status_t starcal_acfn_init(starcal_acfn_t *a, const starcal_acfn_options_t *opt,
                                   const starcal_lm_problem_t *prob, uint32_t n_frames)
{
    if (a == NULL || prob == NULL) {
        return STARCAL_ERR_NULL;
    }
    starcal_acfn_options_t o;
    starcal_acfn_options_default(&o);
    if (opt != NULL) {
        o = *opt;
    }
    if (o.max_iterations < 1 || o.max_iterations > 1000 || !(o.step_sigma_tol > 0.0) ||
        !(o.initial_mu >= 0.0) || !isfinite(o.initial_mu) || !isfinite(o.step_sigma_tol) ||
        !(o.sigma2_fixed >= 0.0) || !isfinite(o.sigma2_fixed)) {
        return STARCAL_ERR_CONFIG;
    }
    if (prob->n_params < 1 || prob->n_params > STARCAL_LM_NMAX || n_frames < 2 ||
        n_frames > STARCAL_MAX_CALIB_FRAMES) {
        return STARCAL_ERR_RANGE;
    }
    uint32_t nf = 0;
    uint8_t idx[STARCAL_LM_NMAX];
    for (uint32_t j = 0; j < prob->n_params; ++j) {
        const starcal_lm_param_t *p = &prob->param[j];
        if (!isfinite(p->x0) || !isfinite(p->prior_mean) || !isfinite(p->prior_sigma)) {
            return STARCAL_ERR_NONFINITE;
        }
        if (p->prior_sigma < 0.0) {
            return STARCAL_ERR_RANGE;
        }
        if (!p->fixed) {
            idx[nf++] = (uint8_t)j;
        }
    }
    if (nf == 0) {
        return STARCAL_ERR_LM_NO_PARAMS;
    }
    memset(a, 0, sizeof *a);
    a->opt = o;
    a->prob = *prob;
    a->n = prob->n_params;
    a->n_free = nf;
    memcpy(a->free_idx, idx, nf);
    a->n_frames = n_frames;
    for (uint32_t j = 0; j < a->n; ++j) {
        a->x[j] = prob->param[j].x0;
    }
    a->mu = o.initial_mu;
    a->wdata = 1.0;
    a->cost_cur = -1.0;
    a->phase = PH_LIN;
    a->magic = ACFN_MAGIC;
    return STARCAL_OK;
}

/* ---- helpers ------------------------------------------------------------------------ */

static void sym6_to_m3(const double p[6], double m[3][3])
{
    m[0][0] = p[0];
    m[1][1] = p[1];
    m[2][2] = p[2];
    m[0][1] = m[1][0] = p[3];
    m[0][2] = m[2][0] = p[4];
    m[1][2] = m[2][1] = p[5];
}

static void m3_to_sym6(double m[3][3], double p[6])
{
    p[0] = m[0][0];
    p[1] = m[1][1];
    p[2] = m[2][2];
    p[3] = 0.5 * (m[0][1] + m[1][0]);
    p[4] = 0.5 * (m[0][2] + m[2][0]);
    p[5] = 0.5 * (m[1][2] + m[2][1]);
}

// Dense prior part of F at x and its gradient/information (added to the free block).
static double prior_cost(const starcal_acfn_t *a, const double *x)
{
    double c = 0.0;
    for (uint32_t j = 0; j < a->n; ++j) {
        const starcal_lm_param_t *p = &a->prob.param[j];
        if (!p->fixed && p->prior_sigma > 0.0) {
            const double d = (x[j] - p->prior_mean) / p->prior_sigma;
            c += 0.5 * d * d;
        }
    }
    return c;
}

static void start_pass(starcal_acfn_t *a, uint32_t phase)
{
    a->phase = phase;
    a->cursor = (phase == PH_BACK) ? a->n_frames : 0u;
    a->obs_cursor = 0;
    a->data_acc = 0.0;
    a->incr_acc = 0.0;
    a->rows_acc = 0;
    a->links_acc = 0;
    a->blocks_acc = 0;
    a->prev_valid = 0;
    a->prev_exact = 0;
    a->singular = 0;
    if (phase == PH_LIN || phase == PH_FINAL) {
        const uint32_t nf = a->n_free;
        memset(a->hxx, 0, sizeof(double) * nf * nf);
        memset(a->gx, 0, sizeof(double) * nf);
        memset(a->smat, 0, sizeof(double) * nf * nf);
        memset(a->svec, 0, sizeof(double) * nf);
    }
}

// Current δ of frame k for the pass (trial: δ + Δδ).
static void delta_of(const starcal_acfn_t *a, uint32_t k, double d[3])
{
    for (int c = 0; c < 3; ++c) {
        d[c] = a->delta[k][c] + ((a->phase == PH_TRIAL) ? a->step[k][c] : 0.0);
    }
}

// Frame close: priors, elimination (LIN/FINAL), recovery (REC). Equations: header.
static starcal_status_t frame_close(starcal_acfn_t *a, uint32_t k, const starcal_acfn_frame_t *fr,
                                    starcal_acfn_frame_fn ff, void *user)
{
    starcal_acfn_frame_t nx;
    memset(&nx, 0, sizeof nx);
    if (k + 1u < a->n_frames) {
        const starcal_status_t st = ff(user, k + 1u, &nx);
        if (st < 0) {
            return st;
        }
    }
    const int lp = (k > 0 && fr->linked && fr->q > 0.0);
    const int ln = (k + 1u < a->n_frames && nx.linked && nx.q > 0.0);
    double dk[3];
    delta_of(a, k, dk);
    double dprev[3] = {0.0, 0.0, 0.0};
    double dnext[3] = {0.0, 0.0, 0.0};
    if (lp) {
        double dp[3];
        delta_of(a, k - 1u, dp);
        for (int c = 0; c < 3; ++c) {
            dprev[c] = dk[c] - dp[c];
            a->incr_acc += dprev[c] * dprev[c] / fr->q;
        }
        a->links_acc++;
    }
    if (a->phase == PH_TRIAL) {
        return STARCAL_OK;
    }
    if (ln) {
        double dn[3];
        delta_of(a, k + 1u, dn);
        for (int c = 0; c < 3; ++c) {
            dnext[c] = dn[c] - dk[c];
        }
    }
    const uint32_t nf = a->n_free;
    if (fr->anchor) {
        memset(a->pinv[k], 0, sizeof a->pinv[k]);
        if (a->phase == PH_REC) {
            memset(a->step[k], 0, sizeof a->step[k]);
        }
        a->prev_valid = 1;
        a->prev_exact = 1;
        return STARCAL_OK;
    }
    // Gradient of the δ_k terms: data + random-walk prior.
    double g[3];
    for (int c = 0; c < 3; ++c) {
        g[c] = a->gk[c] + (lp ? dprev[c] / fr->q : 0.0) - (ln ? dnext[c] / nx.q : 0.0);
    }
    // G_k = P_{k-1} / q_k (only when linked to a non-anchor predecessor).
    const int use_g = lp && a->prev_valid && !a->prev_exact;
    double gm[3][3];
    if (use_g) {
        sym6_to_m3(a->pinv[k - 1u], gm);
        for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 3; ++c) {
                gm[r][c] /= fr->q;
            }
        }
    }
    // Z_k = B_k + G_k Z_{k-1}, z_k = g_k + G_k z_{k-1}.
    double zm[3][STARCAL_LM_NMAX];
    double zv[3];
    for (int r = 0; r < 3; ++r) {
        zv[r] = g[r];
        for (uint32_t j = 0; j < nf; ++j) {
            zm[r][j] = a->bk[r][j];
        }
        if (use_g) {
            for (int c = 0; c < 3; ++c) {
                zv[r] += gm[r][c] * a->z_prev_v[c];
                for (uint32_t j = 0; j < nf; ++j) {
                    zm[r][j] += gm[r][c] * a->z_prev_m[c][j];
                }
            }
        }
    }
    double pm[3][3];
    if (a->phase == PH_REC) {
        sym6_to_m3(a->pinv[k], pm);
        double w[3];
        for (int r = 0; r < 3; ++r) {
            w[r] = -zv[r];
            for (uint32_t j = 0; j < nf; ++j) {
                w[r] -= zm[r][j] * a->dx[a->free_idx[j]];
            }
        }
        starcal_m3_mulv((const double(*)[3])pm, w, a->step[k]);
    } else {
        // E_k = H_kk + mu diag(T_kk) + predicted information; D_k = E_k + I/q_{k+1}.
        double e[3][3];
        for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 3; ++c) {
                e[r][c] = a->hkk[r][c];
            }
            const double tdiag = a->hkk[r][r] + (lp ? 1.0 / fr->q : 0.0) + (ln ? 1.0 / nx.q : 0.0);
            e[r][r] += a->mu * tdiag;
        }
        if (lp && a->prev_valid && a->prev_exact) {
            for (int r = 0; r < 3; ++r) {
                e[r][r] += 1.0 / fr->q;
            }
        } else if (use_g) {
            double ge[3][3];
            starcal_m3_mul((const double(*)[3])gm, (const double(*)[3])a->e_prev, ge);
            for (int r = 0; r < 3; ++r) {
                for (int c = 0; c < 3; ++c) {
                    e[r][c] += 0.5 * (ge[r][c] + ge[c][r]);
                }
            }
        }
        double d[9];
        for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 3; ++c) {
                d[r * 3 + c] = e[r][c] + ((r == c && ln) ? 1.0 / nx.q : 0.0);
            }
        }
        double pinv9[9];
        if (starcal_mat_cholesky(3, d) != STARCAL_OK) {
            a->singular = 1;
            memset(pinv9, 0, sizeof pinv9);
        } else {
            starcal_mat_chol_inverse(3, d, pinv9);
        }
        for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 3; ++c) {
                pm[r][c] = pinv9[r * 3 + c];
            }
        }
        m3_to_sym6(pm, a->pinv[k]);
        sym6_to_m3(a->pinv[k], pm);
        // S -= Z^T P Z, s -= Z^T P z.
        double pz[3][STARCAL_LM_NMAX];
        double pzv[3];
        for (int r = 0; r < 3; ++r) {
            pzv[r] = 0.0;
            for (uint32_t j = 0; j < nf; ++j) {
                pz[r][j] = 0.0;
            }
            for (int c = 0; c < 3; ++c) {
                pzv[r] += pm[r][c] * zv[c];
                for (uint32_t j = 0; j < nf; ++j) {
                    pz[r][j] += pm[r][c] * zm[c][j];
                }
            }
        }
        for (uint32_t i = 0; i < nf; ++i) {
            for (uint32_t j = 0; j < nf; ++j) {
                a->smat[i * nf + j] -= zm[0][i] * pz[0][j] + zm[1][i] * pz[1][j] + zm[2][i] * pz[2][j];
            }
            a->svec[i] -= zm[0][i] * pzv[0] + zm[1][i] * pzv[1] + zm[2][i] * pzv[2];
        }
        memcpy(a->e_prev, e, sizeof e);
    }
    for (int r = 0; r < 3; ++r) {
        a->z_prev_v[r] = zv[r];
        for (uint32_t j = 0; j < nf; ++j) {
            a->z_prev_m[r][j] = zm[r][j];
        }
    }
    a->prev_valid = 1;
    a->prev_exact = 0;
    return STARCAL_OK;
}

// One streaming pass (LIN, REC, TRIAL, FINAL) with a budget.
static starcal_status_t run_pass(starcal_acfn_t *a, starcal_acfn_frame_fn ff, starcal_acfn_eval_fn ev,
                                 void *user, uint32_t *budget)
{
    const uint32_t nf = a->n_free;
    const int want_j = (a->phase != PH_TRIAL);
    const int dense = (a->phase == PH_LIN || a->phase == PH_FINAL);
    const double *xu = (a->phase == PH_TRIAL) ? a->xt : a->x;
    const double w = (a->phase == PH_FINAL) ? a->wdata : 1.0;
    double r[2];
    double jx[2][STARCAL_LM_NMAX];
    double jd[2][3];
    while (a->cursor < a->n_frames) {
        if (*budget == 0) {
            return STARCAL_IN_PROGRESS;
        }
        const uint32_t k = a->cursor;
        starcal_acfn_frame_t fr;
        starcal_status_t st = ff(user, k, &fr);
        if (st < 0) {
            return st;
        }
        if (a->obs_cursor == 0) {
            memset(a->hkk, 0, sizeof a->hkk);
            memset(a->bk, 0, sizeof a->bk);
            memset(a->gk, 0, sizeof a->gk);
        }
        double dk[3];
        delta_of(a, k, dk);
        while (a->obs_cursor < fr.n_obs) {
            if (*budget == 0) {
                return STARCAL_IN_PROGRESS;
            }
            const uint32_t i = fr.first_obs + a->obs_cursor++;
            (*budget)--;
            st = ev(user, i, k, xu, dk, want_j, r, jx, jd);
            if (st < 0) {
                return st;
            }
            if (st > 0) {
                continue;
            }
            a->rows_acc += 2;
            a->blocks_acc++;
            a->data_acc += r[0] * r[0] + r[1] * r[1];
            if (!want_j) {
                continue;
            }
            for (int p = 0; p < 3; ++p) {
                for (int q = 0; q < 3; ++q) {
                    a->hkk[p][q] += w * (jd[0][p] * jd[0][q] + jd[1][p] * jd[1][q]);
                }
                a->gk[p] += w * (jd[0][p] * r[0] + jd[1][p] * r[1]);
                for (uint32_t j = 0; j < nf; ++j) {
                    const uint32_t cj = a->free_idx[j];
                    a->bk[p][j] += w * (jd[0][p] * jx[0][cj] + jd[1][p] * jx[1][cj]);
                }
            }
            if (dense) {
                for (uint32_t ii = 0; ii < nf; ++ii) {
                    const uint32_t ci = a->free_idx[ii];
                    for (uint32_t j = 0; j < nf; ++j) {
                        const uint32_t cj = a->free_idx[j];
                        a->hxx[ii * nf + j] += w * (jx[0][ci] * jx[0][cj] + jx[1][ci] * jx[1][cj]);
                    }
                    a->gx[ii] += w * (jx[0][ci] * r[0] + jx[1][ci] * r[1]);
                }
            }
        }
        if (fr.n_obs == 0) {
            (*budget)--;
        }
        st = frame_close(a, k, &fr, ff, user);
        if (st < 0) {
            return st;
        }
        a->cursor++;
        a->obs_cursor = 0;
    }
    return STARCAL_OK;
}

// Backward pass Δδ_k = y_k + G_{k+1} Δδ_{k+1}, G_{k+1} = P_k / q_{k+1}.
static starcal_status_t run_back(starcal_acfn_t *a, starcal_acfn_frame_fn ff, void *user, uint32_t *budget)
{
    while (a->cursor > 0) {
        if (*budget == 0) {
            return STARCAL_IN_PROGRESS;
        }
        (*budget)--;
        const uint32_t k = --a->cursor;
        if (k + 1u >= a->n_frames) {
            continue;
        }
        starcal_acfn_frame_t fr;
        starcal_acfn_frame_t nx;
        starcal_status_t st = ff(user, k, &fr);
        if (st < 0) {
            return st;
        }
        st = ff(user, k + 1u, &nx);
        if (st < 0) {
            return st;
        }
        if (fr.anchor || nx.anchor || !nx.linked || !(nx.q > 0.0)) {
            continue;
        }
        double pm[3][3];
        double t[3];
        sym6_to_m3(a->pinv[k], pm);
        starcal_m3_mulv((const double(*)[3])pm, a->step[k + 1u], t);
        for (int c = 0; c < 3; ++c) {
            a->step[k][c] += t[c] / nx.q;
        }
    }
    return STARCAL_OK;
}

// Dense part: S = H_xx + priors + mu diag + accumulated -Z^T P Z; solve for dx.
// Leaves the Cholesky factor of S in work. Returns 0 on success.
static int dense_solve(starcal_acfn_t *a, double mu)
{
    const uint32_t nf = a->n_free;
    for (uint32_t i = 0; i < nf; ++i) {
        const uint32_t ci = a->free_idx[i];
        const starcal_lm_param_t *p = &a->prob.param[ci];
        double hd = a->hxx[i * nf + i];
        double gp = a->gx[i];
        if (p->prior_sigma > 0.0) {
            const double pi = 1.0 / (p->prior_sigma * p->prior_sigma);
            hd += pi;
            gp += pi * (a->x[ci] - p->prior_mean);
        }
        for (uint32_t j = 0; j < nf; ++j) {
            a->work[i * nf + j] = a->hxx[i * nf + j] + a->smat[i * nf + j];
        }
        a->work[i * nf + i] += (hd - a->hxx[i * nf + i]) + mu * hd;
        a->work2[i] = gp + a->svec[i];
    }
    memcpy(a->smat, a->work, sizeof(double) * nf * nf); // keep S
    if (a->singular || starcal_mat_cholesky(nf, a->work) != STARCAL_OK) {
        return 1;
    }
    double sol[STARCAL_LM_NMAX];
    starcal_mat_chol_solve(nf, a->work, a->work2, sol);
    memset(a->dx, 0, sizeof a->dx);
    for (uint32_t i = 0; i < nf; ++i) {
        a->dx[a->free_idx[i]] = -sol[i];
    }
    return 0;
}

// Covariance, correlation, condition number into res from S (in smat, factor in work).
static void fill_result(starcal_acfn_t *a, starcal_lm_stop_t stop, int have_s)
{
    starcal_lm_result_t *r = &a->res;
    const uint32_t nf = a->n_free;
    memset(r, 0, sizeof *r);
    r->stop = stop;
    r->iterations = a->iter;
    r->n_params = a->n;
    r->n_free = nf;
    memcpy(r->x, a->x, sizeof r->x);
    r->final_cost = a->cost_cur;
    r->rows_used = a->stats.rows;
    r->blocks_used = a->blocks_acc;
    const double dof = (a->stats.rows > nf) ? (double)(a->stats.rows - nf) : 1.0;
    r->sigma2_hat = (a->opt.sigma2_fixed > 0.0) ? a->opt.sigma2_fixed : a->stats.residual_chi2 / dof;
    if (!have_s) {
        r->stop = STARCAL_LM_STOP_FAILED;
        return;
    }
    // The inverse goes to work2 and the scaled S to work (the factor is spent once the
    // inverse is formed): no NMAX² arrays on the stack (issue #10's 8 KiB bound).
    double *inv = a->work2;
    starcal_mat_chol_inverse(nf, a->work, inv);
    for (uint32_t i = 0; i < nf; ++i) {
        for (uint32_t j = 0; j < nf; ++j) {
            const uint32_t ci = a->free_idx[i];
            const uint32_t cj = a->free_idx[j];
            r->cov[ci][cj] = inv[i * nf + j];
            r->h[ci][cj] = a->smat[i * nf + j];
        }
    }
    for (uint32_t i = 0; i < nf; ++i) {
        for (uint32_t j = 0; j < nf; ++j) {
            const uint32_t ci = a->free_idx[i];
            const uint32_t cj = a->free_idx[j];
            const double den = sqrt(r->cov[ci][ci] * r->cov[cj][cj]);
            r->corr[ci][cj] = (den > 0.0) ? r->cov[ci][cj] / den : 0.0;
        }
    }
    // Condition number of D^-1/2 S D^-1/2 (as the LM reports it).
    for (uint32_t i = 0; i < nf; ++i) {
        for (uint32_t j = 0; j < nf; ++j) {
            const double den = sqrt(a->smat[i * nf + i] * a->smat[j * nf + j]);
            a->work[i * nf + j] = (den > 0.0) ? a->smat[i * nf + j] / den : 0.0;
        }
    }
    double *evecs = a->work2;
    const starcal_status_t est = starcal_mat_sym_eig(nf, a->work, a->evals, evecs);
    r->condition_number = (est == STARCAL_OK && a->evals[0] > 0.0) ? a->evals[nf - 1] / a->evals[0] : 1e300;
    uint32_t wi = 0;
    double wmax = -1.0;
    for (uint32_t i = 0; i < nf; ++i) {
        const double v = fabs(evecs[i * nf + 0]);
        if (v > wmax) {
            wmax = v;
            wi = i;
        }
    }
    r->weakest_param = a->free_idx[wi];
}

static void record_stats(starcal_acfn_t *a)
{
    a->stats.residual_chi2 = a->data_acc;
    a->stats.increment_chi2 = a->incr_acc;
    a->stats.rows = a->rows_acc;
    a->stats.links = a->links_acc;
    const double dof = (a->rows_acc > a->n_free) ? (double)(a->rows_acc - a->n_free) : 1.0;
    a->stats.residual_chi2_dof = a->data_acc / dof;
    a->stats.increment_chi2_dof = (a->links_acc > 0) ? a->incr_acc / (3.0 * (double)a->links_acc) : 0.0;
}

static int step_small(const starcal_acfn_t *a)
{
    // |Δx_j| against the marginal σ_j of the (damped) S whose factor is in work.
    const uint32_t nf = a->n_free;
    double e[STARCAL_LM_NMAX];
    double col[STARCAL_LM_NMAX];
    for (uint32_t i = 0; i < nf; ++i) {
        memset(e, 0, sizeof(double) * nf);
        e[i] = 1.0;
        starcal_mat_chol_solve(nf, a->work, e, col);
        const double sig = sqrt(fmax(col[i], 0.0));
        if (!(fabs(a->dx[a->free_idx[i]]) <= a->opt.step_sigma_tol * sig)) {
            return 0;
        }
    }
    return 1;
}

static void begin_final(starcal_acfn_t *a, starcal_lm_stop_t stop)
{
    a->res.stop = stop;
    const double dof = (a->stats.rows > a->n_free) ? (double)(a->stats.rows - a->n_free) : 1.0;
    const double s2 = (a->opt.sigma2_fixed > 0.0) ? a->opt.sigma2_fixed : a->stats.residual_chi2 / dof;
    a->wdata = 1.0 / fmax(s2, ACFN_SIGMA2_FLOOR);
    start_pass(a, PH_FINAL);
}

starcal_status_t starcal_acfn_step(starcal_acfn_t *a, starcal_acfn_frame_fn ff, starcal_acfn_eval_fn ev,
                                   void *user, uint32_t budget)
{
    if (a == NULL || ff == NULL || ev == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (a->magic != ACFN_MAGIC) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (budget == 0) {
        return STARCAL_ERR_RANGE;
    }
    if (a->phase == PH_DONE) {
        return STARCAL_ERR_STATE;
    }
    if (a->cursor == 0 && a->obs_cursor == 0 && a->phase == PH_LIN && a->cost_cur < 0.0) {
        start_pass(a, PH_LIN);
    }
    for (uint32_t guard = 0; guard < 4u * 1000u + 8u; ++guard) {
        starcal_status_t st;
        if (a->phase == PH_BACK) {
            st = run_back(a, ff, user, &budget);
        } else {
            st = run_pass(a, ff, ev, user, &budget);
        }
        if (st == STARCAL_IN_PROGRESS) {
            return st;
        }
        if (st < 0) {
            fill_result(a, STARCAL_LM_STOP_FAILED, 0);
            a->phase = PH_DONE;
            return st;
        }
        switch (a->phase) {
        case PH_LIN:
            if (a->cost_cur < 0.0) {
                record_stats(a);
                a->cost_cur = 0.5 * (a->data_acc + a->incr_acc) + prior_cost(a, a->x);
                a->res.initial_cost = a->cost_cur;
            }
            if (dense_solve(a, a->mu) != 0) {
                a->mu = fmax(a->mu * 4.0, 1e-8);
                if (a->mu > ACFN_MU_MAX) {
                    begin_final(a, STARCAL_LM_STOP_DIVERGED);
                } else {
                    start_pass(a, PH_LIN);
                }
                break;
            }
            start_pass(a, PH_REC);
            break;
        case PH_REC:
            start_pass(a, PH_BACK);
            break;
        case PH_BACK:
            for (uint32_t j = 0; j < a->n; ++j) {
                a->xt[j] = a->x[j] + a->dx[j];
            }
            start_pass(a, PH_TRIAL);
            break;
        case PH_TRIAL: {
            const double ct = 0.5 * (a->data_acc + a->incr_acc) + prior_cost(a, a->xt);
            const int small = step_small(a);
            a->iter++;
            if (isfinite(ct) && ct < a->cost_cur) {
                memcpy(a->x, a->xt, sizeof a->x);
                for (uint32_t k = 0; k < a->n_frames; ++k) {
                    for (int c = 0; c < 3; ++c) {
                        a->delta[k][c] += a->step[k][c];
                    }
                }
                a->cost_cur = ct;
                record_stats(a);
                a->mu = fmax(a->mu / 3.0, ACFN_MU_MIN);
                a->rejects = 0;
            } else {
                a->mu = fmax(a->mu * 4.0, 1e-8);
                a->rejects++;
            }
            if (small) {
                begin_final(a, STARCAL_LM_STOP_STEP);
            } else if (a->mu > ACFN_MU_MAX || !isfinite(ct)) {
                begin_final(a, STARCAL_LM_STOP_DIVERGED);
            } else if (a->iter >= a->opt.max_iterations) {
                begin_final(a, STARCAL_LM_STOP_MAX_ITER);
            } else {
                start_pass(a, PH_LIN);
            }
            break;
        }
        case PH_FINAL: {
            const starcal_lm_stop_t stop = a->res.stop;
            const int ok = (dense_solve(a, 0.0) == 0);
            fill_result(a, stop, ok);
            a->phase = PH_DONE;
            return STARCAL_OK;
        }
        default:
            return STARCAL_ERR_STATE;
        }
    }
    return STARCAL_IN_PROGRESS;
}

const starcal_lm_result_t *starcal_acfn_result(const starcal_acfn_t *a)
{
    if (a == NULL || a->magic != ACFN_MAGIC || a->phase != PH_DONE) {
        return NULL;
    }
    return &a->res;
}

const starcal_acfn_stats_t *starcal_acfn_stats(const starcal_acfn_t *a)
{
    if (a == NULL || a->magic != ACFN_MAGIC || a->phase != PH_DONE) {
        return NULL;
    }
    return &a->stats;
}

const double *starcal_acfn_delta(const starcal_acfn_t *a, uint32_t k)
{
    if (a == NULL || a->magic != ACFN_MAGIC || k >= a->n_frames) {
        return NULL;
    }
    return a->delta[k];
}

starcal_status_t starcal_acfn_debug_step(starcal_acfn_t *a, starcal_acfn_frame_fn ff,
                                         starcal_acfn_eval_fn ev, void *user, double *dx,
                                         double *ddelta, double *s)
{
    if (a == NULL || ff == NULL || ev == NULL || dx == NULL || ddelta == NULL || s == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (a->magic != ACFN_MAGIC || a->phase == PH_DONE) {
        return STARCAL_ERR_NOT_INIT;
    }
    const double mu = a->mu;
    a->mu = 0.0;
    uint32_t budget = UINT32_MAX;
    start_pass(a, PH_LIN);
    starcal_status_t st = run_pass(a, ff, ev, user, &budget);
    if (st == STARCAL_OK && dense_solve(a, 0.0) != 0) {
        st = STARCAL_ERR_MATH_NOT_POSDEF;
    }
    if (st == STARCAL_OK) {
        const uint32_t nf = a->n_free;
        memset(s, 0, sizeof(double) * a->n * a->n);
        for (uint32_t i = 0; i < nf; ++i) {
            for (uint32_t j = 0; j < nf; ++j) {
                s[a->free_idx[i] * a->n + a->free_idx[j]] = a->smat[i * nf + j];
            }
        }
        start_pass(a, PH_REC);
        budget = UINT32_MAX;
        st = run_pass(a, ff, ev, user, &budget);
    }
    if (st == STARCAL_OK) {
        start_pass(a, PH_BACK);
        budget = UINT32_MAX;
        st = run_back(a, ff, user, &budget);
    }
    if (st == STARCAL_OK) {
        memcpy(dx, a->dx, sizeof(double) * a->n);
        for (uint32_t k = 0; k < a->n_frames; ++k) {
            memcpy(&ddelta[3u * (size_t)k], a->step[k], sizeof a->step[k]);
        }
    }
    a->mu = mu;
    a->cost_cur = -1.0;
    start_pass(a, PH_LIN);
    return st;
}
