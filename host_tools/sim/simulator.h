// starcal's dataset simulator: scenario -> dataset directory (CONVENTIONS §5).
//
//   starcal_sim::Scenario sc = starcal_sim::preset_scenario("paper");
//   starcal_sim::SimResult r = starcal_sim::simulate(sc, "out/paper");   // writes files
//   starcal_sim::SimResult m = starcal_sim::simulate(sc, "");            // in memory only
//
// Frames, centroids (with `hip`), gyro samples (rates or increments), table angles,
// truth attitudes and the truth block are returned in SimResult and, when out_dir is not
// empty, written there with sensor.json (initial camera/mounting), truth.json (true
// ones) and, with sc.images.enabled, 16-bit PNG frames under images/.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "sim/scenario.h"
#include "sim/stars.h"

namespace starcal_sim {

struct SimFrame {
    uint32_t id = 0;
    double t_s = 0.0;
    std::string image;           // relative path, empty without images
    Eigen::Quaterniond q_si;     // truth C_SI at t_s (centre row, mid-exposure)
    uint32_t n_stars = 0, n_false = 0;
};

struct SimCentroid {
    uint32_t frame = 0;
    double u_px = 0, v_px = 0, flux = 0;
    uint32_t hip = 0;            // 0: false spot (or, in lab data, the collimator spot)
};

struct SimGyro {
    double t_s = 0.0;
    Eigen::Vector3d w{0, 0, 0};  // rate [rad/s] or increment [rad] (see increments)
};

struct SimTable {
    uint32_t frame = 0;
    double theta1_rad = 0, theta2_rad = 0;
};

// velocity.csv row: ICRS observer velocity at camera time t_s.
struct SimVelocity {
    double t_s = 0.0;
    Eigen::Vector3d v_km_s{0, 0, 0};
};

struct SimResult {
    std::vector<SimFrame> frames;
    std::vector<SimCentroid> centroids;
    std::vector<SimGyro> gyro;        // empty without a gyro
    bool gyro_increments = false;
    std::vector<SimTable> table;      // lab data only
    std::vector<SimVelocity> velocity;  // velocity.csv rows (scenario `velocity` only)
    Eigen::Vector3d gyro_bias_rad_s{0, 0, 0};
    // Summary.
    size_t observations = 0;          // real-star centroids
    uint32_t stars_min = 0, stars_max = 0;
    double stars_mean = 0.0;
    double fov_coverage = 0.0;        // fraction of 32x32 detector cells with a real star
};

// Called after each frame with (frames done, frames total).
using ProgressFn = std::function<void(size_t, size_t)>;

// Observer velocity at camera time t_s from velocity.csv rows: linear between rows, the
// end rows' value outside them (CONVENTIONS §5). rows must not be empty.
Eigen::Vector3d velocity_at(const std::vector<SimVelocity> &rows, double t_s);

// Runs the scenario. out_dir empty: nothing is written (images need a directory).
// Throws ScenarioError for an inconsistent scenario, std::runtime_error on I/O failure.
SimResult simulate(const Scenario &sc, const std::string &out_dir,
                   const ProgressFn &progress = nullptr);

// The star field a scenario uses (loaded, propagated, merged; catalogue directions, the
// per-frame aberration and refraction are applied by simulate); cached per
// (path, epoch, limit, merge radius) within the process.
const std::vector<Star> &scenario_stars(const Scenario &sc, bool merged);

// Deterministic random streams: stream id -> independent 64-bit generator seeded from
// (seed, id) by SplitMix64. Normal deviates by Box-Muller, Poisson by Knuth (small mean)
// or PTRS (Hoermann 1993), so outputs do not depend on the C++ library.
class Rng {
public:
    Rng(uint64_t seed, uint64_t stream);
    uint64_t next();
    double uniform();         // (0, 1)
    double normal();          // N(0, 1)
    uint64_t poisson(double mean);

private:
    uint64_t s_[4];
    bool has_spare_ = false;
    double spare_ = 0.0;
};

}  // namespace starcal_sim
