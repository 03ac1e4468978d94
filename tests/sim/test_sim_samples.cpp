// starcal's simulator against an independent simulator's output of the same scenarios
// (STARCAL_SAMPLES_DIR: paper_sample/, lis_sample/): same geometry for the paper run
// (truth, stars per frame, star ids and positions), alike statistics for the LIS run.
#include <algorithm>
#include <map>
#include <set>

#include "catgen.h"
#include "sim/scenario.h"
#include "sim/simulator.h"
#include "sim_test_util.h"

using simtest::check;
using simtest::fmt;

namespace {

constexpr double kArcsec = 3.14159265358979323846 / 648000.0;
constexpr double TOL_TRUTH_ATT_RAD = 1e-4 * kArcsec;  // both integrate the same profile
constexpr double TOL_QUAT = 1e-12;
constexpr double TOL_EDGE_PX = 0.5;       // 5 sigma of the sample's 0.1 px noise
constexpr double TOL_FLUX_MEDIAN_REL = 0.02;  // the sample's fluxes carry noise

std::map<uint32_t, Eigen::Vector3d> catalogue()
{
    std::map<uint32_t, Eigen::Vector3d> cat;
    for (const auto &s : starcal_catgen::read_hip2(starcal_catgen::find_hip2_dat())) {
        if (s.hp_mag > 7.0) continue;
        const auto u = starcal_catgen::propagate(s, 2027.0);
        cat[s.hip] = Eigen::Vector3d(u[0], u[1], u[2]);
    }
    return cat;
}

bool near_edge(double u, double v, double w, double h, double tol)
{
    return u < -0.5 + tol || v < -0.5 + tol || u > w - 0.5 - tol || v > h - 0.5 - tol;
}

void test_paper_sample()
{
    const starcal_io::Dataset ref = starcal_io::read_dataset(STARCAL_SAMPLES_DIR "/paper_sample");
    starcal_sim::Scenario sc = starcal_sim::preset_scenario("paper");
    sc.centroid_noise_px = 0.0;
    const std::string dir = simtest::scratch_dir("paper");
    const starcal_sim::SimResult r = starcal_sim::simulate(sc, dir);
    const starcal_io::Dataset me = starcal_io::read_dataset(dir);

    // Same truth: camera, mounting, frame times, attitudes.
    check(me.truth->camera == ref.truth->camera, "true camera equals the sample's");
    double dq = 0.0;
    for (int i = 0; i < 4; ++i)
        dq = std::max(dq, std::fabs((*me.truth->mounting_q_sg)[i] - (*ref.truth->mounting_q_sg)[i]));
    check(dq < TOL_QUAT, fmt("true mounting differs from the sample's by %.3g", dq));
    dq = 0.0;
    for (int i = 0; i < 4; ++i)
        dq = std::max(dq, std::fabs((*me.sensor.mounting_q_sg)[i] - (*ref.sensor.mounting_q_sg)[i]));
    check(dq < TOL_QUAT, fmt("initial mounting differs from the sample's by %.3g", dq));
    check(me.sensor.camera == ref.sensor.camera, "initial camera equals the sample's");
    check(me.frames.size() == ref.frames.size(), "450 frames");
    double att = 0.0;
    for (size_t k = 0; k < std::min(me.frames.size(), ref.frames.size()); ++k) {
        check(me.frames[k].t_s == ref.frames[k].t_s, "frame times equal");
        const Eigen::Matrix3d d = simtest::rot((*me.truth_attitude)[k].q_si) *
                                  simtest::rot((*ref.truth_attitude)[k].q_si).transpose();
        att = std::max(att, simtest::rot_angle(d));
    }
    check(att < TOL_TRUTH_ATT_RAD, fmt("truth attitudes differ by up to %.3g arcsec", att / kArcsec));
    check(me.gyro->front().t_s <= ref.gyro->front().t_s + 1e-9, "gyro stream starts as early");

    // Same stars in every frame (up to stars the sample's noise moved across an edge),
    // at the same positions within its noise.
    std::map<int64_t, std::map<uint32_t, starcal_io::Centroid>> a, b;
    for (const auto &c : *me.centroids) a[c.frame][*c.hip] = c;
    for (const auto &c : *ref.centroids) b[c.frame][*c.hip] = c;
    size_t differing = 0, compared = 0;
    double sum2 = 0.0, worst = 0.0;
    std::vector<double> flux_rel;
    const double w = me.sensor.width, h = me.sensor.height;
    for (size_t k = 0; k < me.frames.size(); ++k) {
        const auto &fa = a[static_cast<int64_t>(k)];
        const auto &fb = b[static_cast<int64_t>(k)];
        for (const auto &kv : fa) {
            auto it = fb.find(kv.first);
            if (it == fb.end()) {
                differing += near_edge(kv.second.u_px, kv.second.v_px, w, h, TOL_EDGE_PX) ? 0 : 1;
                continue;
            }
            const double du = kv.second.u_px - it->second.u_px, dv = kv.second.v_px - it->second.v_px;
            sum2 += du * du + dv * dv;
            worst = std::max(worst, std::hypot(du, dv));
            flux_rel.push_back(kv.second.flux / it->second.flux - 1.0);
            ++compared;
        }
        for (const auto &kv : fb) {
            if (fa.count(kv.first) == 0)
                differing += near_edge(kv.second.u_px, kv.second.v_px, w, h, TOL_EDGE_PX) ? 0 : 1;
        }
    }
    check(differing == 0, fmt("%.0f stars listed by one simulator only", double(differing)));
    check(r.observations == ref.centroids->size(),
          fmt("observations %.0f vs the sample's %.0f", double(r.observations),
              double(ref.centroids->size())));
    // First frame: identical ids in identical (brightness) order.
    std::vector<uint32_t> ia, ib;
    for (const auto &c : *me.centroids)
        if (c.frame == 0) ia.push_back(*c.hip);
    for (const auto &c : *ref.centroids)
        if (c.frame == 0) ib.push_back(*c.hip);
    std::sort(ia.begin(), ia.end());
    std::sort(ib.begin(), ib.end());
    check(!ia.empty() && ia == ib, "first-frame star ids equal the sample's");
    // Our noise-free positions against the sample's 0.1 px noise: RMS per axis ~ 0.1.
    const double rms_axis = std::sqrt(sum2 / (2.0 * static_cast<double>(compared)));
    check(compared > 5000 && rms_axis > 0.09 && rms_axis < 0.11,
          fmt("position difference RMS %.4f px per axis (sample noise 0.1)", rms_axis));
    check(worst < 0.6, fmt("largest position difference %.3g px", worst));
    std::nth_element(flux_rel.begin(), flux_rel.begin() + flux_rel.size() / 2, flux_rel.end());
    const double flux_med = flux_rel.empty() ? 1.0 : flux_rel[flux_rel.size() / 2];
    check(std::fabs(flux_med) < TOL_FLUX_MEDIAN_REL, fmt("median flux ratio - 1 = %.3g", flux_med));
    std::printf("paper vs sample: %zu stars compared, RMS %.4f px/axis, worst %.3f px, "
                "truth attitude max diff %.2e arcsec\n",
                compared, rms_axis, worst, att / kArcsec);
    simtest::remove_dir(dir);
}

// Flux and gyro noise statistics against the sample's: the sample's flux scatter is
// multiplicative (about 2 %, the same at every brightness), which flux_rel_sigma = 0.02
// reproduces; the gyro noise about the true rates has the same per-axis mean (the drawn
// bias) and standard deviation (ARW / sqrt(dt)) in both.
void test_paper_sample_noise()
{
    const starcal_io::Dataset ref = starcal_io::read_dataset(STARCAL_SAMPLES_DIR "/paper_sample");
    starcal_sim::Scenario sc = starcal_sim::preset_scenario("paper");
    sc.flux_rel_sigma = 0.02;
    const starcal_sim::SimResult noisy = starcal_sim::simulate(sc, "");
    starcal_sim::Scenario clean = sc;
    clean.flux_rel_sigma = 0.0;
    clean.centroid_noise_px = 0.0;
    clean.gyro.bias_fixed_rad_s = Eigen::Vector3d::Zero();
    clean.gyro.arw_rad_rts = 0.0;
    const starcal_sim::SimResult truth = starcal_sim::simulate(clean, "");

    std::map<std::pair<uint32_t, uint32_t>, double> expected;
    for (const auto &c : truth.centroids) expected[{c.frame, c.hip}] = c.flux;
    std::vector<double> rel_ref, rel_me;
    for (const auto &c : *ref.centroids) {
        auto it = expected.find({static_cast<uint32_t>(c.frame), *c.hip});
        if (it != expected.end()) rel_ref.push_back(c.flux / it->second - 1.0);
    }
    for (const auto &c : noisy.centroids) rel_me.push_back(c.flux / expected.at({c.frame, c.hip}) - 1.0);
    bool ordered = true;  // brightest first by the noisy flux, as in the sample
    for (size_t i = 1; i < noisy.centroids.size(); ++i)
        if (noisy.centroids[i].frame == noisy.centroids[i - 1].frame &&
            noisy.centroids[i].flux > noisy.centroids[i - 1].flux)
            ordered = false;
    check(ordered, "noisy fluxes listed brightest first");
    auto sd = [](const std::vector<double> &x) {
        double m = 0, s2 = 0;
        for (double v : x) m += v;
        m /= static_cast<double>(x.size());
        for (double v : x) s2 += (v - m) * (v - m);
        return std::sqrt(s2 / static_cast<double>(x.size() - 1));
    };
    const double sd_ref = sd(rel_ref), sd_me = sd(rel_me);
    const double se = std::hypot(sd_ref / std::sqrt(2.0 * double(rel_ref.size())), sd_me / std::sqrt(2.0 * double(rel_me.size())));
    check(rel_ref.size() > 5000 && std::fabs(sd_ref - sd_me) < 4.0 * se,
          fmt("relative flux scatter %.4f vs the sample's %.4f", sd_me, sd_ref));

    // Gyro: residuals about the true rates at the common stamps.
    std::map<long long, Eigen::Vector3d> w_true;
    for (const auto &g : truth.gyro) w_true[std::llround(g.t_s * 1e6)] = g.w;
    const double sigma = sc.gyro.arw_rad_rts / std::sqrt(1.0 / sc.gyro.rate_hz);
    double worst_sd = 0.0;
    for (int ax = 0; ax < 3; ++ax) {
        std::vector<double> a, b;
        for (const auto &g : *ref.gyro) {
            auto it = w_true.find(std::llround(g.t_s * 1e6));
            if (it != w_true.end()) a.push_back(g.w[static_cast<size_t>(ax)] - it->second[ax]);
        }
        for (const auto &g : noisy.gyro) b.push_back(g.w[ax] - w_true.at(std::llround(g.t_s * 1e6))[ax]);
        double ma = 0, mb = 0;
        for (double v : a) ma += v;
        for (double v : b) mb += v;
        ma /= static_cast<double>(a.size());
        mb /= static_cast<double>(b.size());
        const double sa = sd(a), sb = sd(b);
        // Means: the drawn biases (truth.json) within the noise's standard error.
        check(a.size() > 9000 &&
                  std::fabs(ma - (*ref.truth->gyro_bias_rad_s)[static_cast<size_t>(ax)]) <
                      4.0 * sa / std::sqrt(double(a.size())),
              fmt("sample gyro axis %.0f mean residual %.3g rad/s vs its bias", ax, ma));
        check(std::fabs(mb - noisy.gyro_bias_rad_s[ax]) < 4.0 * sb / std::sqrt(double(b.size())),
              fmt("our gyro axis %.0f mean residual %.3g rad/s vs our bias", ax, mb));
        const double se_sd = sigma / std::sqrt(2.0 * double(a.size())) * std::sqrt(2.0);
        check(std::fabs(sa - sb) < 4.0 * se_sd,
              fmt("gyro noise sd %.4g (ours) vs %.4g (sample) rad/s", sb, sa));
        worst_sd = std::max(worst_sd, std::fabs(sa / sigma - 1.0));
    }
    std::printf("paper noise vs sample: relative flux sd %.4f vs %.4f; gyro noise sd within "
                "%.2f %% of ARW/sqrt(dt) in the sample\n",
                sd_me, sd_ref, 100.0 * worst_sd);
}

struct LisStats {
    double mean_real = 0, sd_real = 0, mean_false = 0, resid_sd = 0;
    size_t frames = 0;
};

// Centroid residuals against the dataset's own truth (attitude, camera, catalogue).
LisStats lis_stats(const starcal_io::Dataset &ds, const std::map<uint32_t, Eigen::Vector3d> &cat)
{
    LisStats s;
    std::map<int64_t, Eigen::Matrix3d> c_si;
    for (const auto &a : *ds.truth_attitude) c_si[a.frame] = simtest::rot(a.q_si);
    std::map<int64_t, int> real, fake;
    double r2 = 0.0;
    size_t nr = 0;
    for (const auto &c : *ds.centroids) {
        if (*c.hip == 0) {
            ++fake[c.frame];
            continue;
        }
        ++real[c.frame];
        const Eigen::Vector2d uv = simtest::project(ds.truth->camera, ds.sensor.pitch_mm[0],
                                                    ds.sensor.pitch_mm[1],
                                                    c_si.at(c.frame) * cat.at(*c.hip));
        r2 += (uv - Eigen::Vector2d(c.u_px, c.v_px)).squaredNorm();
        ++nr;
    }
    s.frames = ds.frames.size();
    const double nf = static_cast<double>(s.frames);
    double sum = 0, sum2 = 0, sf = 0;
    for (const auto &f : ds.frames) {
        sum += real[f.id];
        sum2 += double(real[f.id]) * real[f.id];
        sf += fake[f.id];
    }
    s.mean_real = sum / nf;
    s.sd_real = std::sqrt(sum2 / nf - s.mean_real * s.mean_real);
    s.mean_false = sf / nf;
    s.resid_sd = std::sqrt(r2 / (2.0 * static_cast<double>(nr)));
    return s;
}

void test_lis_sample()
{
    const auto cat = catalogue();
    const starcal_io::Dataset ref = starcal_io::read_dataset(STARCAL_SAMPLES_DIR "/lis_sample");
    const starcal_sim::Scenario sc = starcal_sim::preset_scenario("lis");
    const std::string dir = simtest::scratch_dir("lis");
    starcal_sim::simulate(sc, dir);
    const starcal_io::Dataset me = starcal_io::read_dataset(dir);
    check(!me.gyro && !me.sensor.gyro, "lis data has no gyro");
    check(me.sensor.camera == ref.sensor.camera && me.truth->camera == ref.truth->camera,
          "lis: initial and true camera as the sample's");
    const LisStats a = lis_stats(me, cat), b = lis_stats(ref, cat);
    // Mean stars per frame: difference within 4 combined standard errors.
    const double se = std::sqrt(a.sd_real * a.sd_real / double(a.frames) + b.sd_real * b.sd_real / double(b.frames));
    check(std::fabs(a.mean_real - b.mean_real) < 4.0 * se,
          fmt("lis real stars/frame %.2f vs sample %.2f", a.mean_real, b.mean_real));
    check(a.mean_false == 3.0 && b.mean_false == 3.0, "3 false spots per frame in both");
    // 0.3 px noise in both: residual sigma within 4 standard errors (~ sigma/sqrt(2n)).
    for (const LisStats *s : {&a, &b}) {
        check(std::fabs(s->resid_sd - 0.3) < 4.0 * 0.3 / std::sqrt(2.0 * s->mean_real * double(s->frames)),
              fmt("lis centroid noise %.4f px (configured 0.3)", s->resid_sd));
    }
    std::printf("lis: stars/frame %.2f (sd %.2f) vs sample %.2f (sd %.2f); noise %.4f vs %.4f px\n",
                a.mean_real, a.sd_real, b.mean_real, b.sd_real, a.resid_sd, b.resid_sd);
    // Attitudes uniform on SO(3): boresight z component has mean 0, mean square 1/3.
    double mz = 0, mz2 = 0;
    for (const auto &t : *me.truth_attitude) {
        const double z = simtest::rot(t.q_si)(2, 2);
        mz += z;
        mz2 += z * z;
    }
    const double n = static_cast<double>(me.truth_attitude->size());
    check(std::fabs(mz / n) < 4.0 * std::sqrt(1.0 / 3.0 / n), fmt("mean boresight z %.3f", mz / n));
    check(std::fabs(mz2 / n - 1.0 / 3.0) < 4.0 * std::sqrt(4.0 / 45.0 / n),
          fmt("mean boresight z^2 %.3f (1/3)", mz2 / n));
    simtest::remove_dir(dir);
}

}  // namespace

int main()
{
    test_paper_sample();
    test_paper_sample_noise();
    test_lis_sample();
    if (simtest::g_failures == 0) std::printf("PASS test_sim_samples\n");
    return simtest::g_failures == 0 ? 0 : 1;
}
