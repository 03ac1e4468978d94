// Unit tests of lib/attitude: both solvers against simulated truth, against each other on
// the few-star noisy problems where QUEST-type solvers lose accuracy, covariance
// consistency over many noisy trials, and every degenerate input's status.
#include "sc_test.h"

#include <string.h>

#include "starcal_attitude.h"
#include "starcal_math.h"

#define TOL_EXACT_RAD 1e-11     // noise-free recovery of the true attitude
#define TOL_AGREE_SIGMA 1e-5    // ESOQ-2 vs q-method in units of the attitude sigma
#define TOL_AGREE_RAD 1e-8      // ... or absolutely (2 mas), whichever is looser
#define TOL_COV_REL 1e-9        // returned covariance times the test's own F = E
#define TOL_LOSS_REL 1e-9       // ESOQ-2 loss vs q-method loss
#define N_TRUTH 300
#define N_NOISY 400
#define N_NEES 2000
#define MAX_OBS 24
#define PI_ STARCAL_PI

static double gauss(sc_rng_t *r)
{
    // Box-Muller; u1 in (0, 1].
    const double u1 = 1.0 - sc_rng_uniform(r);
    const double u2 = sc_rng_uniform(r);
    return sqrt(-2.0 * log(u1)) * cos(2.0 * PI_ * u2);
}

static void random_q(sc_rng_t *r, double q[4])
{
    double t[4];
    for (int i = 0; i < 4; ++i) {
        t[i] = gauss(r);
    }
    assert_int_equal(starcal_q_normalize(t, q), STARCAL_OK);
}

static void random_unit(sc_rng_t *r, double u[3])
{
    double t[3] = {gauss(r), gauss(r), gauss(r)};
    assert_int_equal(starcal_v3_normalize(t, u), STARCAL_OK);
}

// A unit vector within half_angle of the axis a (uniform in the cap).
static void random_in_cone(sc_rng_t *r, const double a[3], double half_angle, double u[3])
{
    double p[3];
    double e1[3];
    double e2[3];
    random_unit(r, p);
    starcal_v3_cross(a, p, e1);
    assert_int_equal(starcal_v3_normalize(e1, e1), STARCAL_OK);
    starcal_v3_cross(a, e1, e2);
    const double cmin = cos(half_angle);
    const double c = cmin + (1.0 - cmin) * sc_rng_uniform(r);
    const double s = sqrt(1.0 - c * c);
    const double phi = 2.0 * PI_ * sc_rng_uniform(r);
    for (int i = 0; i < 3; ++i) {
        u[i] = c * a[i] + s * (cos(phi) * e1[i] + sin(phi) * e2[i]);
    }
}

// Measured b = normalize(C r + sigma (n1 e1 + n2 e2)), e1, e2 perpendicular to C r.
static void make_obs(sc_rng_t *r, const double q_si[4], const double r_i[3], double sigma,
                     starcal_attitude_obs_t *o)
{
    double b[3];
    starcal_q_rotate(q_si, r_i, b);
    double p[3];
    double e1[3];
    double e2[3];
    random_unit(r, p);
    starcal_v3_cross(b, p, e1);
    assert_int_equal(starcal_v3_normalize(e1, e1), STARCAL_OK);
    starcal_v3_cross(b, e1, e2);
    const double n1 = sigma * gauss(r);
    const double n2 = sigma * gauss(r);
    double bn[3];
    for (int i = 0; i < 3; ++i) {
        bn[i] = b[i] + n1 * e1[i] + n2 * e2[i];
    }
    assert_int_equal(starcal_v3_normalize(bn, o->b_s), STARCAL_OK);
    memcpy(o->r_i, r_i, sizeof o->r_i);
    o->sigma_rad = sigma;
}

// Rotation angle between two attitudes [rad], accurate at small angles:
// 2 atan2(|vec(dq)|, |w(dq)|) with dq = a (x) b^-1.
static double q_angle(const double a[4], const double b[4])
{
    double bc[4];
    double dq[4];
    starcal_q_conj(b, bc);
    starcal_q_mul(a, bc, dq);
    const double v = sqrt(dq[1] * dq[1] + dq[2] * dq[2] + dq[3] * dq[3]);
    return 2.0 * atan2(v, fabs(dq[0]));
}

