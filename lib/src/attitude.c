// Attitude from weighted vector pairs: Davenport's q-method and ESOQ-2 (see
// starcal_attitude.h for conventions).
#include "starcal_attitude.h"

#include <math.h>

#include "starcal_math.h"

// A 3x3 array passed to a const-qualified parameter (ISO C before C2X does not convert
// double (*)[3] to const double (*)[3] implicitly).
#define CM3(m) ((const double(*)[3])(m))

// Newton on the characteristic quartic: step cap and convergence test (absolute, on the
// normalised eigenvalue, whose scale is 1).
#define ESOQ_NEWTON_MAX 30
#define ESOQ_NEWTON_TOL 1e-14
// ESOQ-2 rank test: |m_i x m_j| / |M|_F^2 below this means the largest eigenvalue is
// (nearly) double and the cross product does not determine the axis to full accuracy.
#define ESOQ_MIN_CROSS_REL 1e-4

// Normalised attitude profile matrix B = sum w_k b_k r_k^T with w_k = a_k / sum a
// (Markley & Crassidis 2014, eq. 5.41), and the information matrix F = sum a_k (E - b b^T).
typedef struct {
    double b[3][3];
    double f[3][3];
    double a_sum;
} profile_t;

static starcal_status_t build_profile(const starcal_attitude_obs_t *obs, size_t n,
                                      profile_t *p)
{
    double a_sum = 0.0;
    for (size_t k = 0; k < n; ++k) {
        const starcal_attitude_obs_t *o = &obs[k];
        for (int i = 0; i < 3; ++i) {
            if (!isfinite(o->b_s[i]) || !isfinite(o->r_i[i])) {
                return STARCAL_ERR_NONFINITE;
            }
        }
        if (!isfinite(o->sigma_rad)) {
            return STARCAL_ERR_NONFINITE;
        }
        if (!(o->sigma_rad > 0.0)) {
            return STARCAL_ERR_RANGE;
        }
        a_sum += 1.0 / (o->sigma_rad * o->sigma_rad);
    }
    if (!isfinite(a_sum)) {
        return STARCAL_ERR_RANGE;
    }
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            p->b[i][j] = 0.0;
            p->f[i][j] = 0.0;
        }
    }
    for (size_t k = 0; k < n; ++k) {
        double b[3];
        double r[3];
        if (starcal_v3_normalize(obs[k].b_s, b) != STARCAL_OK ||
            starcal_v3_normalize(obs[k].r_i, r) != STARCAL_OK) {
            return STARCAL_ERR_MATH_DEGENERATE;
        }
        const double a = 1.0 / (obs[k].sigma_rad * obs[k].sigma_rad);
        const double w = a / a_sum;
        for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) {
                p->b[i][j] += w * b[i] * r[j];
                p->f[i][j] += a * (((i == j) ? 1.0 : 0.0) - b[i] * b[j]);
            }
        }
    }
    p->a_sum = a_sum;
    return STARCAL_OK;
}

// Covariance P = F^-1 (Shuster 1981; Markley & Crassidis eq. 5.99 with the measured b),
// through the eigen-decomposition so that the condition test comes for free.
static starcal_status_t covariance(const double f[3][3], double cov[3][3])
{
    double a[9];
    double ev[3];
    double v[9];
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            a[i * 3 + j] = f[i][j];
        }
    }
    const starcal_status_t st = starcal_mat_sym_eig(3, a, ev, v);
    if (st != STARCAL_OK) {
        return st;
    }
    if (!(ev[2] > 0.0) || !(ev[0] > STARCAL_ATTITUDE_MIN_RCOND * ev[2])) {
        return STARCAL_ERR_ATTITUDE_DEGENERATE;
    }
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            double s = 0.0;
            for (int k = 0; k < 3; ++k) {
                s += v[i * 3 + k] * v[j * 3 + k] / ev[k];
            }
            cov[i][j] = s;
        }
    }
    return STARCAL_OK;
}

