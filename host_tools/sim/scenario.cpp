// Scenario files (docs/scenario.md) and presets.
#include "sim/scenario.h"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "catgen.h"

namespace starcal_sim {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kArcsec = kDeg / 3600.0;
constexpr double kDegPerHourToRadS = kDeg / 3600.0;
constexpr double kDegPerRootHourToRadRootS = kDeg / 60.0;

using json = nlohmann::json;

// Strict reader over one JSON object: unknown keys, wrong types and out-of-range
// values throw ScenarioError naming the file and the JSON path.
class Obj {
public:
    Obj(const json &j, std::string src, std::string path)
        : j_(j), src_(std::move(src)), path_(std::move(path))
    {
        if (!j_.is_object()) fail("", "must be an object");
    }
    [[noreturn]] void fail(const std::string &key, const std::string &what) const
    {
        throw ScenarioError(src_ + ": " + path_ + (key.empty() ? "" : "." + key) + ": " + what);
    }
    bool has(const std::string &k) const
    {
        used_.insert(k);
        return j_.contains(k) && !j_.at(k).is_null();
    }
    double num(const std::string &k, double def, double lo = -INFINITY, double hi = INFINITY) const
    {
        if (!has(k)) return def;
        return num_req(k, lo, hi);
    }
    double num_req(const std::string &k, double lo = -INFINITY, double hi = INFINITY) const
    {
        if (!has(k)) fail(k, "missing");
        const json &v = j_.at(k);
        if (!v.is_number()) fail(k, "must be a number");
        const double x = v.get<double>();
        if (!std::isfinite(x) || x < lo || x > hi) {
            std::ostringstream os;
            os << "value " << x << " outside [" << lo << ", " << hi << "]";
            fail(k, os.str());
        }
        return x;
    }
    bool boolean(const std::string &k, bool def) const
    {
        if (!has(k)) return def;
        if (!j_.at(k).is_boolean()) fail(k, "must be true or false");
        return j_.at(k).get<bool>();
    }
    std::string str(const std::string &k, const std::string &def) const
    {
        if (!has(k)) return def;
        if (!j_.at(k).is_string()) fail(k, "must be a string");
        return j_.at(k).get<std::string>();
    }
    std::vector<double> vec(const std::string &k, size_t n) const
    {
        const json &v = j_.at(k);
        if (!v.is_array() || (n != 0 && v.size() != n))
            fail(k, "must be an array of " + std::to_string(n) + " numbers");
        std::vector<double> out;
        for (const auto &e : v) {
            if (!e.is_number() || !std::isfinite(e.get<double>())) fail(k, "must hold numbers");
            out.push_back(e.get<double>());
        }
        return out;
    }
    Obj sub(const std::string &k) const { return Obj(j_.at(k), src_, path_ + "." + k); }
    const json &raw(const std::string &k) const { return j_.at(k); }
    void done() const
    {
        for (auto it = j_.begin(); it != j_.end(); ++it) {
            if (used_.count(it.key()) == 0) fail(it.key(), "unknown key");
        }
    }
    const std::string &src() const { return src_; }
    const std::string &path() const { return path_; }

private:
    const json &j_;
    std::string src_, path_;
    mutable std::set<std::string> used_;
};

CameraParams parse_camera(const Obj &o, const SensorSpec &s)
{
    CameraParams c;
    const double xc = 0.5 * (s.width - 1.0), yc = 0.5 * (s.height - 1.0);
    if (o.has("x0_px") || o.has("y0_px")) {
        if (o.has("cx") || o.has("cy")) o.fail("cx", "give either cx/cy or x0_px/y0_px");
        c.cx = xc + o.num("x0_px", 0.0);
        c.cy = yc + o.num("y0_px", 0.0);
    } else {
        c.cx = o.num("cx", xc);
        c.cy = o.num("cy", yc);
    }
    c.f_mm = o.num_req("f_mm", 1e-3, 1e4);
    c.q1 = o.num("q1", 0.0);
    c.q2 = o.num("q2", 0.0);
    c.p1 = o.num("p1", 0.0);
    c.p2 = o.num("p2", 0.0);
    o.done();
    return c;
}

Eigen::Quaterniond parse_rotation(const Obj &o, const char *q_key)
{
    Eigen::Quaterniond q;
    if (o.has("euler_deg")) {
        const auto e = o.vec("euler_deg", 3);
        q = euler_zyx_quat(e[0] * kDeg, e[1] * kDeg, e[2] * kDeg);
    } else if (o.has(q_key)) {
        const auto v = o.vec(q_key, 4);
        q = Eigen::Quaterniond(v[0], v[1], v[2], v[3]);
        if (std::fabs(q.norm() - 1.0) > 1e-9) o.fail(q_key, "must be a unit quaternion");
    } else {
        o.fail("euler_deg", std::string("missing (or give ") + q_key + ")");
    }
    o.done();
    return q.normalized();
}

Eigen::Vector3d vec3(const std::vector<double> &v) { return Eigen::Vector3d(v[0], v[1], v[2]); }

// `velocity`: {"profile": [[t_s, vx, vy, vz], ...]} (km/s) or {"orbit": {...}}.
VelocitySpec parse_velocity(const Obj &o)
{
    VelocitySpec v;
    if (o.has("profile") == o.has("orbit")) o.fail("profile", "give profile or orbit (one)");
    if (o.has("profile")) {
        const json &p = o.raw("profile");
        if (!p.is_array() || p.empty()) o.fail("profile", "must be a non-empty array");
        for (const auto &row : p) {
            if (!row.is_array() || row.size() != 4)
                o.fail("profile", "rows are [t_s, vx, vy, vz] in s and km/s");
            double x[4];
            for (size_t c = 0; c < 4; ++c) {
                if (!row[c].is_number() || !std::isfinite(row[c].get<double>()))
                    o.fail("profile", "rows must hold finite numbers");
                x[c] = row[c].get<double>();
            }
            if (!v.profile.empty() && !(x[0] > v.profile.back().first))
                o.fail("profile", "times must increase strictly");
            const Eigen::Vector3d vel(x[1], x[2], x[3]);
            if (!(vel.norm() < 1000.0)) o.fail("profile", "|v| must be below 1000 km/s");
            v.profile.emplace_back(x[0], vel);
        }
    } else {
        const Obj b = o.sub("orbit");
        v.speed_km_s = b.num("speed_km_s", v.speed_km_s, 0.0, 100.0);
        v.period_s = b.num("period_s", v.period_s, 1.0, 1e9);
        v.inclination_rad = b.num("inclination_deg", 0.0, -180.0, 180.0) * kDeg;
        v.raan_rad = b.num("raan_deg", 0.0, -360.0, 360.0) * kDeg;
        v.arg_lat0_rad = b.num("arg_lat0_deg", 0.0, -360.0, 360.0) * kDeg;
        if (b.has("base_km_s")) v.base_km_s = vec3(b.vec("base_km_s", 3));
        if (!(v.base_km_s.norm() < 900.0)) b.fail("base_km_s", "|v| must be below 900 km/s");
        v.step_s = b.num("step_s", v.step_s, 1e-3, 1e6);
        b.done();
    }
    o.done();
    return v;
}

}  // namespace

