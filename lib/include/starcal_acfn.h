/**
 * @file starcal_acfn.h
 * @brief Gyro-noise-aware ACF solver (issue #11): MAP Levenberg–Marquardt over a small
 * dense parameter vector x and one 3-vector correction δ_k per frame, tied together by
 * the gyro's angle-random-walk prior, with the corrections eliminated in linear time.
 *
 * ## Problem
 * Minimise F(x, δ) = ½ Σ_i |r_i(x, δ_k(i))|² + ½ Σ_k |δ_k − δ_{k−1}|² / q_k
 *                  + ½ Σ_j ((x_j − μ_j)/σ_j)²
 * where r_i is the whitened residual of star image i (2 rows) of frame k(i), q_k =
 * ARW² Δt_k the random-walk variance per axis over the interval (k−1, k) (only between
 * linked frames), and the last sum the dense priors of the starcal_lm_problem_t. An
 * anchor frame has δ ≡ 0 (its attitude is carried by the dense reference attitude).
 * The calibration engine uses δ_k as the error of the gyro relative attitude in the
 * segment's reference gyro frame G_r, so the increments are exactly the integrated gyro
 * noise (isotropic: ARW² Δt I in any frame).
 *
 * ## Linear-time elimination (per LM iteration)
 * With H_kk = Σ J_δᵀJ_δ, B_k = Σ J_δᵀJ_x, g_k the δ-gradient (data + prior) of frame k,
 * the δ block of the normal matrix is block tridiagonal: T_kk = H_kk + (1/q_k + 1/q_{k+1})I,
 * T_{k,k−1} = −I/q_k. Forward block elimination (Gaussian elimination of a block
 * tridiagonal matrix, e.g. Golub & Van Loan, Matrix Computations, 4th ed., §4.5.1) in
 * the information-filter form that avoids the cancellation of the 1/q terms:
 *   E_k = H_kk + μ diag(T_kk) + G_k E_{k−1},   G_k = D_{k−1}⁻¹ / q_k = (I + q_k E_{k−1})⁻¹,
 *   D_k = E_k + I/q_{k+1},   P_k = D_k⁻¹,
 *   Z_k = B_k + G_k Z_{k−1},  z_k = g_k + G_k z_{k−1},
 *   S = H_xx + μ diag(H_xx) − Σ Z_kᵀ P_k Z_k,   s = g_x − Σ Z_kᵀ P_k z_k,   S Δx = −s,
 * then a second forward pass re-streams the frames to rebuild Z_k, z_k and stores
 * y_k = P_k(−z_k − Z_k Δx), and a backward pass Δδ_k = y_k + G_{k+1} Δδ_{k+1}.
 * (G_k E_{k−1} = (E_{k−1}⁻¹ + q_k I)⁻¹ is the Kalman-predicted information.)
 *
 * ## Memory
 * Per frame: δ_k (3 doubles), P_k (6), y_k / Δδ_k (3) = 96 bytes
 * (STARCAL_ACFN_BYTES_PER_FRAME), in the context for STARCAL_MAX_CALIB_FRAMES frames.
 * Fixed workspace besides: the rolling E, Z, z, the frame accumulators H_kk, B_k, g_k,
 * and S, s, H_xx: sizeof(starcal_acfn_t) − STARCAL_MAX_CALIB_FRAMES ·
 * STARCAL_ACFN_BYTES_PER_FRAME = 36,032 B on the host at 24 parameters (four 24×24 dense
 * matrices 18 KB, the result in the LM result shape 14 KB, the copied problem 0.8 KB;
 * the rolling elimination state is < 1.5 KB). `bench_acfn mem` prints the values.
 *
 * ## Iteration
 * Levenberg–Marquardt with Marquardt scaling on both blocks, Madsen, Nielsen & Tingleff
 * (2004) §3.2; a step is accepted when F decreases (μ /= 3), otherwise μ *= 4. Stop when
 * the Gauss–Newton step of every free x is below step_sigma_tol of its marginal σ
 * (converged), on max_iterations, or when μ exceeds 1e32 (diverged). Each pass over the
 * data costs one callback per star image; starcal_acfn_step() does at most a
 * caller-given number of them (the backward pass counts one unit per frame).
 *
 * ## Covariance and consistency
 * After convergence one more pass at μ = 0 with the data weighted by 1/σ̂²
 * (σ̂² = residual χ²/dof, dof = rows − free x) gives S; cov(x) = S⁻¹ is the marginal
 * covariance with the δ_k integrated out, so it includes the gyro noise by construction.
 * residual_chi2_dof = Σ|r|²/(rows − n_free) and increment_chi2_dof =
 * Σ|δ_k − δ_{k−1}|²/q_k / (3 · links) tell whether the stated noise matches the data.
 */
