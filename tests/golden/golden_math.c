// Golden battery of lib/math: quaternion algebra, exp/log (incl. the small-angle series
// and pi), slerp, Euler angles, and the dense solvers on fixed random SPD systems.
// exp/log/slerp/Euler/angle go through lib's own sin, cos and atan2 (lib/src/elem.c) and
// are compared bit for bit like everything else.
#include "golden.h"
#include "sc_test.h"
#include "starcal_math.h"

#define N_QUAT 64
#define N_EXP 16

void sc_golden_battery_math(void);

static void random_q(sc_rng_t *r, double q[4])
{
    double t[4];
    for (int i = 0; i < 4; ++i) {
        t[i] = sc_rng_range(r, -1.0, 1.0);
    }
    sc_golden_i64("q_normalize.status", starcal_q_normalize(t, q));
}

// A = B B^T + n I with B uniform in [-1, 1]: symmetric positive definite.
static void random_spd(sc_rng_t *r, size_t n, double *a)
{
    static double b[STARCAL_MAX_DENSE * STARCAL_MAX_DENSE];
    for (size_t i = 0; i < n * n; ++i) {
        b[i] = sc_rng_range(r, -1.0, 1.0);
    }
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < n; ++j) {
            double s = (i == j) ? (double)n : 0.0;
            for (size_t k = 0; k < n; ++k) {
                s += b[i * n + k] * b[j * n + k];
            }
            a[i * n + j] = s;
        }
    }
}

static void quaternions(void)
{
    sc_rng_t r = {0x601DE1u};
    char key[64];
    for (unsigned n = 0; n < N_QUAT; ++n) {
        double a[4];
        double b[4];
        double ab[4];
        double ac[4];
        double m[3][3];
        double qm[4];
        double v[3];
        double rv[3];
        double th[3];
        double sl[4];
        double eu[3];
        double me[3][3];
        random_q(&r, a);
        random_q(&r, b);
        starcal_q_mul(a, b, ab);
        sc_golden_f64s(sc_golden_key(key, "q_mul", n), ab, 4);
        starcal_q_conj(a, ac);
        starcal_q_to_m3(a, m);
        sc_golden_f64s(sc_golden_key(key, "q_to_m3", n), &m[0][0], 9);
        starcal_q_from_m3(m, qm);
        sc_golden_f64s(sc_golden_key(key, "q_from_m3", n), qm, 4);
        for (int i = 0; i < 3; ++i) {
            v[i] = sc_rng_range(&r, -2.0, 2.0);
        }
        starcal_q_rotate(a, v, rv);
        sc_golden_f64s(sc_golden_key(key, "q_rotate", n), rv, 3);
        starcal_q_log(a, th);
        sc_golden_f64s(sc_golden_key(key, "q_log", n), th, 3);
        starcal_q_slerp(a, b, sc_rng_uniform(&r), sl);
        sc_golden_f64s(sc_golden_key(key, "q_slerp", n), sl, 4);
        starcal_m3_to_euler_zyx(m, eu);
        sc_golden_f64s(sc_golden_key(key, "euler_zyx", n), eu, 3);
        // Exact inputs (not eu, which already carries atan2's last bit).
        const double p_rad[3] = {sc_rng_range(&r, -3.0, 3.0), sc_rng_range(&r, -1.5, 1.5),
                                 sc_rng_range(&r, -3.0, 3.0)};
        starcal_m3_from_euler_zyx(p_rad, me);
        sc_golden_f64s(sc_golden_key(key, "from_euler_zyx", n), &me[0][0], 9);
        sc_golden_f64(sc_golden_key(key, "m3_det", n), starcal_m3_det(m));
        sc_golden_f64(sc_golden_key(key, "v3_angle", n), starcal_v3_angle(v, rv));
    }
}

