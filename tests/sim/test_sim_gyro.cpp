// Simulated gyro stream: an independent integrator here (RK4 on the quaternion ODE with
// cubic-interpolated rates, CONVENTIONS §2) applied to noise-free samples reproduces
// truth_attitude.csv relative attitudes to TOL_ATT_ARCSEC over the whole paper run, for
// rates, angle increments and a gyro-camera time offset; with noise, bias and angle
// random walk statistics over many seeds match the configured values.
#include <algorithm>
#include <map>

#include "sim/scenario.h"
#include "sim/simulator.h"
#include "sim/trajectory.h"
#include "sim_test_util.h"

using simtest::check;
using simtest::fmt;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kArcsec = kPi / 648000.0;
constexpr double TOL_ATT_ARCSEC = 0.01;
constexpr double kSigmaBound = 4.0;  // statistical checks: within 4 standard errors
constexpr double TOL_TRUTH_ARCSEC = 1e-6;  // truth attitude accuracy the simulator promises

using Samples = std::vector<std::pair<double, Eigen::Vector3d>>;

// Rate at time t by 4-point Lagrange (cubic) interpolation of the samples.
Eigen::Vector3d rate_at(const Samples &s, double t)
{
    const double dt = s[1].first - s[0].first;
    long j = static_cast<long>(std::floor((t - s[0].first) / dt));
    j = std::clamp(j, 1L, static_cast<long>(s.size()) - 3);
    const double x = (t - s[static_cast<size_t>(j)].first) / dt;  // in [0, 1] mostly
    const double xm = x + 1, x1 = x - 1, x2 = x - 2;
    const double l0 = -x * x1 * x2 / 6, l1 = xm * x1 * x2 / 2, l2 = -xm * x * x2 / 2,
                 l3 = xm * x * x1 / 6;
    const auto &w = [&](long k) { return s[static_cast<size_t>(j + k)].second; };
    return l0 * w(-1) + l1 * w(0) + l2 * w(1) + l3 * w(2);
}

// dq/dt = -1/2 (0, w) (x) q for q = q_GI (Hamilton, scalar first).
Eigen::Vector4d qdot(const Eigen::Vector3d &w, const Eigen::Vector4d &q)
{
    const Eigen::Vector3d v(q[1], q[2], q[3]);
    const Eigen::Vector3d c = q[0] * w + w.cross(v);
    return -0.5 * Eigen::Vector4d(-w.dot(v), c.x(), c.y(), c.z());
}

// Integrates from ta to tb with RK4 steps ending on the sample stamps.
Eigen::Vector4d integrate(const Samples &s, double ta, double tb, Eigen::Vector4d q,
                          bool hold = false)
{
    const double dt = s[1].first - s[0].first;
    double t = ta;
    while (t < tb - 1e-12) {
        const double next_stamp =
            s[0].first + dt * (std::floor((t - s[0].first) / dt + 1e-9) + 1.0);
        const double h = std::min(next_stamp, tb) - t;
        if (hold) {
            // Zero-order hold of the last sample (the mistake CONVENTIONS warns about).
            const size_t j = static_cast<size_t>(std::floor((t - s[0].first) / dt + 1e-9));
            const Eigen::Vector3d w = s[j].second;
            q += h * qdot(w, q);
        } else {
            const Eigen::Vector3d w0 = rate_at(s, t), wm = rate_at(s, t + 0.5 * h),
                                  w1 = rate_at(s, t + h);
            const Eigen::Vector4d k1 = qdot(w0, q), k2 = qdot(wm, q + 0.5 * h * k1),
                                  k3 = qdot(wm, q + 0.5 * h * k2), k4 = qdot(w1, q + h * k3);
            q += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
        }
        q.normalize();
        t += h;
    }
    return q;
}

std::array<double, 4> arr(const Eigen::Vector4d &q) { return {{q[0], q[1], q[2], q[3]}}; }

// Max angle between truth relative attitudes and C_SG dC_G(0->k) C_SG^T, dC_G given by
// `rel(k)` (rotation matrix C_G(t_k)I C_G(t_0)I^T).
template <class Rel>
double max_rel_error(const starcal_io::Dataset &ds, Rel rel)
{
    const Eigen::Matrix3d c_sg = simtest::rot(*ds.truth->mounting_q_sg);
    const Eigen::Matrix3d c_s0 = simtest::rot(ds.truth_attitude->front().q_si);
    double worst = 0.0;
    for (size_t k = 0; k < ds.truth_attitude->size(); ++k) {
        const Eigen::Matrix3d truth = simtest::rot((*ds.truth_attitude)[k].q_si) * c_s0.transpose();
        const Eigen::Matrix3d gyro = c_sg * rel(k) * c_sg.transpose();
        worst = std::max(worst, simtest::rot_angle(truth * gyro.transpose()));
    }
    return worst;
}

