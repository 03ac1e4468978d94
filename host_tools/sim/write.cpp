// Dataset writer for simulation results: builds a starcal_io::Dataset and writes it with
// the io writers, so simulated data is exactly what every reader expects.
#include "sim/write.h"

#include <nlohmann/json.hpp>

#include "io/dataset.h"
#include "io/fs_util.h"

namespace starcal_sim {

namespace {

constexpr double kPi = 3.14159265358979323846;

starcal_io::CameraJson camera_json(const CameraParams &c)
{
    starcal_io::CameraJson j;
    j.cx = c.cx;
    j.cy = c.cy;
    j.f_mm = c.f_mm;
    j.q1 = c.q1;
    j.q2 = c.q2;
    j.p1 = c.p1;
    j.p2 = c.p2;
    return j;
}

std::array<double, 4> quat_arr(Eigen::Quaterniond q)
{
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    return {{q.w(), q.x(), q.y(), q.z()}};
}

}  // namespace

void write_mkdir(const std::string &dir) { starcal_io::ensure_dir(dir); }

void write_result(const Scenario &sc, const SimResult &res, const std::string &dir)
{
    const SensorSpec &ss = sc.sensor;
    const bool has_gyro = !res.gyro.empty();
    starcal_io::Dataset ds;

    starcal_io::SensorJson &s = ds.sensor;
    s.width = static_cast<int>(ss.width);
    s.height = static_cast<int>(ss.height);
    s.pitch_mm = {{ss.pu_mm, ss.pv_mm}};
    s.camera = camera_json(ss.camera_initial);
    if (has_gyro) s.mounting_q_sg = quat_arr(ss.q_sg_initial);
    s.frame_rate_hz = ss.frame_rate_hz;
    s.exposure_s = ss.exposure_s;
    if (has_gyro) {
        starcal_io::GyroJson g;
        g.rate_hz = sc.gyro.rate_hz;
        g.bias_deg_h = sc.gyro.nominal_bias_deg_h;
        g.arw_deg_rth = sc.gyro.nominal_arw_deg_rth;
        g.time_offset_s = sc.gyro.time_offset_s;
        s.gyro = g;
    }
    s.row_time_s = ss.row_time_s;
    s.catalog_epoch_jyear = sc.catalog_epoch_jyear;
    s.centroid_sigma_px = sc.centroid_noise_px;
    if (sc.observer_velocity_km_s) {
        const Eigen::Vector3d &v = *sc.observer_velocity_km_s;
        s.observer_velocity_km_s = {{v.x(), v.y(), v.z()}};
    }
    if (!res.velocity.empty()) {
        // velocity.csv overrides it; sensor.json still gives the velocity at the data's
        // mid-time (CONVENTIONS §5) for readers that take one velocity.
        const Eigen::Vector3d v =
            velocity_at(res.velocity, 0.5 * (res.frames.front().t_s + res.frames.back().t_s));
        s.observer_velocity_km_s = {{v.x(), v.y(), v.z()}};
        std::vector<starcal_io::Velocity> rows;
        rows.reserve(res.velocity.size());
        for (const SimVelocity &r : res.velocity)
            rows.push_back({r.t_s, {{r.v_km_s.x(), r.v_km_s.y(), r.v_km_s.z()}}});
        ds.velocity = std::move(rows);
    }
    if (!sc.utc_t0.empty()) s.utc_t0 = sc.utc_t0;
    if (sc.site) {
        starcal_io::SiteJson g;
        g.lat_deg = sc.site->lat_deg;
        g.lon_deg = sc.site->lon_deg;
        g.height_m = sc.site->height_m;
        g.pressure_hpa = sc.site->pressure_hpa;
        g.temperature_c = sc.site->temperature_c;
        s.site = g;
    }

    ds.frames_have_image = sc.images.enabled;
    std::vector<starcal_io::TruthAttitude> att;
    for (const SimFrame &f : res.frames) {
        ds.frames.push_back({static_cast<int64_t>(f.id), f.t_s, f.image});
        att.push_back({static_cast<int64_t>(f.id), quat_arr(f.q_si)});
    }
    ds.truth_attitude = std::move(att);
    std::vector<starcal_io::Centroid> cs;
    cs.reserve(res.centroids.size());
    for (const SimCentroid &c : res.centroids) {
        cs.push_back({static_cast<int64_t>(c.frame), c.u_px, c.v_px, c.flux, c.hip});
    }
    ds.centroids = std::move(cs);
    if (has_gyro) {
        if (res.gyro_increments) {
            std::vector<starcal_io::GyroIncrement> g;
            for (const SimGyro &x : res.gyro) g.push_back({x.t_s, {{x.w.x(), x.w.y(), x.w.z()}}});
            ds.gyro_inc = std::move(g);
        } else {
            std::vector<starcal_io::GyroSample> g;
            for (const SimGyro &x : res.gyro) g.push_back({x.t_s, {{x.w.x(), x.w.y(), x.w.z()}}});
            ds.gyro = std::move(g);
        }
    }
    if (!res.table.empty()) {
        std::vector<starcal_io::TableRow> t;
        for (const SimTable &r : res.table)
            t.push_back({static_cast<int64_t>(r.frame), r.theta1_rad, r.theta2_rad});
        ds.table = std::move(t);
    }

    starcal_io::Truth truth;
    truth.camera = camera_json(ss.camera_true);
    truth.mounting_q_sg =
        quat_arr(sc.mode == AttitudeMode::Table ? sc.table.q_sr_true : ss.q_sg_true);
    truth.gyro_bias_rad_s = {{res.gyro_bias_rad_s.x(), res.gyro_bias_rad_s.y(),
                              res.gyro_bias_rad_s.z()}};
    nlohmann::ordered_json extra;
    nlohmann::ordered_json sim;
    sim["generator"] = "starcal simulate";
    sim["scenario"] = sc.name;
    sim["seed"] = sc.seed;
    sim["centroid_noise_px"] = sc.centroid_noise_px;
    sim["mag_limit_hp"] = ss.mag_limit;
    sim["catalog_epoch_jyear"] = sc.catalog_epoch_jyear;
    sim["merge_radius_arcsec"] = sc.merge_radius_rad * 180.0 / kPi * 3600.0;
    sim["false_stars_per_frame"] = sc.false_stars_per_frame;
    sim["p_missed"] = sc.p_missed;
    sim["frames"] = res.frames.size();
    sim["observations"] = res.observations;
    if (sc.flux_photon_noise || sc.flux_rel_sigma > 0.0) {
        nlohmann::ordered_json fn;
        fn["photon_noise"] = sc.flux_photon_noise;
        fn["aperture_px"] = sc.flux_aperture_px;
        fn["sky_e_px_s"] = sc.images.sky_e_px_s;
        fn["read_noise_e"] = sc.images.read_noise_e;
        fn["rel_sigma"] = sc.flux_rel_sigma;
        sim["flux_noise"] = fn;
    }
    if (sc.observer_velocity_km_s || !res.velocity.empty() || sc.site) {
        sim["apparent"] = "starcal_catalog_apparent: exact aberration with the velocity at "
                          "each frame's t_s, then Saemundsson refraction towards the zenith "
                          "at utc_t0 + t_s (dut1 = 0)";
    }
    sim["centroid_position"] = sc.images.enabled && sc.mode == AttitudeMode::Trajectory
                                   ? "mean of the smeared PSF over the exposure"
                                   : "instantaneous position at the frame's t_s";
    if (sc.mode == AttitudeMode::Table) {
        nlohmann::ordered_json t;
        t["model"] = "s_S = C_SR Ry(-theta2) Rx(-theta1) l_B, "
                     "l_B = (cos beta cos gamma, sin beta cos gamma, sin gamma)";
        t["beta_rad"] = sc.table.beta_rad;
        t["gamma_rad"] = sc.table.gamma_rad;
        const auto q = quat_arr(sc.table.q_sr_true);
        t["q_sr"] = {q[0], q[1], q[2], q[3]};
        extra["table"] = t;
        sim["attitude"] = "rotation table: mounting_q_sg is C_SR, truth_attitude.csv is C_SB "
                          "(B: table base frame)";
    }
    extra["sim"] = sim;
    truth.extra_json = extra.dump();
    ds.truth = truth;

    starcal_io::write_dataset(ds, dir);
}

}  // namespace starcal_sim
