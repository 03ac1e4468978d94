// Speed: host time to solve ACFCM on ~30,000 star images with 16 parameters (7
// intrinsics, mounting 3, reference attitude 3, gyro bias 3 with its prior), starcal vs
// Ceres 2.1 on the same problem in the same run, Ceres with a per-star-image and a
// per-frame residual-block layout, tight tolerances, one thread. Prints medians of
// repeated solves and the cost each reaches.
//   usage: bench_calib_speed [repeats] [starcal]   ("starcal": skip Ceres)
#define SIM_MAX_STARS 6700
#define SIM_MAX_FRAMES 1000
#define SIM_MAX_OBS 32000
#include <algorithm>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "calib_sim.h"
#include "ceres_acfcm.h"

static sim_t g_sim;
static starcal_calib_t g_cal;

struct BiasPrior {
    double isig;
    template <typename T>
    bool operator()(const T *b, T *r) const
    {
        for (int i = 0; i < 3; ++i) {
            r[i] = b[i] * T(isig);
        }
        return true;
    }
};

// Process CPU time: the machine is shared (load ~5x its cores), so wall time would
// measure the other processes; both solvers run single-threaded.
static double now_s()
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

static void m3a(const double m[3][3], std::array<double, 9> &a)
{
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
            a[3 * r + c] = m[r][c];
}

