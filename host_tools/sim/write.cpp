// Dataset writer for simulation results.
#include "sim/write.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace starcal_sim {

namespace {

constexpr double kPi = 3.14159265358979323846;

std::string g17(double x)
{
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", x);
    return b;
}

class Out {
public:
    explicit Out(const std::string &path) : path_(path), f_(std::fopen(path.c_str(), "wb"))
    {
        if (f_ == nullptr) throw std::runtime_error(path + ": cannot write");
    }
    ~Out()
    {
        if (f_ != nullptr) std::fclose(f_);
    }
    Out(const Out &) = delete;
    Out &operator=(const Out &) = delete;
    void put(const std::string &s)
    {
        if (std::fwrite(s.data(), 1, s.size(), f_) != s.size())
            throw std::runtime_error(path_ + ": write failed");
    }
    void close()
    {
        const int rc = std::fclose(f_);
        f_ = nullptr;
        if (rc != 0) throw std::runtime_error(path_ + ": write failed");
    }

private:
    std::string path_;
    FILE *f_;
};

nlohmann::ordered_json camera_json(const CameraParams &c)
{
    nlohmann::ordered_json j;
    j["cx"] = c.cx;
    j["cy"] = c.cy;
    j["f_mm"] = c.f_mm;
    j["q1"] = c.q1;
    j["q2"] = c.q2;
    j["p1"] = c.p1;
    j["p2"] = c.p2;
    return j;
}

nlohmann::ordered_json quat_json(Eigen::Quaterniond q)
{
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    return nlohmann::ordered_json::array({q.w(), q.x(), q.y(), q.z()});
}

std::string quat_csv(Eigen::Quaterniond q)
{
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    return g17(q.w()) + "," + g17(q.x()) + "," + g17(q.y()) + "," + g17(q.z());
}

void write_json(const std::string &path, const nlohmann::ordered_json &j)
{
    Out o(path);
    o.put(j.dump(2) + "\n");
    o.close();
}

// Time in seconds: at least 6 decimals (CONVENTIONS §1), more when needed to read back
// to the same double.
std::string time_s(double t)
{
    char b[64];
    for (int p = 6; p <= 17; ++p) {
        std::snprintf(b, sizeof b, "%.*f", p, t);
        if (std::strtod(b, nullptr) == t) break;
    }
    return b;
}

}  // namespace

void write_mkdir(const std::string &dir)
{
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw std::runtime_error(dir + ": cannot create directory: " + ec.message());
}

