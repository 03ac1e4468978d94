// Geometry and small dense linear algebra (see starcal_math.h for conventions).
#include "starcal_math.h"

#include <math.h>

#include "starcal_port.h"

// ---- 3-vectors ---------------------------------------------------------------------

double starcal_v3_dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

double starcal_v3_norm(const double a[3])
{
    return sqrt(starcal_v3_dot(a, a));
}

void starcal_v3_cross(const double a[3], const double b[3], double out[3])
{
    const double x = a[1] * b[2] - a[2] * b[1];
    const double y = a[2] * b[0] - a[0] * b[2];
    const double z = a[0] * b[1] - a[1] * b[0];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

void starcal_v3_scale(const double a[3], double s, double out[3])
{
    out[0] = a[0] * s;
    out[1] = a[1] * s;
    out[2] = a[2] * s;
}

void starcal_v3_add(const double a[3], const double b[3], double out[3])
{
    out[0] = a[0] + b[0];
    out[1] = a[1] + b[1];
    out[2] = a[2] + b[2];
}

void starcal_v3_sub(const double a[3], const double b[3], double out[3])
{
    out[0] = a[0] - b[0];
    out[1] = a[1] - b[1];
    out[2] = a[2] - b[2];
}

starcal_status_t starcal_v3_normalize(const double a[3], double out[3])
{
    const double n = starcal_v3_norm(a);
    if (!(n > 0.0) || !isfinite(n)) {
        return STARCAL_ERR_MATH_DEGENERATE;
    }
    starcal_v3_scale(a, 1.0 / n, out);
    return STARCAL_OK;
}

double starcal_v3_angle(const double a[3], const double b[3])
{
    double c[3];
    starcal_v3_cross(a, b, c);
    return starcal_atan2(starcal_v3_norm(c), starcal_v3_dot(a, b));
}

// ---- 3x3 matrices ------------------------------------------------------------------

void starcal_m3_identity(double m[3][3])
{
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            m[i][j] = (i == j) ? 1.0 : 0.0;
        }
    }
}

void starcal_m3_mul(const double a[3][3], const double b[3][3], double out[3][3])
{
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            out[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
}

void starcal_m3_tmul(const double a[3][3], const double b[3][3], double out[3][3])
{
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            out[i][j] = a[0][i] * b[0][j] + a[1][i] * b[1][j] + a[2][i] * b[2][j];
        }
    }
}

void starcal_m3_mult(const double a[3][3], const double b[3][3], double out[3][3])
{
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            out[i][j] = a[i][0] * b[j][0] + a[i][1] * b[j][1] + a[i][2] * b[j][2];
        }
    }
}

void starcal_m3_transpose(const double a[3][3], double out[3][3])
{
    double t[3][3];
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            t[j][i] = a[i][j];
        }
    }
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            out[i][j] = t[i][j];
        }
    }
}

void starcal_m3_mulv(const double m[3][3], const double v[3], double out[3])
{
    for (int i = 0; i < 3; ++i) {
        out[i] = m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2];
    }
}

void starcal_m3_tmulv(const double m[3][3], const double v[3], double out[3])
{
    for (int i = 0; i < 3; ++i) {
        out[i] = m[0][i] * v[0] + m[1][i] * v[1] + m[2][i] * v[2];
    }
}

void starcal_m3_skew(const double v[3], double out[3][3])
{
    out[0][0] = 0.0;
    out[0][1] = -v[2];
    out[0][2] = v[1];
    out[1][0] = v[2];
    out[1][1] = 0.0;
    out[1][2] = -v[0];
    out[2][0] = -v[1];
    out[2][1] = v[0];
    out[2][2] = 0.0;
}

