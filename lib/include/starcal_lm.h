/**
 * @file starcal_lm.h
 * @brief Small-dimension Levenberg–Marquardt with streamed normal equations.
 *
 * Minimises F(x) = 1/2 sum_b rho_b(|r_b(x)|^2) + 1/2 sum_i ((x_i - mu_i)/sigma_i)^2 over at
 * most STARCAL_MAX_LM_PARAMS parameters. The residual blocks r_b (one star image, or one
 * frame's interstar angles) and their Jacobian rows are produced one block at a time by a
 * caller callback and folded into J^T W J and J^T W r at once, so memory does not depend
 * on the number of observations.
 *
 * Blocks may carry up to STARCAL_LM_MAX_LOCAL "local" parameters shared by a run of
 * consecutive blocks with the same group id (a frame's attitude). Their columns are
 * eliminated per group by a Schur complement (Triggs et al., "Bundle adjustment — a
 * modern synthesis", 2000, §6.1): H -= W U^-1 W^T, g -= W U^-1 b_l. The caller keeps the
 * local parameters at their optimum for the current x (variable projection, Golub &
 * Pereyra 1973), so the reduced system is the Gauss–Newton system of the reduced problem.
 *
 * The iteration is Madsen, Nielsen & Tingleff, "Methods for non-linear least squares
 * problems", 2nd ed. 2004, Algorithm 3.16 with Marquardt's scaling (eq. 3.15):
 * (H + mu D) h = -g, D = diag(H); gain ratio rho = (F(x) - F(x+h)) / (L(0) - L(h)),
 * accepted steps update mu *= max(1/3, 1 - (2 rho - 1)^3), rejected ones mu *= nu, nu *= 2.
 * A failed Cholesky raises mu the same way.
 *
 * Robust fitting runs in passes: pass 0 estimates the scale s = 1.4826 MAD of the
 * residual components at x0 (a histogram median) and solves with the Huber or Cauchy loss
 * of that scale (plain least squares with STARCAL_LM_LOSS_NONE); each later pass
 * re-estimates s at the current solution, rejects blocks with
 * |r_b|^2 > reject_sigma^2 s^2 m_b, and re-solves from the previous pass's solution with
 * that pass's final damping when it is below tau (a warm start: the path changes, not the
 * minimum). Passes stop when a pass rejects nothing new, or after a pass that ends without
 * converging. With a robust loss the first sweep at x0 evaluates residuals only (it
 * measures F(x0) and the scale's RMS; problems without local parameters).
 *
 * A rejected trial ends a pass as converged when its predicted decrease is below 1e-15 F
 * and its actual change within the rounding noise of F (1e-12 F). A pass also ends as
 * converged at x, without evaluating another trial, when the undamped Gauss–Newton step
 * there is shorter than `step_sigma_tol` standard deviations (Boyd & Vandenberghe,
 * "Convex optimization" 2004, §9.5.1: the Newton decrement gᵀH⁻¹g = hᵀHh as a stopping
 * rule, measured here in the metric of the covariance the solver reports).
 *
 * Re-solves on all blocks (robust passes >= 1, the pass after a coarse stage; no local
 * parameters) build H at their first point only: with Huber's Newton curvature for
 * down-weighted blocks of two or more rows, w (JᵀJ - (Jᵀr̂)(Jᵀr̂)ᵀ) (Triggs et al. 2000
 * §4.3), and their trials accumulate F and g only (options.reuse_h) while each step is at
 * least 10x shorter than the one before. Before such a pass ends, one full sweep at x
 * builds H = w JᵀJ there again, which the final step test, the next pass and the
 * covariance use. The residual histogram of a sweep that builds H gives the next pass's
 * scale without a separate sweep; a rejection sweep that the scale sweep shows would
 * reject nothing is skipped.
 *
 * Star images that share a rotation chain can be given in factored form
 * (starcal_lm_block_t): their normal-equation terms are accumulated in a small packed
 * matrix per run and expanded once per run.
 *
 * Work is bounded per call: starcal_lm_step() evaluates at most `max_blocks` blocks and
 * returns STARCAL_IN_PROGRESS until the solve has finished (then STARCAL_OK).
 * Shape of the result follows Ceres `tiny_solver.h`'s Summary. Re-entrant per context;
 * the context is large (see sizeof) and should live in static storage.
 */
