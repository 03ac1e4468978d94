// Unit tests of lib/calib on data generated here from a known truth (calib_sim.h): every
// method recovers the paper's Table-1 camera from its initial values on noise-free data;
// Jacobians against central differences; robustness to misidentified stars; every
// acceptance gate with its reason; the model store and its CRC blob; call order.
#include "sc_test.h"

#include "calib_sim.h"
#include "starcal_calib.h"

#define TOL_PP_PX 1e-3       // issue #8: principal point on noise-free data
#define TOL_F_MM 1e-5        // issue #8: focal length on noise-free data
#define TOL_DIST_REL 0.01    // issue #8: each distortion term to 1 % of its value
#define TOL_MOUNT_RAD 1e-7   // mounting on noise-free data (0.02")
#define TOL_LAB_MOUNT_RAD 1e-6 // lab: one star per frame, float centroids (0.2")
#define TOL_JAC_REL 2e-5     // analytic vs central-difference Jacobian, relative to row scale
#define STEP_BUDGET 3000u    // star images per step call
// Robust solve (Huber pass, rejection, warm-started re-solve) from two starting points:
// the answers agree to this fraction of their sigma (measured 2e-6 on x86-64). The pass-0
// scale measured at x0 still enters the rejection, so the agreement is not bit-exact.
#define TOL_START_SIGMA 1e-4

// Firmware (QEMU) runs a shorter paper trajectory: 12 s (12 deg) per axis, 180 frames,
// so the whole test stays within the default test time; hosts run the paper's 450.
#ifdef SC_FIRMWARE_TEST
#define PAPER_FRAMES 180u
#define PAPER_SEG_S 12.0
#else
#define PAPER_FRAMES 450u
#define PAPER_SEG_S 30.0
#endif

static void paper_opts(sim_paper_opts_t *o)
{
    sim_paper_defaults(o);
    o->n_frames = PAPER_FRAMES;
    o->seg_t_s = PAPER_SEG_S;
}

static sim_t g_sim;
static starcal_calib_t g_cal;
static starcal_calib_result_t g_res;

static starcal_calib_model_t model(const starcal_camera_t *cam, const double q[4])
{
    starcal_calib_model_t m;
    m.camera = *cam;
    memcpy(m.q_sg, q, sizeof m.q_sg);
    return m;
}

static starcal_status_t run(starcal_calib_t *c, const starcal_calib_config_t *cfg,
                            const starcal_calib_data_t *d, starcal_calib_result_t *res)
{
    starcal_status_t st = starcal_calib_start(c, cfg, d);
    if (st != STARCAL_OK) {
        return st;
    }
    for (int k = 0; k < 1000000; ++k) {
        st = starcal_calib_step(c, STEP_BUDGET);
        if (st != STARCAL_IN_PROGRESS) {
            break;
        }
    }
    if (st != STARCAL_OK) {
        return st;
    }
    return starcal_calib_result(c, res);
}

static void check_truth(const starcal_calib_result_t *r, const starcal_camera_t *t)
{
    SC_ASSERT_NEAR(r->camera.p.cx, t->p.cx, TOL_PP_PX);
    SC_ASSERT_NEAR(r->camera.p.cy, t->p.cy, TOL_PP_PX);
    SC_ASSERT_NEAR(r->camera.p.f_mm, t->p.f_mm, TOL_F_MM);
    SC_ASSERT_NEAR(r->camera.p.q1, t->p.q1, TOL_DIST_REL * fabs(t->p.q1));
    SC_ASSERT_NEAR(r->camera.p.q2, t->p.q2, TOL_DIST_REL * fabs(t->p.q2));
    SC_ASSERT_NEAR(r->camera.p.p1, t->p.p1, TOL_DIST_REL * fabs(t->p.p1));
    SC_ASSERT_NEAR(r->camera.p.p2, t->p.p2, TOL_DIST_REL * fabs(t->p.p2));
}

static double q_angle(const double a[4], const double b[4])
{
    double bc[4];
    double d[4];
    double th[3];
    starcal_q_conj(b, bc);
    starcal_q_mul(a, bc, d);
    starcal_q_log(d, th);
    return starcal_v3_norm(th);
}

static void paper_noise_free(void)
{
    sim_paper_opts_t o;
    paper_opts(&o);
    sim_paper(&g_sim, &o);
}

static void init_engine(const double q_sg[4])
{
    const starcal_calib_model_t f = model(&g_sim.cam_init, q_sg);
    assert_int_equal(starcal_calib_init(&g_cal, &f), STARCAL_OK);
}