// A field of n stars within half_fov of a random boresight seen at attitude q.
static void make_field(sc_rng_t *r, const double q_si[4], size_t n, double half_fov,
                       double sigma_lo, double sigma_hi, starcal_attitude_obs_t *obs)
{
    const double z_s[3] = {0.0, 0.0, 1.0};
    double bore_i[3];
    starcal_q_rotate((const double[4]){q_si[0], -q_si[1], -q_si[2], -q_si[3]}, z_s, bore_i);
    for (size_t k = 0; k < n; ++k) {
        double r_i[3];
        random_in_cone(r, bore_i, half_fov, r_i);
        make_obs(r, q_si, r_i, sc_rng_range(r, sigma_lo, sigma_hi), &obs[k]);
    }
}

static void test_noise_free_truth(void **state)
{
    (void)state;
    sc_rng_t r = {0xA771u};
    static starcal_attitude_obs_t obs[MAX_OBS];
    for (int t = 0; t < N_TRUTH; ++t) {
        double q[4];
        random_q(&r, q);
        // Include rotations near identity and near 180 degrees (QUEST's Gibbs-vector
        // singularity) explicitly.
        if (t % 10 == 1) {
            const double th[3] = {1e-9 * gauss(&r), 1e-9 * gauss(&r), 0.0};
            starcal_q_exp(th, q);
        } else if (t % 10 == 2) {
            double ax[3];
            random_unit(&r, ax);
            const double th[3] = {PI_ * ax[0], PI_ * ax[1], PI_ * ax[2]};
            starcal_q_exp(th, q);
        }
        const size_t n = 2u + (size_t)(t % 12);
        make_field(&r, q, n, 0.15, 1.0, 1.0, obs);
        for (int i = 0; i < (int)n; ++i) {
            starcal_q_rotate(q, obs[i].r_i, obs[i].b_s); // exact
            obs[i].sigma_rad = 1e-4;
        }
        for (int m = 0; m < 2; ++m) {
            starcal_attitude_result_t res;
            assert_int_equal(starcal_attitude_solve(obs, n, (starcal_attitude_method_t)m, &res),
                             STARCAL_OK);
            if (!(q_angle(res.q_si, q) < TOL_EXACT_RAD)) {
                fail_msg("trial %d method %d n %d: error %.3g rad (fallback %u)", t, m, (int)n,
                         q_angle(res.q_si, q), (unsigned)res.fallback);
            }
            assert_true(res.q_si[0] >= 0.0);
            assert_int_equal((int)res.n_obs, (int)n);
        }
    }
}

