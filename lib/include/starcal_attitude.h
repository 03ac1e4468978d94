/**
 * @file starcal_attitude.h
 * @brief Attitude from weighted vector pairs (Wahba's problem) and its covariance.
 *
 * Each observation pairs a unit direction measured in the sensor frame S (`b_s`) with the
 * same direction in the inertial frame I (`r_i`, a catalogue star) and the 1-sigma angular
 * error of the measurement (`sigma_rad`, per axis perpendicular to `b_s`). The solver
 * returns q_SI (R(q_SI) = C_SI, CONVENTIONS §2) minimising Wahba's loss
 * `J(C) = 1/2 sum a_k |b_k - C r_k|^2` with `a_k = 1/sigma_k^2`, and Shuster's
 * covariance of the attitude error.
 *
 * Two solvers give the same optimum:
 * - `STARCAL_ATTITUDE_DAVENPORT`: Davenport's q-method, the reference: the eigenvector of
 *   the largest eigenvalue of the 4x4 matrix K (Markley & Crassidis 2014, §5.3), by
 *   cyclic Jacobi (starcal_mat_sym_eig).
 * - `STARCAL_ATTITUDE_ESOQ2`: Mortari's ESOQ-2 (1997): the largest eigenvalue by Newton
 *   iteration on the characteristic quartic (Shuster's QUEST polynomial), then the
 *   rotation axis as the null vector of a 3x3 matrix by a cross product of its rows.
 *   No Gibbs vector, so no singularity at 180 degrees. Where QUEST-type solvers lose
 *   accuracy (largest eigenvalue nearly double: two or three noisy stars, near-degenerate
 *   geometry; Newton not converged; rank test of the 3x3 matrix failing) it falls back to
 *   the q-method and says so in the result. About 4x fewer flops than the q-method.
 *
 * The functions are pure, re-entrant, allocation-free, with loops bounded by the
 * observation count and fixed iteration caps (Jacobi: 60 sweeps, Newton: 30 steps).
 * Stack use is below 1 KiB. There is no context: nothing persists between calls.
 */
#ifndef STARCAL_ATTITUDE_H
#define STARCAL_ATTITUDE_H

#include <stddef.h>
#include <stdint.h>

#include "starcal_status.h"

#ifdef __cplusplus
extern "C" {
#endif

/**
 * Smallest accepted ratio of the smallest to the largest eigenvalue of the information
 * matrix F = sum a_k (E - b_k b_k^T). Below it the attitude is unobservable about one
 * axis (all directions nearly parallel; two stars closer than about 3 arcsec give 1e-10).
 */
#define STARCAL_ATTITUDE_MIN_RCOND 1e-10

/** Which solver to use. */
typedef enum starcal_attitude_method {
    STARCAL_ATTITUDE_DAVENPORT = 0, /**< q-method, 4x4 symmetric eigenproblem (reference) */
    STARCAL_ATTITUDE_ESOQ2 = 1      /**< ESOQ-2 with q-method fallback (fast) */
} starcal_attitude_method_t;

/** One vector pair. */
typedef struct starcal_attitude_obs {
    double b_s[3];    /**< measured direction in S; any nonzero length (normalised inside) */
    double r_i[3];    /**< reference direction in I; any nonzero length (normalised inside) */
    double sigma_rad; /**< 1-sigma angular error of b_s per perpendicular axis [rad], > 0 */
} starcal_attitude_obs_t;

/** Result of a solve. */
typedef struct starcal_attitude_result {
    double q_si[4];         /**< q_SI, unit, scalar first, w >= 0 */
    double cov_rad2[3][3];  /**< covariance of the attitude error dtheta in S [rad^2], with
                                 C_SI,est = exp([dtheta x]) C_SI,true (Shuster 1981:
                                 P = (sum a_k (E - b_k b_k^T))^-1) */
    double loss;            /**< Wahba loss J = 1/2 sum a_k |b_k - C r_k|^2 at the optimum
                                 (dimensionless; 2J ~ chi^2 with 2n-3 degrees of freedom) */
    uint32_t n_obs;         /**< number of pairs used */
    uint32_t fallback;      /**< 1 if ESOQ-2 fell back to the q-method, else 0 */
} starcal_attitude_result_t;

/**
 * @brief Solve Wahba's problem for q_SI and its covariance.
 * @param obs array of n vector pairs, non-NULL (not modified).
 * @param n number of pairs, >= 2.
 * @param method solver, see starcal_attitude_method_t.
 * @param res output, non-NULL; written only on STARCAL_OK.
 * @return STARCAL_OK;
 *         STARCAL_ERR_NULL (obs or res NULL);
 *         STARCAL_ERR_ATTITUDE_TOO_FEW (n < 2);
 *         STARCAL_ERR_RANGE (method unknown, a sigma <= 0, n > 2^31);
 *         STARCAL_ERR_NONFINITE (a NaN/inf component or sigma);
 *         STARCAL_ERR_MATH_DEGENERATE (a zero-length vector);
 *         STARCAL_ERR_ATTITUDE_DEGENERATE (information matrix condition below
 *         STARCAL_ATTITUDE_MIN_RCOND: directions nearly collinear);
 *         STARCAL_ERR_MATH_NOT_CONVERGED (eigen-solver hit its sweep cap).
 */
STARCAL_WUR starcal_status_t starcal_attitude_solve(const starcal_attitude_obs_t *obs,
                                                   size_t n,
                                                   starcal_attitude_method_t method,
                                                   starcal_attitude_result_t *res);

/**
 * @brief The attitude of starcal_attitude_solve alone, without its covariance and loss.
 *
 * The same q_SI bit for bit, and the same status for every input, except that where a
 * bound on the condition of the information matrix already shows it observable (twice
 * STARCAL_ATTITUDE_MIN_RCOND) its eigen-decomposition is not computed, so that
 * decomposition's STARCAL_ERR_MATH_NOT_CONVERGED cannot occur there. For callers that need
 * only the rotation (a hypothesis to verify): no 3x3 eigen-decomposition, no loss.
 * @param obs array of n vector pairs, non-NULL (not modified).
 * @param n number of pairs, >= 2.
 * @param method solver, see starcal_attitude_method_t.
 * @param q_si output, non-NULL; written only on STARCAL_OK.
 * @return as starcal_attitude_solve.
 */
STARCAL_WUR starcal_status_t starcal_attitude_solve_q(const starcal_attitude_obs_t *obs,
                                                     size_t n,
                                                     starcal_attitude_method_t method,
                                                     double q_si[4]);

#ifdef __cplusplus
}
#endif

#endif /* STARCAL_ATTITUDE_H */