static void test_acfcm_mounting_estimated_recovers_truth(void **state)
{
    (void)state;
    paper_noise_free();
    assert_true(g_sim.n_obs > 10u * PAPER_FRAMES);
    init_engine(g_sim.q_sg_init);
    starcal_calib_config_t cfg;
    starcal_calib_config_default(&cfg);
    cfg.gyro_cov = 0;
    starcal_calib_data_t d;
    sim_data(&g_sim, &d);
    assert_int_equal(run(&g_cal, &cfg, &d, &g_res), STARCAL_OK);
    assert_int_equal(g_res.status, STARCAL_CALIB_CONVERGED);
    check_truth(&g_res, &g_sim.cam_true);
    assert_true(q_angle(g_res.q_sg, g_sim.q_sg_true) < TOL_MOUNT_RAD);
    assert_true(q_angle(g_res.q_si_ref[0], g_sim.q_si_true[0]) < TOL_MOUNT_RAD);
    assert_int_equal(g_res.stars_used, g_sim.n_obs);
    assert_int_equal(g_res.frames_used, g_sim.n_frames);
    assert_int_equal(g_res.mounting_mode, STARCAL_CALIB_MOUNT_ESTIMATE);
    assert_true(g_res.residual_rms_px[0] < 1e-4 && g_res.residual_rms_px[1] < 1e-4);
    assert_true(g_res.rotation_extent_rad[1] > 0.8 * PAPER_SEG_S * SIM_DEG);
    assert_true(g_res.accepted);
}

static void test_acfcm_mounting_fixed_recovers_truth(void **state)
{
    (void)state;
    paper_noise_free();
    init_engine(g_sim.q_sg_true);
    starcal_calib_config_t cfg;
    starcal_calib_config_default(&cfg);
    cfg.mounting_mode = STARCAL_CALIB_MOUNT_FIXED;
    starcal_calib_data_t d;
    sim_data(&g_sim, &d);
    assert_int_equal(run(&g_cal, &cfg, &d, &g_res), STARCAL_OK);
    assert_int_equal(g_res.status, STARCAL_CALIB_CONVERGED);
    check_truth(&g_res, &g_sim.cam_true);
    assert_true(g_res.mounting_sigma_rad[0] == 0.0);
    assert_true(g_res.gyro_cov_included);
    // With gyro noise in the covariance the sigma can only grow.
    for (int i = 0; i < 7; ++i) {
        assert_true(g_res.sigma[i] >= g_res.sigma_plain[i]);
    }
    assert_true(g_res.sigma[0] > g_res.sigma_plain[0]);
}

static void test_acfcm_bias_and_time_offset(void **state)
{
    (void)state;
    // Truth has a gyro bias of 0.5 deg/h per axis (much larger than the paper's) and the
    // model estimates it with its prior; the intrinsics are still recovered.
    sim_paper_opts_t o;
    paper_opts(&o);
    const double b = 0.5 * SIM_DEG / 3600.0;
    o.bias_rad_s[0] = b;
    o.bias_rad_s[1] = -b;
    o.bias_rad_s[2] = 0.5 * b;
    sim_paper(&g_sim, &o);
    init_engine(g_sim.q_sg_true);
    starcal_calib_config_t cfg;
    starcal_calib_config_default(&cfg);
    cfg.mounting_mode = STARCAL_CALIB_MOUNT_FIXED;
    cfg.estimate_bias = 1;
    cfg.gyro_bias_sigma_rad_s = 100.0 * SIM_DEG / 3600.0; // weak prior: MAP ~ truth
    cfg.estimate_time_offset = 1;
    cfg.time_offset_sigma_s = 0.01;
    starcal_calib_data_t d;
    sim_data(&g_sim, &d);
    assert_int_equal(run(&g_cal, &cfg, &d, &g_res), STARCAL_OK);
    assert_int_equal(g_res.status, STARCAL_CALIB_CONVERGED);
    check_truth(&g_res, &g_sim.cam_true);
    for (int i = 0; i < 3; ++i) {
        SC_ASSERT_NEAR(g_res.gyro_bias_rad_s[i], o.bias_rad_s[i], 0.01 * b);
    }
    SC_ASSERT_NEAR(g_res.time_offset_s, 0.0, 1e-6);
}

// Two window segments (as after a gyro gap): the second segment's gyro attitudes are
// relative to an unrelated frame (an arbitrary rotation D), so only its own reference
// attitude ties it to the sky; the joint solve still recovers the truth.
static void test_acfcm_two_segments(void **state)
{
    (void)state;
    paper_noise_free();
    const uint32_t split = g_sim.n_frames / 2u;
    const double d_rot[3] = {0.7, -0.2, 1.9};
    double qd[4];
    starcal_q_exp(d_rot, qd);
    for (uint32_t k = split; k < g_sim.n_frames; ++k) {
        double qn[4];
        starcal_q_mul(g_sim.frames[k].q_gk_g0, qd, qn);
        memcpy(g_sim.frames[k].q_gk_g0, qn, sizeof qn);
        g_sim.frames[k].segment = 1;
    }
    init_engine(g_sim.q_sg_init);
    starcal_calib_config_t cfg;
    starcal_calib_config_default(&cfg);
    starcal_calib_data_t d;
    sim_data(&g_sim, &d);
    d.n_segments = 2;
    assert_int_equal(run(&g_cal, &cfg, &d, &g_res), STARCAL_OK);
    assert_int_equal(g_res.status, STARCAL_CALIB_CONVERGED);
    check_truth(&g_res, &g_sim.cam_true);
    assert_true(q_angle(g_res.q_sg, g_sim.q_sg_true) < TOL_MOUNT_RAD);
    assert_true(q_angle(g_res.q_si_ref[1], g_sim.q_si_true[split]) < TOL_MOUNT_RAD);
    assert_int_equal(g_res.n_est, 7u + 3u + 6u);
    // A segment index beyond n_segments is refused.
    d.n_segments = 1;
    assert_int_equal(starcal_calib_start(&g_cal, &cfg, &d), STARCAL_ERR_RANGE);
}

