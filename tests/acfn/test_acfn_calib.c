/* The gyro-noise-aware ACF mode inside the calibration engine: limits towards plain
 * ACFCM (ARW -> 0) and per-frame bundle adjustment (ARW -> infinity), noise-free truth,
 * MEMS-grade gyro, bad configuration. Synthetic data from tests/calib/calib_sim.h. */
#include "sc_test.h"

#include "../calib/calib_sim.h"

#define TOL_PP_PX 1e-3     /* issue #8/#11: principal point on noise-free data */
#define TOL_F_MM 1e-5      /* focal length on noise-free data */
#define TOL_DIST_REL 0.01  /* each distortion term to 1 % */
#define TOL_LIMIT_SIGMA 1e-3 /* issue #11: the limits agree to 1e-3 sigma */
#define STEP_BUDGET 3000u
#define NAV_ARW (0.003 * SIM_DEG / 60.0)   /* 0.003 deg/sqrt(h) in rad/sqrt(s) */
#define NAV_BIAS (0.01 * SIM_DEG / 3600.0) /* 0.01 deg/h in rad/s */

static sim_t g_sim;
static starcal_calib_t g_cal;
static starcal_calib_result_t g_res, g_ref;

static starcal_status_t run(const starcal_calib_config_t *cfg, starcal_calib_result_t *res)
{
    starcal_calib_model_t f;
    f.camera = g_sim.cam_init;
    memcpy(f.q_sg, g_sim.q_sg_true, sizeof f.q_sg);
    starcal_status_t st = starcal_calib_init(&g_cal, &f);
    if (st != STARCAL_OK) {
        return st;
    }
    starcal_calib_data_t d;
    sim_data(&g_sim, &d);
    st = starcal_calib_start(&g_cal, cfg, &d);
    if (st != STARCAL_OK) {
        return st;
    }
    for (int k = 0; k < 1000000; ++k) {
        st = starcal_calib_step(&g_cal, STEP_BUDGET);
        if (st != STARCAL_IN_PROGRESS) {
            break;
        }
    }
    if (st != STARCAL_OK) {
        return st;
    }
    return starcal_calib_result(&g_cal, res);
}

static void base_cfg(starcal_calib_config_t *cfg)
{
    starcal_calib_config_default(cfg);
    cfg->mounting_mode = STARCAL_CALIB_MOUNT_FIXED;
    cfg->lm.loss = STARCAL_LM_LOSS_NONE; /* the MAP stage is least squares: compare like with like */
    cfg->lm.reject_sigma = 0.0;
    cfg->gyro_arw_rad_rts = NAV_ARW;
    cfg->gyro_bias_sigma_rad_s = NAV_BIAS;
}

static void sim(uint32_t frames, double noise, double arw, double bias)
{
    sim_paper_opts_t o;
    sim_paper_defaults(&o);
    o.n_frames = frames;
    o.noise_px = noise;
    o.arw_rad_rts = arw;
    o.bias_rad_s[0] = bias;
    o.bias_rad_s[1] = -0.5 * bias;
    o.bias_rad_s[2] = 0.7 * bias;
    o.seed = 3;
    sim_paper(&g_sim, &o);
}

static double param(const starcal_calib_result_t *r, int i)
{
    const double v[7] = {r->camera.p.cx, r->camera.p.cy, r->camera.p.f_mm, r->camera.p.q1,
                         r->camera.p.q2, r->camera.p.p1, r->camera.p.p2};
    return v[i];
}

static void expect_same(const starcal_calib_result_t *a, const starcal_calib_result_t *b)
{
    for (int i = 0; i < 7; ++i) {
        SC_ASSERT_NEAR(param(a, i), param(b, i), TOL_LIMIT_SIGMA * b->sigma_plain[i]);
    }
}

static void test_noise_free_recovers_truth(void **state)
{
    (void)state;
    sim(225, 0.0, 0.0, 0.0);
    starcal_calib_config_t cfg;
    base_cfg(&cfg);
    cfg.gyro_map = 1;
    assert_int_equal(run(&cfg, &g_res), STARCAL_OK);
    assert_int_equal(g_res.status, STARCAL_CALIB_CONVERGED);
    assert_true(g_res.gyro_map);
    SC_ASSERT_NEAR(g_res.camera.p.cx, g_sim.cam_true.p.cx, TOL_PP_PX);
    SC_ASSERT_NEAR(g_res.camera.p.cy, g_sim.cam_true.p.cy, TOL_PP_PX);
    SC_ASSERT_NEAR(g_res.camera.p.f_mm, g_sim.cam_true.p.f_mm, TOL_F_MM);
    SC_ASSERT_NEAR(g_res.camera.p.q1, g_sim.cam_true.p.q1, TOL_DIST_REL * fabs(g_sim.cam_true.p.q1));
    SC_ASSERT_NEAR(g_res.camera.p.q2, g_sim.cam_true.p.q2, TOL_DIST_REL * fabs(g_sim.cam_true.p.q2));
    SC_ASSERT_NEAR(g_res.camera.p.p1, g_sim.cam_true.p.p1, TOL_DIST_REL * fabs(g_sim.cam_true.p.p1));
    SC_ASSERT_NEAR(g_res.camera.p.p2, g_sim.cam_true.p.p2, TOL_DIST_REL * fabs(g_sim.cam_true.p.p2));
}

