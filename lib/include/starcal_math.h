/**
 * @file starcal_math.h
 * @brief Double-precision geometry and small dense linear algebra.
 *
 * Conventions (CONVENTIONS §2): 3-vectors are `double[3]`; 3x3 matrices are
 * `double[3][3]`, row-major, `m[row][col]`; quaternions are Hamilton, scalar first,
 * `q = {w, x, y, z}`, and `q_AB` has `R(q_AB) = C_AB` with
 * `R(q) = (w^2 - |r|^2) E + 2 r r^T + 2 w [r x]`, `q_AC = q_AB (x) q_BC`.
 * Dense n x n matrices are row-major arrays of `n*n` doubles, n <= STARCAL_MAX_DENSE.
 *
 * All functions are pure (no state), re-entrant, allocation-free, with bounded loops.
 * Output arguments may alias inputs unless stated otherwise.
 */
#ifndef STARCAL_MATH_H
#define STARCAL_MATH_H

#include <stddef.h>

#include "starcal_config.h"
#include "starcal_status.h"

#ifdef __cplusplus
extern "C" {
#endif

/** pi, defined locally (strict C11 has no M_PI). */
#define STARCAL_PI 3.14159265358979323846
/** Radians per arcsecond. */
#define STARCAL_RAD_PER_ARCSEC (STARCAL_PI / 648000.0)

/* ---- 3-vectors ---------------------------------------------------------------------- */
double starcal_v3_dot(const double a[3], const double b[3]);
double starcal_v3_norm(const double a[3]);
void starcal_v3_cross(const double a[3], const double b[3], double out[3]);
void starcal_v3_scale(const double a[3], double s, double out[3]);
void starcal_v3_add(const double a[3], const double b[3], double out[3]);
void starcal_v3_sub(const double a[3], const double b[3], double out[3]);
/** @brief out = a/|a|. @return STARCAL_ERR_MATH_DEGENERATE if |a| is 0 or not finite. */
STARCAL_WUR starcal_status_t starcal_v3_normalize(const double a[3], double out[3]);
/** @brief Angle between two vectors in [0, pi] rad, accurate at small and large angles
 * (atan2 of |a x b| and a.b). */
double starcal_v3_angle(const double a[3], const double b[3]);

/* ---- 3x3 matrices ------------------------------------------------------------------- */
void starcal_m3_identity(double m[3][3]);
/** out = a b (out may not alias a or b). */
void starcal_m3_mul(const double a[3][3], const double b[3][3], double out[3][3]);
/** out = a^T b (out may not alias a or b). */
void starcal_m3_tmul(const double a[3][3], const double b[3][3], double out[3][3]);
/** out = a b^T (out may not alias a or b). */
void starcal_m3_mult(const double a[3][3], const double b[3][3], double out[3][3]);
void starcal_m3_transpose(const double a[3][3], double out[3][3]);
/** out = m v (out may not alias v). */
void starcal_m3_mulv(const double m[3][3], const double v[3], double out[3]);
/** out = m^T v (out may not alias v). */
void starcal_m3_tmulv(const double m[3][3], const double v[3], double out[3]);
/** Skew matrix [v x], so [v x] w = v x w. */
void starcal_m3_skew(const double v[3], double out[3][3]);
double starcal_m3_det(const double m[3][3]);

/* ---- quaternions ---------------------------------------------------------------------- */
void starcal_q_identity(double q[4]);
/** out = a (x) b (Hamilton product; q_AC = q_AB (x) q_BC). out may not alias a or b. */
void starcal_q_mul(const double a[4], const double b[4], double out[4]);
/** out = conjugate of q (the inverse of a unit quaternion: q_BA from q_AB). */
void starcal_q_conj(const double q[4], double out[4]);
/** @brief out = q/|q|. @return STARCAL_ERR_MATH_DEGENERATE for |q| = 0 or non-finite. */
STARCAL_WUR starcal_status_t starcal_q_normalize(const double q[4], double out[4]);
/** out = R(q) v for unit q (v_A = C_AB v_B with q = q_AB). out may not alias v. */
void starcal_q_rotate(const double q[4], const double v[3], double out[3]);
/** m = R(q) for unit q. */
void starcal_q_to_m3(const double q[4], double m[3][3]);
/** q with R(q) = m for a rotation matrix m (Shepperd's method), normalised, w >= 0. */
void starcal_q_from_m3(const double m[3][3], double q[4]);
/** q = exp(theta/2) for rotation vector theta [rad]: R(q) rotates vectors by |theta|
 * about theta (R(exp(theta)) = exp([theta x])). Series for |theta| < 1e-4 (error <
 * 1e-17). */
void starcal_q_exp(const double theta[3], double q[4]);
/** theta = log(q) for unit q: inverse of starcal_q_exp with |theta| <= pi (q and -q give
 * the same rotation and the same theta). */
void starcal_q_log(const double q[4], double theta[3]);
/** Spherical linear interpolation from a (t=0) to b (t=1) along the shorter arc. */
void starcal_q_slerp(const double a[4], const double b[4], double t, double out[4]);
/** Sign-canonical form: the one of q, -q with w >= 0 (files store this). */
void starcal_q_canonical(const double q[4], double out[4]);

/** @brief Euler angles p of `C = Rz(p3) Ry(p2) Rx(p1)` (CONVENTIONS §2, mounting
 * report), p2 in [-pi/2, pi/2]. */
void starcal_m3_to_euler_zyx(const double m[3][3], double p[3]);
/** @brief `C = Rz(p3) Ry(p2) Rx(p1)` with active rotations Rx, Ry, Rz. */
void starcal_m3_from_euler_zyx(const double p[3], double m[3][3]);

/* ---- small dense symmetric linear algebra (n <= STARCAL_MAX_DENSE) ------------------- */
/** a += alpha x x^T on the full n x n matrix (both triangles). */
void starcal_mat_syr(size_t n, double *a, const double *x, double alpha);
/** a += alpha J^T J for a k x n row-major block J (rank-k update, both triangles). */
void starcal_mat_syrk(size_t n, size_t k, double *a, const double *j, double alpha);
/**
 * @brief In-place Cholesky a = L L^T (L in the lower triangle, upper set to 0).
 * @return STARCAL_OK; STARCAL_ERR_MATH_NOT_POSDEF if a pivot <= 0 or non-finite (a is
 * then partly overwritten); STARCAL_ERR_RANGE if n is 0 or > STARCAL_MAX_DENSE.
 */
STARCAL_WUR starcal_status_t starcal_mat_cholesky(size_t n, double *a);
/** Solve L L^T x = b with L from starcal_mat_cholesky; x may alias b. */
void starcal_mat_chol_solve(size_t n, const double *l, const double *b, double *x);
/** inv = (L L^T)^-1 from the Cholesky factor; inv may not alias l. */
void starcal_mat_chol_inverse(size_t n, const double *l, double *inv);
/**
 * @brief In-place LDL^T of a symmetric matrix: unit lower L below the diagonal, D on
 * the diagonal (upper triangle left untouched).
 * @return STARCAL_ERR_MATH_SINGULAR when |d_i| <= 1e-300 or non-finite.
 */
STARCAL_WUR starcal_status_t starcal_mat_ldlt(size_t n, double *a);
/** Solve (L D L^T) x = b from starcal_mat_ldlt; x may alias b. */
void starcal_mat_ldlt_solve(size_t n, const double *ld, const double *b, double *x);
/**
 * @brief Cyclic Jacobi eigen-decomposition of a symmetric n x n matrix (intended for
 * n = 3, 4 and the normal matrix's condition number). a is destroyed; on return
 * evals[i] are sorted ascending and column i of evecs (row-major n x n) is the unit
 * eigenvector of evals[i].
 * @return STARCAL_ERR_MATH_NOT_CONVERGED if 60 sweeps do not zero the off-diagonal to
 * 1e-15 relative (results are still the best available).
 */
STARCAL_WUR starcal_status_t starcal_mat_sym_eig(size_t n, double *a, double *evals,
                                                double *evecs);

/* ---- Elementary functions (lib/src/elem.c) ------------------------------------------- */
/*
 * The library's own sin, cos, tan, atan, atan2, asin, acos, hypot, exp, log, log1p, log10
 * and erf, built from +, -, *, /, sqrt, fabs, floor and comparisons only, so every result
 * is the same bit pattern on every IEEE-754 binary64 target compiled with
 * -ffp-contract=off (host glibc, newlib on the M7 and the M4F). lib calls these, never
 * libm's transcendentals. Measured accuracy (tests/math/test_elem_ulp.cpp, against a long
 * double reference): every function within 1 ulp on its stated range. Pure, re-entrant,
 * bounded (no loop depends on the argument beyond a fixed count).
 * Special values follow C99 Annex F where stated; out-of-domain arguments give a quiet
 * NaN (never a trap, never an unbounded loop).
 */
/** Largest |x| [rad] the trigonometric functions reduce; beyond (and for +-Inf, NaN)
 * starcal_sin/cos/tan/sincos return NaN. k pi/2 with |k| < 2^20 keeps the Cody-Waite
 * reduction exact. */
#define STARCAL_ELEM_TRIG_MAX_RAD 1.0e6
/** @brief sin x and cos x of x [rad], |x| <= STARCAL_ELEM_TRIG_MAX_RAD (else both NaN);
 * sin(+-0) = +-0. s and c must be valid pointers (never NULL). */
void starcal_sincos(double x, double *s, double *c);
/** @brief sin x, x [rad] (see starcal_sincos). */
double starcal_sin(double x);
/** @brief cos x, x [rad] (see starcal_sincos). */
double starcal_cos(double x);
/** @brief tan x, x [rad], |x| <= STARCAL_ELEM_TRIG_MAX_RAD (else NaN); tan(+-0) = +-0. */
double starcal_tan(double x);
/** @brief atan x in [-pi/2, pi/2] rad; atan(+-Inf) = +-pi/2, atan(+-0) = +-0. */
double starcal_atan(double x);
/** @brief Angle of (x, y) in [-pi, pi] rad with the C99 Annex F signed-zero and infinity
 * cases (atan2(+-0, -0) = +-pi, atan2(+-0, +0) = +-0, atan2(+-Inf, -Inf) = +-3pi/4, ...);
 * NaN if either is NaN. */
double starcal_atan2(double y, double x);
/** @brief asin x in [-pi/2, pi/2] rad for |x| <= 1, else NaN. */
double starcal_asin(double x);
/** @brief acos x in [0, pi] rad for |x| <= 1, else NaN. */
double starcal_acos(double x);
/** @brief sqrt(a^2 + b^2) without intermediate overflow or underflow; +Inf if either is
 * infinite (even with a NaN), else NaN if either is NaN. */
double starcal_hypot(double a, double b);
/** @brief e^x; +Inf above ln(DBL_MAX), +0 below ln(2^-1075); subnormal results are
 * rounded twice (still identical on every target). */
double starcal_exp(double x);
/** @brief Natural logarithm; -Inf at +-0, NaN below 0, +Inf at +Inf. */
double starcal_log(double x);
/** @brief log(1 + x), accurate for small x; -Inf at -1, NaN below -1. */
double starcal_log1p(double x);
/** @brief Base-10 logarithm; -Inf at +-0, NaN below 0. */
double starcal_log10(double x);
/** @brief Error function, erf(+-Inf) = +-1. */
double starcal_erf(double x);

#ifdef __cplusplus
}
#endif

#endif /* STARCAL_MATH_H */