static void test_ba_recovers_truth(void **state)
{
    (void)state;
    paper_noise_free();
    init_engine(g_sim.q_sg_init);
    starcal_calib_config_t cfg;
    starcal_calib_config_default(&cfg);
    cfg.method = STARCAL_CALIB_BA;
    starcal_calib_data_t d;
    sim_data(&g_sim, &d);
    assert_int_equal(run(&g_cal, &cfg, &d, &g_res), STARCAL_OK);
    assert_int_equal(g_res.status, STARCAL_CALIB_CONVERGED);
    check_truth(&g_res, &g_sim.cam_true);
    assert_int_equal(g_res.n_est, 7);
}

static void test_iaicm_recovers_truth(void **state)
{
    (void)state;
    paper_noise_free();
    init_engine(g_sim.q_sg_init);
    starcal_calib_config_t cfg;
    starcal_calib_config_default(&cfg);
    cfg.method = STARCAL_CALIB_IAICM;
    starcal_calib_data_t d;
    sim_data(&g_sim, &d);
    assert_int_equal(run(&g_cal, &cfg, &d, &g_res), STARCAL_OK);
    assert_int_equal(g_res.status, STARCAL_CALIB_CONVERGED);
    check_truth(&g_res, &g_sim.cam_true);
    assert_true(g_res.residual_rms_px[0] < 1e-3);
}

static void test_lab_recovers_truth(void **state)
{
    (void)state;
    const double bg[2] = {30.0 * SIM_DEG, 89.5 * SIM_DEG}; // the simulator's lab preset
    const double p_st[3] = {0.2 * SIM_DEG, -0.1 * SIM_DEG, 30.0 * SIM_DEG};
    double m[3][3];
    double q_st[4];
    starcal_m3_from_euler_zyx(p_st, m);
    starcal_q_from_m3((const double(*)[3])m, q_st);
    sim_lab(&g_sim, 21u, 0.0, 1u, bg, q_st);
    assert_true(g_sim.n_obs > 300u);
    // Initial mounting about the boresight 1 deg off, zero tilt.
    const double p0[3] = {0.0, 0.0, 31.0 * SIM_DEG};
    double q0[4];
    starcal_m3_from_euler_zyx(p0, m);
    starcal_q_from_m3((const double(*)[3])m, q0);
    init_engine(q0);
    starcal_calib_config_t cfg;
    starcal_calib_config_default(&cfg);
    cfg.method = STARCAL_CALIB_LAB;
    starcal_calib_data_t d;
    sim_data(&g_sim, &d);
    assert_int_equal(run(&g_cal, &cfg, &d, &g_res), STARCAL_OK);
    assert_int_equal(g_res.status, STARCAL_CALIB_CONVERGED);
    check_truth(&g_res, &g_sim.cam_true);
    // Near the pole (γ = 89.5°) β alone is weakly defined: compare the direction.
    const double be = g_res.lab_beta_gamma_rad[0];
    const double ge = g_res.lab_beta_gamma_rad[1];
    const double ue[3] = {cos(be) * cos(ge), sin(be) * cos(ge), sin(ge)};
    const double ut[3] = {cos(bg[0]) * cos(bg[1]), sin(bg[0]) * cos(bg[1]), sin(bg[1])};
    assert_true(starcal_v3_angle(ue, ut) < TOL_MOUNT_RAD);
    assert_true(q_angle(g_res.q_sg, q_st) < TOL_LAB_MOUNT_RAD);
}