// ESOQ-2 against the q-method on noisy two- and three-star problems (large sigma, small
// separations): the cases where QUEST's Newton on the quartic meets a nearly double root.
static void test_esoq2_matches_qmethod_few_stars(void **state)
{
    (void)state;
    sc_rng_t r = {0xE5020u};
    starcal_attitude_obs_t obs[4];
    int fallbacks = 0;
    double worst = 0.0;
    for (int t = 0; t < N_NOISY; ++t) {
        double q[4];
        random_q(&r, q);
        const size_t n = 2u + (size_t)(t % 3);
        // Separation from 0.5 degree to 15 degrees, noise up to 1/20 of it.
        const double half = (0.5 + 14.5 * sc_rng_uniform(&r)) * PI_ / 360.0;
        const double sigma = half * 0.05 * sc_rng_uniform(&r) + 1e-6;
        make_field(&r, q, n, half, sigma, sigma * 3.0, obs);
        starcal_attitude_result_t rd;
        starcal_attitude_result_t re;
        const starcal_status_t sd = starcal_attitude_solve(obs, n, STARCAL_ATTITUDE_DAVENPORT, &rd);
        const starcal_status_t se = starcal_attitude_solve(obs, n, STARCAL_ATTITUDE_ESOQ2, &re);
        assert_int_equal(sd, se);
        if (sd != STARCAL_OK) {
            assert_int_equal(sd, STARCAL_ERR_ATTITUDE_DEGENERATE);
            continue;
        }
        fallbacks += (int)re.fallback;
        // Both are optimal: same attitude, same loss. The attitude is only determined to
        // its own sigma (weak axes of a few-star problem are poorly conditioned for any
        // eigen-solver), so agreement is judged in units of that sigma: the Mahalanobis
        // distance sqrt(d^T F d) of the difference, F = sum a_k (E - b b^T) from the test.
        double f[3][3] = {{0.0}};
        for (size_t k = 0; k < n; ++k) {
            const double a = 1.0 / (obs[k].sigma_rad * obs[k].sigma_rad);
            for (int i = 0; i < 3; ++i) {
                for (int j = 0; j < 3; ++j) {
                    f[i][j] += a * (((i == j) ? 1.0 : 0.0) - obs[k].b_s[i] * obs[k].b_s[j]);
                }
            }
        }
        double dc[4];
        double dq[4];
        double d[3];
        double fd[3];
        starcal_q_conj(rd.q_si, dc);
        starcal_q_mul(re.q_si, dc, dq);
        starcal_q_log(dq, d);
        starcal_m3_mulv((const double(*)[3])f, d, fd);
        const double maha = sqrt(starcal_v3_dot(d, fd));
        worst = (maha > worst) ? maha : worst;
        if (!(maha < TOL_AGREE_SIGMA || q_angle(rd.q_si, re.q_si) < TOL_AGREE_RAD)) {
            fail_msg("trial %d n %d: ESOQ-2 vs q-method %.3g rad = %.3g sigma (fallback %u)",
                     t, (int)n, q_angle(rd.q_si, re.q_si), maha, (unsigned)re.fallback);
        }
        SC_ASSERT_NEAR(re.loss, rd.loss, TOL_LOSS_REL * (rd.loss + 1.0));
    }
    print_message("ESOQ-2 fell back to the q-method in %d of %d few-star problems; worst "
                  "difference %.3g sigma\n", fallbacks, N_NOISY, worst);
}

// The covariance is F^-1 and the normalised errors dtheta^T F dtheta are chi^2(3):
// mean 3, per-axis normalised variance 1, within sampling error.
static void test_covariance_consistency(void **state)
{
    (void)state;
    sc_rng_t r = {0xC0Bu};
    static starcal_attitude_obs_t obs[MAX_OBS];
    for (int m = 0; m < 2; ++m) {
        double nees_sum = 0.0;
        double chi_sum = 0.0;
        double dof_sum = 0.0;
        double axis_sum[3] = {0.0, 0.0, 0.0};
        int fallbacks = 0;
        for (int t = 0; t < N_NEES; ++t) {
            double q[4];
            random_q(&r, q);
            const size_t n = 3u + (size_t)(t % 13);
            make_field(&r, q, n, 7.5 * PI_ / 180.0, 2e-5, 1e-4, obs);
            starcal_attitude_result_t res;
            assert_int_equal(starcal_attitude_solve(obs, n, (starcal_attitude_method_t)m, &res),
                             STARCAL_OK);
            // Independent information matrix from the measured directions.
            double f[3][3] = {{0.0}};
            for (size_t k = 0; k < n; ++k) {
                const double a = 1.0 / (obs[k].sigma_rad * obs[k].sigma_rad);
                for (int i = 0; i < 3; ++i) {
                    for (int j = 0; j < 3; ++j) {
                        f[i][j] += a * (((i == j) ? 1.0 : 0.0) - obs[k].b_s[i] * obs[k].b_s[j]);
                    }
                }
            }
            for (int i = 0; i < 3; ++i) {
                for (int j = 0; j < 3; ++j) {
                    double pf = 0.0;
                    for (int k = 0; k < 3; ++k) {
                        pf += res.cov_rad2[i][k] * f[k][j];
                    }
                    SC_ASSERT_NEAR(pf, (i == j) ? 1.0 : 0.0, TOL_COV_REL * 10.0);
                }
            }
            // dtheta with C_est = exp([dtheta x]) C_true: q_est (x) q_true^-1 = exp(dtheta).
            double qc[4];
            double dq[4];
            double dth[3];
            starcal_q_conj(q, qc);
            starcal_q_mul(res.q_si, qc, dq);
            starcal_q_log(dq, dth);
            double fd[3];
            starcal_m3_mulv((const double(*)[3])f, dth, fd);
            nees_sum += starcal_v3_dot(dth, fd);
            for (int i = 0; i < 3; ++i) {
                axis_sum[i] += dth[i] * dth[i] / res.cov_rad2[i][i];
            }
            chi_sum += 2.0 * res.loss;
            fallbacks += (int)res.fallback;
            dof_sum += 2.0 * (double)n - 3.0;
        }
        const double nees = nees_sum / N_NEES;
        // chi^2(3) has variance 6: 4 sigma of the mean of N_NEES samples.
        const double tol_nees = 4.0 * sqrt(6.0 / N_NEES);
        SC_ASSERT_NEAR(nees, 3.0, tol_nees);
        for (int i = 0; i < 3; ++i) {
            // chi^2(1) has variance 2.
            SC_ASSERT_NEAR(axis_sum[i] / N_NEES, 1.0, 4.0 * sqrt(2.0 / N_NEES));
        }
        // 2J ~ chi^2(2n - 3): the sum over trials has variance 2 * dof_sum.
        SC_ASSERT_NEAR(chi_sum, dof_sum, 4.0 * sqrt(2.0 * dof_sum));
        print_message("method %d: mean NEES %.4f (expect 3 +- %.3f), 2J/dof %.4f, "
                      "%d fallbacks\n", m, nees, tol_nees, chi_sum / dof_sum, fallbacks);
    }
}