starcal_sim::Scenario noise_free_paper()
{
    starcal_sim::Scenario sc = starcal_sim::preset_scenario("paper");
    sc.centroid_noise_px = 0.0;
    sc.gyro.arw_rad_rts = 0.0;
    sc.gyro.bias_fixed_rad_s = Eigen::Vector3d::Zero();
    return sc;
}

// The truth attitude itself: Trajectory (closed form + 1 ms RK4 in blends and profiles)
// against this test's own long-double RK4 (0.1 ms steps) on its own rate formula, through a
// smootherstep blend and a piecewise-linear profile, to TOL_TRUTH_ARCSEC.
void test_truth_accuracy()
{
    const double d = kPi / 180.0;
    std::vector<starcal_sim::Segment> segs(3);
    segs[0].duration_s = 30;
    segs[0].rate_g_rad_s = Eigen::Vector3d(d, 0, 0);
    segs[1].duration_s = 30;
    segs[1].rate_g_rad_s = Eigen::Vector3d(0, d, 0);
    segs[2].duration_s = 12;
    segs[2].profile = {{0.0, Eigen::Vector3d(0, 0, d)},
                       {5.0, Eigen::Vector3d(0.5 * d, 0.2 * d, d)},
                       {10.0, Eigen::Vector3d(0, 0, 0.3 * d)}};
    const Eigen::Quaterniond q0 = Eigen::Quaterniond(0.3, -0.5, 0.7, 0.2).normalized();
    const starcal_sim::Trajectory tr(segs, 2.0, q0);
    // The test's rate formula; `left` takes the left limit at the jumps (t = 60, the
    // constant-to-profile joint) so RK4's end-of-step evaluation stays in its interval.
    auto wl = [d](double t, bool left) -> Eigen::Vector3d {
        auto before = [left, t](double b) { return left ? t <= b : t < b; };
        if (before(29.0)) return Eigen::Vector3d(d, 0, 0);
        if (before(31.0)) {
            const double x = (t - 29.0) / 2.0, s = x * x * x * (10 - 15 * x + 6 * x * x);
            return Eigen::Vector3d((1 - s) * d, s * d, 0);
        }
        if (before(60.0)) return Eigen::Vector3d(0, d, 0);
        if (before(65.0)) {
            const double x = (t - 60.0) / 5.0;
            return (1 - x) * Eigen::Vector3d(0, 0, d) + x * Eigen::Vector3d(0.5 * d, 0.2 * d, d);
        }
        if (before(70.0)) {
            const double x = (t - 65.0) / 5.0;
            return (1 - x) * Eigen::Vector3d(0.5 * d, 0.2 * d, d) + x * Eigen::Vector3d(0, 0, 0.3 * d);
        }
        return Eigen::Vector3d(0, 0, 0.3 * d);
    };
    auto w = [&wl](double t) { return wl(t, false); };
    const double checks[] = {10.0, 29.0, 29.7, 30.0, 31.0, 45.0, 60.0, 62.5, 65.0, 69.9, 72.0, 75.0};
    // Reference: classical RK4 in long double (64-bit mantissa, so 750k steps accumulate
    // no visible rounding) with 0.1 ms steps over the whole run.
    using V4 = Eigen::Matrix<long double, 4, 1>;
    auto qdot_l = [](const Eigen::Vector3d &wd, const V4 &qq) {
        const long double wx = wd.x(), wy = wd.y(), wz = wd.z();
        return V4(-0.5L * (-wx * qq[1] - wy * qq[2] - wz * qq[3]),
                  -0.5L * (qq[0] * wx + wy * qq[3] - wz * qq[2]),
                  -0.5L * (qq[0] * wy + wz * qq[1] - wx * qq[3]),
                  -0.5L * (qq[0] * wz + wx * qq[2] - wy * qq[1]));
    };
    constexpr double h = 1e-4;
    const long double hl = 1e-4L;
    V4 q(q0.w(), q0.x(), q0.y(), q0.z());
    long step = 0;  // time = step / 10^4
    double worst = 0.0, worst_rate = 0.0;
    for (double tc : checks) {
        const long end = std::lround(tc / h);
        for (; step < end; ++step) {
            // Times as step / 10^4: correctly rounded, so joints land exactly.
            const double t = static_cast<double>(step) / 1e4,
                         tm = static_cast<double>(2 * step + 1) / 2e4,
                         te = static_cast<double>(step + 1) / 1e4;
            const V4 k1 = qdot_l(w(t), q), k2 = qdot_l(w(tm), q + 0.5L * hl * k1),
                     k3 = qdot_l(w(tm), q + 0.5L * hl * k2), k4 = qdot_l(wl(te, true), q + hl * k3);
            q += hl / 6.0L * (k1 + 2.0L * k2 + 2.0L * k3 + k4);
        }
        const V4 qn = q / q.norm();
        const Eigen::Quaterniond qt = tr.q_gi(tc);
        const Eigen::Matrix3d e =
            simtest::rot({{double(qn[0]), double(qn[1]), double(qn[2]), double(qn[3])}}) *
            simtest::rot({{qt.w(), qt.x(), qt.y(), qt.z()}}).transpose();
        worst = std::max(worst, simtest::rot_angle(e) / kArcsec);
        worst_rate = std::max(worst_rate, (tr.rate_g(tc) - w(tc)).norm());
    }
    // Before tau = 0 the first rate continues: closed form backwards.
    const Eigen::Quaterniond qm = tr.q_gi(-1.0);
    const Eigen::Matrix3d back = simtest::rodrigues(-Eigen::Vector3d(d, 0, 0) * -1.0) *
                                 simtest::rot({{q0.w(), q0.x(), q0.y(), q0.z()}});
    const double err_back =
        simtest::rot_angle(back * simtest::rot({{qm.w(), qm.x(), qm.y(), qm.z()}}).transpose());
    check(worst < TOL_TRUTH_ARCSEC, fmt("truth attitude vs long-double RK4: %.3g arcsec", worst));
    check(worst_rate < 1e-15, fmt("true rate formula differs by %.3g rad/s", worst_rate));
    check(err_back < 1e-14, fmt("truth before tau = 0 off by %.3g rad", err_back));
    std::printf("truth attitude vs independent reference through blend + profile: %.3g arcsec\n",
                worst);
}