#ifndef STARCAL_LM_H
#define STARCAL_LM_H

#include <stddef.h>
#include <stdint.h>

#include "starcal_config.h"
#include "starcal_status.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Maximum parameter count (== STARCAL_MAX_LM_PARAMS from starcal_config.h). */
#define STARCAL_LM_NMAX STARCAL_MAX_LM_PARAMS

/** Robust loss on a block's residual norm t = |r_b| with c = loss_k s sqrt(m_b). */
typedef enum starcal_lm_loss {
    STARCAL_LM_LOSS_NONE = 0,   /**< rho(t^2) = t^2 */
    STARCAL_LM_LOSS_HUBER = 1,  /**< t^2 for t <= c, 2 c t - c^2 beyond */
    STARCAL_LM_LOSS_CAUCHY = 2  /**< c^2 log(1 + t^2 / c^2) */
} starcal_lm_loss_t;

/** Why the iteration stopped (an outcome, not a failure status). */
typedef enum starcal_lm_stop {
    STARCAL_LM_STOP_NONE = 0,       /**< still running / never ran */
    STARCAL_LM_STOP_GRADIENT = 1,   /**< max |g_i| sqrt(D_ii)^-1 <= gradient_tol */
    STARCAL_LM_STOP_STEP = 2,       /**< |D^1/2 h| <= step_tol (|D^1/2 x| + step_tol), or the
                                         Gauss–Newton step at x is below step_sigma_tol
                                         standard deviations (see the options) */
    STARCAL_LM_STOP_COST = 3,       /**< relative cost decrease <= cost_tol */
    STARCAL_LM_STOP_MAX_ITER = 4,   /**< max_iterations reached */
    STARCAL_LM_STOP_DIVERGED = 5,   /**< damping exceeded 1e32 or the cost became non-finite */
    STARCAL_LM_STOP_FAILED = 6      /**< callback error or no usable block */
} starcal_lm_stop_t;

/** Options; starcal_lm_options_default() gives the documented defaults. */
typedef struct starcal_lm_options {
    uint32_t max_iterations;   /**< per pass, 1..10000; default 100 */
    double gradient_tol;       /**< scaled gradient bound; default 1e-12 */
    double step_tol;           /**< relative scaled step bound; default 1e-12 */
    double cost_tol;           /**< relative cost decrease bound; default 1e-14 */
    double initial_tau;        /**< mu0 = tau max(D); default 1e-4, in (0, 1e6] */
    starcal_lm_loss_t loss;    /**< default STARCAL_LM_LOSS_HUBER */
    double loss_k;             /**< c = loss_k s sqrt(m_b); default 2.0 (2 % of Gaussian 2-row blocks down-weighted) */
    double reject_sigma;       /**< reject |r_b| > reject_sigma s sqrt(m_b); 0 = off; default 5 */
    uint32_t max_passes;       /**< robust passes after pass 0, 0..20; default 4 */
    double step_sigma_tol;     /**< stop a pass at x when the undamped Gauss–Newton step h
                                    (H h = -g) has Mahalanobis length
                                    sqrt(hᵀ (H_data / σ̂² + H_prior) h) <= step_sigma_tol,
                                    i.e. x is that many standard deviations (the reported
                                    covariance's) from the minimum of the local model;
                                    σ̂² = sum w r² / (rows - n_free); not used while σ̂² = 0;
                                    default 1e-5, 0 = off, finite, >= 0 */
    uint32_t reuse_h;          /**< 1 (default): in a re-solve on all blocks (robust pass >= 1,
                                    or the pass after a coarse stage; no local parameters)
                                    the trials accumulate F and g only and keep the H of the
                                    pass's last full sweep while each step is at least 10x
                                    shorter (scaled) than the one before; a full sweep at x
                                    renews H before the pass ends; 0 = every sweep builds H */
} starcal_lm_options_t;

/** Parameter definition: initial value, fixed flag and optional Gaussian prior. */
typedef struct starcal_lm_param {
    double x0;          /**< initial value */
    double prior_mean;  /**< prior mean (used when prior_sigma > 0) */
    double prior_sigma; /**< prior 1 sigma in the parameter's unit; 0 = no prior */
    uint8_t fixed;      /**< 1: held at x0 */
} starcal_lm_param_t;