Eigen::Quaterniond euler_zyx_quat(double p1, double p2, double p3)
{
    return (Eigen::Quaterniond(Eigen::AngleAxisd(p3, Eigen::Vector3d::UnitZ())) *
            Eigen::Quaterniond(Eigen::AngleAxisd(p2, Eigen::Vector3d::UnitY())) *
            Eigen::Quaterniond(Eigen::AngleAxisd(p1, Eigen::Vector3d::UnitX())))
        .normalized();
}

Eigen::Quaterniond boresight_attitude(double ra, double dec, double roll)
{
    const Eigen::Vector3d z(std::cos(dec) * std::cos(ra), std::cos(dec) * std::sin(ra),
                            std::sin(dec));
    const Eigen::Vector3d e_a(-std::sin(ra), std::cos(ra), 0.0);
    const Eigen::Vector3d e_d(-std::sin(dec) * std::cos(ra), -std::sin(dec) * std::sin(ra),
                              std::cos(dec));
    const Eigen::Vector3d x = std::cos(roll) * e_a + std::sin(roll) * e_d;
    const Eigen::Vector3d y = -std::sin(roll) * e_a + std::cos(roll) * e_d;
    Eigen::Matrix3d c_si;  // rows: the S axes in I
    c_si.row(0) = x.transpose();
    c_si.row(1) = y.transpose();
    c_si.row(2) = z.transpose();
    return Eigen::Quaterniond(c_si).normalized();
}