// Analytic Jacobian rows vs central differences at the initial point, for a sample of
// blocks of every method.
static void jacobian_check(starcal_calib_method_t method, int estimate_all, double row_time_s)
{
    if (method == STARCAL_CALIB_LAB) {
        const double bg[2] = {30.0 * SIM_DEG, 89.5 * SIM_DEG}; // the simulator's lab preset
        const double q_st[4] = {1.0, 0.0, 0.0, 0.0};
        sim_lab(&g_sim, 9u, 0.0, 2u, bg, q_st);
    } else {
        paper_noise_free();
    }
    init_engine(g_sim.q_sg_init);
    starcal_calib_config_t cfg;
    starcal_calib_config_default(&cfg);
    cfg.method = method;
    if (estimate_all) {
        cfg.estimate_bias = 1;
        cfg.estimate_time_offset = 1;
        cfg.row_time_s = row_time_s;
    }
    starcal_calib_data_t d;
    sim_data(&g_sim, &d);
    assert_int_equal(starcal_calib_start(&g_cal, &cfg, &d), STARCAL_OK);
    // Run past the INIT sweep into the LM phase.
    double x[STARCAL_MAX_LM_PARAMS];
    uint8_t slots[STARCAL_MAX_LM_PARAMS];
    uint32_t n = 0;
    for (int k = 0; k < 100000; ++k) {
        if (starcal_calib_debug_x0(&g_cal, x, slots, &n) == STARCAL_OK) {
            break;
        }
        assert_int_equal(starcal_calib_step(&g_cal, 50u), STARCAL_IN_PROGRESS);
    }
    assert_true(n > 0);
    // Evaluate away from zero so the rotation-vector Jacobians are exercised at a = 0.01.
    for (uint32_t i = 0; i < n; ++i) {
        if (slots[i] >= STARCAL_CALIB_SLOT_MOUNT && slots[i] < STARCAL_CALIB_SLOT_MOUNT + 3) {
            x[i] += 0.01;
        }
        if (slots[i] >= STARCAL_CALIB_SLOT_ATT && method == STARCAL_CALIB_ACFCM) {
            x[i] += 0.002;
        }
        if (slots[i] >= STARCAL_CALIB_SLOT_BIAS && slots[i] < STARCAL_CALIB_SLOT_BIAS + 3) {
            x[i] = 1e-5;
        }
        if (slots[i] == STARCAL_CALIB_SLOT_TIME) {
            x[i] = 0.01;
        }
    }
    static starcal_lm_block_t blk;
    static starcal_lm_block_t bp;
    static starcal_lm_block_t bm;
    const uint32_t nb = (method == STARCAL_CALIB_IAICM) ? d.n_frames : d.n_obs;
    // Central-difference steps per slot: large enough that the 1e-9 px inverse-model
    // tolerance (IAICM) and rounding stay below the tolerance; distortion is linear.
    const double steps[14] = {2e-2, 2e-2, 2e-5, 1e-6, 1e-8, 1e-6, 1e-6,
                              1e-6, 1e-6, 1e-6, 1e-9, 1e-9, 1e-9, 1e-5};
    uint32_t checked = 0;
    for (uint32_t b = 0; b < nb; b += nb / 17u + 1u) {
        assert_int_equal(starcal_calib_debug_eval(&g_cal, b, x, 1, &blk, NULL), STARCAL_OK);
        if (blk.rows == 0) {
            continue;
        }
        ++checked;
        for (uint32_t i = 0; i < n; ++i) {
            const double h = (slots[i] < 14) ? steps[slots[i]] : 1e-6;
            double xp[STARCAL_MAX_LM_PARAMS];
            double xm[STARCAL_MAX_LM_PARAMS];
            memcpy(xp, x, sizeof xp);
            memcpy(xm, x, sizeof xm);
            xp[i] += h;
            xm[i] -= h;
            assert_int_equal(starcal_calib_debug_eval(&g_cal, b, xp, 0, &bp, NULL), STARCAL_OK);
            assert_int_equal(starcal_calib_debug_eval(&g_cal, b, xm, 0, &bm, NULL), STARCAL_OK);
            assert_int_equal(bp.rows, blk.rows);
            double scale = 0.0;
            for (uint32_t r = 0; r < blk.rows; ++r) {
                scale = fmax(scale, fabs(blk.j[r][i]));
            }
            for (uint32_t r = 0; r < blk.rows; ++r) {
                const double fd = (bp.r[r] - bm.r[r]) / (2.0 * h);
                if (!(fabs(blk.j[r][i] - fd) <= TOL_JAC_REL * scale + 1e-9)) {
                    print_message("method %d block %u row %u slot %u\n", (int)method, b, r,
                                  (unsigned)slots[i]);
                }
                SC_ASSERT_NEAR(blk.j[r][i], fd, TOL_JAC_REL * scale + 1e-9);
            }
        }
    }
    assert_true(checked >= 10u);
    assert_int_equal(starcal_calib_abort(&g_cal), STARCAL_OK);
}

static void test_jacobian_acfcm(void **state)
{
    (void)state;
    // With a row time every star image has its own rotation chain (dense blocks).
    jacobian_check(STARCAL_CALIB_ACFCM, 1, 2e-5);
}

static void test_jacobian_acfcm_frame_chain(void **state)
{
    (void)state;
    // Without one the star images of a frame share its chain (factored blocks, expanded
    // by the debug hook): time offset and bias still estimated.
    jacobian_check(STARCAL_CALIB_ACFCM, 1, 0.0);
}

