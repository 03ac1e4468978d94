// Monte Carlo on the paper scenario (calib_sim.h, gyro ARW 0.003 deg/sqrt(h), bias drawn
// per run from N(0, 0.01 deg/h) per axis): for IAICM, ACFCM with the mounting estimated,
// fixed at truth, or known with a 10" prior (prior mean drawn per run around the truth),
// and per-frame bundle adjustment, the mean and standard deviation of every intrinsic
// over the runs beside the paper's Tables 2-3, the mean reported sigma, the Cramér–Rao
// bound sqrt(diag(F^-1)) of the model (F = JᵀJ/σ² at the estimate, priors included;
// the plain model treats the gyro as exact) and efficiency = std / bound. Also the
// per-frame-refit residual on noise-free positions (the paper's Fig. 5 quantity).
// Also the gyro-noise-aware MAP mode (lib/acfn; its bound column is the plain model's).
//   usage: bench_calib_mc RUNS NOISE_PX [SEED0 [NAME_FILTER]]
#include <Eigen/Dense>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "calib_sim.h"

static sim_t g_sim;
static starcal_calib_t g_cal;

namespace {

const char *k_names[7] = {"x0 [px]", "y0 [px]", "f [mm]", "q1", "q2", "p1", "p2"};
const double k_truth[7] = {5.0, -5.0, 25.6, 2e-4, -4e-7, 2e-4, 2e-4};
// Paper Tables 2 (IAICM) and 3 (ACFCM): mean and std at 0.1 and 0.2 px.
const double k_paper_iaicm[2][2][7] = {
    {{4.89, -5.02, 25.5999, 2.01e-4, -5.38e-7, 1.99e-4, 2e-4},
     {1.23, 1.21, 0.0013, 1.84e-5, 1.9e-6, 6.55e-6, 6.2e-6}},
    {{4.73, -5.49, 25.6002, 1.96e-4, 5.16e-8, 1.98e-4, 1.97e-4},
     {3.02, 2.79, 0.0026, 3e-5, 3.77e-6, 1.56e-5, 1.43e-5}}};
const double k_paper_acfcm[2][2][7] = {
    {{5.05, -4.97, 25.6000, 1.96e-4, 1.55e-7, 1.99e-4, 2.02e-4},
     {0.45, 0.56, 0.0007, 1.0e-6, 1.88e-6, 1.65e-4, 1.66e-4}},
    {{5.03, -4.92, 25.6002, 1.97e-4, -5.82e-8, 2.02e-4, 1.98e-4},
     {0.99, 1.12, 0.0014, 2.15e-5, 2.29e-6, 5.49e-6, 5.55e-6}}};

struct Method {
    std::string name;
    starcal_calib_method_t method;
    starcal_calib_mounting_mode_t mode;
    bool prior;
    bool gyro_map; // gyro-noise-aware MAP mode (lib/acfn): its bound column is the plain model's
    std::vector<std::array<double, 7>> est, sig, sig_plain, bound;
    std::vector<double> fig5;
    int failed = 0, not_accepted = 0;
};

double refit_rms_noise_free(const starcal_camera_t &cam)
{
    // Per-frame attitude refit (Gauss–Newton from the true attitude) to the noise-free
    // positions with the calibrated camera: what no attitude can absorb.
    double ss = 0.0;
    long n = 0;
    for (uint32_t k = 0; k < g_sim.n_frames; ++k) {
        const starcal_calib_frame_t &fr = g_sim.frames[k];
        if (fr.n_obs < 3) {
            continue;
        }
        Eigen::Quaterniond q(g_sim.q_si_true[k][0], g_sim.q_si_true[k][1], g_sim.q_si_true[k][2],
                             g_sim.q_si_true[k][3]);
        for (int it = 0; it < 6; ++it) {
            Eigen::Matrix3d r = q.toRotationMatrix();
            Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
            Eigen::Vector3d g = Eigen::Vector3d::Zero();
            double s2 = 0.0;
            for (uint32_t i = fr.first_obs; i < fr.first_obs + fr.n_obs; ++i) {
                Eigen::Vector3d u(g_sim.u_i[g_sim.obs[i].star]);
                Eigen::Vector3d s = r * u;
                double uv[2], js[2][3];
                if (starcal_camera_project(&cam, s.data(), uv, nullptr, js) != STARCAL_OK) {
                    continue;
                }
                Eigen::Matrix<double, 2, 3> jsm;
                jsm << js[0][0], js[0][1], js[0][2], js[1][0], js[1][1], js[1][2];
                Eigen::Matrix3d sk;
                sk << 0, -s.z(), s.y(), s.z(), 0, -s.x(), -s.y(), s.x(), 0;
                Eigen::Matrix<double, 2, 3> jr = -jsm * sk;
                Eigen::Vector2d e(uv[0] - g_sim.u_true[i], uv[1] - g_sim.v_true[i]);
                h += jr.transpose() * jr;
                g += jr.transpose() * e;
                s2 += e.squaredNorm();
                if (it == 5) {
                    ss += e.squaredNorm();
                    ++n;
                }
            }
            Eigen::Vector3d d = -h.ldlt().solve(g);
            const double a = d.norm();
            if (a > 0) {
                q = Eigen::Quaterniond(Eigen::AngleAxisd(a, d / a)) * q;
            }
            (void)s2;
        }
    }
    return n > 0 ? std::sqrt(ss / (double)n) : 0.0;
}

} // namespace

