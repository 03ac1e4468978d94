// Apparent star directions in simulated data (CONVENTIONS §5): refraction at a ground
// site, stellar aberration with a constant and with a time-varying observer velocity
// (velocity.csv). Every expectation is computed here, independently of the simulator and
// of lib/catalog's formulas: Saemundsson's refraction written out and checked against
// hand-computed values, aberration by a Lorentz boost of the photon momentum, velocity.csv
// interpolated here, the orbit formula written with rotation matrices, the camera model of
// sim_test_util.h. Only the local zenith comes from starcal_catalog_zenith (the model the
// dataset's readers use; tested against Meeus + IAU 1976 in tests/catalog).
#include <algorithm>
#include <map>
#include <tuple>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "catgen.h"
#include "sim/scenario.h"
#include "sim/simulator.h"
#include "sim_test_util.h"
#include "sim_truth_catalog.h"
#include "starcal_catalog.h"

using simtest::check;
using simtest::fmt;

using simtest::catalogue;
using simtest::CatStar;
using simtest::true_direction;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kArcsec = kDeg / 3600.0;
constexpr double kC_km_s = 299792.458;
constexpr double TOL_REPROJ_PX = 1e-9;
// Hand-computed refraction values are rounded to 1e-6".
constexpr double TOL_REFRACTION_ARCSEC = 2e-6;
constexpr double TOL_VELOCITY_KM_S = 1e-12;
constexpr double TOL_IMAGE_CENTROID_PX = 0.01;  // the issue's rendered-centroid bound

// Saemundsson 1986 with Meeus' zero-at-zenith offset and P/T factor (Astronomical
// Algorithms eq. 16.4), h the true elevation [deg]; result in arcsec.
double saemundsson_arcsec(double h_deg, double p_hpa, double t_c)
{
    const double r_arcmin = 1.02 / std::tan((h_deg + 10.3 / (h_deg + 5.11)) * kDeg) + 0.0019279;
    return 60.0 * r_arcmin * (p_hpa / 1010.0) * (283.0 / (273.0 + t_c));
}

// Refracted direction: u turned by R about the axis u x zenith (towards the zenith).
Eigen::Vector3d refract(const Eigen::Vector3d &u, const Eigen::Vector3d &zen, double p, double t)
{
    const double h = std::asin(std::clamp(u.dot(zen), -1.0, 1.0)) / kDeg;
    const double r = saemundsson_arcsec(h, p, t) * kArcsec;
    const Eigen::Vector3d axis = u.cross(zen).normalized();
    return simtest::rodrigues(r * axis) * u;
}

// Apparent direction for an observer moving at v: boost the photon 4-momentum
// (E, -E u) into the observer's frame, p'_par = gamma (p_par - beta E), p'_perp = p_perp,
// so u' ~ u + (gamma - 1)(u.b)b + gamma beta, b the unit velocity.
Eigen::Vector3d aberrate(const Eigen::Vector3d &u, const Eigen::Vector3d &v_km_s)
{
    const Eigen::Vector3d beta = v_km_s / kC_km_s;
    const double b = beta.norm();
    if (b == 0.0) return u;
    const double gamma = 1.0 / std::sqrt(1.0 - b * b);
    const Eigen::Vector3d bh = beta / b;
    return (u + (gamma - 1.0) * u.dot(bh) * bh + gamma * beta).normalized();
}

// velocity.csv read back, interpolated linearly (end values outside).
Eigen::Vector3d interp_velocity(const std::vector<starcal_io::Velocity> &rows, double t)
{
    auto vec = [](const starcal_io::Velocity &r) {
        return Eigen::Vector3d(r.v_km_s[0], r.v_km_s[1], r.v_km_s[2]);
    };
    if (t <= rows.front().t_s) return vec(rows.front());
    if (t >= rows.back().t_s) return vec(rows.back());
    for (size_t i = 1; i < rows.size(); ++i) {
        if (t <= rows[i].t_s) {
            const double a = (t - rows[i - 1].t_s) / (rows[i].t_s - rows[i - 1].t_s);
            return (1.0 - a) * vec(rows[i - 1]) + a * vec(rows[i]);
        }
    }
    return vec(rows.back());
}

