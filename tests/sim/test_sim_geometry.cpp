// Simulator geometry: every noise-free centroid re-projects from its true star and the
// true attitude through the CONVENTIONS §4 formula computed here (sim_test_util.h), to
// TOL_REPROJ_PX; every visible star is listed; rolling shutter and the rotation table
// follow their documented models; identical seeds give byte-identical datasets.
// Aberration and refraction: test_sim_apparent.cpp.
#include <algorithm>
#include <map>
#include <tuple>
#include <nlohmann/json.hpp>
#include <set>

#include "catgen.h"
#include "sim/scenario.h"
#include "sim/simulator.h"
#include "sim_test_util.h"
#include "sim_truth_catalog.h"

using simtest::check;
using simtest::fmt;

using simtest::catalogue;
using simtest::CatStar;
using simtest::true_direction;

namespace {

constexpr double TOL_REPROJ_PX = 1e-9;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

void test_reprojection_paper()
{
    starcal_sim::Scenario sc = starcal_sim::preset_scenario("paper");
    sc.centroid_noise_px = 0.0;
    const std::string dir = simtest::scratch_dir("reproj");
    starcal_sim::simulate(sc, dir);
    const starcal_io::Dataset ds = starcal_io::read_dataset(dir);
    const auto &cam = ds.truth->camera;
    const double pu = ds.sensor.pitch_mm[0], pv = ds.sensor.pitch_mm[1];
    std::map<int64_t, Eigen::Matrix3d> c_si;
    for (const auto &a : *ds.truth_attitude) c_si[a.frame] = simtest::rot(a.q_si);
    double worst = 0.0;
    size_t n = 0;
    std::map<int64_t, std::set<uint32_t>> listed;
    for (const auto &c : *ds.centroids) {
        check(c.hip.has_value() && *c.hip != 0, "paper centroid without a true hip");
        const Eigen::Vector3d s =
            c_si.at(c.frame) * true_direction(*c.hip, sc.sensor.mag_limit, sc.merge_radius_rad);
        const Eigen::Vector2d uv = simtest::project(cam, pu, pv, s);
        worst = std::max(worst, std::hypot(uv.x() - c.u_px, uv.y() - c.v_px));
        listed[c.frame].insert(*c.hip);
        ++n;
    }
    check(n > 5000, "paper run has > 5000 centroids");
    check(worst < TOL_REPROJ_PX, fmt("reprojection error %.3g px", worst));
    std::printf("paper noise-free: %zu centroids, worst reprojection %.3g px\n", n, worst);

    // Completeness: every star brighter than the limit inside the detector is listed
    // (merged companions excepted: they are not separate spots).
    size_t missing = 0;
    for (const auto &kv : c_si) {
        for (const auto &st : catalogue()) {
            if (st.second.hp > sc.sensor.mag_limit) continue;
            const Eigen::Vector3d s = kv.second * st.second.u;
            if (s.z() < 0.9) continue;
            const Eigen::Vector2d uv = simtest::project(cam, pu, pv, s);
            if (uv.x() < 0.5 || uv.y() < 0.5 || uv.x() > ds.sensor.width - 1.5 ||
                uv.y() > ds.sensor.height - 1.5)
                continue;  // away from the edge by a pixel: merged shift cannot cross it
            if (listed[kv.first].count(st.first) == 0) ++missing;
        }
    }
    check(missing == 0, fmt("%.0f visible stars missing from centroids.csv", double(missing)));
    simtest::remove_dir(dir);
}

// One constant-rate segment with a rolling shutter: the test computes the attitude at
// any time in closed form, C_SI(t) = C_SG exp(-[w t x]) C_SG^T C_SI(0), and solves each
// centroid's row time itself.
void test_rolling_shutter()
{
    const char *json = R"({
      "name": "rs", "seed": 3,
      "sensor": { "camera_true": { "x0_px": 5, "y0_px": -5, "f_mm": 25.6, "q1": 2e-4,
                                   "q2": -4e-7, "p1": 2e-4, "p2": 2e-4 },
                  "mounting_true": { "euler_deg": [10, -20, 30] },
                  "row_time_s": 5e-5, "frames": 25, "frame0_t_s": 10, "mag_limit_hp": 5.5 },
      "attitude": { "initial": { "ra_deg": 80, "dec_deg": 20, "roll_deg": 15 },
                    "segments": [ { "duration_s": 10, "rate_deg_s": [0.6, -0.8, 0.5] } ] }
    })";
    const starcal_sim::Scenario sc = starcal_sim::parse_scenario(json, "rs.json");
    const std::string dir = simtest::scratch_dir("rs");
    starcal_sim::simulate(sc, dir);
    const starcal_io::Dataset ds = starcal_io::read_dataset(dir);
    check(ds.sensor.row_time_s == 5e-5, "sensor.json carries row_time_s");
    const auto &cam = ds.truth->camera;
    const double pu = ds.sensor.pitch_mm[0], pv = ds.sensor.pitch_mm[1];
    const Eigen::Matrix3d c_sg = simtest::rot(*ds.truth->mounting_q_sg);
    const Eigen::Matrix3d c_si0 = simtest::rot(ds.truth_attitude->front().q_si);
    const Eigen::Vector3d w = Eigen::Vector3d(0.6, -0.8, 0.5) * kDeg;
    const double t0 = ds.frames.front().t_s, vc = 0.5 * (ds.sensor.height - 1.0);
    double worst = 0.0, max_shift = 0.0;
    for (const auto &c : *ds.centroids) {
        const double tf = ds.frames.at(static_cast<size_t>(c.frame)).t_s;
        const Eigen::Vector3d u = true_direction(*c.hip, 5.5, sc.merge_radius_rad);
        auto at = [&](double t) {
            return simtest::project(cam, pu, pv,
                                    c_sg * simtest::rodrigues(-w * (t - t0)) * c_sg.transpose() *
                                        c_si0 * u);
        };
        Eigen::Vector2d uv = at(tf);
        const Eigen::Vector2d global = uv;
        for (int it = 0; it < 50; ++it) uv = at(tf + (uv.y() - vc) * 5e-5);
        worst = std::max(worst, (uv - Eigen::Vector2d(c.u_px, c.v_px)).norm());
        max_shift = std::max(max_shift, (uv - global).norm());
    }
    check(worst < TOL_REPROJ_PX, fmt("rolling-shutter reprojection error %.3g px", worst));
    check(max_shift > 1.0, fmt("rolling shutter moves spots (max %.3g px)", max_shift));
    std::printf("rolling shutter: worst %.3g px, shutter shift up to %.3g px\n", worst, max_shift);
    // Truth attitude at frame k is C_SI at its t_s (centre row).
    for (const auto &a : *ds.truth_attitude) {
        const double t = ds.frames.at(static_cast<size_t>(a.frame)).t_s;
        const Eigen::Matrix3d e =
            c_sg * simtest::rodrigues(-w * (t - t0)) * c_sg.transpose() * c_si0;
        const double err = simtest::rot_angle(simtest::rot(a.q_si) * e.transpose());
        check(err < 1e-12, fmt("closed-form truth attitude error %.3g rad", err));
    }
    simtest::remove_dir(dir);
}