double starcal_m3_det(const double m[3][3])
{
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
           m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

// ---- quaternions -------------------------------------------------------------------

void starcal_q_identity(double q[4])
{
    q[0] = 1.0;
    q[1] = 0.0;
    q[2] = 0.0;
    q[3] = 0.0;
}

void starcal_q_mul(const double a[4], const double b[4], double out[4])
{
    // Hamilton product: (a0 b0 - a.b, a0 b + b0 a + a x b).
    out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

void starcal_q_conj(const double q[4], double out[4])
{
    out[0] = q[0];
    out[1] = -q[1];
    out[2] = -q[2];
    out[3] = -q[3];
}

starcal_status_t starcal_q_normalize(const double q[4], double out[4])
{
    const double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (!(n > 0.0) || !isfinite(n)) {
        return STARCAL_ERR_MATH_DEGENERATE;
    }
    const double s = 1.0 / n;
    for (int i = 0; i < 4; ++i) {
        out[i] = q[i] * s;
    }
    return STARCAL_OK;
}

void starcal_q_rotate(const double q[4], const double v[3], double out[3])
{
    // v' = v + 2w (r x v) + 2 r x (r x v), equal to R(q) v for unit q.
    const double r[3] = {q[1], q[2], q[3]};
    double t[3];
    double u[3];
    starcal_v3_cross(r, v, t);
    starcal_v3_scale(t, 2.0, t);
    starcal_v3_cross(r, t, u);
    out[0] = v[0] + q[0] * t[0] + u[0];
    out[1] = v[1] + q[0] * t[1] + u[1];
    out[2] = v[2] + q[0] * t[2] + u[2];
}

void starcal_q_to_m3(const double q[4], double m[3][3])
{
    const double w = q[0];
    const double x = q[1];
    const double y = q[2];
    const double z = q[3];
    m[0][0] = w * w + x * x - y * y - z * z;
    m[0][1] = 2.0 * (x * y - w * z);
    m[0][2] = 2.0 * (x * z + w * y);
    m[1][0] = 2.0 * (x * y + w * z);
    m[1][1] = w * w - x * x + y * y - z * z;
    m[1][2] = 2.0 * (y * z - w * x);
    m[2][0] = 2.0 * (x * z - w * y);
    m[2][1] = 2.0 * (y * z + w * x);
    m[2][2] = w * w - x * x - y * y + z * z;
}

void starcal_q_canonical(const double q[4], double out[4])
{
    const double s = (q[0] < 0.0) ? -1.0 : 1.0;
    for (int i = 0; i < 4; ++i) {
        out[i] = s * q[i];
    }
}

void starcal_q_from_m3(const double m[3][3], double q[4])
{
    // Shepperd (1978): pivot on the largest of w^2, x^2, y^2, z^2 for full precision.
    const double tr = m[0][0] + m[1][1] + m[2][2];
    double t[4];
    if (tr >= m[0][0] && tr >= m[1][1] && tr >= m[2][2]) {
        const double w = 0.5 * sqrt(fmax(1.0 + tr, 0.0));
        const double k = 0.25 / w;
        t[0] = w;
        t[1] = (m[2][1] - m[1][2]) * k;
        t[2] = (m[0][2] - m[2][0]) * k;
        t[3] = (m[1][0] - m[0][1]) * k;
    } else if (m[0][0] >= m[1][1] && m[0][0] >= m[2][2]) {
        const double x = 0.5 * sqrt(fmax(1.0 + m[0][0] - m[1][1] - m[2][2], 0.0));
        const double k = 0.25 / x;
        t[0] = (m[2][1] - m[1][2]) * k;
        t[1] = x;
        t[2] = (m[0][1] + m[1][0]) * k;
        t[3] = (m[0][2] + m[2][0]) * k;
    } else if (m[1][1] >= m[2][2]) {
        const double y = 0.5 * sqrt(fmax(1.0 - m[0][0] + m[1][1] - m[2][2], 0.0));
        const double k = 0.25 / y;
        t[0] = (m[0][2] - m[2][0]) * k;
        t[1] = (m[0][1] + m[1][0]) * k;
        t[2] = y;
        t[3] = (m[1][2] + m[2][1]) * k;
    } else {
        const double z = 0.5 * sqrt(fmax(1.0 - m[0][0] - m[1][1] + m[2][2], 0.0));
        const double k = 0.25 / z;
        t[0] = (m[1][0] - m[0][1]) * k;
        t[1] = (m[0][2] + m[2][0]) * k;
        t[2] = (m[1][2] + m[2][1]) * k;
        t[3] = z;
    }
    double n[4];
    if (starcal_q_normalize(t, n) != STARCAL_OK) {
        STARCAL_ASSERT(0);
        starcal_q_identity(q);
        return;
    }
    starcal_q_canonical(n, q);
}

void starcal_q_exp(const double theta[3], double q[4])
{
    // q = (cos(|t|/2), sin(|t|/2) t/|t|). For |t| < 1e-4 the Taylor series to a^4 (a =
    // |t|/2) has a truncation error below a^6/720 < 2e-29.
    const double ang = starcal_v3_norm(theta);
    const double a = 0.5 * ang;
    double c;
    double s_over;
    if (ang < 1e-4) {
        const double a2 = a * a;
        c = 1.0 - a2 / 2.0 + a2 * a2 / 24.0;
        s_over = 0.5 * (1.0 - a2 / 6.0 + a2 * a2 / 120.0);
    } else {
        double s;
        starcal_sincos(a, &s, &c);
        s_over = s / ang;
    }
    q[0] = c;
    q[1] = theta[0] * s_over;
    q[2] = theta[1] * s_over;
    q[3] = theta[2] * s_over;
}

void starcal_q_log(const double q[4], double theta[3])
{
    // theta = 2 atan2(|r|, w) r/|r| with w >= 0 so that |theta| <= pi.
    double c[4];
    starcal_q_canonical(q, c);
    const double n = sqrt(c[1] * c[1] + c[2] * c[2] + c[3] * c[3]);
    double k;
    if (n < 1e-8 && c[0] > 0.5) {
        // 2 atan(n/w)/n = (2/w)(1 - n^2/(3 w^2) + ...): next term < 1e-32 relative.
        const double w = c[0];
        k = (2.0 / w) * (1.0 - (n * n) / (3.0 * w * w));
    } else {
        k = 2.0 * starcal_atan2(n, c[0]) / n;
    }
    theta[0] = c[1] * k;
    theta[1] = c[2] * k;
    theta[2] = c[3] * k;
}

void starcal_q_slerp(const double a[4], const double b[4], double t, double out[4])
{
    // slerp(a, b, t) = a (x) exp(t log(a* (x) b)); log takes the shorter arc.
    double ac[4];
    double d[4];
    double th[3];
    double e[4];
    starcal_q_conj(a, ac);
    starcal_q_mul(ac, b, d);
    starcal_q_log(d, th);
    starcal_v3_scale(th, t, th);
    starcal_q_exp(th, e);
    starcal_q_mul(a, e, out);
}

void starcal_m3_to_euler_zyx(const double m[3][3], double p[3])
{
    // C = Rz(p3) Ry(p2) Rx(p1): C20 = -sin p2, C21 = cos p2 sin p1, C22 = cos p2 cos p1,
    // C10 = sin p3 cos p2, C00 = cos p3 cos p2.
    p[1] = starcal_atan2(-m[2][0], sqrt(m[0][0] * m[0][0] + m[1][0] * m[1][0]));
    p[0] = starcal_atan2(m[2][1], m[2][2]);
    p[2] = starcal_atan2(m[1][0], m[0][0]);
}

void starcal_m3_from_euler_zyx(const double p[3], double m[3][3])
{
    double c1;
    double s1;
    double c2;
    double s2;
    double c3;
    double s3;
    starcal_sincos(p[0], &s1, &c1);
    starcal_sincos(p[1], &s2, &c2);
    starcal_sincos(p[2], &s3, &c3);
    m[0][0] = c3 * c2;
    m[0][1] = c3 * s2 * s1 - s3 * c1;
    m[0][2] = c3 * s2 * c1 + s3 * s1;
    m[1][0] = s3 * c2;
    m[1][1] = s3 * s2 * s1 + c3 * c1;
    m[1][2] = s3 * s2 * c1 - c3 * s1;
    m[2][0] = -s2;
    m[2][1] = c2 * s1;
    m[2][2] = c2 * c1;
}

// ---- small dense linear algebra ------------------------------------------------------

void starcal_mat_syr(size_t n, double *a, const double *x, double alpha)
{
    for (size_t i = 0; i < n; ++i) {
        const double ax = alpha * x[i];
        for (size_t j = 0; j < n; ++j) {
            a[i * n + j] += ax * x[j];
        }
    }
}

void starcal_mat_syrk(size_t n, size_t k, double *a, const double *j, double alpha)
{
    for (size_t r = 0; r < k; ++r) {
        starcal_mat_syr(n, a, j + r * n, alpha);
    }
}

starcal_status_t starcal_mat_cholesky(size_t n, double *a)
{
    // Cholesky-Banachiewicz, row by row (Golub & Van Loan, alg. 4.2.1).
    if (n == 0 || n > STARCAL_MAX_DENSE) {
        return STARCAL_ERR_RANGE;
    }
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j <= i; ++j) {
            double s = a[i * n + j];
            for (size_t k = 0; k < j; ++k) {
                s -= a[i * n + k] * a[j * n + k];
            }
            if (i == j) {
                if (!(s > 0.0) || !isfinite(s)) {
                    return STARCAL_ERR_MATH_NOT_POSDEF;
                }
                a[i * n + i] = sqrt(s);
            } else {
                a[i * n + j] = s / a[j * n + j];
            }
        }
        for (size_t j = i + 1; j < n; ++j) {
            a[i * n + j] = 0.0;
        }
    }
    return STARCAL_OK;
}