// Refraction formula against values computed by hand (python, the formula above), and
// the library's implementation the simulator calls against both.
void test_refraction_values()
{
    struct V {
        double h_deg, r_arcsec;
    } vals[] = {{5, 580.563270},  {10, 324.576522}, {20, 164.587931}, {30, 104.874775},
                {45, 60.878134}, {60, 35.224571},  {80, 10.773649}};
    for (const V &v : vals) {
        const double mine = saemundsson_arcsec(v.h_deg, 1010.0, 10.0);
        double lib = 0.0;
        check(starcal_catalog_refraction(v.h_deg * kDeg, 1010.0, 10.0, &lib) == STARCAL_OK,
              "refraction status");
        check(std::fabs(mine - v.r_arcsec) < TOL_REFRACTION_ARCSEC,
              fmt("test formula R(%.0f deg) = %.7f arcsec", v.h_deg, mine));
        check(std::fabs(lib / kArcsec - v.r_arcsec) < TOL_REFRACTION_ARCSEC,
              fmt("lib R(%.0f deg) = %.7f arcsec", v.h_deg, lib / kArcsec));
    }
    // Site conditions scale R by (P / 1010)(283 / (273 + T)): 860 hPa, 5 C.
    double lib = 0.0;
    check(starcal_catalog_refraction(45.0 * kDeg, 860.0, 5.0, &lib) == STARCAL_OK, "refraction status");
    const double expect = 60.878134 * (860.0 / 1010.0) * (283.0 / 278.0);
    check(std::fabs(lib / kArcsec - expect) < TOL_REFRACTION_ARCSEC,
          fmt("R(45 deg, 860 hPa, 5 C) = %.6f arcsec, expected %.6f", lib / kArcsec, expect));
}

// The CONVENTIONS example site; a boresight at elevation ~35 deg at frame 0, turning
// slowly, no gyro.
starcal_sim::Scenario ground_scenario(double jd0)
{
    starcal_sim::Scenario sc = starcal_sim::preset_scenario("paper");
    sc.gyro.enabled = false;
    sc.centroid_noise_px = 0.0;
    sc.sensor.frames = 20;
    sc.sensor.frame_rate_hz = 1.0;
    sc.sensor.frame0_t_s = 30.0;
    sc.sensor.mag_limit = 6.0;
    sc.utc_t0 = "2026-12-12T16:13:16Z";
    starcal_sim::SiteSpec site;
    site.lat_deg = 28.4222;
    site.lon_deg = 114.1157;
    site.height_m = 1389;
    site.pressure_hpa = 860;
    site.temperature_c = 5;
    sc.site = site;
    starcal_site_t s{site.lat_deg * kDeg, site.lon_deg * kDeg, site.height_m, site.pressure_hpa,
                     site.temperature_c, 0.0};
    double z[3];
    check(starcal_catalog_zenith(&s, jd0 + sc.sensor.frame0_t_s / 86400.0, z) == STARCAL_OK,
          "zenith status");
    const Eigen::Vector3d zen(z[0], z[1], z[2]);
    const Eigen::Vector3d east = Eigen::Vector3d::UnitZ().cross(zen).normalized();
    const Eigen::Vector3d b = std::cos(55 * kDeg) * zen + std::sin(55 * kDeg) * east;
    sc.q_si0 = starcal_sim::boresight_attitude(std::atan2(b.y(), b.x()), std::asin(b.z()), 0.3);
    sc.blend_s = 0.0;
    sc.segments.clear();
    starcal_sim::Segment seg;
    seg.duration_s = 25;
    seg.rate_g_rad_s = Eigen::Vector3d(0.05, 0.02, -0.03) * kDeg;
    sc.segments.push_back(seg);
    return sc;
}

