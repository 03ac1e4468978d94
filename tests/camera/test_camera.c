// Unit tests of lib/camera: hand-computed projections, Jacobians against central
// differences, and the inverse model over the whole detector.
#include "sc_test.h"

#include "starcal_camera.h"
#include "starcal_math.h"

#define TOL_PROJ_PX 1e-9     // hand-computed projection (exact decimal arithmetic)
#define TOL_JAC_REL 1e-6     // analytic vs central-difference Jacobian, relative
#define TOL_INVERSE_PX 1e-6  // CONVENTIONS §4: inverse to better than 1e-6 px
#define INVERSE_MARGIN_PX 50 // margin beyond the detector edge checked by the round trip

// The paper's Table 1 true camera on the reference 1024 x 1024, 6.45 um detector.
static starcal_camera_t table1_camera(void)
{
    const starcal_camera_params_t p = {516.5, 506.5, 25.6, 2e-4, -4e-7, 2e-4, 2e-4};
    starcal_camera_t cam;
    assert_int_equal(starcal_camera_init(&cam, 1024u, 1024u, 0.00645, 0.00645, &p),
                     STARCAL_OK);
    return cam;
}

static void test_project_hand_computed(void **state)
{
    (void)state;
    const starcal_camera_t cam = table1_camera();
    // s = (0.1, -0.05, 1): xb = 2.56, yb = -1.28 mm, r2 = 8.192; values evaluated in
    // 40-digit decimal arithmetic from the CONVENTIONS §4 formula.
    const double s[3] = {0.1, -0.05, 1.0};
    double uv[2];
    assert_int_equal(starcal_camera_project(&cam, s, uv, NULL, NULL), STARCAL_OK);
    SC_ASSERT_NEAR(uv[0], 914.49607822066108527, TOL_PROJ_PX);
    SC_ASSERT_NEAR(uv[1], 307.88298414548341085, TOL_PROJ_PX);
    // The boresight images at the principal point; the length of s does not matter.
    const double z[3] = {0.0, 0.0, 3.0};
    assert_int_equal(starcal_camera_project(&cam, z, uv, NULL, NULL), STARCAL_OK);
    SC_ASSERT_NEAR(uv[0], 516.5, 1e-12);
    SC_ASSERT_NEAR(uv[1], 506.5, 1e-12);
    // CONVENTIONS §2: positive s_x images at u > cx.
    const double px[3] = {0.01, 0.0, 1.0};
    assert_int_equal(starcal_camera_project(&cam, px, uv, NULL, NULL), STARCAL_OK);
    assert_true(uv[0] > 516.5);
}

static void test_project_rejects_behind_and_nan(void **state)
{
    (void)state;
    const starcal_camera_t cam = table1_camera();
    double uv[2] = {-7.0, -7.0};
    const double back[3] = {0.0, 0.0, -1.0};
    const double side[3] = {1.0, 0.0, 0.0};
    const double nan3[3] = {NAN, 0.0, 1.0};
    assert_int_equal(starcal_camera_project(&cam, back, uv, NULL, NULL),
                     STARCAL_ERR_CAMERA_BEHIND);
    assert_int_equal(starcal_camera_project(&cam, side, uv, NULL, NULL),
                     STARCAL_ERR_CAMERA_BEHIND);
    assert_int_equal(starcal_camera_project(&cam, nan3, uv, NULL, NULL),
                     STARCAL_ERR_CAMERA_BEHIND);
    SC_ASSERT_NEAR(uv[0], -7.0, 0.0); // untouched
    assert_int_equal(starcal_camera_project(NULL, back, uv, NULL, NULL), STARCAL_ERR_NULL);
    double s[3];
    assert_int_equal(starcal_camera_unproject(&cam, NAN, 1.0, s), STARCAL_ERR_NONFINITE);
}

