// The simulator's star field, from the catalogue engineer's starcal_catgen library so that
// simulated stars are read, propagated and merged exactly as the catalogue blob's.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace starcal_sim {

struct Star {
    uint32_t hip = 0;              // brightest member's hip for a merged pair
    double hp_mag = 0.0;           // Hp (merged: -2.5 log10(sum 10^(-0.4 m_i)))
    Eigen::Vector3d u_i{0, 0, 1};  // unit vector, ICRS, at the epoch
};

// Stars with Hp <= mag_limit from hip2.dat (empty path: starcal_catgen::find_hip2_dat()),
// propagated to epoch_jyear (CONVENTIONS §5). merge: close pairs closer than radius_rad
// become one flux-weighted star (starcal_catgen::apply_close_rule, CloseRule::merge);
// otherwise every star is kept. The parsed catalogue is cached per path.
// Throws std::runtime_error (starcal_catgen::ParseError) naming file and line.
std::vector<Star> sky_stars(const std::string &hip2_path, double epoch_jyear,
                            double mag_limit, double radius_rad, bool merge);

}  // namespace starcal_sim