// A noise-free dataset with a ground site re-projects exactly through refraction (zenith
// at utc_t0 + t_s) and the camera model; the site and utc_t0 reach sensor.json.
void test_ground_site()
{
    const double jd0 = starcal_catgen::utc_iso8601_to_jd("2026-12-12T16:13:16Z");
    const starcal_sim::Scenario sc = ground_scenario(jd0);
    const std::string dir = simtest::scratch_dir("ground");
    starcal_sim::simulate(sc, dir);
    const starcal_io::Dataset ds = starcal_io::read_dataset(dir);
    check(ds.sensor.utc_t0 && *ds.sensor.utc_t0 == sc.utc_t0, "sensor.json carries utc_t0");
    check(ds.sensor.site && ds.sensor.site->lat_deg == 28.4222 &&
              ds.sensor.site->pressure_hpa == 860 && ds.sensor.site->temperature_c == 5,
          "sensor.json carries the site");
    check(!ds.sensor.observer_velocity_km_s && !ds.velocity, "no velocity in ground data");
    const auto &site = *ds.sensor.site;
    const starcal_site_t s{site.lat_deg * kDeg, site.lon_deg * kDeg, site.height_m,
                           site.pressure_hpa, site.temperature_c, 0.0};
    std::map<int64_t, Eigen::Matrix3d> c_si;
    for (const auto &a : *ds.truth_attitude) c_si[a.frame] = simtest::rot(a.q_si);
    std::map<int64_t, double> t_of;
    for (const auto &f : ds.frames) t_of[f.id] = f.t_s;
    const auto &cam = ds.truth->camera;
    const double pu = ds.sensor.pitch_mm[0], pv = ds.sensor.pitch_mm[1];
    double worst = 0.0, shift_max = 0.0, shift_min = 1e9, elev_min = 90, elev_max = -90;
    size_t n = 0;
    for (const auto &c : *ds.centroids) {
        double z[3];
        check(starcal_catalog_zenith(&s, jd0 + t_of.at(c.frame) / 86400.0, z) == STARCAL_OK,
              "zenith status");
        const Eigen::Vector3d zen(z[0], z[1], z[2]);
        const Eigen::Vector3d u = true_direction(*c.hip, sc.sensor.mag_limit, sc.merge_radius_rad);
        const Eigen::Vector3d ur = refract(u, zen, site.pressure_hpa, site.temperature_c);
        const Eigen::Vector2d uv = simtest::project(cam, pu, pv, c_si.at(c.frame) * ur);
        const Eigen::Vector2d u0 = simtest::project(cam, pu, pv, c_si.at(c.frame) * u);
        worst = std::max(worst, (uv - Eigen::Vector2d(c.u_px, c.v_px)).norm());
        shift_max = std::max(shift_max, (uv - u0).norm());
        shift_min = std::min(shift_min, (uv - u0).norm());
        const double e = std::asin(u.dot(zen)) / kDeg;
        elev_min = std::min(elev_min, e);
        elev_max = std::max(elev_max, e);
        ++n;
    }
    check(n > 100, fmt("ground run has %.0f centroids", double(n)));
    check(worst < TOL_REPROJ_PX, fmt("refracted reprojection error %.3g px", worst));
    // 28..45 deg elevation at 860 hPa: R ~ 55..100", i.e. ~1..2 px at 52"/px.
    check(shift_min > 0.8 && shift_max > 1.6,
          fmt("refraction moves spots by %.3g..%.3g px", shift_min, shift_max));
    std::printf("ground site: %zu centroids at elevation %.1f..%.1f deg, refraction shift "
                "%.2f..%.2f px, worst reprojection %.3g px\n",
                n, elev_min, elev_max, shift_min, shift_max, worst);
    simtest::remove_dir(dir);

    // Rendered frames use the same refracted directions: an isolated bright star's
    // brightness-weighted centroid (noise-free image) equals its centroids.csv position.
    starcal_sim::Scenario si = sc;
    si.sensor.frames = 2;
    si.images.enabled = true;
    si.images.noise = false;
    si.images.hot_pixels = 0;
    si.flux0_e_s *= 20.0;  // bright enough that 1-DN rounding stays negligible
    const std::string dir_img = simtest::scratch_dir("ground_img");
    starcal_sim::simulate(si, dir_img);
    const starcal_io::Dataset di = starcal_io::read_dataset(dir_img);
    const double bg = si.images.dark_offset_dn + si.images.sky_e_px_s * si.sensor.exposure_s /
                                                     si.images.gain_e_dn;
    double worst_img = 0.0;
    size_t n_img = 0;
    for (const auto &c : *di.centroids) {
        if (c.flux < 5e4 || c.u_px < 25 || c.v_px < 25 || c.u_px > 998 || c.v_px > 998) continue;
        bool isolated = true;
        for (const auto &o : *di.centroids)
            if (&o != &c && o.frame == c.frame && std::hypot(o.u_px - c.u_px, o.v_px - c.v_px) < 30)
                isolated = false;
        if (!isolated) continue;
        const cv::Mat img = cv::imread(dir_img + "/" + di.frames.at(static_cast<size_t>(c.frame)).image,
                                       cv::IMREAD_UNCHANGED);
        const int u0 = static_cast<int>(std::lround(c.u_px)), v0 = static_cast<int>(std::lround(c.v_px));
        double sw = 0, su = 0, sv = 0;
        for (int v = v0 - 12; v <= v0 + 12; ++v)
            for (int u = u0 - 12; u <= u0 + 12; ++u) {
                const double x = img.at<uint16_t>(v, u) - bg;
                sw += x;
                su += x * u;
                sv += x * v;
            }
        worst_img = std::max(worst_img, std::hypot(su / sw - c.u_px, sv / sw - c.v_px));
        ++n_img;
    }
    check(n_img >= 10, fmt("%.0f isolated bright stars in the ground images", double(n_img)));
    check(worst_img < TOL_IMAGE_CENTROID_PX,
          fmt("ground images: brightness-weighted centroid vs list %.3g px", worst_img));
    std::printf("ground images: %zu stars, brightness-weighted centroid vs list %.3g px\n", n_img,
                worst_img);
    simtest::remove_dir(dir_img);

    // A site without utc_t0 is rejected with the JSON path.
    std::string msg;
    try {
        (void)starcal_sim::parse_scenario(
            R"({"sensor": {"camera_true": {"f_mm": 25}}, "attitude": {"mode": "random"},
                "site": {"lat_deg": 10, "lon_deg": 20}})",
            "g.json");
    } catch (const starcal_sim::ScenarioError &e) {
        msg = e.what();
    }
    check(msg.find("g.json: $.site: requires utc_t0") == 0, "site without utc_t0: " + msg);
}

