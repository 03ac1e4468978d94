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
    // Fig. 5 analysis (refit_matrix): per run the estimate error d = est - truth, the
    // linear prediction sqrt(d'Md/N) of fig5, and the bound's E[r^2] = tr(M S)/N and
    // E[rms] for d ~ N(0, S), S the intrinsics block of F^-1.
    std::vector<std::array<double, 7>> err;
    std::vector<int> run_of;
    std::vector<double> fig5_lin, bound_e2, bound_rms;
    int failed = 0, not_accepted = 0;
};

// Pixel Jacobian w.r.t. a small rotation δθ of the frame (s -> (I - [δθ×]) s):
// d(uv)/dδθ = -(d(uv)/ds) [s×], the same for the refit and its linearisation.
Eigen::Matrix<double, 2, 3> attitude_jacobian(const double js[2][3], const Eigen::Vector3d &s)
{
    Eigen::Matrix<double, 2, 3> jsm;
    jsm << js[0][0], js[0][1], js[0][2], js[1][0], js[1][1], js[1][2];
    Eigen::Matrix3d sk;
    sk << 0, -s.z(), s.y(), s.z(), 0, -s.x(), -s.y(), s.x(), 0;
    return -jsm * sk;
}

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
            for (uint32_t i = fr.first_obs; i < fr.first_obs + fr.n_obs; ++i) {
                Eigen::Vector3d u(g_sim.u_i[g_sim.obs[i].star]);
                Eigen::Vector3d s = r * u;
                double uv[2], js[2][3];
                if (starcal_camera_project(&cam, s.data(), uv, nullptr, js) != STARCAL_OK) {
                    continue;
                }
                const Eigen::Matrix<double, 2, 3> jr = attitude_jacobian(js, s);
                Eigen::Vector2d e(uv[0] - g_sim.u_true[i], uv[1] - g_sim.v_true[i]);
                h += jr.transpose() * jr;
                g += jr.transpose() * e;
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
        }
    }
    return n > 0 ? std::sqrt(ss / (double)n) : 0.0;
}

// Fig. 5 quantity, linearised: with G_k (2n x 7) the star images' pixel Jacobian w.r.t.
// the intrinsics and A_k (2n x 3) the attitude Jacobian of frame k (same rows, same frames
// and star images as refit_rms_noise_free), a small intrinsics error d leaves after the
// per-frame least-squares attitude refit the residual (I - P_k) G_k d with
// P_k = A_k (A_k'A_k)^-1 A_k' (Gauss–Newton projection), so refit_rms_noise_free^2 =
// d' M d / N with M = sum_k G_k'(I - P_k) G_k and N the number of star images (the RMS
// there is of the 2-D residual norm per star image, i.e. sqrt(2) x the per-coordinate
// RMS). For d ~ N(b, S): E[fig5^2] = (tr(M S) + b'Mb) / N.
struct RefitMatrix {
    Eigen::Matrix<double, 7, 7> m = Eigen::Matrix<double, 7, 7>::Zero();
    long n = 0;
};

RefitMatrix refit_matrix(const starcal_camera_t &cam)
{
    RefitMatrix out;
    for (uint32_t k = 0; k < g_sim.n_frames; ++k) {
        const starcal_calib_frame_t &fr = g_sim.frames[k];
        if (fr.n_obs < 3) {
            continue;
        }
        Eigen::Quaterniond q(g_sim.q_si_true[k][0], g_sim.q_si_true[k][1], g_sim.q_si_true[k][2],
                             g_sim.q_si_true[k][3]);
        const Eigen::Matrix3d r = q.toRotationMatrix();
        Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
        Eigen::Matrix<double, 3, 7> atg = Eigen::Matrix<double, 3, 7>::Zero();
        Eigen::Matrix<double, 7, 7> gtg = Eigen::Matrix<double, 7, 7>::Zero();
        for (uint32_t i = fr.first_obs; i < fr.first_obs + fr.n_obs; ++i) {
            Eigen::Vector3d u(g_sim.u_i[g_sim.obs[i].star]);
            Eigen::Vector3d s = r * u;
            double uv[2], jp[2][7], js[2][3];
            if (starcal_camera_project(&cam, s.data(), uv, jp, js) != STARCAL_OK) {
                continue;
            }
            const Eigen::Matrix<double, 2, 3> a = attitude_jacobian(js, s);
            Eigen::Matrix<double, 2, 7> g;
            for (int c = 0; c < 7; ++c) {
                g(0, c) = jp[0][c];
                g(1, c) = jp[1][c];
            }
            ata += a.transpose() * a;
            atg += a.transpose() * g;
            gtg += g.transpose() * g;
            ++out.n;
        }
        out.m += gtg - atg.transpose() * ata.ldlt().solve(atg);
    }
    return out;
}

