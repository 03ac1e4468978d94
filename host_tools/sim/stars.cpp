// Star field for the simulator, through starcal_catgen.
#include "sim/stars.h"

#include <map>

#include "catgen.h"

namespace starcal_sim {

std::vector<Star> sky_stars(const std::string &hip2_path, double epoch_jyear,
                            double mag_limit, double radius_rad, bool merge)
{
    static std::map<std::string, std::vector<starcal_catgen::Hip2Star>> cache;
    const std::string path = hip2_path.empty() ? starcal_catgen::find_hip2_dat() : hip2_path;
    auto it = cache.find(path);
    if (it == cache.end()) it = cache.emplace(path, starcal_catgen::read_hip2(path)).first;
    const auto entries = starcal_catgen::build_star_list(
        it->second, epoch_jyear, mag_limit, merge ? radius_rad : 0.0,
        merge ? starcal_catgen::CloseRule::merge : starcal_catgen::CloseRule::keep);
    std::vector<Star> out;
    out.reserve(entries.size());
    for (const auto &e : entries) {
        Star s;
        s.hip = e.hip;
        s.hp_mag = e.mag;
        s.u_i = Eigen::Vector3d(e.u[0], e.u[1], e.u[2]);
        out.push_back(s);
    }
    return out;
}

}  // namespace starcal_sim