void starcal_mat_chol_solve(size_t n, const double *l, const double *b, double *x)
{
    // Forward L y = b, then back L^T x = y, in place in x.
    for (size_t i = 0; i < n; ++i) {
        double s = b[i];
        for (size_t k = 0; k < i; ++k) {
            s -= l[i * n + k] * x[k];
        }
        x[i] = s / l[i * n + i];
    }
    for (size_t ii = n; ii > 0; --ii) {
        const size_t i = ii - 1;
        double s = x[i];
        for (size_t k = i + 1; k < n; ++k) {
            s -= l[k * n + i] * x[k];
        }
        x[i] = s / l[i * n + i];
    }
}

void starcal_mat_chol_inverse(size_t n, const double *l, double *inv)
{
    double e[STARCAL_MAX_DENSE];
    for (size_t c = 0; c < n; ++c) {
        for (size_t i = 0; i < n; ++i) {
            e[i] = (i == c) ? 1.0 : 0.0;
        }
        starcal_mat_chol_solve(n, l, e, e);
        for (size_t i = 0; i < n; ++i) {
            inv[i * n + c] = e[i];
        }
    }
    // Symmetrise exactly.
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = i + 1; j < n; ++j) {
            const double m = 0.5 * (inv[i * n + j] + inv[j * n + i]);
            inv[i * n + j] = m;
            inv[j * n + i] = m;
        }
    }
}

