// Host cross-check: the same ACFCM problem (paper scenario, 0.1 px centroid noise,
// mounting estimated) solved by starcal's LM and by Ceres with an independent model
// (benchmarks/calib/ceres_acfcm.h, automatic derivatives) reaches the same minimum.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "calib_sim.h"
#include "ceres_acfcm.h"

static constexpr double TOL_COST_REL = 1e-9;   // issue #8: cost within 1e-9 relative
static constexpr double TOL_PARAM_SIGMA = 1e-3; // issue #8: parameters within 1e-3 sigma

static sim_t g_sim;
static starcal_calib_t g_cal;

static void m3_to_array(const double m[3][3], std::array<double, 9> &a)
{
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            a[3 * r + c] = m[r][c];
        }
    }
}

static double q_angle(const double a[4], const double b[4])
{
    double bc[4], d[4], th[3];
    starcal_q_conj(b, bc);
    starcal_q_mul(a, bc, d);
    starcal_q_log(d, th);
    return starcal_v3_norm(th);
}

int main()
{
    sim_paper_opts_t o;
    sim_paper_defaults(&o);
    o.noise_px = 0.1;
    o.seed = 7;
    sim_paper(&g_sim, &o);
    starcal_calib_model_t f;
    f.camera = g_sim.cam_init;
    std::memcpy(f.q_sg, g_sim.q_sg_init, sizeof f.q_sg);
    if (starcal_calib_init(&g_cal, &f) != STARCAL_OK) {
        std::printf("FAIL init\n");
        return 1;
    }
    starcal_calib_config_t cfg;
    starcal_calib_config_default(&cfg);
    cfg.lm.loss = STARCAL_LM_LOSS_NONE;
    cfg.lm.reject_sigma = 0.0;
    cfg.gyro_cov = 0;
    starcal_calib_data_t d;
    sim_data(&g_sim, &d);
    starcal_status_t st = starcal_calib_start(&g_cal, &cfg, &d);
    while (st == STARCAL_OK || st == STARCAL_IN_PROGRESS) {
        st = starcal_calib_step(&g_cal, 100000u);
        if (st == STARCAL_OK) {
            break;
        }
    }
    starcal_calib_result_t res;
    if (st != STARCAL_OK || starcal_calib_result(&g_cal, &res) != STARCAL_OK) {
        std::printf("FAIL starcal run %d\n", (int)st);
        return 1;
    }
    const starcal_lm_result_t *lr = starcal_lm_result(&g_cal.lm);

    // Ceres: start from the Table-1 initial camera and mounting and the true frame-0
    // attitude; the minimum must not depend on the start.
    ceres_acfcm::Geometry geo;
    double c_sg0[3][3];
    starcal_q_to_m3(g_sim.q_sg_init, c_sg0);
    m3_to_array(c_sg0, geo.c_sg0);
    double c_s0i0[3][3];
    starcal_q_to_m3(g_sim.q_si_true[0], c_s0i0);
    double intr[7] = {511.5, 511.5, 25.5, 0, 0, 0, 0};
    double mnt[3] = {0, 0, 0};
    double att[3] = {0, 0, 0};
    ceres::Problem problem;
    for (uint32_t i = 0; i < g_sim.n_obs; ++i) {
        const starcal_calib_obs_t &ob = g_sim.obs[i];
        ceres_acfcm::StarData sd;
        sd.u_px = ob.u_px;
        sd.v_px = ob.v_px;
        sd.isig = 1.0 / cfg.centroid_sigma_px;
        double z[3];
        starcal_m3_mulv(c_s0i0, g_sim.u_i[ob.star], z);
        sd.z0 = {z[0], z[1], z[2]};
        double dc[3][3];
        starcal_q_to_m3(g_sim.frames[ob.frame].q_gk_g0, dc);
        m3_to_array(dc, sd.dc);
        sd.a.fill(0.0);
        auto *cost = new ceres::AutoDiffCostFunction<ceres_acfcm::StarCost, 2, 7, 3, 3>(
            new ceres_acfcm::StarCost{&geo, sd});
        problem.AddResidualBlock(cost, nullptr, intr, mnt, att);
    }
    ceres::Solver::Options opt;
    opt.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    opt.max_num_iterations = 500;
    opt.function_tolerance = 1e-16;
    opt.gradient_tolerance = 1e-16;
    opt.parameter_tolerance = 1e-16;
    opt.num_threads = 1;
    ceres::Solver::Summary sum;
    ceres::Solve(opt, &problem, &sum);
    std::printf("ceres: %s cost %.15g iters %d\n", sum.termination_type == ceres::CONVERGENCE ? "converged" : "not converged",
                sum.final_cost, (int)sum.iterations.size());
    std::printf("starcal: cost %.15g iters %u\n", lr->final_cost, res.iterations);
    int fail = 0;
    const double rel = std::fabs(sum.final_cost - lr->final_cost) / lr->final_cost;
    std::printf("cost rel diff %.3g (tol %.1g)\n", rel, TOL_COST_REL);
    if (!(rel <= TOL_COST_REL)) {
        fail = 1;
    }
    const double mine[7] = {res.camera.p.cx, res.camera.p.cy, res.camera.p.f_mm, res.camera.p.q1,
                            res.camera.p.q2, res.camera.p.p1, res.camera.p.p2};
    for (int i = 0; i < 7; ++i) {
        const double z = std::fabs(mine[i] - intr[i]) / res.sigma_plain[i];
        std::printf("param %d: starcal %.12g ceres %.12g  |diff|/sigma %.3g\n", i, mine[i], intr[i], z);
        if (!(z <= TOL_PARAM_SIGMA)) {
            fail = 1;
        }
    }
    // Mounting and reference attitude as rotations (parameterisation-independent).
    double em[3][3], csg[3][3], qm[4], qsg[4];
    ceres::AngleAxisToRotationMatrix(mnt, ceres::RowMajorAdapter3x3(&em[0][0]));
    starcal_m3_mul(em, c_sg0, csg);
    starcal_q_from_m3(csg, qsg);
    starcal_q_canonical(qsg, qm);
    const double smax = std::fmax(res.mounting_sigma_rad[0],
                                  std::fmax(res.mounting_sigma_rad[1], res.mounting_sigma_rad[2]));
    const double dm = q_angle(qm, res.q_sg);
    std::printf("mounting |diff| %.3g rad = %.3g sigma\n", dm, dm / smax);
    if (!(dm <= TOL_PARAM_SIGMA * smax)) {
        fail = 1;
    }
    double ea[3][3], csi[3][3], qa[4];
    ceres::AngleAxisToRotationMatrix(att, ceres::RowMajorAdapter3x3(&ea[0][0]));
    starcal_m3_mul(ea, c_s0i0, csi);
    starcal_q_from_m3(csi, qa);
    const double da = q_angle(qa, res.q_si_ref[0]);
    std::printf("reference attitude |diff| %.3g rad\n", da);
    if (!(da <= TOL_PARAM_SIGMA * smax * 2.0)) {
        fail = 1;
    }
    std::printf(fail ? "FAIL\n" : "PASS\n");
    return fail;
}