static void test_init_validates(void **state)
{
    (void)state;
    starcal_camera_params_t p = {511.5, 511.5, 25.5, 0, 0, 0, 0};
    starcal_camera_t cam;
    assert_int_equal(starcal_camera_init(&cam, 0u, 10u, 0.01, 0.01, &p), STARCAL_ERR_RANGE);
    assert_int_equal(starcal_camera_init(&cam, 10u, 10u, -0.01, 0.01, &p), STARCAL_ERR_RANGE);
    assert_int_equal(starcal_camera_init(&cam, 10u, 10u, NAN, 0.01, &p), STARCAL_ERR_NONFINITE);
    assert_int_equal(starcal_camera_init(NULL, 10u, 10u, 0.01, 0.01, &p), STARCAL_ERR_NULL);
    p.f_mm = 0.0;
    assert_int_equal(starcal_camera_init(&cam, 10u, 10u, 0.01, 0.01, &p),
                     STARCAL_ERR_CAMERA_PARAMS);
    p.f_mm = 25.0;
    p.q1 = INFINITY;
    assert_int_equal(starcal_camera_init(&cam, 10u, 10u, 0.01, 0.01, &p),
                     STARCAL_ERR_NONFINITE);
}

static void assert_rel(double analytic, double numeric, double scale)
{
    SC_ASSERT_NEAR(analytic, numeric, TOL_JAC_REL * scale);
}

static void test_jacobians_central_differences(void **state)
{
    (void)state;
    const starcal_camera_t cam = table1_camera();
    sc_rng_t r = {2024u};
    for (int n = 0; n < 500; ++n) {
        // Directions spread over the field (half-angle about 10 deg incl. corners).
        const double s[3] = {sc_rng_range(&r, -0.18, 0.18), sc_rng_range(&r, -0.18, 0.18),
                             1.0};
        double uv[2];
        double jp[2][7];
        double js[2][3];
        assert_int_equal(starcal_camera_project(&cam, s, uv, jp, js), STARCAL_OK);
        double a[7];
        starcal_camera_params_to_array(&cam.p, a);
        for (int k = 0; k < 7; ++k) {
            // Step scaled to each parameter's size; central differences are O(h^2).
            const double h = (k < 2) ? 1e-3 : (k == 2 ? 1e-6 : fmax(fabs(a[k]), 1e-4) * 1e-3);
            starcal_camera_t cp = cam;
            starcal_camera_t cm = cam;
            double ap[7];
            double am[7];
            for (int i = 0; i < 7; ++i) {
                ap[i] = a[i];
                am[i] = a[i];
            }
            ap[k] += h;
            am[k] -= h;
            starcal_camera_params_from_array(ap, &cp.p);
            starcal_camera_params_from_array(am, &cm.p);
            double up[2];
            double um[2];
            assert_int_equal(starcal_camera_project(&cp, s, up, NULL, NULL), STARCAL_OK);
            assert_int_equal(starcal_camera_project(&cm, s, um, NULL, NULL), STARCAL_OK);
            for (int row = 0; row < 2; ++row) {
                const double num = (up[row] - um[row]) / (2.0 * h);
                assert_rel(jp[row][k], num, fmax(fabs(num), 1e-3 * fabs(jp[row][k]) + 1e-6));
            }
        }
        for (int k = 0; k < 3; ++k) {
            const double h = 1e-6;
            double sp[3] = {s[0], s[1], s[2]};
            double sm[3] = {s[0], s[1], s[2]};
            sp[k] += h;
            sm[k] -= h;
            double up[2];
            double um[2];
            assert_int_equal(starcal_camera_project(&cam, sp, up, NULL, NULL), STARCAL_OK);
            assert_int_equal(starcal_camera_project(&cam, sm, um, NULL, NULL), STARCAL_OK);
            for (int row = 0; row < 2; ++row) {
                const double num = (up[row] - um[row]) / (2.0 * h);
                assert_rel(js[row][k], num, fmax(fabs(num), 1.0));
            }
        }
    }
}

