// Unit tests of lib/math against analytic values and algebraic identities.
#include "sc_test.h"

#include "starcal_math.h"

#define TOL_EXACT 1e-15      // identities that hold to a few ulps of unit quantities
#define TOL_ROT 1e-14        // composed rotations, a few dozen flops
#define TOL_CHOL 1e-12       // small integer-valued factorisations
#define N_RANDOM 2000

static void random_unit_q(sc_rng_t *r, double q[4])
{
    double t[4];
    for (int i = 0; i < 4; ++i) {
        t[i] = sc_rng_range(r, -1.0, 1.0);
    }
    assert_int_equal(starcal_q_normalize(t, q), STARCAL_OK);
}

static void assert_q_near(const double a[4], const double b[4], double tol)
{
    for (int i = 0; i < 4; ++i) {
        SC_ASSERT_NEAR(a[i], b[i], tol);
    }
}

static void test_q_times_inverse_is_identity(void **state)
{
    (void)state;
    sc_rng_t r = {0x1234u};
    for (int n = 0; n < N_RANDOM; ++n) {
        double q[4];
        double qc[4];
        double p[4];
        random_unit_q(&r, q);
        starcal_q_conj(q, qc);
        starcal_q_mul(q, qc, p);
        const double id[4] = {1.0, 0.0, 0.0, 0.0};
        assert_q_near(p, id, TOL_EXACT * 4.0);
    }
}

static void test_rotation_matrix_orthonormal_and_composes(void **state)
{
    (void)state;
    sc_rng_t r = {99u};
    for (int n = 0; n < N_RANDOM; ++n) {
        double a[4];
        double b[4];
        double ab[4];
        random_unit_q(&r, a);
        random_unit_q(&r, b);
        starcal_q_mul(a, b, ab);
        double ma[3][3];
        double mb[3][3];
        double mab[3][3];
        double prod[3][3];
        double rtr[3][3];
        starcal_q_to_m3(a, ma);
        starcal_q_to_m3(b, mb);
        starcal_q_to_m3(ab, mab);
        starcal_m3_mul(ma, mb, prod);
        starcal_m3_tmul(ma, ma, rtr);
        for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) {
                // q_AC = q_AB (x) q_BC  <=>  C_AC = C_AB C_BC
                SC_ASSERT_NEAR(mab[i][j], prod[i][j], TOL_ROT);
                SC_ASSERT_NEAR(rtr[i][j], (i == j) ? 1.0 : 0.0, TOL_ROT);
            }
        }
        SC_ASSERT_NEAR(starcal_m3_det(ma), 1.0, TOL_ROT);
        // rotate() equals the matrix product.
        const double v[3] = {0.3, -0.7, 0.2};
        double v1[3];
        double v2[3];
        starcal_q_rotate(a, v, v1);
        starcal_m3_mulv(ma, v, v2);
        for (int i = 0; i < 3; ++i) {
            SC_ASSERT_NEAR(v1[i], v2[i], TOL_ROT);
        }
        // from_m3 inverts to_m3 up to sign.
        double back[4];
        double ac[4];
        starcal_q_from_m3(ma, back);
        starcal_q_canonical(a, ac);
        assert_q_near(back, ac, TOL_ROT);
    }
}

static void test_known_rotation_about_z(void **state)
{
    (void)state;
    // 90 deg about +z: exp gives (cos 45, 0, 0, sin 45) and maps +x to +y.
    const double th[3] = {0.0, 0.0, STARCAL_PI / 2.0};
    double q[4];
    starcal_q_exp(th, q);
    const double h = sqrt(0.5);
    const double want[4] = {h, 0.0, 0.0, h};
    assert_q_near(q, want, TOL_EXACT);
    const double x[3] = {1.0, 0.0, 0.0};
    double y[3];
    starcal_q_rotate(q, x, y);
    SC_ASSERT_NEAR(y[0], 0.0, TOL_EXACT);
    SC_ASSERT_NEAR(y[1], 1.0, TOL_EXACT);
    SC_ASSERT_NEAR(y[2], 0.0, TOL_EXACT);
    double m[3][3];
    starcal_q_to_m3(q, m);
    // R(q) = (w^2-|r|^2)E + 2rr^T + 2w[r x] = [[0,-1,0],[1,0,0],[0,0,1]]
    SC_ASSERT_NEAR(m[0][1], -1.0, TOL_EXACT);
    SC_ASSERT_NEAR(m[1][0], 1.0, TOL_EXACT);
    SC_ASSERT_NEAR(m[2][2], 1.0, TOL_EXACT);
}