#ifndef STARCAL_ACFN_H
#define STARCAL_ACFN_H

#include <stddef.h>
#include <stdint.h>

#include "starcal_config.h"
#include "starcal_lm.h"
#include "starcal_status.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Bytes of per-frame state (δ, P = D⁻¹, y/Δδ). */
#define STARCAL_ACFN_BYTES_PER_FRAME (12u * sizeof(double))

/** Frame description returned by the frame callback. */
typedef struct starcal_acfn_frame {
    uint32_t first_obs; /**< index of its first star image (observations contiguous per frame) */
    uint32_t n_obs;     /**< number of star images */
    uint8_t anchor;     /**< 1: δ_k ≡ 0 */
    uint8_t linked;     /**< 1: random-walk link to frame k−1 (k > 0) */
    double q;           /**< link variance per axis [rad²] (ARW² Δt), > 0 when linked */
} starcal_acfn_frame_t;

/** Frame callback: describe frame k (0..n_frames−1). Return STARCAL_OK or a negative status. */
typedef starcal_status_t (*starcal_acfn_frame_fn)(void *user, uint32_t k, starcal_acfn_frame_t *out);

/**
 * Residual callback for star image i of frame k at dense x and correction δ = delta:
 * whitened r[2]; when want_j, jx[2][n] = ∂r/∂x and jd[2][3] = ∂r/∂δ. Return STARCAL_OK,
 * a positive value for "block unusable / rejected" (skipped), or a negative status.
 */
typedef starcal_status_t (*starcal_acfn_eval_fn)(void *user, uint32_t i, uint32_t k,
                                                const double *x, const double delta[3],
                                                int want_j, double r[2],
                                                double jx[2][STARCAL_LM_NMAX], double jd[2][3]);

/** Options. */
typedef struct starcal_acfn_options {
    uint32_t max_iterations; /**< 1..1000; default 50 */
    double step_sigma_tol;   /**< converged when every |Δx_j| < tol · σ_j; default 1e-6 */
    double initial_mu;       /**< initial damping, >= 0; default 1e-8 */
    double sigma2_fixed;     /**< > 0: use this σ̂² for the covariance (1: the Cramér–Rao
                                  bound at the stated noise); 0 = residual estimate (default) */
} starcal_acfn_options_t;

/** Result extras beyond the starcal_lm_result_t shape. */
typedef struct starcal_acfn_stats {
    double residual_chi2;       /**< Σ |r|² at the solution (whitened by the stated σ_c) */
    double increment_chi2;      /**< Σ |δ_k − δ_{k−1}|² / q_k */
    uint32_t rows;              /**< residual rows used */
    uint32_t links;             /**< random-walk links */
    double residual_chi2_dof;   /**< residual_chi2 / (rows − n_free) */
    double increment_chi2_dof;  /**< increment_chi2 / (3 links) (0 without links) */
} starcal_acfn_stats_t;