void test_rates_reproduce_truth()
{
    const std::string dir = simtest::scratch_dir("gyro_rate");
    starcal_sim::simulate(noise_free_paper(), dir);
    const starcal_io::Dataset ds = starcal_io::read_dataset(dir);
    Samples s;
    for (const auto &g : *ds.gyro) s.emplace_back(g.t_s, Eigen::Vector3d(g.w[0], g.w[1], g.w[2]));
    check(s.front().first <= ds.frames.front().t_s - 0.99 &&
              s.back().first >= ds.frames.back().t_s + 0.99,
          "gyro stream covers every frame with a 1 s margin");
    for (bool hold : {false, true}) {
        std::vector<Eigen::Matrix3d> rel;
        Eigen::Vector4d q(1, 0, 0, 0);
        double t = ds.frames.front().t_s;
        for (const auto &f : ds.frames) {
            q = integrate(s, t, f.t_s, q, hold);
            t = f.t_s;
            rel.push_back(simtest::rot(arr(q)));
        }
        const double err = max_rel_error(ds, [&](size_t k) { return rel[k]; }) / kArcsec;
        if (!hold) {
            check(err < TOL_ATT_ARCSEC, fmt("integrated gyro.csv vs truth: %.3g arcsec", err));
            std::printf("gyro.csv RK4 vs truth over %zu frames: %.3g arcsec\n", ds.frames.size(), err);
        } else {
            // The comparison is sensitive: holding samples constant delays by half a sample.
            check(err > 1.0, fmt("zero-order hold should be off by arcseconds, got %.3g", err));
        }
    }
    simtest::remove_dir(dir);
}