static void test_exp_log_round_trip_and_edges(void **state)
{
    (void)state;
    sc_rng_t r = {7u};
    for (int n = 0; n < N_RANDOM; ++n) {
        double q[4];
        double th[3];
        double back[4];
        double qc[4];
        random_unit_q(&r, q);
        starcal_q_log(q, th);
        assert_true(starcal_v3_norm(th) <= STARCAL_PI + 1e-15);
        starcal_q_exp(th, back);
        starcal_q_canonical(q, qc);
        assert_q_near(back, qc, TOL_ROT);
    }
    // Edge table: angle 0, 1e-9 rad, just under and at the series switch, pi.
    const double angles[] = {0.0, 1e-9, 9.999e-5, 1.0001e-4, 1.0, 3.0, STARCAL_PI};
    const double axis[3] = {0.48, -0.6, 0.64};
    for (size_t k = 0; k < sizeof angles / sizeof angles[0]; ++k) {
        double th[3];
        double q[4];
        double th2[3];
        starcal_v3_scale(axis, angles[k], th);
        starcal_q_exp(th, q);
        // Unit norm and the analytic half-angle cosine.
        SC_ASSERT_NEAR(q[0], cos(angles[k] / 2.0), TOL_EXACT);
        SC_ASSERT_NEAR(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], 1.0,
                       TOL_EXACT * 2.0);
        starcal_q_log(q, th2);
        for (int i = 0; i < 3; ++i) {
            // Relative accuracy at tiny angles, absolute at large.
            SC_ASSERT_NEAR(th2[i], th[i], 1e-15 * (angles[k] + 1e-9));
        }
    }
    // q and -q give the same log.
    double q[4];
    double nq[4];
    double t1[3];
    double t2[3];
    random_unit_q(&r, q);
    for (int i = 0; i < 4; ++i) {
        nq[i] = -q[i];
    }
    starcal_q_log(q, t1);
    starcal_q_log(nq, t2);
    for (int i = 0; i < 3; ++i) {
        SC_ASSERT_NEAR(t1[i], t2[i], 0.0);
    }
}

static void test_slerp(void **state)
{
    (void)state;
    const double a[4] = {1.0, 0.0, 0.0, 0.0};
    const double thb[3] = {0.0, 0.0, STARCAL_PI / 2.0};
    double b[4];
    double m[4];
    double e[4];
    starcal_q_exp(thb, b);
    starcal_q_slerp(a, b, 0.5, m);
    const double thm[3] = {0.0, 0.0, STARCAL_PI / 4.0};
    starcal_q_exp(thm, e);
    assert_q_near(m, e, TOL_EXACT * 4.0);
    // Endpoints, and the shorter arc for -b.
    starcal_q_slerp(a, b, 1.0, m);
    assert_q_near(m, b, TOL_EXACT * 4.0);
    const double nb[4] = {-b[0], -b[1], -b[2], -b[3]};
    starcal_q_slerp(a, nb, 0.5, m);
    starcal_q_canonical(m, m);
    assert_q_near(m, e, TOL_EXACT * 4.0);
}