/** Rows of a block given in factored form. */
#define STARCAL_LM_FACT_ROWS 2
/** Direct columns of a factored block. */
#define STARCAL_LM_FACT_DIRECT 8
/** Rows of the chain matrix shared by a run of factored blocks. */
#define STARCAL_LM_FACT_CHAIN 3

/**
 * One residual block filled by the callback. Rows beyond `rows` are ignored.
 *
 * Dense form (`factored` 0, the default the solver sets before each call): the Jacobian
 * rows are `j`. Factored form (`factored` 1, only with `rows` <= STARCAL_LM_FACT_ROWS):
 * row r of the Jacobian is
 *   dr_r/dx = sum_a jd[r][a] e_{jd_col[a]} + sum_v jv[r][v] M[v][.],
 * where M (nv x n_params, row stride STARCAL_LM_NMAX, at `chain_m`) is shared by a run
 * of consecutive blocks with the same `chain` id, `nd` and `jd_col` (e.g. all star images
 * of a frame share the frame's rotation chain). The solver reads M when a run starts,
 * accumulates the small per-run sums w jdᵀjd, w jdᵀjv, w jvᵀjv, w jdᵀr, w jvᵀr and adds
 * Eᵀ(.)E, Eᵀ(.)M and Mᵀ(.)M to the normal equations once per run. With local parameters
 * (n_local > 0) a factored block is expanded to the dense form first.
 */
typedef struct starcal_lm_block {
    uint32_t rows;   /**< 0..STARCAL_LM_MAX_BLOCK_ROWS; 0 = block unusable (skipped) */
    uint32_t group;  /**< group id of the local parameters (consecutive blocks) */
    double r[STARCAL_LM_MAX_BLOCK_ROWS];                       /**< residuals (whitened) */
    double j[STARCAL_LM_MAX_BLOCK_ROWS][STARCAL_LM_NMAX];      /**< dr/dx (dense form) */
    double jl[STARCAL_LM_MAX_BLOCK_ROWS][STARCAL_LM_MAX_LOCAL]; /**< dr/d(local) */
    uint32_t factored; /**< 0: dense `j`; 1: factored form below */
    uint32_t nd;       /**< direct columns, 0..STARCAL_LM_FACT_DIRECT */
    uint32_t nv;       /**< chain rows, 0..STARCAL_LM_FACT_CHAIN */
    uint32_t chain;    /**< chain id (consecutive blocks with one id share M) */
    uint32_t jd_col[STARCAL_LM_FACT_DIRECT];                   /**< parameter index of each direct column */
    double jd[STARCAL_LM_FACT_ROWS][STARCAL_LM_FACT_DIRECT];   /**< direct part */
    double jv[STARCAL_LM_FACT_ROWS][STARCAL_LM_FACT_CHAIN];    /**< chain part (rows x nv) */
    const double *chain_m; /**< M, nv rows of stride STARCAL_LM_NMAX; read when a run starts */
    uint32_t sweep;    /**< input, set by the solver before each call: the same value in two
                            calls of one solve means the same `x` values (a cache key) */
} starcal_lm_block_t;

/**
 * @brief Residual callback: fill `out` for block `b` at parameters `x`.
 * Columns of fixed parameters may be left at any value. `want_jacobian` 0 means only
 * rows and r are needed. Return STARCAL_OK, or a negative status to abort the solve.
 */
typedef starcal_status_t (*starcal_lm_eval_fn)(void *user, uint32_t b, const double *x,
                                              int want_jacobian, starcal_lm_block_t *out);

/** A run of consecutive blocks [first, first + count). */
typedef struct starcal_lm_range {
    uint32_t first; /**< first block */
    uint32_t count; /**< blocks in the run, >= 1 */
} starcal_lm_range_t;

/** Problem: sizes and the parameter table. */
typedef struct starcal_lm_problem {
    uint32_t n_params;  /**< 1..STARCAL_LM_NMAX */
    uint32_t n_local;   /**< 0..STARCAL_LM_MAX_LOCAL local columns per group */
    uint32_t n_blocks;  /**< 1..STARCAL_MAX_LM_BLOCKS */
    starcal_lm_param_t param[STARCAL_LM_NMAX];
} starcal_lm_problem_t;