static void test_degenerate_inputs(void **state)
{
    (void)state;
    sc_rng_t r = {77u};
    starcal_attitude_obs_t obs[4];
    double q[4];
    random_q(&r, q);
    make_field(&r, q, 4, 0.1, 1e-4, 1e-4, obs);
    starcal_attitude_result_t res;
    starcal_attitude_result_t guard;
    memset(&res, 0x5A, sizeof res);
    memcpy(&guard, &res, sizeof res);
    assert_int_equal(starcal_attitude_solve(NULL, 4, STARCAL_ATTITUDE_ESOQ2, &res),
                     STARCAL_ERR_NULL);
    assert_int_equal(starcal_attitude_solve(obs, 4, STARCAL_ATTITUDE_ESOQ2, NULL),
                     STARCAL_ERR_NULL);
    assert_int_equal(starcal_attitude_solve(obs, 1, STARCAL_ATTITUDE_ESOQ2, &res),
                     STARCAL_ERR_ATTITUDE_TOO_FEW);
    assert_int_equal(starcal_attitude_solve(obs, 0, STARCAL_ATTITUDE_DAVENPORT, &res),
                     STARCAL_ERR_ATTITUDE_TOO_FEW);
    assert_int_equal(starcal_attitude_solve(obs, 4, (starcal_attitude_method_t)7, &res),
                     STARCAL_ERR_RANGE);
    starcal_attitude_obs_t bad[4];
    memcpy(bad, obs, sizeof bad);
    bad[2].sigma_rad = 0.0;
    assert_int_equal(starcal_attitude_solve(bad, 4, STARCAL_ATTITUDE_ESOQ2, &res),
                     STARCAL_ERR_RANGE);
    bad[2].sigma_rad = -1e-4;
    assert_int_equal(starcal_attitude_solve(bad, 4, STARCAL_ATTITUDE_ESOQ2, &res),
                     STARCAL_ERR_RANGE);
    bad[2].sigma_rad = NAN;
    assert_int_equal(starcal_attitude_solve(bad, 4, STARCAL_ATTITUDE_ESOQ2, &res),
                     STARCAL_ERR_NONFINITE);
    memcpy(bad, obs, sizeof bad);
    bad[1].b_s[1] = INFINITY;
    assert_int_equal(starcal_attitude_solve(bad, 4, STARCAL_ATTITUDE_DAVENPORT, &res),
                     STARCAL_ERR_NONFINITE);
    memcpy(bad, obs, sizeof bad);
    bad[3].r_i[0] = bad[3].r_i[1] = bad[3].r_i[2] = 0.0;
    assert_int_equal(starcal_attitude_solve(bad, 4, STARCAL_ATTITUDE_ESOQ2, &res),
                     STARCAL_ERR_MATH_DEGENERATE);
    // All measured directions parallel: rotation about them unobservable.
    memcpy(bad, obs, sizeof bad);
    for (int k = 1; k < 4; ++k) {
        memcpy(bad[k].b_s, bad[0].b_s, sizeof bad[0].b_s);
        memcpy(bad[k].r_i, bad[0].r_i, sizeof bad[0].r_i);
    }
    assert_int_equal(starcal_attitude_solve(bad, 4, STARCAL_ATTITUDE_ESOQ2, &res),
                     STARCAL_ERR_ATTITUDE_DEGENERATE);
    assert_int_equal(starcal_attitude_solve(bad, 4, STARCAL_ATTITUDE_DAVENPORT, &res),
                     STARCAL_ERR_ATTITUDE_DEGENERATE);
    // Nothing was written on any failure.
    assert_memory_equal(&res, &guard, sizeof res);
    // Two stars are enough when they are apart; the inputs were not modified.
    starcal_attitude_obs_t copy[4];
    memcpy(copy, obs, sizeof copy);
    assert_int_equal(starcal_attitude_solve(obs, 2, STARCAL_ATTITUDE_ESOQ2, &res), STARCAL_OK);
    assert_memory_equal(copy, obs, sizeof copy);
}