// Rotation table (docs/scenario.md, eq. 4): s_S = C_SR Ry(-theta2) Rx(-theta1) l_B.
void test_lab_table()
{
    starcal_sim::Scenario sc = starcal_sim::preset_scenario("lab");
    sc.centroid_noise_px = 0.0;
    const std::string dir = simtest::scratch_dir("lab");
    starcal_sim::simulate(sc, dir);
    const starcal_io::Dataset ds = starcal_io::read_dataset(dir);
    check(ds.table.has_value() && ds.table->size() == ds.frames.size(), "table.csv row per frame");
    check(!ds.gyro && !ds.sensor.gyro, "lab data has no gyro");
    const auto extra = nlohmann::json::parse(ds.truth->extra_json);
    const double beta = extra["table"]["beta_rad"], gamma = extra["table"]["gamma_rad"];
    const Eigen::Vector3d l_b(std::cos(beta) * std::cos(gamma), std::sin(beta) * std::cos(gamma),
                              std::sin(gamma));
    const Eigen::Matrix3d c_sr = simtest::rot(*ds.truth->mounting_q_sg);
    auto rx = [](double a) {
        Eigen::Matrix3d m;
        m << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
        return m;
    };
    auto ry = [](double a) {
        Eigen::Matrix3d m;
        m << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
        return m;
    };
    double worst = 0.0, umin = 1e9, umax = -1e9, vmin = 1e9, vmax = -1e9;
    check(ds.centroids->size() == ds.frames.size(), "one spot per lab frame");
    for (size_t i = 0; i < ds.centroids->size() && i < ds.table->size(); ++i) {
        const auto &c = (*ds.centroids)[i];
        const auto &t = (*ds.table)[i];
        check(c.frame == t.frame, "lab centroid and table rows align");
        const Eigen::Vector3d s = c_sr * ry(-t.theta2_rad) * rx(-t.theta1_rad) * l_b;
        const Eigen::Vector2d uv = simtest::project(ds.truth->camera, ds.sensor.pitch_mm[0],
                                                    ds.sensor.pitch_mm[1], s);
        worst = std::max(worst, (uv - Eigen::Vector2d(c.u_px, c.v_px)).norm());
        umin = std::min(umin, c.u_px);
        umax = std::max(umax, c.u_px);
        vmin = std::min(vmin, c.v_px);
        vmax = std::max(vmax, c.v_px);
    }
    check(worst < TOL_REPROJ_PX, fmt("lab reprojection error %.3g px", worst));
    check(umax - umin > 800 && vmax - vmin > 800,
          fmt("lab grid covers the detector (%.0f x %.0f px)", umax - umin, vmax - vmin));
    std::printf("lab: %zu frames, worst %.3g px\n", ds.frames.size(), worst);
    simtest::remove_dir(dir);
}