// Mean over draws d ~ N(b, S) of sqrt(d' M d / n): the expected mean of the per-run RMS
// (below sqrt(E[r^2]) by Jensen). S is factored in its correlation form (the intrinsics
// differ by 10 orders of magnitude in scale); negative eigenvalues are clamped to 0.
double sampled_mean_rms(const Eigen::Matrix<double, 7, 7> &m, double n,
                        const Eigen::Matrix<double, 7, 1> &b, const Eigen::Matrix<double, 7, 7> &cov,
                        int draws, sim_rng_t *rng)
{
    Eigen::Matrix<double, 7, 1> sd;
    for (int i = 0; i < 7; ++i) {
        sd(i) = std::sqrt(cov(i, i) > 0 ? cov(i, i) : 0.0);
    }
    Eigen::Matrix<double, 7, 7> c = cov;
    for (int i = 0; i < 7; ++i)
        for (int j = 0; j < 7; ++j)
            c(i, j) = (sd(i) > 0 && sd(j) > 0) ? cov(i, j) / (sd(i) * sd(j)) : 0.0;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 7, 7>> es(c);
    Eigen::Matrix<double, 7, 1> ev = es.eigenvalues();
    for (int i = 0; i < 7; ++i) {
        ev(i) = ev(i) > 0 ? std::sqrt(ev(i)) : 0.0;
    }
    const Eigen::Matrix<double, 7, 7> l = sd.asDiagonal() * es.eigenvectors() * ev.asDiagonal();
    double acc = 0.0;
    for (int t = 0; t < draws; ++t) {
        Eigen::Matrix<double, 7, 1> z;
        for (int i = 0; i < 7; ++i) {
            z(i) = sim_gauss(rng);
        }
        const Eigen::Matrix<double, 7, 1> d = b + l * z;
        acc += std::sqrt((d.transpose() * m * d)(0, 0) / n);
    }
    return acc / (double)draws;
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
    std::vector<Eigen::Matrix<double, 7, 7>> ref_m;
    std::vector<double> ref_n;
    sim_rng_t draw_rng = {0xF165u + seed0};
    const int k_draws = 400;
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
        const RefitMatrix rm = refit_matrix(g_sim.cam_true);
        ref_m.push_back(rm.m);
        ref_n.push_back((double)rm.n);
        double truth[7];
        starcal_camera_params_to_array(&g_sim.cam_true.p, truth);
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
            double est[7];
            starcal_camera_params_to_array(&res.camera.p, est);
            std::array<double, 7> er{};
            Eigen::Matrix<double, 7, 1> dv;
            for (int i = 0; i < 7; ++i) {
                er[i] = est[i] - truth[i];
                dv(i) = er[i];
            }
            m.err.push_back(er);
            m.run_of.push_back(run);
            m.fig5_lin.push_back(std::sqrt((dv.transpose() * rm.m * dv)(0, 0) / (double)rm.n));
            if (noise > 0) {
                const Eigen::Matrix<double, 7, 7> sb = hi.topLeftCorner(7, 7);
                m.bound_e2.push_back((rm.m * sb).trace() / (double)rm.n);
                m.bound_rms.push_back(sampled_mean_rms(rm.m, (double)rm.n, Eigen::Matrix<double, 7, 1>::Zero(),
                                                       sb, k_draws, &draw_rng));
            }
        }
    }
    const int pi = (noise > 0.15) ? 1 : 0;
    std::printf("## Monte Carlo, paper scenario, centroid noise %.3g px, %d runs (seeds %llu..)\n\n", noise,
                runs, (unsigned long long)seed0);
    std::printf("Sampling error of a std over N runs: 1/sqrt(2(N-1)) = %.1f %%.\n\n",
                100.0 / std::sqrt(2.0 * (runs - 1 > 0 ? runs - 1 : 1)));
    const Method *bap = nullptr;
    for (const Method &m : ms) {
        if (m.method == STARCAL_CALIB_BA) {
            bap = &m;
        }
    }
    const Method empty_ba = {"", STARCAL_CALIB_BA, STARCAL_CALIB_MOUNT_FIXED, false, false, {}, {}, {}, {}, {}};
    const Method &ba = bap != nullptr ? *bap : empty_ba;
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
        if (n == 0) {
            continue;
        }
        // Validation of the linearised formula: (a) per run, sqrt(d'Md/N) with d this run's
        // estimate error; (b) from the MC's empirical mean b and covariance S of d alone.
        double f5sq = 0, lin = 0, lin_maxrel = 0;
        Eigen::Matrix<double, 7, 1> b = Eigen::Matrix<double, 7, 1>::Zero();
        Eigen::Matrix<double, 7, 7> mbar = Eigen::Matrix<double, 7, 7>::Zero();
        for (size_t r = 0; r < n; ++r) {
            f5sq += m.fig5[r] * m.fig5[r];
            lin += m.fig5_lin[r];
            const double rel = std::fabs(m.fig5_lin[r] - m.fig5[r]) / (m.fig5[r] > 0 ? m.fig5[r] : 1.0);
            lin_maxrel = rel > lin_maxrel ? rel : lin_maxrel;
            for (int i = 0; i < 7; ++i) {
                b(i) += m.err[r][i] / (double)n;
            }
            mbar += ref_m[(size_t)m.run_of[r]] / ref_n[(size_t)m.run_of[r]] / (double)n;
        }
        Eigen::Matrix<double, 7, 7> cov = Eigen::Matrix<double, 7, 7>::Zero();
        for (size_t r = 0; r < n; ++r) {
            Eigen::Matrix<double, 7, 1> dv;
            for (int i = 0; i < 7; ++i) {
                dv(i) = m.err[r][i] - b(i);
            }
            cov += dv * dv.transpose() / (double)(n > 1 ? n - 1 : 1);
        }
        double f5var = 0;
        for (size_t r = 0; r < n; ++r) {
            const double dv = m.fig5[r] - f5 / (double)n;
            f5var += dv * dv / (double)(n > 1 ? n - 1 : 1);
        }
        const double emp_e2 = (mbar * cov).trace() + (b.transpose() * mbar * b)(0, 0);
        sim_rng_t vr = {0xC0FFEEu + seed0};
        const double emp_rms = sampled_mean_rms(mbar, 1.0, b, cov, 20000, &vr);
        const double emp_rms0 = sampled_mean_rms(mbar, 1.0, Eigen::Matrix<double, 7, 1>::Zero(), cov, 20000, &vr);
        std::printf("Fig. 5 validation: measured mean %.4g +- %.2g px (standard error), sqrt(mean fig5^2) %.4g px; linear prediction per run "
                    "sqrt(d'Md/N) mean %.4g px (max per-run rel. diff %.2g); from the MC's mean and covariance "
                    "of d: sqrt(E[r^2]) %.4g px, E[rms] %.4g px (bias removed: %.4g px)\n\n",
                    f5 / (double)n, std::sqrt(f5var / (double)n), std::sqrt(f5sq / (double)n), lin / (double)n, lin_maxrel, std::sqrt(emp_e2), emp_rms, emp_rms0);
        if (!m.bound_e2.empty()) {
            double be2 = 0, brms = 0;
            for (size_t r = 0; r < m.bound_e2.size(); ++r) {
                be2 += m.bound_e2[r];
                brms += m.bound_rms[r];
            }
            std::printf("Fig. 5 quantity implied by the bound (d ~ N(0, F^-1 intrinsics block)%s): "
                        "%.4g px (E[rms] over runs), sqrt(E[r^2]) %.4g px\n\n",
                        m.gyro_map ? ", plain model's F" : "", brms / (double)m.bound_rms.size(),
                        std::sqrt(be2 / (double)m.bound_e2.size()));
        }
    }
    return 0;
}