// Unnormalised input vectors give the same answer as unit ones; scaling all sigmas
// scales the covariance by the square and leaves the attitude unchanged.
static void test_invariances(void **state)
{
    (void)state;
    sc_rng_t r = {0xBEEFu};
    starcal_attitude_obs_t obs[8];
    starcal_attitude_obs_t obs2[8];
    double q[4];
    random_q(&r, q);
    make_field(&r, q, 8, 0.12, 3e-5, 9e-5, obs);
    memcpy(obs2, obs, sizeof obs2);
    for (int k = 0; k < 8; ++k) {
        starcal_v3_scale(obs2[k].b_s, 3.5 + k, obs2[k].b_s);
        starcal_v3_scale(obs2[k].r_i, 0.25, obs2[k].r_i);
        obs2[k].sigma_rad *= 10.0;
    }
    for (int m = 0; m < 2; ++m) {
        starcal_attitude_result_t a;
        starcal_attitude_result_t b;
        assert_int_equal(starcal_attitude_solve(obs, 8, (starcal_attitude_method_t)m, &a), STARCAL_OK);
        assert_int_equal(starcal_attitude_solve(obs2, 8, (starcal_attitude_method_t)m, &b), STARCAL_OK);
        assert_true(q_angle(a.q_si, b.q_si) < TOL_EXACT_RAD);
        for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) {
                SC_ASSERT_NEAR(b.cov_rad2[i][j], 100.0 * a.cov_rad2[i][j],
                               TOL_COV_REL * 100.0 * a.cov_rad2[i][i]);
            }
        }
        SC_ASSERT_NEAR(b.loss * 100.0, a.loss, TOL_LOSS_REL * (a.loss + 1.0));
    }
}