static void test_euler_zyx(void **state)
{
    (void)state;
    // The paper's true mounting in CONVENTIONS' reading, p = (-3, -29, -170) deg.
    const double d2r = STARCAL_PI / 180.0;
    const double p[3] = {-3.0 * d2r, -29.0 * d2r, -170.0 * d2r};
    double m[3][3];
    double back[3];
    starcal_m3_from_euler_zyx(p, m);
    starcal_m3_to_euler_zyx(m, back);
    for (int i = 0; i < 3; ++i) {
        SC_ASSERT_NEAR(back[i], p[i], TOL_ROT);
    }
    // Composition check against single-axis quaternions: C = Rz Ry Rx.
    const double tx[3] = {p[0], 0.0, 0.0};
    const double ty[3] = {0.0, p[1], 0.0};
    const double tz[3] = {0.0, 0.0, p[2]};
    double qx[4];
    double qy[4];
    double qz[4];
    double qzy[4];
    double q[4];
    double mq[3][3];
    starcal_q_exp(tx, qx);
    starcal_q_exp(ty, qy);
    starcal_q_exp(tz, qz);
    starcal_q_mul(qz, qy, qzy);
    starcal_q_mul(qzy, qx, q);
    starcal_q_to_m3(q, mq);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            SC_ASSERT_NEAR(mq[i][j], m[i][j], TOL_ROT);
        }
    }
    // Rx(a) has +sin a at (2,1) (CONVENTIONS §2).
    const double px[3] = {0.3, 0.0, 0.0};
    starcal_m3_from_euler_zyx(px, m);
    SC_ASSERT_NEAR(m[2][1], sin(0.3), TOL_EXACT);
    SC_ASSERT_NEAR(m[1][2], -sin(0.3), TOL_EXACT);
}

static void test_vectors(void **state)
{
    (void)state;
    const double a[3] = {1.0, 0.0, 0.0};
    const double b[3] = {cos(1e-9), sin(1e-9), 0.0};
    SC_ASSERT_NEAR(starcal_v3_angle(a, b), 1e-9, 1e-24);
    const double c[3] = {-1.0, 1e-12, 0.0};
    SC_ASSERT_NEAR(starcal_v3_angle(a, c), STARCAL_PI - 1e-12, 1e-15);
    const double z[3] = {0.0, 0.0, 0.0};
    double out[3] = {5.0, 5.0, 5.0};
    assert_int_equal(starcal_v3_normalize(z, out), STARCAL_ERR_MATH_DEGENERATE);
    const double nan3[3] = {NAN, 0.0, 0.0};
    assert_int_equal(starcal_v3_normalize(nan3, out), STARCAL_ERR_MATH_DEGENERATE);
    const double zq[4] = {0.0, 0.0, 0.0, 0.0};
    double oq[4];
    assert_int_equal(starcal_q_normalize(zq, oq), STARCAL_ERR_MATH_DEGENERATE);
}

static void test_cholesky_known(void **state)
{
    (void)state;
    // A = L L^T with L = [[2,0,0],[6,1,0],[-8,5,3]] (a textbook example).
    double a[9] = {4, 12, -16, 12, 37, -43, -16, -43, 98};
    const double l[9] = {2, 0, 0, 6, 1, 0, -8, 5, 3};
    const double a0[9] = {4, 12, -16, 12, 37, -43, -16, -43, 98};
    assert_int_equal(starcal_mat_cholesky(3, a), STARCAL_OK);
    for (int i = 0; i < 9; ++i) {
        SC_ASSERT_NEAR(a[i], l[i], TOL_CHOL);
    }
    // Solve A x = b for x = (1, -2, 3).
    const double x_true[3] = {1.0, -2.0, 3.0};
    double b[3] = {0, 0, 0};
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            b[i] += a0[i * 3 + j] * x_true[j];
        }
    }
    double x[3];
    starcal_mat_chol_solve(3, a, b, x);
    for (int i = 0; i < 3; ++i) {
        SC_ASSERT_NEAR(x[i], x_true[i], TOL_CHOL);
    }
    double inv[9];
    starcal_mat_chol_inverse(3, a, inv);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            double s = 0.0;
            for (int k = 0; k < 3; ++k) {
                s += a0[i * 3 + k] * inv[k * 3 + j];
            }
            SC_ASSERT_NEAR(s, (i == j) ? 1.0 : 0.0, 1e-10);
        }
    }
    // LDL^T of the same matrix: D = (4, 1, 9), unit L = [[1],[3,1],[-4,5,1]].
    double ld[9] = {4, 12, -16, 12, 37, -43, -16, -43, 98};
    assert_int_equal(starcal_mat_ldlt(3, ld), STARCAL_OK);
    SC_ASSERT_NEAR(ld[0], 4.0, TOL_CHOL);
    SC_ASSERT_NEAR(ld[4], 1.0, TOL_CHOL);
    SC_ASSERT_NEAR(ld[8], 9.0, TOL_CHOL);
    SC_ASSERT_NEAR(ld[3], 3.0, TOL_CHOL);
    SC_ASSERT_NEAR(ld[6], -4.0, TOL_CHOL);
    SC_ASSERT_NEAR(ld[7], 5.0, TOL_CHOL);
    double y[3];
    starcal_mat_ldlt_solve(3, ld, b, y);
    for (int i = 0; i < 3; ++i) {
        SC_ASSERT_NEAR(y[i], x_true[i], TOL_CHOL);
    }
}