// Constant observer velocity: exact aberration (Lorentz boost) before projection.
void test_constant_velocity()
{
    starcal_sim::Scenario sc = starcal_sim::preset_scenario("paper");
    sc.sensor.frames = 15;
    sc.centroid_noise_px = 0.0;
    const Eigen::Vector3d v(-12.0, 25.0, 9.0);  // km/s, ICRS
    sc.observer_velocity_km_s = v;
    const std::string dir = simtest::scratch_dir("aberr");
    starcal_sim::simulate(sc, dir);
    const starcal_io::Dataset ds = starcal_io::read_dataset(dir);
    check(ds.sensor.observer_velocity_km_s.has_value() &&
              (*ds.sensor.observer_velocity_km_s)[1] == 25.0,
          "sensor.json carries observer_velocity_km_s");
    check(!ds.velocity, "a constant velocity writes no velocity.csv");
    std::map<int64_t, Eigen::Matrix3d> c_si;
    for (const auto &a : *ds.truth_attitude) c_si[a.frame] = simtest::rot(a.q_si);
    const auto &cam = ds.truth->camera;
    const double pu = ds.sensor.pitch_mm[0], pv = ds.sensor.pitch_mm[1];
    double worst = 0.0, shift = 0.0;
    for (const auto &c : *ds.centroids) {
        const Eigen::Vector3d u = true_direction(*c.hip, sc.sensor.mag_limit, sc.merge_radius_rad);
        const Eigen::Vector2d uv = simtest::project(cam, pu, pv, c_si.at(c.frame) * aberrate(u, v));
        const Eigen::Vector2d u0 = simtest::project(cam, pu, pv, c_si.at(c.frame) * u);
        worst = std::max(worst, (uv - Eigen::Vector2d(c.u_px, c.v_px)).norm());
        shift = std::max(shift, (uv - u0).norm());
    }
    check(worst < TOL_REPROJ_PX, fmt("aberrated reprojection error %.3g px", worst));
    check(shift > 0.2, fmt("aberration moves spots (max %.3g px)", shift));
    simtest::remove_dir(dir);
}

