// Simulator scenario: everything a simulated dataset depends on (docs/scenario.md).
//
// A scenario is read from JSON (parse_scenario) or built from a named preset
// (preset_scenario). All angles inside these structs are radians, times seconds, rates
// rad/s; the JSON file uses the labelled units documented in docs/scenario.md.
#pragma once

#include <array>
#include <stdexcept>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Geometry>

namespace starcal_sim {

// Bad scenario content; the message names the file and the JSON path of the problem.
struct ScenarioError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// Intrinsics in the order and units of CONVENTIONS §4.
struct CameraParams {
    double cx = 511.5, cy = 511.5, f_mm = 25.5, q1 = 0, q2 = 0, p1 = 0, p2 = 0;
};

struct SensorSpec {
    uint32_t width = 1024, height = 1024;
    double pu_mm = 0.00645, pv_mm = 0.00645;
    CameraParams camera_true, camera_initial;
    Eigen::Quaterniond q_sg_true{1, 0, 0, 0}, q_sg_initial{1, 0, 0, 0};
    double frame_rate_hz = 5.0;
    double exposure_s = 0.15;
    double row_time_s = 0.0;      // rolling shutter: row v at t + (v - (H-1)/2) row_time_s
    double mag_limit = 5.3;       // Hp detection limit (stars with Hp <= limit)
    double frame0_t_s = 100.0;    // t_s of frame 0 (mid-exposure of the centre row)
    uint32_t frames = 450;
};

struct GyroSpec {
    bool enabled = true;
    double rate_hz = 100.0;
    double bias_sigma_rad_s = 0.0;                 // 1 sigma per axis of the turn-on bias
    std::optional<Eigen::Vector3d> bias_fixed_rad_s;  // overrides the random draw
    double arw_rad_rts = 0.0;                      // angle random walk [rad/sqrt(s)]
    Eigen::Vector3d scale_factor{0, 0, 0};         // per-axis scale-factor error [-]
    Eigen::Matrix3d misalignment = Eigen::Matrix3d::Zero();  // off-diagonal axis errors [rad]
    bool increments = false;                       // write gyro_inc.csv instead of gyro.csv
    double time_offset_s = 0.0;  // sample stamped t_s is taken at camera time t_s + offset
    double margin_s = 1.0;       // stream covers [first frame - margin, last frame + margin]
    // Values written to sensor.json's gyro block (what the user states about the unit).
    double nominal_bias_deg_h = 0.0, nominal_arw_deg_rth = 0.0;
};

// One trajectory segment: constant rate, or a piecewise-linear rate profile.
struct Segment {
    double duration_s = 0.0;
    Eigen::Vector3d rate_g_rad_s{0, 0, 0};  // constant rate in G (profile empty)
    // Profile knots (time from segment start [s], rate in G [rad/s]); linear between
    // knots, held at the ends. Non-empty means a profile segment.
    std::vector<std::pair<double, Eigen::Vector3d>> profile;
};

enum class AttitudeMode { Trajectory, RandomUniform, Table };

struct TableSpec {
    // Collimated star direction in the table base frame B (eq. 4's (beta, gamma)).
    double beta_rad = 0.5, gamma_rad = 1.5533430342749532;  // gamma 89 deg
    Eigen::Quaterniond q_sr_true{1, 0, 0, 0};  // C_SR: sensor mounting on the table
    double theta_max_rad = 0.11;               // grid half-range for theta1 and theta2
    uint32_t grid = 11;                        // grid x grid table positions
    uint32_t repeats = 3;                      // frames per position
    double spot_hp = 2.0;                      // collimator spot brightness (as Hp)
};

struct ImageSpec {
    bool enabled = false;
    double psf_sigma_px = 1.0;
    double sky_e_px_s = 200.0;      // sky background [e-/px/s]
    double read_noise_e = 10.0;
    double gain_e_dn = 2.0;         // electrons per DN
    double dark_offset_dn = 100.0;
    uint32_t hot_pixels = 20;
    double hot_pixel_dn = 3000.0;   // added to a hot pixel
    bool noise = true;              // Poisson + read noise (false: expected values)
};

// Observer velocity over time (written to velocity.csv; CONVENTIONS §5).
struct VelocitySpec {
    // Knots (camera time t_s [s], ICRS velocity [km/s]); written as they are. Non-empty
    // means a profile; else the circular orbit below, sampled every step_s.
    std::vector<std::pair<double, Eigen::Vector3d>> profile;
    double speed_km_s = 7.6;           // orbital speed
    double period_s = 5550.0;          // orbital period
    double inclination_rad = 0.0;      // of the orbit plane to the ICRS equator
    double raan_rad = 0.0;             // ICRS right ascension of the ascending node
    double arg_lat0_rad = 0.0;         // argument of latitude at t_s = 0
    Eigen::Vector3d base_km_s{0, 0, 0};  // added (e.g. the Earth's barycentric velocity)
    double step_s = 1.0;               // row spacing of velocity.csv
};

// Ground site (sensor.json `site`, with `utc_t0`): refraction of every star direction.
struct SiteSpec {
    // Degrees as written to sensor.json, so the dataset's reader converts exactly as the
    // simulator did (lat_deg * pi / 180).
    double lat_deg = 0.0, lon_deg = 0.0, height_m = 0.0;
    double pressure_hpa = 1010.0;  // 0: estimated from height_m (starcal_catalog_refract)
    double temperature_c = 10.0;
};

struct Scenario {
    std::string name = "custom";
    uint64_t seed = 1;
    std::string hip2_path;          // empty: default Hipparcos-2 file (sim/stars.h)
    double catalog_epoch_jyear = 2027.0;
    double merge_radius_rad = 0.0;  // close pairs closer than this become one spot
    SensorSpec sensor;
    GyroSpec gyro;
    AttitudeMode mode = AttitudeMode::Trajectory;
    Eigen::Quaterniond q_si0{1, 0, 0, 0};  // C_SI at trajectory time 0 (= frame 0)
    double blend_s = 0.0;                  // smootherstep blend at constant-rate joints
    std::vector<Segment> segments;
    TableSpec table;
    double centroid_noise_px = 0.0;
    double false_stars_per_frame = 0.0;  // exact count when integral, else Poisson mean
    double p_missed = 0.0;
    double flux0_e_s = 1.333e7;          // centroid flux = flux0 * exposure * 10^(-0.4 Hp)
    // Flux noise of the centroid lists (off: the flux column is the expected value).
    // Photon noise: Poisson(F) + Poisson(B) - B + N(0, n_ap read^2) with
    // B = n_ap sky_e_px_s exposure (images block's sky and read noise), n_ap pixels.
    bool flux_photon_noise = false;
    double flux_aperture_px = 25.0;
    double flux_rel_sigma = 0.0;         // extra multiplicative scatter, flux *= 1 + s N(0,1)
    std::optional<Eigen::Vector3d> observer_velocity_km_s;  // constant velocity
    std::optional<VelocitySpec> velocity;                   // velocity.csv (overrides)
    std::optional<SiteSpec> site;        // ground data: refraction (needs utc_t0)
    std::string utc_t0;                  // UTC of t_s = 0, "YYYY-MM-DDTHH:MM:SS[.f]Z"
    ImageSpec images;
};

// Parses a scenario JSON text; `source` names the file in error messages.
Scenario parse_scenario(const std::string &json_text, const std::string &source);
Scenario load_scenario_file(const std::string &path);

// Named presets: paper, paper-mems, lab, lis. Throws ScenarioError for an unknown name.
Scenario preset_scenario(const std::string &name);
std::vector<std::string> preset_names();

// C_SI from boresight (RA, Dec) and roll: roll 0 has +X_S = e_alpha (east), +Y_S = e_delta
// (north), +Z_S = boresight; roll phi turns X_S towards Y_S by phi.
Eigen::Quaterniond boresight_attitude(double ra_rad, double dec_rad, double roll_rad);

// C = Rz(p3) Ry(p2) Rx(p1) (CONVENTIONS §2 Euler angles) as a quaternion.
Eigen::Quaterniond euler_zyx_quat(double p1_rad, double p2_rad, double p3_rad);

}  // namespace starcal_sim