static void test_jacobian_ba(void **state)
{
    (void)state;
    jacobian_check(STARCAL_CALIB_BA, 0, 0.0);
}

static void test_jacobian_iaicm(void **state)
{
    (void)state;
    jacobian_check(STARCAL_CALIB_IAICM, 0, 0.0);
}

static void test_jacobian_lab(void **state)
{
    (void)state;
    jacobian_check(STARCAL_CALIB_LAB, 0, 0.0);
}

// 10 % of the star images misidentified (assigned to a wrong catalogue star): the
// robust fit lands within 1 sigma of the clean fit.
static void test_misidentified_robust(void **state)
{
    (void)state;
    sim_paper_opts_t o;
    paper_opts(&o);
    o.noise_px = 0.1;
    sim_paper(&g_sim, &o);
    init_engine(g_sim.q_sg_true);
    starcal_calib_config_t cfg;
    starcal_calib_config_default(&cfg);
    cfg.mounting_mode = STARCAL_CALIB_MOUNT_FIXED;
    cfg.gyro_cov = 0;
    starcal_calib_data_t d;
    sim_data(&g_sim, &d);
    assert_int_equal(run(&g_cal, &cfg, &d, &g_res), STARCAL_OK);
    const starcal_calib_result_t clean = g_res;
    assert_int_equal(clean.outliers_rejected, 0);
    uint32_t bad = 0;
    for (uint32_t i = 0; i < g_sim.n_obs; i += 10) {
        g_sim.obs[i].star = (uint16_t)((g_sim.obs[i].star + 977u) % g_sim.n_stars);
        ++bad;
    }
    init_engine(g_sim.q_sg_true);
    assert_int_equal(run(&g_cal, &cfg, &d, &g_res), STARCAL_OK);
    assert_int_equal(g_res.status, STARCAL_CALIB_CONVERGED);
    assert_true(g_res.outliers_rejected >= bad * 95u / 100u);
    assert_true(g_res.outliers_rejected <= bad + bad / 20u);
    assert_true((g_res.flags & STARCAL_CALIB_F_OUTLIERS_REJECTED) != 0);
    SC_ASSERT_NEAR(g_res.camera.p.cx, clean.camera.p.cx, clean.sigma[0]);
    SC_ASSERT_NEAR(g_res.camera.p.cy, clean.camera.p.cy, clean.sigma[1]);
    SC_ASSERT_NEAR(g_res.camera.p.f_mm, clean.camera.p.f_mm, clean.sigma[2]);
    SC_ASSERT_NEAR(g_res.camera.p.q1, clean.camera.p.q1, clean.sigma[3]);
    SC_ASSERT_NEAR(g_res.camera.p.q2, clean.camera.p.q2, clean.sigma[4]);
    SC_ASSERT_NEAR(g_res.camera.p.p1, clean.camera.p.p1, clean.sigma[5]);
    SC_ASSERT_NEAR(g_res.camera.p.p2, clean.camera.p.p2, clean.sigma[6]);
}

// The default robust solve (Huber pass 0 at the scale of x0, rejection, re-solve at the
// solution's scale, warm-started) reaches the same answer from two different starts.
static void test_robust_answer_independent_of_start(void **state)
{
    (void)state;
    sim_paper_opts_t o;
    paper_opts(&o);
    o.noise_px = 0.1;
    sim_paper(&g_sim, &o);
    starcal_calib_config_t cfg;
    starcal_calib_config_default(&cfg);
    starcal_calib_data_t d;
    sim_data(&g_sim, &d);
    init_engine(g_sim.q_sg_init);
    assert_int_equal(run(&g_cal, &cfg, &d, &g_res), STARCAL_OK);
    assert_int_equal(g_res.status, STARCAL_CALIB_CONVERGED);
    const starcal_calib_result_t a = g_res;
    starcal_camera_t start = g_sim.cam_init;
    start.p.cx += 3.0;
    start.p.cy -= 2.0;
    start.p.f_mm += 0.01;
    const starcal_calib_model_t f = model(&start, g_sim.q_sg_init);
    assert_int_equal(starcal_calib_init(&g_cal, &f), STARCAL_OK);
    assert_int_equal(run(&g_cal, &cfg, &d, &g_res), STARCAL_OK);
    assert_int_equal(g_res.status, STARCAL_CALIB_CONVERGED);
    double pa[7];
    double pb[7];
    starcal_camera_params_to_array(&a.camera.p, pa);
    starcal_camera_params_to_array(&g_res.camera.p, pb);
    for (int k = 0; k < 7; ++k) {
        SC_ASSERT_NEAR(pb[k], pa[k], TOL_START_SIGMA * a.sigma[k]);
    }
}

/* ---- gates ---- */