// Orbital motion: velocity.csv rows follow the orbit; each frame's aberration uses the
// velocity interpolated at its t_s.
void test_orbit_velocity()
{
    starcal_sim::Scenario sc = starcal_sim::preset_scenario("paper");
    sc.centroid_noise_px = 0.0;
    const char *json = R"({"orbit": {"speed_km_s": 7.6, "period_s": 600, "inclination_deg": 51.6,
        "raan_deg": 30, "arg_lat0_deg": 10, "base_km_s": [-12, 25, 9], "step_s": 1}})";
    const std::string full = std::string(R"({"sensor": {"camera_true": {"f_mm": 25}},
        "attitude": {"mode": "random"}, "velocity": )") + json + "}";
    sc.velocity = starcal_sim::parse_scenario(full, "orbit.json").velocity;
    check(sc.velocity.has_value(), "velocity block parsed");
    const std::string dir = simtest::scratch_dir("orbit");
    starcal_sim::simulate(sc, dir);
    const starcal_io::Dataset ds = starcal_io::read_dataset(dir);
    check(ds.velocity.has_value() && ds.velocity->size() > 90, "velocity.csv has a row per second");
    const auto &rows = *ds.velocity;
    check(rows.front().t_s <= ds.frames.front().t_s && rows.back().t_s >= ds.frames.back().t_s,
          "velocity.csv covers every frame");
    // Rows against the orbit: Rz(raan) Rx(incl) V (-sin a, cos a, 0) + base.
    const Eigen::Matrix3d rz = Eigen::AngleAxisd(30 * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Matrix3d rx = Eigen::AngleAxisd(51.6 * kDeg, Eigen::Vector3d::UnitX()).toRotationMatrix();
    double dv = 0.0;
    for (const auto &r : rows) {
        const double a = 10 * kDeg + 2 * kPi * r.t_s / 600.0;
        const Eigen::Vector3d v = rz * rx * Eigen::Vector3d(-std::sin(a), std::cos(a), 0.0) * 7.6 +
                                  Eigen::Vector3d(-12, 25, 9);
        dv = std::max(dv, (v - Eigen::Vector3d(r.v_km_s[0], r.v_km_s[1], r.v_km_s[2])).norm());
    }
    check(dv < TOL_VELOCITY_KM_S, fmt("velocity.csv vs the orbit: %.3g km/s", dv));
    // sensor.json: the velocity at the data's mid-time.
    const double t_mid = 0.5 * (ds.frames.front().t_s + ds.frames.back().t_s);
    const Eigen::Vector3d v_mid = interp_velocity(rows, t_mid);
    check(ds.sensor.observer_velocity_km_s &&
              (Eigen::Vector3d((*ds.sensor.observer_velocity_km_s)[0],
                               (*ds.sensor.observer_velocity_km_s)[1],
                               (*ds.sensor.observer_velocity_km_s)[2]) - v_mid).norm() < 1e-12,
          "sensor.json observer_velocity_km_s is the mid-time velocity");

    std::map<int64_t, Eigen::Matrix3d> c_si;
    for (const auto &a : *ds.truth_attitude) c_si[a.frame] = simtest::rot(a.q_si);
    std::map<int64_t, double> t_of;
    for (const auto &f : ds.frames) t_of[f.id] = f.t_s;
    const auto &cam = ds.truth->camera;
    const double pu = ds.sensor.pitch_mm[0], pv = ds.sensor.pitch_mm[1];
    double worst = 0.0, vs_const = 0.0;
    for (const auto &c : *ds.centroids) {
        const Eigen::Vector3d u = true_direction(*c.hip, sc.sensor.mag_limit, sc.merge_radius_rad);
        const Eigen::Vector3d v = interp_velocity(rows, t_of.at(c.frame));
        const Eigen::Vector2d uv = simtest::project(cam, pu, pv, c_si.at(c.frame) * aberrate(u, v));
        const Eigen::Vector2d um = simtest::project(cam, pu, pv, c_si.at(c.frame) * aberrate(u, v_mid));
        worst = std::max(worst, (uv - Eigen::Vector2d(c.u_px, c.v_px)).norm());
        vs_const = std::max(vs_const, (uv - um).norm());
    }
    const Eigen::Vector3d v0 = interp_velocity(rows, ds.frames.front().t_s);
    const Eigen::Vector3d v1 = interp_velocity(rows, ds.frames.back().t_s);
    const double turn = std::acos((v0 - Eigen::Vector3d(-12, 25, 9)).normalized().dot(
                            (v1 - Eigen::Vector3d(-12, 25, 9)).normalized())) / kDeg;
    check(worst < TOL_REPROJ_PX, fmt("orbit: reprojection error %.3g px", worst));
    check(turn > 50.0, fmt("orbital velocity turns %.1f deg over the run", turn));
    check(vs_const > 0.03, fmt("time-varying vs mid-time velocity: %.3g px", vs_const));
    std::printf("orbit: %zu velocity rows, velocity turns %.1f deg, worst reprojection %.3g px, "
                "a constant mid-time velocity would be off by up to %.3f px\n",
                rows.size(), turn, worst, vs_const);
    simtest::remove_dir(dir);
}