// The condition test of covariance() without its eigen-decomposition where a bound
// decides it: for the symmetric positive semi-definite F with eigenvalues l0 <= l1 <= l2,
// det F = l0 l1 l2, c2 (the sum of its principal 2x2 minors) = l0 l1 + l0 l2 + l1 l2 >=
// l1 l2 and tr F >= l2, so l0 / l2 >= det F / (c2 tr F). A bound above twice the
// threshold (a margin for the rounding of det F, relative kappa eps ~1e-6 at the
// threshold's kappa 1e10) passes; otherwise covariance() decides, as in
// starcal_attitude_solve.
static starcal_status_t observable(const double f[3][3])
{
    const double tr = f[0][0] + f[1][1] + f[2][2];
    const double c2 = f[0][0] * f[1][1] - f[0][1] * f[1][0] + f[0][0] * f[2][2] -
                      f[0][2] * f[2][0] + f[1][1] * f[2][2] - f[1][2] * f[2][1];
    const double det = starcal_m3_det(f);
    if (det > 2.0 * STARCAL_ATTITUDE_MIN_RCOND * c2 * tr && isfinite(det) && c2 > 0.0) {
        return STARCAL_OK;
    }
    double cov[3][3];
    return covariance(f, cov);
}

// Davenport's K for q = (w, x, y, z) with R(q) = C_SI (Hamilton, CONVENTIONS §2):
// g(q) = tr(R(q) B^T) = q^T K q,  K = [[s, z^T], [z, S - s E]],
// s = tr B, S = B + B^T, z = (B32 - B23, B13 - B31, B21 - B12).
// (Shuster's JPL-convention K has -z: his vector part is the negative of ours.)
static void k_parts(const double b[3][3], double *sig, double s[3][3], double z[3])
{
    *sig = b[0][0] + b[1][1] + b[2][2];
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            s[i][j] = b[i][j] + b[j][i];
        }
    }
    z[0] = b[2][1] - b[1][2];
    z[1] = b[0][2] - b[2][0];
    z[2] = b[1][0] - b[0][1];
}

static starcal_status_t solve_davenport(const double b[3][3], double q[4])
{
    double sig;
    double s[3][3];
    double z[3];
    k_parts(b, &sig, s, z);
    double k[16];
    k[0] = sig;
    for (int i = 0; i < 3; ++i) {
        k[i + 1] = z[i];
        k[(size_t)(i + 1) * 4u] = z[i];
        for (int j = 0; j < 3; ++j) {
            k[(i + 1) * 4 + (j + 1)] = s[i][j] - ((i == j) ? sig : 0.0);
        }
    }
    double ev[4];
    double v[16];
    const starcal_status_t st = starcal_mat_sym_eig(4, k, ev, v);
    if (st != STARCAL_OK) {
        return st;
    }
    // Column 3 belongs to the largest eigenvalue (ascending order).
    const double qq[4] = {v[3], v[7], v[11], v[15]};
    if (starcal_q_normalize(qq, q) != STARCAL_OK) {
        return STARCAL_ERR_MATH_DEGENERATE;
    }
    return STARCAL_OK;
}