static void gate_run(starcal_calib_config_t *cfg, const sim_paper_opts_t *o, uint32_t n_frames)
{
    sim_paper_opts_t oo = *o;
    oo.n_frames = n_frames;
    sim_paper(&g_sim, &oo);
    init_engine(g_sim.q_sg_true);
    starcal_calib_data_t d;
    sim_data(&g_sim, &d);
    assert_int_equal(run(&g_cal, cfg, &d, &g_res), STARCAL_OK);
}

static void expect_rejected(uint32_t flag)
{

    assert_true((g_res.flags & flag) != 0);
    assert_false(g_res.accepted);
    assert_true(starcal_calib_flag_reason(flag)[0] != '\0');
    starcal_calib_model_t before;
    starcal_calib_model_t after;
    assert_int_equal(starcal_calib_installed(&g_cal, &before), STARCAL_OK);
    assert_int_equal(starcal_calib_accept(&g_cal), STARCAL_ERR_CALIB_REJECTED);
    assert_int_equal(starcal_calib_installed(&g_cal, &after), STARCAL_OK);
    assert_memory_equal(&before, &after, sizeof before);
}

static void test_gates(void **state)
{
    (void)state;
    sim_paper_opts_t o;
    paper_opts(&o);
    o.noise_px = 0.1;
    starcal_calib_config_t cfg;

    // not_converged: one LM iteration from the Table-1 initial values.
    starcal_calib_config_default(&cfg);
    cfg.mounting_mode = STARCAL_CALIB_MOUNT_FIXED;
    cfg.lm.max_iterations = 1;
    gate_run(&cfg, &o, PAPER_FRAMES);
    assert_int_equal(g_res.status, STARCAL_CALIB_MAX_ITERATIONS);
    expect_rejected(STARCAL_CALIB_F_NOT_CONVERGED);
    assert_true(strcmp(starcal_calib_flag_name(STARCAL_CALIB_F_NOT_CONVERGED), "not_converged") == 0);

    // residual_too_high: data noise 0.5 px while the configuration says 0.1 px.
    sim_paper_opts_t noisy = o;
    noisy.noise_px = 0.5;
    starcal_calib_config_default(&cfg);
    cfg.mounting_mode = STARCAL_CALIB_MOUNT_FIXED;
    gate_run(&cfg, &noisy, PAPER_FRAMES);
    expect_rejected(STARCAL_CALIB_F_RESIDUAL_TOO_HIGH);

    // sigma_too_high: bounds tighter than the data support.
    starcal_calib_config_default(&cfg);
    cfg.mounting_mode = STARCAL_CALIB_MOUNT_FIXED;
    cfg.sigma_pp_max_px = 1e-4;
    cfg.dist_corner_max_px = 1e-4;
    gate_run(&cfg, &o, PAPER_FRAMES);
    expect_rejected(STARCAL_CALIB_F_SIGMA_TOO_HIGH);
    assert_true((g_res.sigma_too_high_mask & 1u) != 0);
    assert_true((g_res.sigma_too_high_mask & (1u << STARCAL_CALIB_DETAIL_DISTORTION)) != 0);
    assert_true((g_res.sigma_too_high_mask & (1u << STARCAL_CALIB_SLOT_F)) == 0);

    // outside_limits: f limited to within 0.1 % of the initial 25.5 mm (truth 25.6).
    starcal_calib_config_default(&cfg);
    cfg.mounting_mode = STARCAL_CALIB_MOUNT_FIXED;
    cfg.f_ratio_limits[0] = 0.999;
    cfg.f_ratio_limits[1] = 1.001;
    gate_run(&cfg, &o, PAPER_FRAMES);
    expect_rejected(STARCAL_CALIB_F_OUTSIDE_LIMITS);
    assert_true(g_res.outside_limits_mask == (1u << STARCAL_CALIB_SLOT_F));
    assert_true(strcmp(starcal_calib_slot_name(STARCAL_CALIB_ACFCM, STARCAL_CALIB_SLOT_F), "f_mm") == 0);

    // weakly_observable: a condition-number bound below any real problem's.
    starcal_calib_config_default(&cfg);
    cfg.cond_max = 2.0;
    gate_run(&cfg, &o, PAPER_FRAMES);
    expect_rejected(STARCAL_CALIB_F_WEAKLY_OBSERVABLE);
    assert_true(g_res.weak_slot < STARCAL_CALIB_NSLOTS);

    // insufficient_rotation + mounting_unobservable: 8 s about x only.
    starcal_calib_config_default(&cfg);
    sim_paper_opts_t one = o;
    one.axes = 1;
    gate_run(&cfg, &one, 40u);
    expect_rejected(STARCAL_CALIB_F_INSUFFICIENT_ROTATION);
    assert_true((g_res.flags & STARCAL_CALIB_F_MOUNTING_UNOBSERVABLE) != 0);
    // Same motion with the mounting fixed: insufficient_rotation only.
    cfg.mounting_mode = STARCAL_CALIB_MOUNT_FIXED;
    gate_run(&cfg, &one, 40u);
    assert_true((g_res.flags & STARCAL_CALIB_F_INSUFFICIENT_ROTATION) != 0);
    assert_true((g_res.flags & STARCAL_CALIB_F_MOUNTING_UNOBSERVABLE) == 0);

    // no_improvement: the installed model is the truth and the run stops after two
    // iterations from the Table-1 initial values.
    sim_paper(&g_sim, &o);
    const starcal_calib_model_t truth = model(&g_sim.cam_true, g_sim.q_sg_true);
    assert_int_equal(starcal_calib_init(&g_cal, &truth), STARCAL_OK);
    starcal_calib_config_default(&cfg);
    cfg.mounting_mode = STARCAL_CALIB_MOUNT_FIXED;
    cfg.use_initial = 1;
    cfg.initial = model(&g_sim.cam_init, g_sim.q_sg_true);
    cfg.lm.max_iterations = 1;
    cfg.lm.initial_tau = 1e3; // heavy damping: the one step barely moves
    starcal_calib_data_t d;
    sim_data(&g_sim, &d);
    assert_int_equal(run(&g_cal, &cfg, &d, &g_res), STARCAL_OK);
    expect_rejected(STARCAL_CALIB_F_NO_IMPROVEMENT);
    assert_true(g_res.refit_rms_px >= g_res.refit_rms_installed_px);
}