// A velocity profile is written as given; one that does not cover the frames is refused.
void test_velocity_profile()
{
    const char *base = R"({"sensor": {"camera_true": {"f_mm": 25.6}, "frames": 10,
        "frame0_t_s": 0, "frame_rate_hz": 1, "mag_limit_hp": 5},
        "attitude": {"mode": "random"}, "velocity": {"profile": %s}})";
    char buf[1024];
    std::snprintf(buf, sizeof buf, base, "[[-1, 10, 0, 0], [4, 0, 20, 0], [9.5, 0, 0, 30]]");
    const starcal_sim::Scenario sc = starcal_sim::parse_scenario(buf, "p.json");
    const std::string dir = simtest::scratch_dir("vprofile");
    starcal_sim::simulate(sc, dir);
    const starcal_io::Dataset ds = starcal_io::read_dataset(dir);
    check(ds.velocity && ds.velocity->size() == 3 && (*ds.velocity)[1].t_s == 4.0 &&
              (*ds.velocity)[1].v_km_s[1] == 20.0,
          "velocity.csv holds the profile rows");
    const std::string text = simtest::read_text(dir + "/velocity.csv");
    check(text.rfind("t_s,vx_km_s,vy_km_s,vz_km_s\n", 0) == 0, "velocity.csv header");
    simtest::remove_dir(dir);

    std::snprintf(buf, sizeof buf, base, "[[0.5, 10, 0, 0], [9, 0, 20, 0]]");
    std::string msg;
    try {
        (void)starcal_sim::simulate(starcal_sim::parse_scenario(buf, "p.json"), "");
    } catch (const starcal_sim::ScenarioError &e) {
        msg = e.what();
    }
    check(msg.find("must cover every frame") != std::string::npos, "short profile: " + msg);
    std::snprintf(buf, sizeof buf, base, "[[0, 10, 0, 0], [0, 0, 20, 0]]");
    msg.clear();
    try {
        (void)starcal_sim::parse_scenario(buf, "p.json");
    } catch (const starcal_sim::ScenarioError &e) {
        msg = e.what();
    }
    check(msg.find("$.velocity.profile: times must increase") != std::string::npos,
          "non-increasing profile: " + msg);
}