void test_increments_reproduce_truth()
{
    starcal_sim::Scenario sc = noise_free_paper();
    sc.gyro.increments = true;
    const std::string dir = simtest::scratch_dir("gyro_inc");
    starcal_sim::simulate(sc, dir);
    const starcal_io::Dataset ds = starcal_io::read_dataset(dir);
    check(ds.gyro_inc.has_value() && !ds.gyro, "gyro_inc.csv written instead of gyro.csv");
    std::vector<Eigen::Matrix3d> rel;
    Eigen::Matrix3d c = Eigen::Matrix3d::Identity();
    size_t j = 0;
    const auto &inc = *ds.gyro_inc;
    for (const auto &f : ds.frames) {
        // Compose exp(-[d x]) for every increment ending at or before the frame time.
        while (j < inc.size() && inc[j].t_s <= f.t_s + 1e-9) {
            if (inc[j].t_s > ds.frames.front().t_s + 1e-9) {
                c = simtest::rodrigues(-Eigen::Vector3d(inc[j].d[0], inc[j].d[1], inc[j].d[2])) * c;
            }
            ++j;
        }
        rel.push_back(c);
    }
    const double err = max_rel_error(ds, [&](size_t k) { return rel[k]; }) / kArcsec;
    check(err < TOL_ATT_ARCSEC, fmt("composed gyro_inc.csv vs truth: %.3g arcsec", err));
    std::printf("gyro_inc.csv composed vs truth: %.3g arcsec\n", err);
    simtest::remove_dir(dir);
}

// time_offset_s: a sample stamped t was taken at camera time t + offset.
void test_time_offset()
{
    starcal_sim::Scenario sc = noise_free_paper();
    sc.gyro.time_offset_s = 0.0137;
    sc.sensor.frames = 200;  // through the first blend
    const std::string dir = simtest::scratch_dir("gyro_off");
    starcal_sim::simulate(sc, dir);
    const starcal_io::Dataset ds = starcal_io::read_dataset(dir);
    check(ds.sensor.gyro->time_offset_s == 0.0137, "sensor.json carries the time offset");
    for (double shift : {0.0137, 0.0}) {
        Samples s;
        for (const auto &g : *ds.gyro)
            s.emplace_back(g.t_s + shift, Eigen::Vector3d(g.w[0], g.w[1], g.w[2]));
        std::vector<Eigen::Matrix3d> rel;
        Eigen::Vector4d q(1, 0, 0, 0);
        double t = ds.frames.front().t_s;
        for (const auto &f : ds.frames) {
            q = integrate(s, t, f.t_s, q);
            t = f.t_s;
            rel.push_back(simtest::rot(arr(q)));
        }
        const double err = max_rel_error(ds, [&](size_t k) { return rel[k]; }) / kArcsec;
        if (shift != 0.0) {
            check(err < TOL_ATT_ARCSEC, fmt("time-offset stream vs truth: %.3g arcsec", err));
        } else {
            check(err > 1.0, fmt("ignoring the offset should cost arcseconds, got %.3g", err));
        }
    }
    simtest::remove_dir(dir);
}

// Scale factor and misalignment: a constant rate reads (I + S + M) w.
void test_scale_misalignment()
{
    starcal_sim::Scenario sc = noise_free_paper();
    sc.sensor.frames = 5;
    sc.gyro.scale_factor = Eigen::Vector3d(300e-6, -200e-6, 100e-6);
    sc.gyro.misalignment << 0, 1e-4, -2e-4, 3e-4, 0, -1e-4, 2e-4, 5e-5, 0;
    const starcal_sim::SimResult r = starcal_sim::simulate(sc, "");
    const Eigen::Vector3d w(kPi / 180.0, 0, 0);
    const Eigen::Vector3d expect =
        (Eigen::Matrix3d::Identity() + Eigen::Matrix3d(sc.gyro.scale_factor.asDiagonal()) +
         sc.gyro.misalignment) * w;
    double worst = 0.0;
    for (const auto &g : r.gyro) worst = std::max(worst, (g.w - expect).norm());
    check(worst < 1e-15, fmt("scale factor / misalignment reading error %.3g rad/s", worst));
}

struct NoiseStats {
    double bias_sd = 0, resid_bias_sd = 0, white_sd = 0, walk_sd = 0, bias_mean = 0;
    size_t n = 0;
};