Scenario parse_scenario(const std::string &text, const std::string &source)
{
    json j;
    try {
        j = json::parse(text);
    } catch (const json::parse_error &e) {
        throw ScenarioError(source + ": not valid JSON (byte " + std::to_string(e.byte) +
                            "): " + e.what());
    }
    const Obj root(j, source, "$");
    Scenario sc;
    sc.name = root.str("name", "custom");
    if (root.has("seed")) {
        const json &s = root.raw("seed");
        if (!s.is_number_unsigned()) root.fail("seed", "must be a non-negative integer");
        sc.seed = s.get<uint64_t>();
    }
    double merge_rad = -1.0, merge_px = 2.0;
    if (root.has("catalog")) {
        const Obj c = root.sub("catalog");
        sc.hip2_path = c.str("hip2_path", "");
        sc.catalog_epoch_jyear = c.num("epoch_jyear", 2027.0, 1900.0, 2200.0);
        if (c.has("merge_radius_arcsec") && c.has("merge_radius_px"))
            c.fail("merge_radius_px", "give merge_radius_arcsec or merge_radius_px, not both");
        if (c.has("merge_radius_arcsec"))
            merge_rad = c.num_req("merge_radius_arcsec", 0.0, 3600.0) * kArcsec;
        merge_px = c.num("merge_radius_px", merge_px, 0.0, 1000.0);
        c.done();
    }
    {
        if (!root.has("sensor")) root.fail("sensor", "missing");
        const Obj s = root.sub("sensor");
        SensorSpec &ss = sc.sensor;
        ss.width = static_cast<uint32_t>(s.num("width", 1024, 1, 65535));
        ss.height = static_cast<uint32_t>(s.num("height", 1024, 1, 65535));
        if (s.has("pitch_mm")) {
            const auto p = s.vec("pitch_mm", 2);
            if (!(p[0] > 0 && p[1] > 0 && p[0] <= 1 && p[1] <= 1))
                s.fail("pitch_mm", "must be in (0, 1] mm");
            ss.pu_mm = p[0];
            ss.pv_mm = p[1];
        }
        if (!s.has("camera_true")) s.fail("camera_true", "missing");
        ss.camera_true = parse_camera(s.sub("camera_true"), ss);
        ss.camera_initial =
            s.has("camera_initial") ? parse_camera(s.sub("camera_initial"), ss) : ss.camera_true;
        if (s.has("mounting_true")) ss.q_sg_true = parse_rotation(s.sub("mounting_true"), "q_sg");
        ss.q_sg_initial = s.has("mounting_initial")
                              ? parse_rotation(s.sub("mounting_initial"), "q_sg")
                              : ss.q_sg_true;
        ss.frame_rate_hz = s.num("frame_rate_hz", 5.0, 1e-6, 1e4);
        ss.exposure_s = s.num("exposure_s", 0.15, 0.0, 100.0);
        ss.row_time_s = s.num("row_time_s", 0.0, 0.0, 1.0);
        ss.mag_limit = s.num("mag_limit_hp", 5.3, -2.0, 12.0);
        ss.frame0_t_s = s.num("frame0_t_s", 100.0, -1e9, 1e9);
        ss.frames = static_cast<uint32_t>(s.num("frames", 450, 1, 1e7));
        s.done();
    }
    // Merge radius in pixels converts at the true camera's plate scale.
    sc.merge_radius_rad = merge_rad >= 0.0 ? merge_rad
                                           : merge_px * 0.5 * (sc.sensor.pu_mm + sc.sensor.pv_mm) /
                                                 sc.sensor.camera_true.f_mm;
    if (root.has("gyro")) {
        const Obj g = root.sub("gyro");
        GyroSpec &gs = sc.gyro;
        gs.enabled = true;
        gs.rate_hz = g.num("rate_hz", 100.0, 1e-3, 1e6);
        gs.nominal_bias_deg_h = g.num("bias_deg_h", 0.0, 0.0, 1e6);
        gs.bias_sigma_rad_s = gs.nominal_bias_deg_h * kDegPerHourToRadS;
        if (g.has("bias_rad_s")) gs.bias_fixed_rad_s = vec3(g.vec("bias_rad_s", 3));
        gs.nominal_arw_deg_rth = g.num("arw_deg_rth", 0.0, 0.0, 1e6);
        gs.arw_rad_rts = gs.nominal_arw_deg_rth * kDegPerRootHourToRadRootS;
        if (g.has("scale_factor_ppm")) gs.scale_factor = vec3(g.vec("scale_factor_ppm", 3)) * 1e-6;
        if (g.has("misalignment_rad")) {
            const auto m = g.vec("misalignment_rad", 6);
            // (xy, xz, yx, yz, zx, zy): off-diagonal entries of the axis matrix.
            gs.misalignment << 0, m[0], m[1], m[2], 0, m[3], m[4], m[5], 0;
        }
        const std::string out = g.str("output", "rate");
        if (out != "rate" && out != "increment") g.fail("output", "must be \"rate\" or \"increment\"");
        gs.increments = out == "increment";
        gs.time_offset_s = g.num("time_offset_s", 0.0, -10.0, 10.0);
        gs.margin_s = g.num("margin_s", 1.0, 0.0, 1e4);
        g.done();
    } else {
        sc.gyro.enabled = false;
    }
    {
        if (!root.has("attitude")) root.fail("attitude", "missing");
        const Obj a = root.sub("attitude");
        const std::string mode = a.str("mode", "trajectory");
        if (mode == "trajectory") {
            sc.mode = AttitudeMode::Trajectory;
            if (!a.has("initial")) a.fail("initial", "missing");
            const Obj in = a.sub("initial");
            if (in.has("q_si")) {
                const auto v = in.vec("q_si", 4);
                sc.q_si0 = Eigen::Quaterniond(v[0], v[1], v[2], v[3]);
                if (std::fabs(sc.q_si0.norm() - 1.0) > 1e-9) in.fail("q_si", "must be a unit quaternion");
            } else {
                sc.q_si0 = boresight_attitude(in.num_req("ra_deg", -360, 360) * kDeg,
                                              in.num_req("dec_deg", -90, 90) * kDeg,
                                              in.num("roll_deg", 0.0, -360, 360) * kDeg);
            }
            in.done();
            sc.blend_s = a.num("blend_s", 0.0, 0.0, 1e4);
            if (!a.has("segments") || !a.raw("segments").is_array() || a.raw("segments").empty())
                a.fail("segments", "must be a non-empty array");
            const json &segs = a.raw("segments");
            for (size_t i = 0; i < segs.size(); ++i) {
                const Obj so(segs[i], source, a.path() + ".segments[" + std::to_string(i) + "]");
                Segment seg;
                seg.duration_s = so.num_req("duration_s", 1e-9, 1e7);
                if (so.has("rate_deg_s")) {
                    seg.rate_g_rad_s = vec3(so.vec("rate_deg_s", 3)) * kDeg;
                } else if (so.has("profile")) {
                    const json &p = so.raw("profile");
                    if (!p.is_array() || p.empty()) so.fail("profile", "must be a non-empty array");
                    for (const auto &row : p) {
                        if (!row.is_array() || row.size() != 4)
                            so.fail("profile", "rows are [t_s, wx, wy, wz] in deg/s");
                        double v[4];
                        for (size_t c = 0; c < 4; ++c) {
                            if (!row[c].is_number()) so.fail("profile", "rows must hold numbers");
                            v[c] = row[c].get<double>();
                        }
                        seg.profile.emplace_back(v[0], Eigen::Vector3d(v[1], v[2], v[3]) * kDeg);
                    }
                } else {
                    so.fail("rate_deg_s", "missing (or give profile)");
                }
                so.done();
                sc.segments.push_back(seg);
            }
        } else if (mode == "random") {
            sc.mode = AttitudeMode::RandomUniform;
        } else if (mode == "table") {
            sc.mode = AttitudeMode::Table;
            TableSpec &t = sc.table;
            t.beta_rad = a.num("beta_deg", t.beta_rad / kDeg, -360, 360) * kDeg;
            t.gamma_rad = a.num("gamma_deg", t.gamma_rad / kDeg, -90, 90) * kDeg;
            if (a.has("mounting")) t.q_sr_true = parse_rotation(a.sub("mounting"), "q_sr");
            t.theta_max_rad = a.num("theta_max_deg", t.theta_max_rad / kDeg, 0, 80) * kDeg;
            t.grid = static_cast<uint32_t>(a.num("grid", t.grid, 1, 1000));
            t.repeats = static_cast<uint32_t>(a.num("repeats", t.repeats, 1, 1000));
            t.spot_hp = a.num("spot_hp", t.spot_hp, -5, 15);
        } else {
            a.fail("mode", "must be \"trajectory\", \"random\" or \"table\"");
        }
        a.done();
    }
    if (root.has("centroids")) {
        const Obj c = root.sub("centroids");
        sc.centroid_noise_px = c.num("noise_px", 0.0, 0.0, 100.0);
        sc.false_stars_per_frame = c.num("false_per_frame", 0.0, 0.0, 1000.0);
        sc.p_missed = c.num("p_missed", 0.0, 0.0, 1.0);
        sc.flux0_e_s = c.num("flux0_e_s", sc.flux0_e_s, 0.0, 1e15);
        sc.flux_photon_noise = c.boolean("flux_photon_noise", false);
        sc.flux_aperture_px = c.num("flux_aperture_px", sc.flux_aperture_px, 1.0, 1e6);
        sc.flux_rel_sigma = c.num("flux_rel_sigma", 0.0, 0.0, 1.0);
        c.done();
    }
    if (root.has("observer_velocity_km_s")) sc.observer_velocity_km_s = vec3(root.vec("observer_velocity_km_s", 3));
    if (root.has("velocity")) {
        if (sc.observer_velocity_km_s)
            root.fail("velocity", "give observer_velocity_km_s or velocity, not both");
        sc.velocity = parse_velocity(root.sub("velocity"));
    }
    if (root.has("utc_t0")) {
        sc.utc_t0 = root.str("utc_t0", "");
        try {
            (void)starcal_catgen::utc_iso8601_to_jd(sc.utc_t0);
        } catch (const std::exception &e) {
            root.fail("utc_t0", e.what());
        }
    }
    if (root.has("site")) {
        if (sc.utc_t0.empty()) root.fail("site", "requires utc_t0 (the UTC of t_s = 0)");
        const Obj g = root.sub("site");
        SiteSpec site;
        site.lat_deg = g.num_req("lat_deg", -90.0, 90.0);
        site.lon_deg = g.num_req("lon_deg", -360.0, 360.0);
        site.height_m = g.num("height_m", 0.0, -500.0, 9000.0);
        site.pressure_hpa = g.num("pressure_hpa", site.pressure_hpa, 0.0, 1100.0);
        if (site.pressure_hpa != 0.0 && site.pressure_hpa < 100.0)
            g.fail("pressure_hpa", "must be 0 (from height_m) or 100..1100");
        site.temperature_c = g.num("temperature_c", site.temperature_c, -80.0, 60.0);
        g.done();
        sc.site = site;
    }
    if (root.has("images")) {
        const Obj im = root.sub("images");
        ImageSpec &is = sc.images;
        is.enabled = im.boolean("enabled", true);
        is.psf_sigma_px = im.num("psf_sigma_px", is.psf_sigma_px, 0.3, 50.0);
        is.sky_e_px_s = im.num("sky_e_px_s", is.sky_e_px_s, 0.0, 1e9);
        is.read_noise_e = im.num("read_noise_e", is.read_noise_e, 0.0, 1e6);
        is.gain_e_dn = im.num("gain_e_dn", is.gain_e_dn, 1e-6, 1e6);
        is.dark_offset_dn = im.num("dark_offset_dn", is.dark_offset_dn, 0.0, 65535.0);
        is.hot_pixels = static_cast<uint32_t>(im.num("hot_pixels", is.hot_pixels, 0, 1e6));
        is.hot_pixel_dn = im.num("hot_pixel_dn", is.hot_pixel_dn, 0.0, 65535.0);
        is.noise = im.boolean("noise", true);
        im.done();
    }
    root.done();
    return sc;
}

