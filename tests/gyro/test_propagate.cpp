// Host tests of gyro propagation on datasets:
//  1. the independent simulator's paper_sample: relative attitudes from lib/gyro within
//     5 sigma of the error predicted by the configured ARW and bias (and, with the true
//     bias subtracted, by the ARW alone);
//  2. `starcal propagate` on paper_sample: gyro_attitude.csv follows CONVENTIONS §5;
//  3. `starcal propagate` on synthetic coning datasets (rates with a time offset, and
//     increments) against the closed-form attitude; a gyro gap gives exit 1 and a
//     partial file; a dataset without mounting gives exit 2.
// usage: test_propagate <starcal CLI> <samples dir> <scratch dir>
#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <sys/wait.h>
#include <vector>

#include "io/dataset.h"
#include "io/fs_util.h"
#include "starcal_gyro.h"
#include "starcal_math.h"

namespace {

constexpr double kSigmaBound = 5.0;        // errors within 5 sigma of the noise model
constexpr double kTolClosedFormArcsec = 0.01;  // noise-free synthetic data (issue #7)
constexpr double kArcsec = STARCAL_PI / 648000.0;
constexpr double kDeg = STARCAL_PI / 180.0;

int g_failures = 0;

void check(bool ok, const std::string &what)
{
    if (!ok) {
        std::fprintf(stderr, "FAIL: %s\n", what.c_str());
        ++g_failures;
    }
}

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;

// R(q) of CONVENTIONS §2, written out independently of lib/math.
Mat3 rot(const std::array<double, 4> &q)
{
    const double w = q[0];
    const Vec3 r(q[1], q[2], q[3]);
    Mat3 sk;
    sk << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
    return (w * w - r.squaredNorm()) * Mat3::Identity() + 2.0 * r * r.transpose() + 2.0 * w * sk;
}

// Rotation vector of a rotation matrix (small or large angle), via Eigen's AngleAxis.
Vec3 rotvec(const Mat3 &m)
{
    const Eigen::AngleAxisd aa(m);
    return aa.angle() * aa.axis();
}

// ---- 1. lib/gyro on paper_sample ---------------------------------------------------

void test_paper_lib(const std::string &dir)
{
    const starcal_io::Dataset ds = starcal_io::read_dataset(dir);
    check(ds.gyro.has_value() && ds.truth && ds.truth_attitude, "paper_sample has gyro+truth");
    if (!ds.gyro || !ds.truth || !ds.truth_attitude || !ds.truth->mounting_q_sg ||
        !ds.truth->gyro_bias_rad_s) {
        return;
    }
    const double arw = ds.sensor.gyro->arw_deg_rth * kDeg / 60.0;     // rad/sqrt(s)
    const double sig_b = ds.sensor.gyro->bias_deg_h * kDeg / 3600.0;  // rad/s
    const Mat3 c_sg_true = rot(*ds.truth->mounting_q_sg);
    const Mat3 c_s0i = rot(ds.truth_attitude->front().q_si);

    for (int with_bias = 0; with_bias < 2; ++with_bias) {
        starcal_gyro_config_t cfg;
        check(starcal_gyro_config_default(&cfg) == STARCAL_OK, "defaults");
        cfg.time_offset_s = ds.sensor.gyro->time_offset_s;
        if (with_bias) {
            for (int i = 0; i < 3; ++i) cfg.bias_rad_s[i] = (*ds.truth->gyro_bias_rad_s)[i];
        }
        static starcal_gyro_t g;
        check(starcal_gyro_init(&g, &cfg) == STARCAL_OK, "init");
        size_t next = 0;
        double q0[4] = {1, 0, 0, 0};
        double worst_ratio = 0.0;
        double worst_arcsec = 0.0;
        auto query = [&](int64_t t_limit) {
            while (next < ds.frames.size() &&
                   std::llround(ds.frames[next].t_s * 1e6) <= t_limit) {
                const int64_t t_us = std::llround(ds.frames[next].t_s * 1e6);
                double q[4];
                check(starcal_gyro_attitude_at(&g, t_us, 0.0, q, nullptr) == STARCAL_OK,
                      "frame in span");
                if (next == 0) {
                    for (int i = 0; i < 4; ++i) q0[i] = q[i];
                }
                // dC_G(0->k) = R(q_k) R(q_0)^T; truth: C_SG^T C_{S_k I} C_{S_0 I}^T C_SG.
                const Mat3 dc = rot({q[0], q[1], q[2], q[3]}) *
                                rot({q0[0], q0[1], q0[2], q0[3]}).transpose();
                const Mat3 dc_true = c_sg_true.transpose() *
                                     rot(ds.truth_attitude->at(next).q_si) *
                                     c_s0i.transpose() * c_sg_true;
                const Vec3 e = rotvec(dc * dc_true.transpose());
                const double dt = ds.frames[next].t_s - ds.frames[0].t_s;
                const double bias_part = with_bias ? 0.0 : sig_b * dt;
                const double sigma = std::sqrt(arw * arw * dt + bias_part * bias_part);
                for (int i = 0; i < 3 && next > 0; ++i) {
                    worst_ratio = std::max(worst_ratio, std::fabs(e[i]) / sigma);
                }
                worst_arcsec = std::max(worst_arcsec, e.norm() / kArcsec);
                ++next;
            }
        };
        for (const auto &s : *ds.gyro) {
            const double v[3] = {s.w[0], s.w[1], s.w[2]};
            check(starcal_gyro_add(&g, std::llround(s.t_s * 1e6), v) == STARCAL_OK, "sample");
            int64_t t_final = 0;
            if (starcal_gyro_span(&g, nullptr, &t_final, nullptr) == STARCAL_OK) query(t_final);
        }
        int64_t t_last = 0;
        check(starcal_gyro_span(&g, nullptr, nullptr, &t_last) == STARCAL_OK, "span");
        query(t_last);
        check(next == ds.frames.size(), "every frame propagated");
        std::printf("paper_sample, %s: worst |error| %.3f\", worst per-axis error %.2f sigma\n",
                    with_bias ? "true bias subtracted (ARW only)" : "no bias subtracted",
                    worst_arcsec, worst_ratio);
        check(worst_ratio <= kSigmaBound, "paper_sample error within 5 sigma of noise model");
    }
}

// ---- 2./3. the CLI ------------------------------------------------------------------

int run_cli(const std::string &cli, const std::string &args)
{
    const std::string cmd = "'" + cli + "' propagate " + args + " > /dev/null 2>&1";
    const int rc = std::system(cmd.c_str());
    return (rc >= 0 && WIFEXITED(rc)) ? WEXITSTATUS(rc) : -1;
}

void test_paper_cli(const std::string &cli, const std::string &dir, const std::string &out)
{
    check(run_cli(cli, "'" + dir + "' --out '" + out + "'") == 0, "propagate paper_sample exit 0");
    const starcal_io::Dataset ds = starcal_io::read_dataset(dir);
    const auto rows = starcal_io::read_gyro_attitude_csv(
        starcal_io::join_path(out, "gyro_attitude.csv"), ds.frames);
    check(rows.size() == ds.frames.size(), "one row per frame");
    check(rows.front().frame == ds.frames.front().id, "frame 0 first");
    // Undo the file's definition with sensor.json's mounting: dC = C_SG^T R(q) C_SG, then
    // compare to the truth in G (as in part 1).
    const Mat3 c_sg = rot(*ds.sensor.mounting_q_sg);
    const Mat3 c_sg_true = rot(*ds.truth->mounting_q_sg);
    const Mat3 c_s0i = rot(ds.truth_attitude->front().q_si);
    const double arw = ds.sensor.gyro->arw_deg_rth * kDeg / 60.0;
    const double sig_b = ds.sensor.gyro->bias_deg_h * kDeg / 3600.0;
    double worst = 0.0;
    for (size_t k = 0; k < rows.size(); ++k) {
        check(rows[k].q[0] >= 0.0, "qw >= 0");
        const Mat3 dc = c_sg.transpose() * rot(rows[k].q) * c_sg;
        const Mat3 dc_true = c_sg_true.transpose() * rot(ds.truth_attitude->at(k).q_si) *
                             c_s0i.transpose() * c_sg_true;
        const Vec3 e = rotvec(dc * dc_true.transpose());
        const double dt = ds.frames[k].t_s - ds.frames[0].t_s;
        const double sigma = std::sqrt(arw * arw * dt + sig_b * sig_b * dt * dt);
        for (int i = 0; i < 3 && k > 0; ++i) worst = std::max(worst, std::fabs(e[i]) / sigma);
    }
    std::printf("starcal propagate paper_sample: worst per-axis error %.2f sigma\n", worst);
    check(worst <= kSigmaBound, "CLI output within 5 sigma");
}

// Coning (1 deg half-cone at 1 Hz) in camera time: q_IG(t).
Mat3 cone_c_gi(double t)
{
    const double b = kDeg;
    const double om = 2.0 * STARCAL_PI;
    const std::array<double, 4> q_ig = {std::cos(b / 2), std::sin(b / 2) * std::cos(om * t),
                                        std::sin(b / 2) * std::sin(om * t), 0.0};
    return rot(q_ig).transpose();
}

Vec3 cone_w(double t)
{
    const double b = kDeg;
    const double om = 2.0 * STARCAL_PI;
    return Vec3(-om * std::sin(b) * std::sin(om * t), om * std::sin(b) * std::cos(om * t),
                -2.0 * om * std::sin(b / 2) * std::sin(b / 2));
}

Vec3 cone_inc(double t0, double t1)
{
    const double b = kDeg;
    const double om = 2.0 * STARCAL_PI;
    return Vec3(std::sin(b) * (std::cos(om * t1) - std::cos(om * t0)),
                std::sin(b) * (std::sin(om * t1) - std::sin(om * t0)),
                -2.0 * om * std::sin(b / 2) * std::sin(b / 2) * (t1 - t0));
}

// Writes a synthetic dataset: 100 Hz gyro (gyro stamps t_g, taken at camera time
// t_g + offset) from 9.5 s to 31 s, frames at 5 Hz from 10 s to 30 s.
starcal_io::Dataset synthetic(bool inc, double offset_s, double gap_at_s)
{
    starcal_io::Dataset ds;
    ds.sensor.width = 1024;
    ds.sensor.height = 1024;
    ds.sensor.pitch_mm = {0.00645, 0.00645};
    ds.sensor.camera = {511.5, 511.5, 25.5, 0, 0, 0, 0};
    ds.sensor.mounting_q_sg = std::array<double, 4>{0.5, 0.5, -0.5, 0.5};
    ds.sensor.frame_rate_hz = 5.0;
    ds.sensor.exposure_s = 0.1;
    starcal_io::GyroJson gj;
    gj.rate_hz = 100.0;
    gj.bias_deg_h = 0.01;
    gj.arw_deg_rth = 0.003;
    gj.time_offset_s = offset_s;
    ds.sensor.gyro = gj;
    ds.sensor.catalog_epoch_jyear = 2027.0;
    for (int k = 0; k <= 100; ++k) {
        starcal_io::Frame f;
        f.id = 1000 + k;
        f.t_s = 10.0 + 0.2 * k;
        ds.frames.push_back(f);
    }
    // The reader wants star data; propagate ignores it.
    starcal_io::Centroid c;
    c.frame = ds.frames.front().id;
    c.u_px = 100.0;
    c.v_px = 200.0;
    c.flux = 1000.0;
    ds.centroids = std::vector<starcal_io::Centroid>{c};
    std::vector<starcal_io::GyroSample> rates;
    std::vector<starcal_io::GyroIncrement> incs;
    for (int k = 0; k <= 2150; ++k) {
        const double t_g = 9.5 + 0.01 * k - offset_s;
        if (gap_at_s > 0.0 && t_g > gap_at_s && t_g < gap_at_s + 0.5) continue;
        const double t_c = t_g + offset_s;
        if (inc) {
            starcal_io::GyroIncrement s;
            s.t_s = t_g;
            const Vec3 d = cone_inc(t_c - 0.01, t_c);
            s.d = {d.x(), d.y(), d.z()};
            incs.push_back(s);
        } else {
            starcal_io::GyroSample s;
            s.t_s = t_g;
            const Vec3 w = cone_w(t_c);
            s.w = {w.x(), w.y(), w.z()};
            rates.push_back(s);
        }
    }
    if (inc) {
        ds.gyro_inc = incs;
    } else {
        ds.gyro = rates;
    }
    return ds;
}

void check_synthetic(const std::string &cli, const std::string &scratch, bool inc,
                     double offset_s)
{
    const std::string dir = starcal_io::join_path(
        scratch, std::string("synthetic_") + (inc ? "inc" : "rate"));
    const starcal_io::Dataset ds = synthetic(inc, offset_s, -1.0);
    starcal_io::write_dataset(ds, dir);
    check(run_cli(cli, "'" + dir + "'") == 0, "propagate synthetic exit 0");
    const auto rows = starcal_io::read_gyro_attitude_csv(
        starcal_io::join_path(dir, "gyro_attitude.csv"), ds.frames);
    check(rows.size() == ds.frames.size(), "synthetic: one row per frame");
    const Mat3 c_sg = rot(*ds.sensor.mounting_q_sg);
    const Mat3 c_g0i = cone_c_gi(ds.frames[0].t_s);
    double worst = 0.0;
    for (size_t k = 0; k < rows.size(); ++k) {
        // CONVENTIONS §5: R(q) = C_SG dC_G(0->k) C_SG^T with dC = C_{G_k I} C_{G_0 I}^T.
        const Mat3 expect = c_sg * cone_c_gi(ds.frames[k].t_s) * c_g0i.transpose() *
                            c_sg.transpose();
        worst = std::max(worst, rotvec(rot(rows[k].q) * expect.transpose()).norm() / kArcsec);
    }
    std::printf("starcal propagate synthetic coning (%s, time offset %.4f s): worst %.2e\"\n",
                inc ? "increments" : "rates", offset_s, worst);
    check(worst <= kTolClosedFormArcsec, "synthetic: closed form within 0.01 arcsec");
}

void check_gap_and_bad(const std::string &cli, const std::string &scratch)
{
    const std::string dir = starcal_io::join_path(scratch, "synthetic_gap");
    const starcal_io::Dataset ds = synthetic(false, 0.0, 20.05);
    starcal_io::write_dataset(ds, dir);
    check(run_cli(cli, "'" + dir + "'") == 1, "gap: exit 1");
    const auto rows = starcal_io::read_gyro_attitude_csv(
        starcal_io::join_path(dir, "gyro_attitude.csv"), ds.frames);
    // Frames up to the last sample before the gap (20.05 s) are written: 10.0 .. 20.0 s.
    check(rows.size() == 51u, "gap: frames 10.0 .. 20.0 s written, got " +
                                  std::to_string(rows.size()));

    const std::string dir2 = starcal_io::join_path(scratch, "synthetic_nomount");
    starcal_io::Dataset ds2 = synthetic(false, 0.0, -1.0);
    ds2.sensor.mounting_q_sg.reset();
    starcal_io::write_dataset(ds2, dir2);
    check(run_cli(cli, "'" + dir2 + "'") == 2, "no mounting: exit 2");
    check(run_cli(cli, "'" + dir2 + "' --bogus") == 2, "unknown option: exit 2");
    check(run_cli(cli, "--help") == 0, "--help: exit 0");
}

}  // namespace

int main(int argc, char **argv)
{
    if (argc != 4) {
        std::fprintf(stderr, "usage: test_propagate <starcal CLI> <samples dir> <scratch>\n");
        return 2;
    }
    const std::string cli = argv[1];
    const std::string paper = starcal_io::join_path(argv[2], "paper_sample");
    const std::string scratch = argv[3];
    try {
        starcal_io::ensure_dir(scratch);
        test_paper_lib(paper);
        test_paper_cli(cli, paper, starcal_io::join_path(scratch, "paper_out"));
        check_synthetic(cli, scratch, false, 0.0371);
        check_synthetic(cli, scratch, true, -0.0123);
        check_gap_and_bad(cli, scratch);
    } catch (const std::exception &e) {
        std::fprintf(stderr, "FAIL: exception: %s\n", e.what());
        return 1;
    }
    if (g_failures != 0) {
        std::fprintf(stderr, "%d check(s) failed\n", g_failures);
        return 1;
    }
    std::printf("PASS\n");
    return 0;
}