static void test_inverse_round_trip_whole_detector(void **state)
{
    (void)state;
    const starcal_camera_t cam = table1_camera();
    double worst = 0.0;
    for (int iv = -INVERSE_MARGIN_PX; iv <= 1023 + INVERSE_MARGIN_PX; iv += 7) {
        for (int iu = -INVERSE_MARGIN_PX; iu <= 1023 + INVERSE_MARGIN_PX; iu += 7) {
            double s[3];
            double uv[2];
            assert_int_equal(starcal_camera_unproject(&cam, iu, iv, s), STARCAL_OK);
            SC_ASSERT_NEAR(starcal_v3_norm(s), 1.0, 1e-15);
            assert_int_equal(starcal_camera_project(&cam, s, uv, NULL, NULL), STARCAL_OK);
            const double e = fmax(fabs(uv[0] - iu), fabs(uv[1] - iv));
            worst = fmax(worst, e);
        }
    }
    assert_true(worst < TOL_INVERSE_PX);
    // The corner distortion of Table 1 is a few pixels (CONVENTIONS §4).
    const starcal_camera_params_t ideal = {516.5, 506.5, 25.6, 0, 0, 0, 0};
    starcal_camera_t c0;
    assert_int_equal(starcal_camera_init(&c0, 1024u, 1024u, 0.00645, 0.00645, &ideal),
                     STARCAL_OK);
    double dmax = 0.0;
    const double corners[4][2] = {{0, 0}, {1023, 0}, {0, 1023}, {1023, 1023}};
    for (int k = 0; k < 4; ++k) {
        double s[3];
        double uv[2];
        assert_int_equal(starcal_camera_unproject(&c0, corners[k][0], corners[k][1], s),
                         STARCAL_OK);
        assert_int_equal(starcal_camera_project(&cam, s, uv, NULL, NULL), STARCAL_OK);
        dmax = fmax(dmax, hypot(uv[0] - corners[k][0], uv[1] - corners[k][1]));
    }
    assert_true(dmax > 1.0 && dmax < 10.0);
}

// The scaled projection equals the unscaled one with each Jacobian entry multiplied by w
// afterwards, to the bit (the calibration's whitening relies on it), and checks w.
static void test_project_scaled_bit_identical(void **state)
{
    (void)state;
    const starcal_camera_t cam = table1_camera();
    const double w = 1.0 / 0.1; // a whitening 1/σ, not a power of two
    const double dirs[3][3] = {{0.1, -0.05, 1.0}, {-0.17, 0.13, 0.98}, {0.0, 0.0, 2.0}};
    for (int n = 0; n < 3; ++n) {
        double uv[2];
        double jp[2][7];
        double js[2][3];
        double uvw[2];
        double jpw[2][7];
        double jsw[2][3];
        assert_int_equal(starcal_camera_project(&cam, dirs[n], uv, jp, js), STARCAL_OK);
        assert_int_equal(starcal_camera_project_scaled(&cam, dirs[n], w, uvw, jpw, jsw),
                         STARCAL_OK);
        for (int a = 0; a < 2; ++a) {
            SC_ASSERT_NEAR(uvw[a], uv[a], 0.0);
            for (int q = 0; q < 7; ++q) {
                SC_ASSERT_NEAR(jpw[a][q], jp[a][q] * w, 0.0);
            }
            for (int q = 0; q < 3; ++q) {
                SC_ASSERT_NEAR(jsw[a][q], js[a][q] * w, 0.0);
            }
        }
    }
    double uv[2] = {-7.0, -7.0};
    const double back[3] = {0.0, 0.0, -1.0};
    assert_int_equal(starcal_camera_project_scaled(&cam, back, w, uv, NULL, NULL),
                     STARCAL_ERR_CAMERA_BEHIND);
    SC_ASSERT_NEAR(uv[0], -7.0, 0.0); // untouched
    assert_int_equal(starcal_camera_project_scaled(&cam, dirs[0], 0.0, uv, NULL, NULL),
                     STARCAL_ERR_RANGE);
    assert_int_equal(starcal_camera_project_scaled(&cam, dirs[0], INFINITY, uv, NULL, NULL),
                     STARCAL_ERR_RANGE);
    assert_int_equal(starcal_camera_project_scaled(NULL, dirs[0], w, uv, NULL, NULL),
                     STARCAL_ERR_NULL);
}

static void test_offset_conversions(void **state)
{
    (void)state;
    const starcal_camera_t cam = table1_camera();
    double x0;
    double y0;
    starcal_camera_pp_to_offset(&cam, 516.5, 506.5, &x0, &y0);
    SC_ASSERT_NEAR(x0, 5.0, 0.0);
    SC_ASSERT_NEAR(y0, -5.0, 0.0);
    double cx;
    double cy;
    starcal_camera_offset_to_pp(&cam, x0, y0, &cx, &cy);
    SC_ASSERT_NEAR(cx, 516.5, 0.0);
    SC_ASSERT_NEAR(cy, 506.5, 0.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_project_hand_computed),
        cmocka_unit_test(test_project_rejects_behind_and_nan),
        cmocka_unit_test(test_init_validates),
        cmocka_unit_test(test_jacobians_central_differences),
        cmocka_unit_test(test_inverse_round_trip_whole_detector),
        cmocka_unit_test(test_project_scaled_bit_identical),
        cmocka_unit_test(test_offset_conversions),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