// Accepted result installs; previous/factory restore; blob round trip and corruption.
static void test_accept_store_blob(void **state)
{
    (void)state;
    sim_paper_opts_t o;
    paper_opts(&o);
    o.noise_px = 0.1;
    sim_paper(&g_sim, &o);
    init_engine(g_sim.q_sg_init);
    starcal_calib_config_t cfg;
    starcal_calib_config_default(&cfg);
    starcal_calib_data_t d;
    sim_data(&g_sim, &d);
    assert_int_equal(starcal_calib_accept(&g_cal), STARCAL_ERR_CALIB_NOT_READY);
    assert_int_equal(starcal_calib_restore(&g_cal, STARCAL_CALIB_RESTORE_PREVIOUS),
                     STARCAL_ERR_CALIB_NOT_READY);
    assert_int_equal(run(&g_cal, &cfg, &d, &g_res), STARCAL_OK);
    assert_true(g_res.accepted);
    assert_true((g_res.flags & STARCAL_CALIB_GATING_FLAGS) == 0);
    assert_int_equal(starcal_calib_accept(&g_cal), STARCAL_OK);
    assert_int_equal(starcal_calib_accept(&g_cal), STARCAL_ERR_CALIB_NOT_READY);
    starcal_calib_model_t m;
    assert_int_equal(starcal_calib_installed(&g_cal, &m), STARCAL_OK);
    assert_true(m.camera.p.cx == g_res.camera.p.cx && m.camera.p.f_mm == g_res.camera.p.f_mm);
    assert_true(q_angle(m.q_sg, g_res.q_sg) < 1e-12);
    static uint8_t blob[STARCAL_CALIB_BLOB_SIZE + 8];
    size_t len = 0;
    assert_int_equal(starcal_calib_save(&g_cal, blob, 10, &len), STARCAL_ERR_CAPACITY);
    assert_int_equal(starcal_calib_save(&g_cal, blob, sizeof blob, &len), STARCAL_OK);
    assert_int_equal(len, STARCAL_CALIB_BLOB_SIZE);
    // previous = factory (initial) model
    assert_int_equal(starcal_calib_restore(&g_cal, STARCAL_CALIB_RESTORE_PREVIOUS), STARCAL_OK);
    starcal_calib_model_t p;
    assert_int_equal(starcal_calib_installed(&g_cal, &p), STARCAL_OK);
    assert_true(p.camera.p.f_mm == g_sim.cam_init.p.f_mm);
    assert_int_equal(starcal_calib_load(&g_cal, blob, len), STARCAL_OK);
    assert_int_equal(starcal_calib_installed(&g_cal, &p), STARCAL_OK);
    assert_memory_equal(&p, &m, sizeof p);
    assert_int_equal(starcal_calib_restore(&g_cal, STARCAL_CALIB_RESTORE_FACTORY), STARCAL_OK);
    assert_int_equal(starcal_calib_installed(&g_cal, &p), STARCAL_OK);
    assert_true(p.camera.p.f_mm == g_sim.cam_init.p.f_mm);
    // Any flipped bit, a wrong length or a wrong magic: status, model unchanged.
    for (size_t i = 0; i < len; i += 7) {
        blob[i] ^= 0x10u;
        assert_int_equal(starcal_calib_load(&g_cal, blob, len), STARCAL_ERR_CALIB_BLOB);
        blob[i] ^= 0x10u;
    }
    assert_int_equal(starcal_calib_load(&g_cal, blob, len - 1), STARCAL_ERR_CALIB_BLOB);
    starcal_calib_model_t q;
    assert_int_equal(starcal_calib_installed(&g_cal, &q), STARCAL_OK);
    assert_memory_equal(&p, &q, sizeof p);
    assert_int_equal(starcal_calib_restore(&g_cal, (starcal_calib_restore_which_t)7),
                     STARCAL_ERR_RANGE);
}