static void exp_log_edges(void)
{
    // Rotation angles across the series branch (1e-4), tiny, and up to pi.
    static const double angles_rad[N_EXP] = {0.0,    1e-12, 1e-9,  1e-6, 5e-5, 9.99e-5,
                                             1e-4,   1.01e-4, 1e-3, 0.1,  0.5,  1.0,
                                             2.0,    3.0,   3.14159, STARCAL_PI};
    const double axis[3] = {0.48, -0.6, 0.64};
    char key[64];
    for (unsigned i = 0; i < N_EXP; ++i) {
        double th[3];
        double q[4];
        double back[3];
        starcal_v3_scale(axis, angles_rad[i], th);
        starcal_q_exp(th, q);
        if (angles_rad[i] < 1e-4) {
            // The series branch: arithmetic only, so bit-identical.
            sc_golden_f64s(sc_golden_key(key, "q_exp_series", i), q, 4);
        } else {
            sc_golden_f64s(sc_golden_key(key, "q_exp", i), q, 4);
        }
        starcal_q_log(q, back);
        sc_golden_f64s(sc_golden_key(key, "q_log_exp", i), back, 3);
    }
}

static void solvers(void)
{
    static const size_t dims[] = {3, 7, 16, STARCAL_MAX_DENSE};
    sc_rng_t r = {0xC401u};
    char key[64];
    for (unsigned d = 0; d < sizeof dims / sizeof dims[0]; ++d) {
        const size_t n = dims[d];
        static double a[STARCAL_MAX_DENSE * STARCAL_MAX_DENSE];
        static double l[STARCAL_MAX_DENSE * STARCAL_MAX_DENSE];
        static double ld[STARCAL_MAX_DENSE * STARCAL_MAX_DENSE];
        static double inv[STARCAL_MAX_DENSE * STARCAL_MAX_DENSE];
        double b[STARCAL_MAX_DENSE];
        double x[STARCAL_MAX_DENSE];
        random_spd(&r, n, a);
        for (size_t i = 0; i < n; ++i) {
            b[i] = sc_rng_range(&r, -10.0, 10.0);
        }
        for (size_t i = 0; i < n * n; ++i) {
            l[i] = a[i];
            ld[i] = a[i];
        }
        sc_golden_i64(sc_golden_key(key, "cholesky.status", d), starcal_mat_cholesky(n, l));
        sc_golden_f64s(sc_golden_key(key, "cholesky.l", d), l, n * n);
        starcal_mat_chol_solve(n, l, b, x);
        sc_golden_f64s(sc_golden_key(key, "chol_solve", d), x, n);
        starcal_mat_chol_inverse(n, l, inv);
        sc_golden_f64s(sc_golden_key(key, "chol_inverse", d), inv, n * n);
        sc_golden_i64(sc_golden_key(key, "ldlt.status", d), starcal_mat_ldlt(n, ld));
        starcal_mat_ldlt_solve(n, ld, b, x);
        sc_golden_f64s(sc_golden_key(key, "ldlt_solve", d), x, n);
        // Rank-1 and rank-k updates on the same matrix.
        starcal_mat_syr(n, a, b, 0.25);
        starcal_mat_syrk(n, 1, a, b, -0.125);
        sc_golden_f64s(sc_golden_key(key, "syr_syrk", d), a, n * n);
    }
    // Jacobi eigen-decomposition, 3x3 and 4x4.
    for (unsigned n = 3; n <= 4; ++n) {
        double a[16];
        double evals[4];
        double evecs[16];
        random_spd(&r, n, a);
        sc_golden_i64(sc_golden_key(key, "sym_eig.status", n),
                      starcal_mat_sym_eig(n, a, evals, evecs));
        sc_golden_f64s(sc_golden_key(key, "sym_eig.values", n), evals, n);
        sc_golden_f64s(sc_golden_key(key, "sym_eig.vectors", n), evecs, n * n);
    }
}

void sc_golden_battery_math(void)
{
    quaternions();
    exp_log_edges();
    solvers();
}