// ESOQ-2 (Mortari 1997) for one reference-frame flip. Returns 0 when the fast path is
// not trustworthy (the caller then uses the q-method).
static int esoq2_core(const double b[3][3], double q[4])
{
    double sig;
    double s[3][3];
    double z[3];
    k_parts(b, &sig, s, z);
    // Characteristic polynomial of K (Shuster & Oh 1981, QUEST):
    // psi(l) = l^4 - (a + b) l^2 - c l + (a b + c sig - d), kappa = tr adj S,
    // delta = det S, a = sig^2 - kappa, b = sig^2 + z.z, c = delta + z.S z, d = z.S^2 z.
    const double kappa = s[1][1] * s[2][2] - s[1][2] * s[2][1] + s[0][0] * s[2][2] -
                         s[0][2] * s[2][0] + s[0][0] * s[1][1] - s[0][1] * s[1][0];
    const double delta = starcal_m3_det(CM3(s));
    double sz[3];
    starcal_m3_mulv(CM3(s), z, sz);
    const double ca = sig * sig - kappa;
    const double cb = sig * sig + starcal_v3_dot(z, z);
    const double cc = delta + starcal_v3_dot(z, sz);
    const double cd = starcal_v3_dot(sz, sz);
    const double c0 = ca * cb + cc * sig - cd;
    // Newton from l = 1 (the sum of normalised weights, an upper bound of the largest
    // root): monotone convergence from the right on this real-rooted quartic.
    double lam = 1.0;
    int converged = 0;
    for (int it = 0; it < ESOQ_NEWTON_MAX; ++it) {
        const double l2 = lam * lam;
        const double psi = (l2 - (ca + cb)) * l2 - cc * lam + c0;
        const double dpsi = 4.0 * l2 * lam - 2.0 * (ca + cb) * lam - cc;
        if (!(dpsi > 0.0)) {
            break;
        }
        const double step = psi / dpsi;
        lam -= step;
        if (fabs(step) < ESOQ_NEWTON_TOL) {
            converged = 1;
            break;
        }
    }
    if (!converged || !isfinite(lam)) {
        return 0;
    }
    // M e = 0 with M = (l - sig)((l + sig) E - S) - z z^T (Mortari's eq. for the axis e);
    // then q = (z.e, (l - sig) e) up to scale.
    const double ls = lam - sig;
    double m[3][3];
    double mf2 = 0.0;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            m[i][j] = ls * (((i == j) ? (lam + sig) : 0.0) - s[i][j]) - z[i] * z[j];
            mf2 += m[i][j] * m[i][j];
        }
    }
    double best[3] = {0.0, 0.0, 0.0};
    double best_n2 = -1.0;
    for (int i = 0; i < 3; ++i) {
        double c[3];
        const int j = (i + 1) % 3;
        starcal_v3_cross(m[i], m[j], c);
        const double n2 = starcal_v3_dot(c, c);
        if (n2 > best_n2) {
            best_n2 = n2;
            best[0] = c[0];
            best[1] = c[1];
            best[2] = c[2];
        }
    }
    if (!(mf2 > 0.0) || !(sqrt(best_n2) > ESOQ_MIN_CROSS_REL * mf2)) {
        return 0;
    }
    double e[3];
    if (starcal_v3_normalize(best, e) != STARCAL_OK) {
        return 0;
    }
    const double qq[4] = {starcal_v3_dot(z, e), ls * e[0], ls * e[1], ls * e[2]};
    return starcal_q_normalize(qq, q) == STARCAL_OK;
}

// ESOQ-2 with the method of sequential rotations (Shuster & Oh 1981, used for QUEST):
// solve for the reference frame flipped by 180 degrees about the axis that makes the
// rotation farthest from identity (smallest trace of B F), where M has rank 2.
static int solve_esoq2(const double b[3][3], double q[4])
{
    const double t[4] = {b[0][0] + b[1][1] + b[2][2], b[0][0] - b[1][1] - b[2][2],
                         -b[0][0] + b[1][1] - b[2][2], -b[0][0] - b[1][1] + b[2][2]};
    int flip = 0;
    for (int i = 1; i < 4; ++i) {
        if (t[i] < t[flip]) {
            flip = i;
        }
    }
    // B' = B F with F = R(q_F), q_F = unit quaternion of a 180 degree turn about axis flip.
    double bf[3][3];
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            const double sgn = (flip == 0 || j == flip - 1) ? 1.0 : -1.0;
            bf[i][j] = b[i][j] * sgn;
        }
    }
    double qp[4];
    if (!esoq2_core(CM3(bf), qp)) {
        return 0;
    }
    // C' = C F^T  =>  C = C' F, q = q' (x) q_F.
    double qf[4] = {0.0, 0.0, 0.0, 0.0};
    if (flip == 0) {
        qf[0] = 1.0;
    } else {
        qf[flip] = 1.0;
    }
    starcal_q_mul(qp, qf, q);
    return 1;
}