// starcal_attitude_solve_q: the quaternion of starcal_attitude_solve bit for bit (both
// methods, 2..MAX_OBS stars, narrow and wide fields, noisy), and the same status on every
// rejected input, in particular on pairs of stars swept through the condition threshold
// (separations from 0.3 to 30 arcsec around the ~3 arcsec of STARCAL_ATTITUDE_MIN_RCOND).
#define N_SOLVE_Q 300
#define ARCSEC_ (PI_ / 648000.0)
static void test_solve_q_matches_solve(void **state)
{
    (void)state;
    sc_rng_t r = {4242u};
    starcal_attitude_obs_t obs[MAX_OBS];
    starcal_attitude_result_t res;
    double q[4];
    double qq[4];
    for (int t = 0; t < N_SOLVE_Q; ++t) {
        random_q(&r, q);
        const size_t n = 2u + (size_t)(t % (MAX_OBS - 1));
        const double fov = (t % 2) ? 0.01 : 0.3;
        make_field(&r, q, n, fov, 1e-5, 1e-4, obs);
        for (int m = 0; m < 2; ++m) {
            const starcal_attitude_method_t meth =
                m ? STARCAL_ATTITUDE_ESOQ2 : STARCAL_ATTITUDE_DAVENPORT;
            const starcal_status_t st = starcal_attitude_solve(obs, n, meth, &res);
            memset(qq, 0x5A, sizeof qq);
            assert_int_equal(starcal_attitude_solve_q(obs, n, meth, qq), st);
            if (st == STARCAL_OK) {
                assert_memory_equal(qq, res.q_si, sizeof qq);
            }
        }
    }
    // Two stars d apart: degenerate below the threshold, the same verdict from both.
    int n_degenerate = 0;
    int n_ok = 0;
    for (int t = 0; t < 200; ++t) {
        random_q(&r, q);
        const double d = 0.3 * ARCSEC_ * pow(100.0, (double)t / 199.0);
        double a[3];
        double b[3];
        random_unit(&r, a);
        random_in_cone(&r, a, d, b);
        make_obs(&r, q, a, 1e-9, &obs[0]);
        make_obs(&r, q, b, 1e-9, &obs[1]);
        const starcal_status_t st = starcal_attitude_solve(obs, 2, STARCAL_ATTITUDE_ESOQ2, &res);
        assert_int_equal(starcal_attitude_solve_q(obs, 2, STARCAL_ATTITUDE_ESOQ2, qq), st);
        n_degenerate += (st == STARCAL_ERR_ATTITUDE_DEGENERATE) ? 1 : 0;
        n_ok += (st == STARCAL_OK) ? 1 : 0;
        if (st == STARCAL_OK) {
            assert_memory_equal(qq, res.q_si, sizeof qq);
        }
    }
    assert_true(n_degenerate > 0); // the sweep does reach both sides of the threshold
    assert_true(n_ok > 0);
    // Argument errors as starcal_attitude_solve's.
    make_field(&r, q, 4, 0.1, 1e-4, 1e-4, obs);
    assert_int_equal(starcal_attitude_solve_q(NULL, 4, STARCAL_ATTITUDE_ESOQ2, qq),
                     STARCAL_ERR_NULL);
    assert_int_equal(starcal_attitude_solve_q(obs, 4, STARCAL_ATTITUDE_ESOQ2, NULL),
                     STARCAL_ERR_NULL);
    assert_int_equal(starcal_attitude_solve_q(obs, 1, STARCAL_ATTITUDE_ESOQ2, qq),
                     STARCAL_ERR_ATTITUDE_TOO_FEW);
    assert_int_equal(starcal_attitude_solve_q(obs, 4, (starcal_attitude_method_t)7, qq),
                     STARCAL_ERR_RANGE);
    obs[1].b_s[0] = NAN;
    assert_int_equal(starcal_attitude_solve_q(obs, 4, STARCAL_ATTITUDE_ESOQ2, qq),
                     STARCAL_ERR_NONFINITE);
    // All four parallel.
    make_field(&r, q, 4, 0.1, 1e-4, 1e-4, obs);
    for (int k = 1; k < 4; ++k) {
        memcpy(obs[k].b_s, obs[0].b_s, sizeof obs[0].b_s);
        memcpy(obs[k].r_i, obs[0].r_i, sizeof obs[0].r_i);
    }
    assert_int_equal(starcal_attitude_solve_q(obs, 4, STARCAL_ATTITUDE_ESOQ2, qq),
                     STARCAL_ERR_ATTITUDE_DEGENERATE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_noise_free_truth),
        cmocka_unit_test(test_esoq2_matches_qmethod_few_stars),
        cmocka_unit_test(test_covariance_consistency),
        cmocka_unit_test(test_degenerate_inputs),
        cmocka_unit_test(test_invariances),
        cmocka_unit_test(test_solve_q_matches_solve),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