// Identical seed -> byte-identical dataset; another seed -> different noise.
void test_determinism()
{
    starcal_sim::Scenario sc = starcal_sim::preset_scenario("paper");
    sc.sensor.frames = 30;
    sc.false_stars_per_frame = 1.5;
    sc.p_missed = 0.1;
    sc.seed = 5;
    const std::string a = simtest::scratch_dir("det_a"), b = simtest::scratch_dir("det_b"),
                      c = simtest::scratch_dir("det_c");
    starcal_sim::simulate(sc, a);
    starcal_sim::simulate(sc, b);
    sc.seed = 6;
    starcal_sim::simulate(sc, c);
    for (const char *f : {"sensor.json", "frames.csv", "centroids.csv", "gyro.csv", "truth.json",
                          "truth_attitude.csv"}) {
        const std::string ta = simtest::read_text(a + "/" + f);
        check(!ta.empty() && ta == simtest::read_text(b + "/" + f),
              std::string("same seed, same bytes: ") + f);
    }
    check(simtest::read_text(a + "/centroids.csv") != simtest::read_text(c + "/centroids.csv"),
          "another seed changes centroids.csv");
    check(simtest::read_text(a + "/gyro.csv") != simtest::read_text(c + "/gyro.csv"),
          "another seed changes gyro.csv");
    for (const auto &d : {a, b, c}) simtest::remove_dir(d);
}

// The documented scenario file (tests/sim/data/paper.json, quoted in docs/scenario.md)
// is the paper preset; malformed scenarios name the JSON path of the problem.
void test_scenario_file()
{
    starcal_sim::Scenario f = starcal_sim::load_scenario_file(STARCAL_SIM_TEST_DATA "/paper.json");
    starcal_sim::Scenario p = starcal_sim::preset_scenario("paper");
    f.sensor.frames = p.sensor.frames = 20;
    const auto rf = starcal_sim::simulate(f, "");
    const auto rp = starcal_sim::simulate(p, "");
    bool same = rf.centroids.size() == rp.centroids.size() && rf.gyro.size() == rp.gyro.size();
    for (size_t i = 0; same && i < rf.centroids.size(); ++i)
        same = rf.centroids[i].u_px == rp.centroids[i].u_px &&
               rf.centroids[i].v_px == rp.centroids[i].v_px;
    for (size_t i = 0; same && i < rf.gyro.size(); ++i) same = rf.gyro[i].w == rp.gyro[i].w;
    check(same, "docs' paper.json equals the paper preset");

    struct Bad {
        const char *json, *expect;
    } bad[] = {
        {R"({"sensor": {"camera_true": {"f_mm": 25}}, "attitude": {"mode": "random"}, "sedd": 1})",
         "$.sedd: unknown key"},
        {R"({"sensor": {"camera_true": {"cx": 1}}, "attitude": {"mode": "random"}})",
         "$.sensor.camera_true.f_mm: missing"},
        {R"({"sensor": {"camera_true": {"f_mm": 25}, "frame_rate_hz": -1}, "attitude": {"mode": "random"}})",
         "$.sensor.frame_rate_hz: value -1 outside"},
        {R"({"sensor": {"camera_true": {"f_mm": 25}}, "attitude": {"initial": {"ra_deg": 0, "dec_deg": 0},
            "segments": [{"duration_s": 1, "rate_deg_s": [1, 0]}]}})",
         "$.attitude.segments[0].rate_deg_s: must be an array of 3 numbers"},
        {R"({"sensor": {"camera_true": {"f_mm": 25}}, "attitude": {"mode": "random"}, "seed": -3})",
         "$.seed: must be a non-negative integer"},
        {R"({"sensor": {"camera_true": {"f_mm": 25}}, "attitude": {"mode": "rando"}})",
         "$.attitude.mode: must be"},
        {R"({"sensor": {"camera_true": {"f_mm": 25}}, "attitude": {"mode": "random"})",
         "bad.json: not valid JSON"},
    };
    for (const Bad &b : bad) {
        std::string msg;
        try {
            (void)starcal_sim::parse_scenario(b.json, "bad.json");
        } catch (const starcal_sim::ScenarioError &e) {
            msg = e.what();
        }
        check(msg.find(b.expect) != std::string::npos && msg.find("bad.json") == 0,
              "scenario error '" + msg + "' should contain '" + b.expect + "'");
    }
    // A blend longer than its segments is rejected when simulating.
    starcal_sim::Scenario q = starcal_sim::preset_scenario("paper");
    q.blend_s = 40.0;
    std::string msg;
    try {
        (void)starcal_sim::simulate(q, "");
    } catch (const starcal_sim::ScenarioError &e) {
        msg = e.what();
    }
    check(msg.find("does not fit") != std::string::npos, "over-long blend rejected: " + msg);
}

}  // namespace

int main()
{
    test_reprojection_paper();
    test_rolling_shutter();
    test_lab_table();
    test_determinism();
    test_scenario_file();
    if (simtest::g_failures == 0) std::printf("PASS test_sim_geometry\n");
    return simtest::g_failures == 0 ? 0 : 1;
}