/** Result (Ceres tiny_solver Summary shape plus the statistics calibration needs). */
typedef struct starcal_lm_result_s {
    starcal_lm_stop_t stop;        /**< stop reason of the last pass */
    uint32_t iterations;           /**< accepted + rejected LM iterations, all passes */
    uint32_t coarse_iterations;    /**< of which in the coarse stage (on a block subset) */
    uint32_t passes;               /**< robust passes run after pass 0 */
    uint32_t n_params;             /**< as in the problem */
    uint32_t n_free;               /**< parameters not fixed */
    double x[STARCAL_LM_NMAX];     /**< solution */
    double initial_cost;           /**< F(x0) (over the coarse blocks with a coarse stage) */
    double final_cost;             /**< F(x) */
    double gradient_max_norm;      /**< max scaled |g_i| at x */
    double sigma2_hat;             /**< sum w r^2 / (rows - n_free - 3 groups used) */
    double scale;                  /**< robust scale s of the last pass (0 in pass 0 only) */
    uint32_t rows_used;            /**< residual rows in the final normal equations */
    uint32_t blocks_used;          /**< blocks in the final normal equations */
    uint32_t blocks_rejected;      /**< blocks rejected as gross outliers */
    uint32_t groups_singular;      /**< groups dropped: local block not positive definite */
    double cov[STARCAL_LM_NMAX][STARCAL_LM_NMAX]; /**< (H_data/sigma2_hat + H_prior)^-1; 0 for fixed */
    double corr[STARCAL_LM_NMAX][STARCAL_LM_NMAX]; /**< correlation; 0 rows for fixed */
    double condition_number;       /**< lambda_max/lambda_min of D^-1/2 H D^-1/2 (free part) */
    uint32_t weakest_param;        /**< parameter with the largest share of the weakest eigenvector */
    double h[STARCAL_LM_NMAX][STARCAL_LM_NMAX];   /**< final normal matrix H (free and fixed) */
} starcal_lm_result_t;

/** Fill `opt` with the documented defaults. */
void starcal_lm_options_default(starcal_lm_options_t *opt);