int main(int argc, char **argv)
{
    if (argc < 3) {
        std::fprintf(stderr, "usage: bench_calib_mc RUNS NOISE_PX [SEED0]\n");
        return 2;
    }
    const int runs = std::atoi(argv[1]);
    const double noise = std::atof(argv[2]);
    const uint64_t seed0 = (argc > 3) ? std::strtoull(argv[3], nullptr, 10) : 1000u;
    const double arw = 0.003 * SIM_DEG / 60.0;
    const double bias_sig = 0.01 * SIM_DEG / 3600.0;
    const double prior_sig = 10.0 / 3600.0 * SIM_DEG;
    std::vector<Method> ms = {
        {"IAICM", STARCAL_CALIB_IAICM, STARCAL_CALIB_MOUNT_FIXED, false, false, {}, {}, {}, {}, {}},
        {"ACFCM mounting estimated", STARCAL_CALIB_ACFCM, STARCAL_CALIB_MOUNT_ESTIMATE, false, false, {}, {}, {}, {}, {}},
        {"ACFCM mounting fixed at truth", STARCAL_CALIB_ACFCM, STARCAL_CALIB_MOUNT_FIXED, false, false, {}, {}, {}, {}, {}},
        {"ACFCM mounting 10\" prior", STARCAL_CALIB_ACFCM, STARCAL_CALIB_MOUNT_PRIOR, true, false, {}, {}, {}, {}, {}},
        {"bundle adjustment", STARCAL_CALIB_BA, STARCAL_CALIB_MOUNT_FIXED, false, false, {}, {}, {}, {}, {}},
        {"ACFCM gyro-noise-aware (MAP), mounting estimated", STARCAL_CALIB_ACFCM, STARCAL_CALIB_MOUNT_ESTIMATE, false, true, {}, {}, {}, {}, {}}};
    // Optional 4th argument: run only the methods whose name contains it (e.g. "MAP").
    if (argc > 4) {
        std::vector<Method> keep;
        for (const Method &m : ms) {
            if (m.name.find(argv[4]) != std::string::npos) {
                keep.push_back(m);
            }
        }
        ms = keep;
    }
    for (int run = 0; run < runs; ++run) {
        sim_paper_opts_t o;
        sim_paper_defaults(&o);
        o.seed = seed0 + (uint64_t)run;
        o.noise_px = noise;
        o.arw_rad_rts = arw;
        sim_rng_t br = {0xB1A5u + 7919u * (uint64_t)run};
        for (int i = 0; i < 3; ++i) {
            o.bias_rad_s[i] = bias_sig * sim_gauss(&br);
        }
        sim_paper(&g_sim, &o);
        // Prior mean: the truth rotated by N(0, 10") per axis (in S).
        double pe[3] = {prior_sig * sim_gauss(&br), prior_sig * sim_gauss(&br), prior_sig * sim_gauss(&br)};
        double qe[4], q_prior[4];
        starcal_q_exp(pe, qe);
        starcal_q_mul(qe, g_sim.q_sg_true, q_prior);
        for (Method &m : ms) {
            starcal_calib_model_t f;
            f.camera = g_sim.cam_init;
            const double *q0 = g_sim.q_sg_init;
            if (m.method == STARCAL_CALIB_ACFCM && m.mode == STARCAL_CALIB_MOUNT_FIXED) {
                q0 = g_sim.q_sg_true;
            }
            if (m.prior) {
                q0 = q_prior;
            }
            std::memcpy(f.q_sg, q0, sizeof f.q_sg);
            if (starcal_calib_init(&g_cal, &f) != STARCAL_OK) {
                return 1;
            }
            starcal_calib_config_t cfg;
            starcal_calib_config_default(&cfg);
            cfg.method = m.method;
            cfg.mounting_mode = m.mode;
            cfg.mounting_prior_sigma_rad = prior_sig;
            cfg.centroid_sigma_px = noise > 0 ? noise : 0.1;
            cfg.gyro_arw_rad_rts = arw;
            cfg.gyro_bias_sigma_rad_s = bias_sig;
            cfg.gyro_map = m.gyro_map ? 1u : 0u;
            starcal_calib_data_t d;
            sim_data(&g_sim, &d);
            starcal_status_t st = starcal_calib_start(&g_cal, &cfg, &d);
            while (st == STARCAL_OK || st == STARCAL_IN_PROGRESS) {
                st = starcal_calib_step(&g_cal, 1u << 30);
                if (st == STARCAL_OK) {
                    break;
                }
            }
            starcal_calib_result_t res;
            if (st != STARCAL_OK || starcal_calib_result(&g_cal, &res) != STARCAL_OK ||
                res.status != STARCAL_CALIB_CONVERGED) {
                ++m.failed;
                continue;
            }
            if (!res.accepted) {
                ++m.not_accepted;
            }
            const starcal_lm_result_t *lr = starcal_lm_result(&g_cal.lm);
            const int n = (int)res.n_est;
            Eigen::MatrixXd h(n, n);
            for (int a = 0; a < n; ++a)
                for (int b = 0; b < n; ++b)
                    h(a, b) = lr->h[a][b];
            Eigen::MatrixXd hi = h.ldlt().solve(Eigen::MatrixXd::Identity(n, n));
            std::array<double, 7> e{}, s{}, sp{}, bd{};
            const double p[7] = {res.camera.p.cx - 511.5, res.camera.p.cy - 511.5, res.camera.p.f_mm,
                                 res.camera.p.q1, res.camera.p.q2, res.camera.p.p1, res.camera.p.p2};
            for (int i = 0; i < 7; ++i) {
                e[i] = p[i];
                s[i] = res.sigma[i];
                sp[i] = res.sigma_plain[i];
                bd[i] = std::sqrt(hi(i, i)) * (noise > 0 ? 1.0 : 0.0);
            }
            m.est.push_back(e);
            m.sig.push_back(s);
            m.sig_plain.push_back(sp);
            m.bound.push_back(bd);
            m.fig5.push_back(refit_rms_noise_free(res.camera));
        }
    }
    const int pi = (noise > 0.15) ? 1 : 0;
    std::printf("## Monte Carlo, paper scenario, centroid noise %.3g px, %d runs (seeds %llu..)\n\n", noise,
                runs, (unsigned long long)seed0);
    std::printf("Sampling error of a std over N runs: 1/sqrt(2(N-1)) = %.1f %%.\n\n",
                100.0 / std::sqrt(2.0 * (runs - 1 > 0 ? runs - 1 : 1)));
    const Method &ba = ms[4];
    for (const Method &m : ms) {
        const size_t n = m.est.size();
        std::printf("### %s (%zu converged, %d failed, %d not accepted by the gates)\n\n", m.name.c_str(), n,
                    m.failed, m.not_accepted);
        std::printf("| param | truth | mean | std (MC) | mean reported sigma | sigma w/o gyro term | bound | std/bound |%s paper mean | paper std |\n",
                    m.method == STARCAL_CALIB_IAICM ? " std/gyro-free bound (BA) |" : "");
        std::printf("|---|---|---|---|---|---|---|---|%s---|---|\n", m.method == STARCAL_CALIB_IAICM ? "---|" : "");
        for (int i = 0; i < 7; ++i) {
            double mean = 0, m2 = 0, sg = 0, sgp = 0, bd = 0, bdba = 0;
            for (size_t r = 0; r < n; ++r) {
                mean += m.est[r][i];
                sg += m.sig[r][i];
                sgp += m.sig_plain[r][i];
                bd += m.bound[r][i];
            }
            for (size_t r = 0; r < ba.est.size(); ++r) {
                bdba += ba.bound[r][i];
            }
            mean /= (double)n;
            sg /= (double)n;
            sgp /= (double)n;
            bd /= (double)n;
            bdba /= (double)(ba.est.size() > 0 ? ba.est.size() : 1);
            for (size_t r = 0; r < n; ++r) {
                m2 += (m.est[r][i] - mean) * (m.est[r][i] - mean);
            }
            const double sd = std::sqrt(m2 / (double)(n > 1 ? n - 1 : 1));
            const bool acf = (m.method != STARCAL_CALIB_IAICM);
            const double(*pp)[2][7] = acf ? k_paper_acfcm : k_paper_iaicm;
            const bool show_paper = (m.method == STARCAL_CALIB_IAICM || m.method == STARCAL_CALIB_ACFCM) && noise > 0.05;
            char ex[64] = "";
            if (m.method == STARCAL_CALIB_IAICM) {
                std::snprintf(ex, sizeof ex, " %.3f |", bdba > 0 ? sd / bdba : 0.0);
            }
            char pm[32] = "-";
            char ps[32] = "-";
            if (show_paper) {
                std::snprintf(pm, sizeof pm, "%.6g", pp[pi][0][i]);
                std::snprintf(ps, sizeof ps, "%.3g", pp[pi][1][i]);
            }
            std::printf("| %s | %.6g | %.6g | %.3g | %.3g | %.3g | %.3g | %.3f |%s %s | %s |\n", k_names[i], k_truth[i], mean,
                        sd, sg, sgp, bd, bd > 0 ? sd / bd : 0.0, ex, pm, ps);
        }
        double f5 = 0;
        for (double v : m.fig5) {
            f5 += v;
        }
        std::printf("\nPer-frame refit RMS on noise-free positions (paper Fig. 5 quantity): %.4g px (mean over runs)\n\n",
                    f5 / (double)(m.fig5.empty() ? 1 : m.fig5.size()));
    }
    return 0;
}