/** Context (caller-owned, large: keep it static). Fields are private. */
typedef struct starcal_acfn {
    uint32_t magic, phase;
    starcal_acfn_options_t opt;
    starcal_lm_problem_t prob;
    uint32_t n_frames, n, n_free;
    uint8_t free_idx[STARCAL_LM_NMAX];
    uint32_t cursor, obs_cursor, iter, rejects;
    double mu, wdata;
    double x[STARCAL_LM_NMAX], xt[STARCAL_LM_NMAX], dx[STARCAL_LM_NMAX];
    double cost_cur, cost_acc, data_acc, incr_acc;
    uint32_t rows_acc, links_acc, blocks_acc;
    int singular;
    /* frame accumulators */
    double hkk[3][3], bk[3][STARCAL_LM_NMAX], gk[3];
    /* rolling elimination state */
    int prev_valid, prev_exact;
    double e_prev[3][3], z_prev_m[3][STARCAL_LM_NMAX], z_prev_v[3];
    double hxx[STARCAL_LM_NMAX * STARCAL_LM_NMAX], gx[STARCAL_LM_NMAX];
    double smat[STARCAL_LM_NMAX * STARCAL_LM_NMAX], svec[STARCAL_LM_NMAX];
    double work[STARCAL_LM_NMAX * STARCAL_LM_NMAX], work2[STARCAL_LM_NMAX * STARCAL_LM_NMAX];
    double evals[STARCAL_LM_NMAX];
    /* per-frame state */
    double delta[STARCAL_MAX_CALIB_FRAMES][3];
    double pinv[STARCAL_MAX_CALIB_FRAMES][6];
    double step[STARCAL_MAX_CALIB_FRAMES][3];
    starcal_lm_result_t res;
    starcal_acfn_stats_t stats;
} starcal_acfn_t;

/** Fill `opt` with the defaults. */
void starcal_acfn_options_default(starcal_acfn_options_t *opt);

/**
 * @brief Validate and start a solve at x0 = prob->param[].x0 and δ ≡ 0.
 * @param a context, non-NULL. @param opt options (NULL = defaults).
 * @param prob dense problem (sizes, fixed flags, priors as for starcal_lm_init; n_blocks
 *        is ignored). @param n_frames 2..STARCAL_MAX_CALIB_FRAMES.
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_RANGE, STARCAL_ERR_NONFINITE,
 *         STARCAL_ERR_CONFIG (bad option), STARCAL_ERR_LM_NO_PARAMS.
 */
STARCAL_WUR starcal_status_t starcal_acfn_init(starcal_acfn_t *a, const starcal_acfn_options_t *opt,
                                              const starcal_lm_problem_t *prob, uint32_t n_frames);

/**
 * @brief Advance by at most `budget` star-image evaluations (frames without star images
 * and the backward pass count one unit per frame; dense O(n³) work between passes).
 * @return STARCAL_IN_PROGRESS, STARCAL_OK (finished: read starcal_acfn_result), STARCAL_ERR_NULL,
 *         STARCAL_ERR_RANGE (budget 0), STARCAL_ERR_NOT_INIT, STARCAL_ERR_STATE (finished),
 *         or a callback's negative status (the solve then finishes with stop FAILED).
 */
STARCAL_WUR starcal_status_t starcal_acfn_step(starcal_acfn_t *a, starcal_acfn_frame_fn frame_fn,
                                              starcal_acfn_eval_fn eval, void *user, uint32_t budget);

/**
 * @brief The finished solve in the starcal_lm_result_t shape (x, cov = S⁻¹, corr, h = S,
 * condition number of the scaled S, sigma2_hat, stop, iterations, rows/blocks used).
 * @return pointer, or NULL if a is NULL or not finished.
 */
const starcal_lm_result_t *starcal_acfn_result(const starcal_acfn_t *a);

/** @return the consistency statistics of a finished solve, or NULL. */
const starcal_acfn_stats_t *starcal_acfn_stats(const starcal_acfn_t *a);

/** @return δ_k of frame k (current / final), or NULL when out of range or not initialised. */
const double *starcal_acfn_delta(const starcal_acfn_t *a, uint32_t k);

/**
 * @brief Test hook: with the solve initialised (any state before finishing), compute
 * the undamped (μ = 0) step at the current point by the linear-time elimination and
 * write Δx (n values, 0 for fixed) and Δδ (3 per frame, n_frames·3 values) and S
 * (n×n row-major, free rows/columns, fixed ones zero). Runs unbounded.
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT, STARCAL_ERR_MATH_NOT_POSDEF,
 *         or a callback's status.
 */
STARCAL_WUR starcal_status_t starcal_acfn_debug_step(starcal_acfn_t *a, starcal_acfn_frame_fn frame_fn,
                                                    starcal_acfn_eval_fn eval, void *user,
                                                    double *dx, double *ddelta, double *s);

#ifdef __cplusplus
}
#endif

#endif /* STARCAL_ACFN_H */