/** Solver context: caller-owned, opaque contents (large: keep it static). */
typedef struct starcal_lm {
    uint32_t magic;
    uint32_t phase;
    starcal_lm_options_t opt;
    starcal_lm_problem_t prob;
    uint32_t next_block;
    uint32_t pass;
    uint32_t iter_in_pass;
    double mu, nu;
    double mu_last;             /* damping at the end of the last finished pass */
    double x[STARCAL_LM_NMAX];
    double xt[STARCAL_LM_NMAX];
    double hstep[STARCAL_LM_NMAX];
    double cost;                /* F(x) */
    double cost_data;           /* data part of F(x), for sigma2 */
    double hmat[STARCAL_LM_NMAX * STARCAL_LM_NMAX];  /* normal matrix at x */
    double gvec[STARCAL_LM_NMAX];                    /* gradient at x */
    double acc_h[STARCAL_LM_NMAX * STARCAL_LM_NMAX]; /* accumulation in progress */
    double acc_g[STARCAL_LM_NMAX];
    double acc_cost;
    double acc_wr2;
    uint32_t acc_rows, acc_blocks, acc_groups, acc_singular;
    uint32_t rows, blocks, groups, singular;
    /* current Schur group */
    uint32_t grp_id;
    int grp_open;
    double grp_u[STARCAL_LM_MAX_LOCAL * STARCAL_LM_MAX_LOCAL];
    double grp_w[STARCAL_LM_NMAX * STARCAL_LM_MAX_LOCAL];
    double grp_b[STARCAL_LM_MAX_LOCAL];
    double grp_h[STARCAL_LM_NMAX * STARCAL_LM_NMAX];
    double grp_g[STARCAL_LM_NMAX];
    double grp_cost, grp_wr2, grp_r2;
    uint32_t grp_rows, grp_blocks;
    /* open run of factored blocks sharing one chain matrix */
    int ch_open;
    uint32_t ch_id, ch_nd, ch_nv;
    uint32_t ch_col[STARCAL_LM_FACT_DIRECT];
    double ch_m[STARCAL_LM_FACT_CHAIN * STARCAL_LM_NMAX];
    double ch_t[STARCAL_LM_FACT_CHAIN * STARCAL_LM_NMAX];
    double ch_u[(STARCAL_LM_FACT_DIRECT + STARCAL_LM_FACT_CHAIN) *
                (STARCAL_LM_FACT_DIRECT + STARCAL_LM_FACT_CHAIN + 1) / 2]; /* packed w z zᵀ */
    double ch_gz[STARCAL_LM_FACT_DIRECT + STARCAL_LM_FACT_CHAIN];         /* w z r */
    double ch_x[STARCAL_LM_NMAX];
    uint32_t ch_mcol[STARCAL_LM_NMAX]; /* nonzero columns of ch_m, ascending */
    uint32_t ch_nm;
    double acc_r2;
    double r2_at_x;
    double wr2_at_x;
    double work[STARCAL_LM_NMAX * STARCAL_LM_NMAX];
    double work2[STARCAL_LM_NMAX * STARCAL_LM_NMAX];
    double evals[STARCAL_LM_NMAX];
    double evecs[STARCAL_LM_NMAX * STARCAL_LM_NMAX];
    double prior_info[STARCAL_LM_NMAX];
    uint32_t trial_is_initial;
    uint32_t pass0_scaled;
    uint32_t first_no_j;        /* 1: the first sweep at x0 evaluates residuals only */
    const starcal_lm_range_t *coarse; /* coarse-stage runs (starcal_lm_set_coarse) */
    uint32_t n_coarse;
    uint32_t started;           /* 1 once a step has run */
    uint32_t coarse_on;         /* 1: sweeps run over the coarse runs only (coarse stage) */
    uint32_t after_coarse;      /* 1: the coarse stage has ended (damping warm start) */
    uint32_t coarse_run;        /* current run of the coarse runs in a coarse sweep */
    uint32_t gonly;             /* 1: the current EVAL sweep accumulates F and g only */
    uint32_t h_stale;           /* 1: hmat is from an earlier x than x */
    double last_hn;             /* scaled length of the previous trial step */
    uint32_t sweep_newton;      /* 1: this sweep builds H with Huber's Newton curvature */
    uint32_t h_newton;          /* 1: hmat was built so (a renewing sweep before a stop) */
    uint32_t confirm;           /* 1: the current EVAL sweep renews H at x before a stop */
    starcal_lm_stop_t confirm_why; /* the stop it is for */
    double scale;
    double rms_component;
    uint32_t hist[STARCAL_LM_HIST_BINS + 1];
    uint32_t hist_count;
    double hist_max;
    double hist_t2r_max;        /* largest |r_b|²/m_b of the scale sweep */
    uint32_t thist[STARCAL_LM_HIST_BINS + 1]; /* histogram of the evaluation sweep */
    uint32_t thist_count;
    double thist_max;           /* its range (0: none) */
    double thist_t2r_max;
    uint32_t thist_full;        /* 1: over all blocks (not the coarse stage) */
    uint32_t xhist_valid;       /* 1: hist holds the histogram at x (from the sweep of x) */
    uint32_t sweep_id;          /* counts the sweeps (starcal_lm_block_t.sweep) */
    int blk_cont;               /* 1: the evaluated block continues the open factored run */
    uint32_t new_rejects;
    uint32_t n_rejected;
    uint8_t rejected[(STARCAL_MAX_LM_BLOCKS + 7) / 8];
    starcal_lm_block_t blk;
    starcal_lm_result_t res;
} starcal_lm_t;

/**
 * @brief Validate options and problem, copy them, and reset the solver to x0.
 * @param lm context, non-NULL (left un-initialised on failure).
 * @param opt options, NULL = defaults.
 * @param prob problem, non-NULL: sizes in range, all x0/prior values finite,
 *        prior_sigma >= 0, at least one free parameter.
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_RANGE, STARCAL_ERR_NONFINITE,
 *         STARCAL_ERR_CONFIG (bad option), STARCAL_ERR_LM_NO_PARAMS.
 */