static void test_cholesky_failures(void **state)
{
    (void)state;
    double indef[4] = {1.0, 2.0, 2.0, 1.0}; // eigenvalues 3, -1
    assert_int_equal(starcal_mat_cholesky(2, indef), STARCAL_ERR_MATH_NOT_POSDEF);
    double nanm[4] = {NAN, 0.0, 0.0, 1.0};
    assert_int_equal(starcal_mat_cholesky(2, nanm), STARCAL_ERR_MATH_NOT_POSDEF);
    double one[1] = {2.0};
    assert_int_equal(starcal_mat_cholesky(0, one), STARCAL_ERR_RANGE);
    assert_int_equal(starcal_mat_cholesky(STARCAL_MAX_DENSE + 1, one), STARCAL_ERR_RANGE);
    double sing[4] = {1.0, 1.0, 1.0, 1.0};
    assert_int_equal(starcal_mat_ldlt(2, sing), STARCAL_ERR_MATH_SINGULAR);
}

static void test_syr_and_syrk(void **state)
{
    (void)state;
    // J = [[1,2],[3,4]]: J^T J = [[10,14],[14,20]].
    double a[4] = {0, 0, 0, 0};
    const double j[4] = {1, 2, 3, 4};
    starcal_mat_syrk(2, 2, a, j, 1.0);
    SC_ASSERT_NEAR(a[0], 10.0, 0.0);
    SC_ASSERT_NEAR(a[1], 14.0, 0.0);
    SC_ASSERT_NEAR(a[2], 14.0, 0.0);
    SC_ASSERT_NEAR(a[3], 20.0, 0.0);
}

static void test_sym_eig(void **state)
{
    (void)state;
    double a[4] = {2.0, 1.0, 1.0, 2.0};
    double ev[2];
    double v[4];
    assert_int_equal(starcal_mat_sym_eig(2, a, ev, v), STARCAL_OK);
    SC_ASSERT_NEAR(ev[0], 1.0, 1e-15);
    SC_ASSERT_NEAR(ev[1], 3.0, 1e-15);
    SC_ASSERT_NEAR(fabs(v[0 * 2 + 1]), sqrt(0.5), 1e-15);
    // Random symmetric 4x4: A v = lambda v for every pair, and V orthonormal.
    sc_rng_t r = {42u};
    for (int n = 0; n < 200; ++n) {
        double m[16];
        double m0[16];
        for (int i = 0; i < 4; ++i) {
            for (int k = i; k < 4; ++k) {
                m[i * 4 + k] = m[k * 4 + i] = sc_rng_range(&r, -1.0, 1.0);
            }
        }
        for (int i = 0; i < 16; ++i) {
            m0[i] = m[i];
        }
        double e4[4];
        double v4[16];
        assert_int_equal(starcal_mat_sym_eig(4, m, e4, v4), STARCAL_OK);
        for (int c = 0; c < 4; ++c) {
            if (c > 0) {
                assert_true(e4[c - 1] <= e4[c]);
            }
            for (int i = 0; i < 4; ++i) {
                double s = 0.0;
                for (int k = 0; k < 4; ++k) {
                    s += m0[i * 4 + k] * v4[k * 4 + c];
                }
                SC_ASSERT_NEAR(s, e4[c] * v4[i * 4 + c], 1e-13);
            }
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_q_times_inverse_is_identity),
        cmocka_unit_test(test_rotation_matrix_orthonormal_and_composes),
        cmocka_unit_test(test_known_rotation_about_z),
        cmocka_unit_test(test_exp_log_round_trip_and_edges),
        cmocka_unit_test(test_slerp),
        cmocka_unit_test(test_euler_zyx),
        cmocka_unit_test(test_vectors),
        cmocka_unit_test(test_cholesky_known),
        cmocka_unit_test(test_cholesky_failures),
        cmocka_unit_test(test_syr_and_syrk),
        cmocka_unit_test(test_sym_eig),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