int main(int argc, char **argv)
{
    const int reps = (argc > 1) ? std::atoi(argv[1]) : 5;
    sim_paper_opts_t o;
    sim_paper_defaults(&o);
    o.n_frames = 960;
    o.noise_px = 0.1;
    o.seed = 3;
    sim_paper(&g_sim, &o);
    std::printf("data: %u star images, %u frames\n", g_sim.n_obs, g_sim.n_frames);
    starcal_calib_model_t f;
    f.camera = g_sim.cam_init;
    std::memcpy(f.q_sg, g_sim.q_sg_init, sizeof f.q_sg);
    starcal_calib_config_t cfg;
    starcal_calib_config_default(&cfg);
    cfg.lm.loss = STARCAL_LM_LOSS_NONE;
    cfg.lm.reject_sigma = 0.0;
    cfg.estimate_bias = 1;
    cfg.gyro_cov = 0;
    starcal_calib_data_t d;
    sim_data(&g_sim, &d);
    std::vector<double> t_sc;
    double sc_cost = 0.0;
    uint32_t sc_iter = 0;
    starcal_calib_result_t res;
    for (int r = 0; r < reps; ++r) {
        if (starcal_calib_init(&g_cal, &f) != STARCAL_OK) {
            return 1;
        }
        const double t0 = now_s();
        starcal_status_t st = starcal_calib_start(&g_cal, &cfg, &d);
        while (st == STARCAL_OK || st == STARCAL_IN_PROGRESS) {
            st = starcal_calib_step(&g_cal, 1u << 30);
            if (st == STARCAL_OK) {
                break;
            }
        }
        t_sc.push_back(now_s() - t0);
        if (st != STARCAL_OK || starcal_calib_result(&g_cal, &res) != STARCAL_OK) {
            std::printf("starcal failed %d\n", (int)st);
            return 1;
        }
        sc_cost = starcal_lm_result(&g_cal.lm)->final_cost;
        sc_iter = res.iterations;
    }
    std::printf("starcal: n_params %u, median %.1f ms (min %.1f, max %.1f) over %d, %u iterations, cost %.12g, status %d\n",
                res.n_est, 1e3 * median(t_sc), 1e3 * *std::min_element(t_sc.begin(), t_sc.end()),
                1e3 * *std::max_element(t_sc.begin(), t_sc.end()), reps, sc_iter, sc_cost, (int)res.status);

    ceres_acfcm::Geometry geo;
    double c_sg0[3][3];
    starcal_q_to_m3(g_sim.q_sg_init, c_sg0);
    m3a(c_sg0, geo.c_sg0);
    double c_s0i0[3][3];
    starcal_q_to_m3(g_sim.q_si_true[0], c_s0i0);
    // A_k: trapezoid of C_{G_0 G} over the frames (as the lib does).
    std::vector<std::array<double, 9>> a_k(g_sim.n_frames);
    {
        double acc[3][3] = {{0}};
        for (uint32_t k = 0; k < g_sim.n_frames; ++k) {
            if (k > 0) {
                double m0[3][3], m1[3][3];
                starcal_q_to_m3(g_sim.frames[k - 1].q_gk_g0, m0);
                starcal_q_to_m3(g_sim.frames[k].q_gk_g0, m1);
                const double dt = (double)(g_sim.frames[k].t_us - g_sim.frames[k - 1].t_us) * 1e-6;
                for (int i = 0; i < 3; ++i)
                    for (int j = 0; j < 3; ++j)
                        acc[i][j] += 0.5 * dt * (m0[j][i] + m1[j][i]);
            }
            m3a(acc, a_k[k]);
        }
    }
    auto star_data = [&](uint32_t i) {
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
        m3a(dc, sd.dc);
        sd.a = a_k[ob.frame];
        return sd;
    };
    const bool only_starcal = (argc > 2 && std::strcmp(argv[2], "starcal") == 0);
    for (int layout = 0; layout < (only_starcal ? 0 : 2); ++layout) {
        std::vector<double> t_c;
        double cost = 0.0;
        int iters = 0;
        for (int r = 0; r < reps; ++r) {
            double intr[7] = {511.5, 511.5, 25.5, 0, 0, 0, 0};
            double mnt[3] = {0, 0, 0}, att[3] = {0, 0, 0}, bias[3] = {0, 0, 0};
            ceres::Problem problem;
            if (layout == 0) {
                for (uint32_t i = 0; i < g_sim.n_obs; ++i) {
                    problem.AddResidualBlock(
                        new ceres::AutoDiffCostFunction<ceres_acfcm::StarCostBias, 2, 7, 3, 3, 3>(
                            new ceres_acfcm::StarCostBias{&geo, star_data(i)}),
                        nullptr, intr, mnt, att, bias);
                }
            } else {
                for (uint32_t k = 0; k < g_sim.n_frames; ++k) {
                    const starcal_calib_frame_t &fr = g_sim.frames[k];
                    if (fr.n_obs == 0) {
                        continue;
                    }
                    auto *fc = new ceres_acfcm::FrameCost{&geo, {}, true};
                    for (uint32_t i = fr.first_obs; i < fr.first_obs + fr.n_obs; ++i) {
                        fc->stars.push_back(star_data(i));
                    }
                    auto *cost_fn = new ceres::DynamicAutoDiffCostFunction<ceres_acfcm::FrameCost, 4>(fc);
                    cost_fn->AddParameterBlock(7);
                    cost_fn->AddParameterBlock(3);
                    cost_fn->AddParameterBlock(3);
                    cost_fn->AddParameterBlock(3);
                    cost_fn->SetNumResiduals(2 * (int)fr.n_obs);
                    problem.AddResidualBlock(cost_fn, nullptr, {intr, mnt, att, bias});
                }
            }
            problem.AddResidualBlock(new ceres::AutoDiffCostFunction<BiasPrior, 3, 3>(
                                         new BiasPrior{1.0 / cfg.gyro_bias_sigma_rad_s}),
                                     nullptr, bias);
            ceres::Solver::Options opt;
            opt.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
            opt.max_num_iterations = 500;
            opt.function_tolerance = 1e-15;
            opt.gradient_tolerance = 1e-15;
            opt.parameter_tolerance = 1e-15;
            opt.num_threads = 1;
            ceres::Solver::Summary sum;
            const double t0 = now_s();
            ceres::Solve(opt, &problem, &sum);
            t_c.push_back(now_s() - t0);
            cost = sum.final_cost;
            iters = (int)sum.iterations.size() - 1;
        }
        std::printf("ceres %s: median %.1f ms (min %.1f, max %.1f), %d iterations, cost %.12g (rel diff to starcal %.2g); ratio ceres/starcal %.2f\n",
                    layout == 0 ? "per-star-image" : "per-frame", 1e3 * median(t_c),
                    1e3 * *std::min_element(t_c.begin(), t_c.end()),
                    1e3 * *std::max_element(t_c.begin(), t_c.end()), iters, cost,
                    std::fabs(cost - sc_cost) / sc_cost, median(t_c) / median(t_sc));
    }
    return 0;
}