// Many seeds of a constant-rate run (true rate known exactly): per seed and axis the
// measured bias (mean error), the within-seed white-noise sigma and the angle random walk
// sum((e - b_true) dt) over the stream.
NoiseStats noise_stats(const char *preset, int seeds, double span_s)
{
    starcal_sim::Scenario sc = starcal_sim::preset_scenario(preset);
    sc.sensor.frames = 1;
    sc.gyro.margin_s = 0.5 * span_s;
    const Eigen::Vector3d w_true(kPi / 180.0, 0, 0);
    double sb = 0, sb2 = 0, sr2 = 0, sw2 = 0, sa2 = 0;
    size_t nw = 0, n = 0;
    for (int seed = 1; seed <= seeds; ++seed) {
        sc.seed = static_cast<uint64_t>(seed);
        const starcal_sim::SimResult r = starcal_sim::simulate(sc, "");
        const double dt = r.gyro[1].t_s - r.gyro[0].t_s;
        for (int ax = 0; ax < 3; ++ax) {
            double sum = 0, sum2 = 0;
            for (const auto &g : r.gyro) {
                const double e = g.w[ax] - w_true[ax];
                sum += e;
                sum2 += e * e;
            }
            const double m = static_cast<double>(r.gyro.size());
            const double mean = sum / m;
            const double b = r.gyro_bias_rad_s[ax];
            sb += mean;
            sb2 += mean * mean;
            sr2 += (mean - b) * (mean - b);
            sw2 += sum2 - m * mean * mean;
            nw += r.gyro.size() - 1;
            const double walk = (sum - m * b) * dt;
            sa2 += walk * walk;
            ++n;
        }
    }
    NoiseStats st;
    st.n = n;
    st.bias_mean = sb / static_cast<double>(n);
    st.bias_sd = std::sqrt(sb2 / static_cast<double>(n));
    st.resid_bias_sd = std::sqrt(sr2 / static_cast<double>(n));
    st.white_sd = std::sqrt(sw2 / static_cast<double>(nw));
    st.walk_sd = std::sqrt(sa2 / static_cast<double>(n));
    return st;
}

void test_noise_statistics()
{
    constexpr double kDegH = kPi / 180.0 / 3600.0, kDegRtH = kPi / 180.0 / 60.0;
    struct Case {
        const char *preset;
        double bias_deg_h, arw_deg_rth;
    } cases[] = {{"paper", 0.01, 0.003}, {"paper-mems", 10.0, 0.2}};
    constexpr int kSeeds = 200;
    constexpr double kSpanS = 20.0;
    for (const Case &c : cases) {
        const NoiseStats s = noise_stats(c.preset, kSeeds, kSpanS);
        const double rate = 100.0, m = kSpanS * rate + 1.0, n = static_cast<double>(s.n);
        const double sb = c.bias_deg_h * kDegH, arw = c.arw_deg_rth * kDegRtH;
        const double sigma = arw * std::sqrt(rate);  // per-sample sigma = ARW / sqrt(dt)
        // Sample standard deviations of n Gaussian values have relative SE 1/sqrt(2n).
        const double rel_se = 1.0 / std::sqrt(2.0 * n);
        const double mean_noise = sigma / std::sqrt(m);
        const double e_bias_sd = std::sqrt(sb * sb + mean_noise * mean_noise);
        check(std::fabs(s.bias_sd / e_bias_sd - 1.0) < kSigmaBound * rel_se,
              fmt("measured-bias sd ratio %.4f", s.bias_sd / e_bias_sd) + " " + c.preset);
        check(std::fabs(s.bias_mean) < kSigmaBound * e_bias_sd / std::sqrt(n),
              std::string("measured bias mean ~ 0: ") + c.preset);
        check(std::fabs(s.resid_bias_sd / mean_noise - 1.0) < kSigmaBound * rel_se,
              fmt("measured minus true bias sd ratio %.4f", s.resid_bias_sd / mean_noise));
        const double white_se = 1.0 / std::sqrt(2.0 * n * m);
        check(std::fabs(s.white_sd / sigma - 1.0) < kSigmaBound * white_se + 1e-9,
              fmt("white rate noise sd ratio %.5f", s.white_sd / sigma));
        // Angle random walk: sd of the integrated noise over T = m dt is ARW sqrt(T).
        const double e_walk = arw * std::sqrt(m / rate);
        check(std::fabs(s.walk_sd / e_walk - 1.0) < kSigmaBound * rel_se,
              fmt("angle random walk sd ratio %.4f", s.walk_sd / e_walk));
        std::printf("%s over %d seeds x 3 axes: bias sd %.4g (expect %.4g) rad/s, white %.4g "
                    "(expect %.4g) rad/s, walk over %.0f s %.4g (expect %.4g) rad\n",
                    c.preset, kSeeds, s.bias_sd, e_bias_sd, s.white_sd, sigma, kSpanS, s.walk_sd,
                    e_walk);
    }
}

}  // namespace

int main()
{
    test_truth_accuracy();
    test_rates_reproduce_truth();
    test_increments_reproduce_truth();
    test_time_offset();
    test_scale_misalignment();
    test_noise_statistics();
    if (simtest::g_failures == 0) std::printf("PASS test_sim_gyro\n");
    return simtest::g_failures == 0 ? 0 : 1;
}