// Every call in a wrong order returns a status.
static void test_call_order_and_bad_input(void **state)
{
    (void)state;
    static starcal_calib_t fresh;
    starcal_calib_result_t r;
    starcal_calib_config_t cfg;
    starcal_calib_config_default(&cfg);
    starcal_calib_data_t d;
    paper_noise_free();
    sim_data(&g_sim, &d);
    assert_int_equal(starcal_calib_step(&fresh, 10), STARCAL_ERR_NOT_INIT);
    assert_int_equal(starcal_calib_start(&fresh, &cfg, &d), STARCAL_ERR_NOT_INIT);
    assert_int_equal(starcal_calib_accept(&fresh), STARCAL_ERR_NOT_INIT);
    assert_int_equal(starcal_calib_init(NULL, NULL), STARCAL_ERR_NULL);
    starcal_calib_model_t bad = model(&g_sim.cam_init, g_sim.q_sg_init);
    bad.q_sg[0] = 2.0;
    assert_int_equal(starcal_calib_init(&g_cal, &bad), STARCAL_ERR_RANGE);
    init_engine(g_sim.q_sg_init);
    assert_int_equal(starcal_calib_step(&g_cal, 10), STARCAL_ERR_STATE);
    assert_int_equal(starcal_calib_result(&g_cal, &r), STARCAL_ERR_CALIB_NOT_READY);
    assert_int_equal(starcal_calib_abort(&g_cal), STARCAL_ERR_STATE);
    cfg.centroid_sigma_px = -1.0;
    assert_int_equal(starcal_calib_start(&g_cal, &cfg, &d), STARCAL_ERR_CONFIG);
    starcal_calib_config_default(&cfg);
    starcal_calib_data_t dbad = d;
    dbad.n_frames = 1;
    assert_int_equal(starcal_calib_start(&g_cal, &cfg, &dbad), STARCAL_ERR_RANGE);
    dbad = d;
    dbad.n_stars = 10; // star indices out of range
    assert_int_equal(starcal_calib_start(&g_cal, &cfg, &dbad), STARCAL_ERR_RANGE);
    assert_int_equal(starcal_calib_start(&g_cal, &cfg, &d), STARCAL_OK);
    assert_int_equal(starcal_calib_start(&g_cal, &cfg, &d), STARCAL_ERR_STATE);
    assert_int_equal(starcal_calib_step(&g_cal, 0), STARCAL_ERR_RANGE);
    assert_int_equal(starcal_calib_step(&g_cal, 100), STARCAL_IN_PROGRESS);
    assert_int_equal(starcal_calib_result(&g_cal, &r), STARCAL_ERR_CALIB_NOT_READY);
    assert_int_equal(starcal_calib_accept(&g_cal), STARCAL_ERR_CALIB_NOT_READY);
    assert_int_equal(starcal_calib_restore(&g_cal, STARCAL_CALIB_RESTORE_FACTORY),
                     STARCAL_ERR_STATE);
    static uint8_t blob[STARCAL_CALIB_BLOB_SIZE];
    assert_int_equal(starcal_calib_load(&g_cal, blob, sizeof blob), STARCAL_ERR_STATE);
    assert_int_equal(starcal_calib_abort(&g_cal), STARCAL_OK);
    assert_int_equal(starcal_calib_step(&g_cal, 10), STARCAL_ERR_STATE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_acfcm_mounting_estimated_recovers_truth),
        cmocka_unit_test(test_acfcm_mounting_fixed_recovers_truth),
        cmocka_unit_test(test_acfcm_bias_and_time_offset),
        cmocka_unit_test(test_acfcm_two_segments),
        cmocka_unit_test(test_ba_recovers_truth),
        cmocka_unit_test(test_iaicm_recovers_truth),
        cmocka_unit_test(test_lab_recovers_truth),
        cmocka_unit_test(test_jacobian_acfcm),
        cmocka_unit_test(test_jacobian_acfcm_frame_chain),
        cmocka_unit_test(test_jacobian_ba),
        cmocka_unit_test(test_jacobian_iaicm),
        cmocka_unit_test(test_jacobian_lab),
        cmocka_unit_test(test_misidentified_robust),
        cmocka_unit_test(test_robust_answer_independent_of_start),
        cmocka_unit_test(test_gates),
        cmocka_unit_test(test_accept_store_blob),
        cmocka_unit_test(test_call_order_and_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