STARCAL_WUR starcal_status_t starcal_lm_init(starcal_lm_t *lm, const starcal_lm_options_t *opt,
                                            const starcal_lm_problem_t *prob);

/**
 * @brief Give the solve a coarse stage: pass 0 then runs only on the blocks of `runs`
 * (caller-owned; read during the solve, so it must stay valid like a block's chain_m),
 * from x0 to its own convergence, and the solve continues on all blocks from that point
 * (the robust passes' scale, rejection and re-solve, or for plain least squares a
 * re-solve) with the full convergence tests, so the answer is the minimum over all
 * blocks; only the far-from-minimum iterations cost less than a full sweep. The coarse
 * stage stops at 100 x step_sigma_tol (its answer is only a start) and, once its steps
 * shrink 10x per iteration, its trials are gradient-only (options.reuse_h). With a
 * robust loss the scale of pass 1 is then measured (on all blocks) at the coarse
 * solution. Call after starcal_lm_init and before the first starcal_lm_step.
 * @param lm initialised context, non-NULL.
 * @param runs n ascending, non-overlapping runs inside n_blocks, each count >= 1;
 *        non-NULL when n > 0.
 * @param n 0 (no coarse stage) .. n_blocks. Also 0 in effect with a robust loss and
 *        max_passes 0 (the stage needs a full-data pass after it).
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT, STARCAL_ERR_STATE (a step
 *         has run), STARCAL_ERR_RANGE (a run out of order, empty or outside the blocks;
 *         the context is then unchanged).
 */
STARCAL_WUR starcal_status_t starcal_lm_set_coarse(starcal_lm_t *lm, const starcal_lm_range_t *runs,
                                                  uint32_t n);

/**
 * @brief Advance the solve by at most `max_blocks` callback evaluations (plus O(n^3)
 * dense work between passes over the data).
 * @param eval callback, non-NULL; called only from inside this function.
 * @param user passed to eval unchanged.
 * @param max_blocks 1..UINT32_MAX.
 * @return STARCAL_IN_PROGRESS (call again), STARCAL_OK (finished: read the result; the
 *         stop reason may still say max_iterations/diverged/failed), STARCAL_ERR_NULL,
 *         STARCAL_ERR_RANGE (max_blocks 0), STARCAL_ERR_NOT_INIT, STARCAL_ERR_STATE
 *         (already finished), or the callback's negative status (solve then finished with
 *         stop = FAILED); a malformed factored block (rows, nd, nv or a direct column out
 *         of range, chain_m NULL) ends the solve the same way with STARCAL_ERR_RANGE.
 */
STARCAL_WUR starcal_status_t starcal_lm_step(starcal_lm_t *lm, starcal_lm_eval_fn eval,
                                            void *user, uint32_t max_blocks);

/**
 * @brief Run starcal_lm_step until finished (unbounded convenience for hosts/tests).
 * @return as starcal_lm_step, never STARCAL_IN_PROGRESS.
 */
STARCAL_WUR starcal_status_t starcal_lm_solve(starcal_lm_t *lm, starcal_lm_eval_fn eval,
                                             void *user);

/**
 * @brief The result of a finished solve.
 * @return pointer valid until the next init, or NULL if lm is NULL/not finished.
 */
const starcal_lm_result_t *starcal_lm_result(const starcal_lm_t *lm);

/**
 * @brief Expand a factored block (see starcal_lm_block_t) to the dense form in place:
 * j[r][.] = E jd[r] + jv[r] M over the first n_params columns; `factored` becomes 0.
 * A dense block is left unchanged.
 * @param b block, non-NULL.
 * @param n_params 1..STARCAL_LM_NMAX (columns to fill).
 * @return STARCAL_OK, STARCAL_ERR_NULL (b NULL, or chain_m NULL with nv > 0),
 *         STARCAL_ERR_RANGE (n_params, rows, nd, nv or a direct column out of range).
 */
STARCAL_WUR starcal_status_t starcal_lm_block_densify(starcal_lm_block_t *b, uint32_t n_params);

/** @return 1 if block b was rejected as a gross outlier in a finished/running solve. */
int starcal_lm_block_rejected(const starcal_lm_t *lm, uint32_t b);

#ifdef __cplusplus
}
#endif

#endif /* STARCAL_LM_H */