static void test_small_arw_is_plain_acfcm(void **state)
{
    (void)state;
    sim(225, 0.1, NAV_ARW, NAV_BIAS);
    starcal_calib_config_t cfg;
    base_cfg(&cfg);
    cfg.estimate_bias = 1; /* the MAP mode carries the bias with its prior: so does the reference */
    assert_int_equal(run(&cfg, &g_ref), STARCAL_OK);
    cfg.gyro_map = 1;
    cfg.gyro_arw_rad_rts = NAV_ARW * 1e-6;
    assert_int_equal(run(&cfg, &g_res), STARCAL_OK);
    assert_int_equal(g_res.status, STARCAL_CALIB_CONVERGED);
    assert_true(g_res.gyro_map);
    expect_same(&g_res, &g_ref);
    /* control: at the stated ARW the MAP estimate is a different one */
    cfg.gyro_arw_rad_rts = NAV_ARW;
    assert_int_equal(run(&cfg, &g_res), STARCAL_OK);
    assert_true(fabs(g_res.camera.p.cx - g_ref.camera.p.cx) > 10.0 * TOL_LIMIT_SIGMA * g_ref.sigma_plain[0]);
}

static void test_huge_arw_is_bundle_adjustment(void **state)
{
    (void)state;
    sim(225, 0.1, NAV_ARW, NAV_BIAS);
    starcal_calib_config_t cfg;
    base_cfg(&cfg);
    cfg.method = STARCAL_CALIB_BA;
    assert_int_equal(run(&cfg, &g_ref), STARCAL_OK);
    base_cfg(&cfg);
    cfg.gyro_map = 1;
    cfg.gyro_arw_rad_rts = NAV_ARW * 1e6;
    assert_int_equal(run(&cfg, &g_res), STARCAL_OK);
    assert_int_equal(g_res.status, STARCAL_CALIB_CONVERGED);
    assert_true(g_res.gyro_map);
    expect_same(&g_res, &g_ref);
}

static void test_mems_gyro(void **state)
{
    (void)state;
    /* bias 10 deg/h, ARW 0.2 deg/sqrt(h): plain ACFCM is refused, the MAP mode accepted */
    const double arw = 0.2 * SIM_DEG / 60.0;
    const double bias = 10.0 * SIM_DEG / 3600.0;
    sim(225, 0.1, arw, bias);
    starcal_calib_config_t cfg;
    base_cfg(&cfg);
    cfg.gyro_arw_rad_rts = arw;
    cfg.gyro_bias_sigma_rad_s = bias;
    assert_int_equal(run(&cfg, &g_ref), STARCAL_OK);
    assert_false(g_ref.accepted);
    cfg.gyro_map = 1;
    assert_int_equal(run(&cfg, &g_res), STARCAL_OK);
    assert_true(g_res.accepted);
    assert_false(g_res.gyro_noise_mismatch);
    assert_true(fabs(g_res.camera.p.cx - g_sim.cam_true.p.cx) < 4.0 * g_res.sigma[0]);
    assert_true(fabs(g_res.camera.p.cy - g_sim.cam_true.p.cy) < 4.0 * g_res.sigma[1]);
    /* stated ARW 10x too small: the increment statistic says so */
    cfg.gyro_arw_rad_rts = arw / 10.0;
    assert_int_equal(run(&cfg, &g_res), STARCAL_OK);
    assert_true(g_res.gyro_noise_mismatch);
    assert_true(g_res.increment_chi2_dof > cfg.gyro_mismatch_ratio);
}

static void test_bad_config(void **state)
{
    (void)state;
    sim(20, 0.1, 0.0, 0.0);
    starcal_calib_config_t cfg;
    base_cfg(&cfg);
    cfg.gyro_map = 1;
    cfg.gyro_arw_rad_rts = 0.0;
    assert_int_equal(run(&cfg, &g_res), STARCAL_ERR_CONFIG);
    base_cfg(&cfg);
    cfg.gyro_map = 1;
    cfg.gyro_bias_sigma_rad_s = 0.0;
    assert_int_equal(run(&cfg, &g_res), STARCAL_ERR_CONFIG);
    base_cfg(&cfg);
    cfg.gyro_map = 1;
    cfg.method = STARCAL_CALIB_BA;
    assert_int_equal(run(&cfg, &g_res), STARCAL_ERR_CONFIG);
    base_cfg(&cfg);
    cfg.gyro_map = 1;
    cfg.gyro_mismatch_ratio = 1.0;
    assert_int_equal(run(&cfg, &g_res), STARCAL_ERR_CONFIG);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bad_config),
        cmocka_unit_test(test_noise_free_recovers_truth),
        cmocka_unit_test(test_small_arw_is_plain_acfcm),
        cmocka_unit_test(test_huge_arw_is_bundle_adjustment),
        cmocka_unit_test(test_mems_gyro),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
