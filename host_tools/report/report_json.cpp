#include "report/report_json.h"

#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace starcal_report {

using nlohmann::json;

static json camera_json(const CameraBlock &c)
{
    return json{{"cx", c.cx}, {"cy", c.cy}, {"x0_px", c.x0_px}, {"y0_px", c.y0_px},
                {"f_mm", c.f_mm}, {"q1", c.q1}, {"q2", c.q2}, {"p1", c.p1}, {"p2", c.p2}};
}

static CameraBlock camera_from(const json &j)
{
    CameraBlock c;
    c.cx = j.at("cx").get<double>();
    c.cy = j.at("cy").get<double>();
    c.x0_px = j.value("x0_px", 0.0);
    c.y0_px = j.value("y0_px", 0.0);
    c.f_mm = j.at("f_mm").get<double>();
    c.q1 = j.at("q1").get<double>();
    c.q2 = j.at("q2").get<double>();
    c.p1 = j.at("p1").get<double>();
    c.p2 = j.at("p2").get<double>();
    return c;
}

void write_report(const std::string &path, const CalibReport &r)
{
    json j;
    j["method"] = r.method;
    j["status"] = r.status;
    j["camera"] = camera_json(r.camera);
    j["sigma"] = {{"cx", r.sigma.cx}, {"cy", r.sigma.cy}, {"f_mm", r.sigma.f_mm},
                  {"q1", r.sigma.q1}, {"q2", r.sigma.q2}, {"p1", r.sigma.p1},
                  {"p2", r.sigma.p2}};
    j["mounting_q_sg"] = r.mounting_q_sg;
    j["mounting_sigma_rad"] = r.mounting_sigma_rad;
    j["mounting_mode"] = r.mounting_mode;
    j["residual_rms_px"] = r.residual_rms_px;
    j["stars_used"] = r.stars_used;
    j["frames_used"] = r.frames_used;
    j["iterations"] = r.iterations;
    j["accepted"] = r.accepted;
    j["flags"] = r.flags;
    if (r.has_gyro_consistency) {
        j["gyro_consistency"] = {{"residual_chi2_dof", r.residual_chi2_dof},
                                 {"increment_chi2_dof", r.increment_chi2_dof},
                                 {"noise_mismatch", r.gyro_noise_mismatch}};
    }
    j["reasons"] = r.reasons;
    j["correlation"] = {{"names", r.correlation_names}, {"matrix", r.correlation}};
    j["condition_number"] = r.condition_number;
    j["initial_camera"] = camera_json(r.initial_camera);
    j["initial_residual_rms_px"] = r.initial_residual_rms_px;
    j["mounting_euler_deg"] = r.mounting_euler_deg;
    j["sigma_scale"] = r.sigma_scale;
    std::ofstream out(path);
    if (!out) throw std::runtime_error("cannot write " + path);
    // nlohmann writes doubles with enough digits to round-trip (17 significant).
    out << j.dump(2) << "\n";
    if (!out) throw std::runtime_error("cannot write " + path);
}

CalibReport read_report(const std::string &path)
{
    std::ifstream in(path);
    if (!in) throw std::runtime_error(path + ": cannot open");
    json j;
    try {
        in >> j;
        CalibReport r;
        r.method = j.at("method").get<std::string>();
        r.status = j.at("status").get<std::string>();
        r.camera = camera_from(j.at("camera"));
        const json &s = j.at("sigma");
        r.sigma = {s.at("cx").get<double>(), s.at("cy").get<double>(),
                   s.at("f_mm").get<double>(), s.at("q1").get<double>(),
                   s.at("q2").get<double>(), s.at("p1").get<double>(),
                   s.at("p2").get<double>()};
        r.mounting_q_sg = j.at("mounting_q_sg").get<std::array<double, 4>>();
        r.mounting_sigma_rad = j.at("mounting_sigma_rad").get<std::array<double, 3>>();
        r.mounting_mode = j.value("mounting_mode", std::string("fixed"));
        r.residual_rms_px = j.at("residual_rms_px").get<std::array<double, 2>>();
        r.stars_used = j.at("stars_used").get<long>();
        r.frames_used = j.at("frames_used").get<long>();
        r.iterations = j.at("iterations").get<long>();
        r.accepted = j.at("accepted").get<bool>();
        r.flags = j.at("flags").get<std::vector<std::string>>();
        r.reasons = j.value("reasons", std::vector<std::string>{});
        if (j.contains("correlation")) {
            r.correlation_names = j["correlation"].value("names", std::vector<std::string>{});
            r.correlation =
                j["correlation"].value("matrix", std::vector<std::vector<double>>{});
        }
        r.condition_number = j.value("condition_number", 0.0);
        return r;
    } catch (const json::exception &e) {
        throw std::runtime_error(path + ": " + e.what());
    }
}

}  // namespace starcal_report
