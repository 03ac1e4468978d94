// The simulation's truth directions, from the catalogue library (not the simulator):
// Hipparcos-2 stars to Hp 7 propagated to the epoch 2027.0, and a centroid's true
// direction (the star, or the flux-weighted mean of it and its companions within the
// merge radius: CONVENTIONS §5 / catalogue rule). Shared by the geometry and
// apparent-direction tests.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <tuple>

#include "catgen.h"

namespace simtest {

struct CatStar {
    Eigen::Vector3d u;
    double hp;
};

// Hipparcos-2 stars propagated to the epoch, by hip.
inline const std::map<uint32_t, CatStar> &catalogue()
{
    static std::map<uint32_t, CatStar> cat;
    if (cat.empty()) {
        for (const auto &s : starcal_catgen::read_hip2(starcal_catgen::find_hip2_dat())) {
            if (s.hp_mag > 7.0) continue;
            const auto u = starcal_catgen::propagate(s, 2027.0);
            cat[s.hip] = {Eigen::Vector3d(u[0], u[1], u[2]), s.hp_mag};
        }
    }
    return cat;
}

// The true direction of a centroid's star (flux-weighted with merged companions).
inline Eigen::Vector3d true_direction(uint32_t hip, double mag_limit, double merge_rad)
{
    // Memoised per (hip, limit, radius): the catalogue scan is the tests' hot loop.
    static std::map<std::tuple<uint32_t, double, double>, Eigen::Vector3d> memo;
    const auto key = std::make_tuple(hip, mag_limit, merge_rad);
    const auto m = memo.find(key);
    if (m != memo.end()) return m->second;
    const auto &cat = catalogue();
    const CatStar &s = cat.at(hip);
    Eigen::Vector3d sum = std::pow(10.0, -0.4 * s.hp) * s.u;
    for (const auto &kv : cat) {
        if (kv.first == hip || kv.second.hp > mag_limit) continue;
        if (std::acos(std::min(1.0, kv.second.u.dot(s.u))) < merge_rad)
            sum += std::pow(10.0, -0.4 * kv.second.hp) * kv.second.u;
    }
    return memo[key] = sum.normalized();
}

}  // namespace simtest