void write_result(const Scenario &sc, const SimResult &res, const std::string &dir)
{
    write_mkdir(dir);
    const SensorSpec &ss = sc.sensor;
    const bool has_gyro = !res.gyro.empty();

    nlohmann::ordered_json sensor;
    sensor["width"] = ss.width;
    sensor["height"] = ss.height;
    sensor["pitch_mm"] = {ss.pu_mm, ss.pv_mm};
    sensor["camera"] = camera_json(ss.camera_initial);
    sensor["mounting_q_sg"] = has_gyro ? quat_json(ss.q_sg_initial) : nlohmann::ordered_json();
    sensor["frame_rate_hz"] = ss.frame_rate_hz;
    sensor["exposure_s"] = ss.exposure_s;
    if (has_gyro) {
        nlohmann::ordered_json g;
        g["rate_hz"] = sc.gyro.rate_hz;
        g["bias_deg_h"] = sc.gyro.nominal_bias_deg_h;
        g["arw_deg_rth"] = sc.gyro.nominal_arw_deg_rth;
        if (sc.gyro.time_offset_s != 0.0) g["time_offset_s"] = sc.gyro.time_offset_s;
        sensor["gyro"] = g;
    } else {
        sensor["gyro"] = nullptr;
    }
    sensor["catalog_epoch_jyear"] = sc.catalog_epoch_jyear;
    sensor["centroid_sigma_px"] = sc.centroid_noise_px;
    if (ss.row_time_s != 0.0) sensor["row_time_s"] = ss.row_time_s;
    if (sc.observer_velocity_km_s) {
        const Eigen::Vector3d &v = *sc.observer_velocity_km_s;
        sensor["observer_velocity_km_s"] = {v.x(), v.y(), v.z()};
    }
    write_json(dir + "/sensor.json", sensor);

    {
        Out o(dir + "/frames.csv");
        const bool img = sc.images.enabled;
        o.put(img ? "frame,t_s,image\n" : "frame,t_s\n");
        for (const SimFrame &f : res.frames) {
            o.put(std::to_string(f.id) + "," + time_s(f.t_s) + (img ? "," + f.image : "") + "\n");
        }
        o.close();
    }
    {
        Out o(dir + "/centroids.csv");
        o.put("frame,u_px,v_px,flux,hip\n");
        for (const SimCentroid &c : res.centroids) {
            o.put(std::to_string(c.frame) + "," + g17(c.u_px) + "," + g17(c.v_px) + "," +
                  g17(c.flux) + "," + std::to_string(c.hip) + "\n");
        }
        o.close();
    }
    if (has_gyro) {
        Out o(dir + (res.gyro_increments ? "/gyro_inc.csv" : "/gyro.csv"));
        o.put(res.gyro_increments ? "t_s,dx_rad,dy_rad,dz_rad\n" : "t_s,wx_rad_s,wy_rad_s,wz_rad_s\n");
        for (const SimGyro &g : res.gyro) {
            o.put(time_s(g.t_s) + "," + g17(g.w.x()) + "," + g17(g.w.y()) + "," + g17(g.w.z()) + "\n");
        }
        o.close();
    }
    if (!res.table.empty()) {
        Out o(dir + "/table.csv");
        o.put("frame,theta1_rad,theta2_rad\n");
        for (const SimTable &t : res.table) {
            o.put(std::to_string(t.frame) + "," + g17(t.theta1_rad) + "," + g17(t.theta2_rad) +
                  "\n");
        }
        o.close();
    }
    {
        Out o(dir + "/truth_attitude.csv");
        o.put("frame,qw,qx,qy,qz,n_stars,n_false\n");
        for (const SimFrame &f : res.frames) {
            o.put(std::to_string(f.id) + "," + quat_csv(f.q_si) + "," +
                  std::to_string(f.n_stars) + "," + std::to_string(f.n_false) + "\n");
        }
        o.close();
    }

    nlohmann::ordered_json truth;
    truth["camera"] = camera_json(ss.camera_true);
    truth["mounting_q_sg"] = quat_json(sc.mode == AttitudeMode::Table ? sc.table.q_sr_true
                                                                      : ss.q_sg_true);
    truth["gyro_bias_rad_s"] = {res.gyro_bias_rad_s.x(), res.gyro_bias_rad_s.y(),
                                res.gyro_bias_rad_s.z()};
    nlohmann::ordered_json sim;
    sim["generator"] = "starcal simulate";
    sim["scenario"] = sc.name;
    sim["seed"] = sc.seed;
    sim["centroid_noise_px"] = sc.centroid_noise_px;
    sim["mag_limit_hp"] = ss.mag_limit;
    sim["merge_radius_arcsec"] = sc.merge_radius_rad * 180.0 / kPi * 3600.0;
    sim["false_stars_per_frame"] = sc.false_stars_per_frame;
    sim["p_missed"] = sc.p_missed;
    sim["frames"] = res.frames.size();
    sim["observations"] = res.observations;
    sim["centroid_position"] = sc.images.enabled
                                   ? "mean of the smeared PSF over the exposure"
                                   : "instantaneous position at the frame's t_s";
    if (sc.mode == AttitudeMode::Table) {
        nlohmann::ordered_json t;
        t["model"] = "s_S = C_SR Ry(-theta2) Rx(-theta1) l_B, l_B = (cos b cos g, sin b cos g, sin g)";
        t["beta_rad"] = sc.table.beta_rad;
        t["gamma_rad"] = sc.table.gamma_rad;
        t["q_sr"] = quat_json(sc.table.q_sr_true);
        truth["table"] = t;
        sim["attitude"] = "rotation table; truth_attitude.csv holds C_SB (B: table base frame)";
    }
    truth["sim"] = sim;
    write_json(dir + "/truth.json", truth);
}

}  // namespace starcal_sim