starcal_status_t starcal_mat_ldlt(size_t n, double *a)
{
    if (n == 0 || n > STARCAL_MAX_DENSE) {
        return STARCAL_ERR_RANGE;
    }
    for (size_t j = 0; j < n; ++j) {
        double d = a[j * n + j];
        for (size_t k = 0; k < j; ++k) {
            d -= a[j * n + k] * a[j * n + k] * a[k * n + k];
        }
        if (!(fabs(d) > 1e-300) || !isfinite(d)) {
            return STARCAL_ERR_MATH_SINGULAR;
        }
        a[j * n + j] = d;
        for (size_t i = j + 1; i < n; ++i) {
            double s = a[i * n + j];
            for (size_t k = 0; k < j; ++k) {
                s -= a[i * n + k] * a[j * n + k] * a[k * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    return STARCAL_OK;
}

void starcal_mat_ldlt_solve(size_t n, const double *ld, const double *b, double *x)
{
    for (size_t i = 0; i < n; ++i) {
        double s = b[i];
        for (size_t k = 0; k < i; ++k) {
            s -= ld[i * n + k] * x[k];
        }
        x[i] = s;
    }
    for (size_t i = 0; i < n; ++i) {
        x[i] /= ld[i * n + i];
    }
    for (size_t ii = n; ii > 0; --ii) {
        const size_t i = ii - 1;
        double s = x[i];
        for (size_t k = i + 1; k < n; ++k) {
            s -= ld[k * n + i] * x[k];
        }
        x[i] = s;
    }
}

starcal_status_t starcal_mat_sym_eig(size_t n, double *a, double *evals, double *evecs)
{
    // Cyclic Jacobi (Golub & Van Loan, alg. 8.5.3) with the stable rotation of
    // Rutishauser; quadratically convergent, bounded by 60 sweeps.
    if (n == 0 || n > STARCAL_MAX_DENSE) {
        return STARCAL_ERR_RANGE;
    }
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < n; ++j) {
            evecs[i * n + j] = (i == j) ? 1.0 : 0.0;
        }
    }
    starcal_status_t st = STARCAL_ERR_MATH_NOT_CONVERGED;
    for (int sweep = 0; sweep < 60; ++sweep) {
        double off = 0.0;
        double diag = 0.0;
        for (size_t i = 0; i < n; ++i) {
            diag += a[i * n + i] * a[i * n + i];
            for (size_t j = i + 1; j < n; ++j) {
                off += a[i * n + j] * a[i * n + j];
            }
        }
        if (!isfinite(off) || !isfinite(diag)) {
            break;
        }
        if (off <= 1e-30 * diag || off == 0.0) {
            st = STARCAL_OK;
            break;
        }
        for (size_t p = 0; p + 1 < n; ++p) {
            for (size_t q = p + 1; q < n; ++q) {
                const double apq = a[p * n + q];
                if (apq == 0.0) {
                    continue;
                }
                const double theta = (a[q * n + q] - a[p * n + p]) / (2.0 * apq);
                const double t = ((theta >= 0.0) ? 1.0 : -1.0) /
                                 (fabs(theta) + sqrt(theta * theta + 1.0));
                const double c = 1.0 / sqrt(t * t + 1.0);
                const double s = t * c;
                for (size_t k = 0; k < n; ++k) {
                    const double akp = a[k * n + p];
                    const double akq = a[k * n + q];
                    a[k * n + p] = c * akp - s * akq;
                    a[k * n + q] = s * akp + c * akq;
                }
                for (size_t k = 0; k < n; ++k) {
                    const double apk = a[p * n + k];
                    const double aqk = a[q * n + k];
                    a[p * n + k] = c * apk - s * aqk;
                    a[q * n + k] = s * apk + c * aqk;
                }
                for (size_t k = 0; k < n; ++k) {
                    const double vkp = evecs[k * n + p];
                    const double vkq = evecs[k * n + q];
                    evecs[k * n + p] = c * vkp - s * vkq;
                    evecs[k * n + q] = s * vkp + c * vkq;
                }
            }
        }
    }
    for (size_t i = 0; i < n; ++i) {
        evals[i] = a[i * n + i];
    }
    // Selection sort ascending, swapping eigenvector columns along (n <= 64).
    for (size_t i = 0; i + 1 < n; ++i) {
        size_t m = i;
        for (size_t j = i + 1; j < n; ++j) {
            if (evals[j] < evals[m]) {
                m = j;
            }
        }
        if (m != i) {
            const double t = evals[i];
            evals[i] = evals[m];
            evals[m] = t;
            for (size_t k = 0; k < n; ++k) {
                const double v = evecs[k * n + i];
                evecs[k * n + i] = evecs[k * n + m];
                evecs[k * n + m] = v;
            }
        }
    }
    return st;
}