static double wahba_loss(const starcal_attitude_obs_t *obs, size_t n, const double q[4])
{
    double loss = 0.0;
    for (size_t k = 0; k < n; ++k) {
        double b[3];
        double r[3];
        double cr[3];
        double d[3];
        // Inputs were validated by build_profile, so these normalisations succeed.
        if (starcal_v3_normalize(obs[k].b_s, b) != STARCAL_OK ||
            starcal_v3_normalize(obs[k].r_i, r) != STARCAL_OK) {
            return HUGE_VAL;
        }
        starcal_q_rotate(q, r, cr);
        starcal_v3_sub(b, cr, d);
        loss += 0.5 * starcal_v3_dot(d, d) / (obs[k].sigma_rad * obs[k].sigma_rad);
    }
    return loss;
}

// The argument checks shared by both entry points (NULL tested by the callers).
// The checks both solvers make of their arguments, then the profile of the observations.
static starcal_status_t check_and_profile(const starcal_attitude_obs_t *obs, size_t n,
                                          starcal_attitude_method_t method, profile_t *p)
{
    if (n < 2) {
        return STARCAL_ERR_ATTITUDE_TOO_FEW;
    }
    if (n > 0x7fffffffu) {
        return STARCAL_ERR_RANGE;
    }
    if (method != STARCAL_ATTITUDE_DAVENPORT && method != STARCAL_ATTITUDE_ESOQ2) {
        return STARCAL_ERR_RANGE;
    }
    return build_profile(obs, n, p);
}

// The optimal q (not yet canonical) of profile b by the method; *fallback as in the
// result.
static starcal_status_t solve_q(const double b[3][3], starcal_attitude_method_t method,
                                double q[4], uint32_t *fallback)
{
    if (method == STARCAL_ATTITUDE_ESOQ2 && solve_esoq2(b, q)) {
        *fallback = 0;
        return STARCAL_OK;
    }
    *fallback = (method == STARCAL_ATTITUDE_ESOQ2) ? 1u : 0u;
    return solve_davenport(b, q);
}

starcal_status_t starcal_attitude_solve(const starcal_attitude_obs_t *obs, size_t n,
                                        starcal_attitude_method_t method,
                                        starcal_attitude_result_t *res)
{
    if (obs == NULL || res == NULL) {
        return STARCAL_ERR_NULL;
    }
    profile_t p;
    starcal_status_t st = check_and_profile(obs, n, method, &p);
    if (st != STARCAL_OK) {
        return st;
    }
    double cov[3][3];
    st = covariance(CM3(p.f), cov);
    if (st != STARCAL_OK) {
        return st;
    }
    double q[4];
    uint32_t fallback = 0;
    st = solve_q(CM3(p.b), method, q, &fallback);
    if (st != STARCAL_OK) {
        return st;
    }
    starcal_q_canonical(q, res->q_si);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            res->cov_rad2[i][j] = cov[i][j];
        }
    }
    res->loss = wahba_loss(obs, n, res->q_si);
    res->n_obs = (uint32_t)n;
    res->fallback = fallback;
    return STARCAL_OK;
}

starcal_status_t starcal_attitude_solve_q(const starcal_attitude_obs_t *obs, size_t n,
                                          starcal_attitude_method_t method, double q_si[4])
{
    if (obs == NULL || q_si == NULL) {
        return STARCAL_ERR_NULL;
    }
    profile_t p;
    starcal_status_t st = check_and_profile(obs, n, method, &p);
    if (st != STARCAL_OK) {
        return st;
    }
    st = observable(CM3(p.f));
    if (st != STARCAL_OK) {
        return st;
    }
    double q[4];
    uint32_t fallback = 0;
    st = solve_q(CM3(p.b), method, q, &fallback);
    if (st != STARCAL_OK) {
        return st;
    }
    starcal_q_canonical(q, q_si);
    return STARCAL_OK;
}