// The example scenario files quoted in docs/scenario.md run and read back; conflicting
// keys are refused with their JSON path.
void test_scenario_files()
{
    for (const char *name : {"ground.json", "orbit.json"}) {
        const starcal_sim::Scenario sc =
            starcal_sim::load_scenario_file(std::string(STARCAL_SIM_TEST_DATA "/") + name);
        const std::string dir = simtest::scratch_dir(name);
        const starcal_sim::SimResult r = starcal_sim::simulate(sc, dir);
        const starcal_io::Dataset ds = starcal_io::read_dataset(dir);
        check(ds.centroids && ds.centroids->size() == r.centroids.size() && !r.centroids.empty(),
              std::string(name) + ": dataset reads back");
        if (sc.site) check(ds.sensor.site.has_value(), std::string(name) + ": site written");
        if (sc.velocity)
            check(ds.velocity && ds.velocity->size() == r.velocity.size() && r.velocity.size() > 90,
                  std::string(name) + ": velocity.csv written");
        simtest::remove_dir(dir);
    }
    struct Bad {
        const char *json, *expect;
    } bad[] = {
        {R"({"sensor": {"camera_true": {"f_mm": 25}}, "attitude": {"mode": "random"},
             "observer_velocity_km_s": [1, 2, 3], "velocity": {"orbit": {}}})",
         "$.velocity: give observer_velocity_km_s or velocity, not both"},
        {R"({"sensor": {"camera_true": {"f_mm": 25}}, "attitude": {"mode": "random"},
             "velocity": {"orbit": {}, "profile": [[0, 1, 2, 3]]}})",
         "$.velocity.profile: give profile or orbit (one)"},
        {R"({"sensor": {"camera_true": {"f_mm": 25}}, "attitude": {"mode": "random"},
             "utc_t0": "2026-13-01T00:00:00Z"})",
         "$.utc_t0:"},
        {R"({"sensor": {"camera_true": {"f_mm": 25}}, "attitude": {"mode": "random"},
             "utc_t0": "2026-12-01T00:00:00Z", "site": {"lat_deg": 10, "lon_deg": 0, "pressure_hpa": 50}})",
         "$.site.pressure_hpa: must be 0 (from height_m) or 100..1100"},
    };
    for (const Bad &b : bad) {
        std::string msg;
        try {
            (void)starcal_sim::parse_scenario(b.json, "bad.json");
        } catch (const starcal_sim::ScenarioError &e) {
            msg = e.what();
        }
        check(msg.find(b.expect) != std::string::npos, "scenario error '" + msg + "' should contain '" + b.expect + "'");
    }
    starcal_sim::Scenario lab = starcal_sim::preset_scenario("lab");
    lab.observer_velocity_km_s = Eigen::Vector3d(1, 2, 3);
    std::string msg;
    try {
        (void)starcal_sim::simulate(lab, "");
    } catch (const starcal_sim::ScenarioError &e) {
        msg = e.what();
    }
    check(msg.find("table mode") != std::string::npos, "lab with a velocity refused: " + msg);
}

}  // namespace

int main()
{
    test_refraction_values();
    test_ground_site();
    test_constant_velocity();
    test_orbit_velocity();
    test_velocity_profile();
    test_scenario_files();
    if (simtest::g_failures == 0) std::printf("PASS test_sim_apparent\n");
    return simtest::g_failures == 0 ? 0 : 1;
}