Scenario load_scenario_file(const std::string &path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) throw ScenarioError(path + ": cannot open");
    std::ostringstream ss;
    ss << in.rdbuf();
    return parse_scenario(ss.str(), path);
}

std::vector<std::string> preset_names() { return {"paper", "paper-mems", "lab", "lis"}; }

namespace {

// Table 1 of the paper (true and initial camera), 1024 x 1024, 6.45 um pixels.
void table1_sensor(SensorSpec &s)
{
    s.width = s.height = 1024;
    s.pu_mm = s.pv_mm = 0.00645;
    s.camera_true = {511.5 + 5.0, 511.5 - 5.0, 25.6, 2e-4, -4e-7, 2e-4, 2e-4};
    s.camera_initial = {511.5, 511.5, 25.5, 0, 0, 0, 0};
    s.frame_rate_hz = 5.0;
    s.exposure_s = 0.15;
    s.frame0_t_s = 100.0;
}

}  // namespace

Scenario preset_scenario(const std::string &name)
{
    Scenario sc;
    sc.name = name;
    sc.seed = 1;
    sc.flux0_e_s = 1.333e7;  // e-/s at Hp 0, the median of the sample datasets
    // Close pairs within 2 px at the Table-1 plate scale (6.45 um / 25.6 mm) are one spot,
    // the catalogue's default rule (catalog_gen --close-px 2), so identification and
    // scoring agree.
    sc.merge_radius_rad = 2.0 * 0.00645 / 25.6;
    if (name == "paper" || name == "paper-mems") {
        table1_sensor(sc.sensor);
        sc.sensor.q_sg_true = euler_zyx_quat(-3 * kDeg, -29 * kDeg, -170 * kDeg);
        sc.sensor.q_sg_initial = euler_zyx_quat(0, -30 * kDeg, -160 * kDeg);
        sc.sensor.mag_limit = 5.3;
        sc.sensor.frames = 450;
        sc.gyro.enabled = true;
        sc.gyro.rate_hz = 100.0;
        sc.gyro.nominal_bias_deg_h = name == "paper" ? 0.01 : 10.0;
        sc.gyro.nominal_arw_deg_rth = name == "paper" ? 0.003 : 0.2;
        sc.gyro.bias_sigma_rad_s = sc.gyro.nominal_bias_deg_h * kDegPerHourToRadS;
        sc.gyro.arw_rad_rts = sc.gyro.nominal_arw_deg_rth * kDegPerRootHourToRadRootS;
        sc.mode = AttitudeMode::Trajectory;
        sc.q_si0 = boresight_attitude(0.0, 60 * kDeg, 0.0);
        sc.blend_s = 2.0;
        for (int ax = 0; ax < 3; ++ax) {
            Segment s;
            s.duration_s = 30.0;
            s.rate_g_rad_s = Eigen::Vector3d::Unit(ax) * kDeg;
            sc.segments.push_back(s);
        }
        sc.centroid_noise_px = 0.1;
        return sc;
    }
    if (name == "lis") {
        table1_sensor(sc.sensor);
        sc.seed = 77;
        sc.sensor.mag_limit = 6.0;
        sc.sensor.frames = 200;
        sc.gyro.enabled = false;
        sc.mode = AttitudeMode::RandomUniform;
        sc.centroid_noise_px = 0.3;
        sc.false_stars_per_frame = 3;
        sc.p_missed = 0.2;
        return sc;
    }
    if (name == "lab") {
        table1_sensor(sc.sensor);
        sc.sensor.camera_initial = {511.5, 511.5, 25.5, 0, 0, 0, 0};
        sc.sensor.frame_rate_hz = 1.0;
        sc.sensor.frame0_t_s = 0.0;
        sc.gyro.enabled = false;
        sc.mode = AttitudeMode::Table;
        sc.table.q_sr_true = euler_zyx_quat(0.2 * kDeg, -0.3 * kDeg, 0.5 * kDeg);
        sc.table.beta_rad = 30 * kDeg;
        sc.table.gamma_rad = 89.5 * kDeg;
        sc.table.theta_max_rad = 7.5 * kDeg;
        sc.table.grid = 15;
        sc.table.repeats = 3;
        sc.centroid_noise_px = 0.05;
        return sc;
    }
    std::string all;
    for (const auto &n : preset_names()) all += (all.empty() ? "" : ", ") + n;
    throw ScenarioError("unknown preset '" + name + "' (presets: " + all + ")");
}

}  // namespace starcal_sim
