// Star-image rendering for the simulator (internal to host_tools/sim).
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <opencv2/core.hpp>

#include "sim/scenario.h"
#include "sim/simulator.h"

namespace starcal_sim {

// A star's image-plane track during the exposure: equal-time sub-positions [px]; the
// star's electrons are split equally among them.
struct RenderStar {
    std::vector<Eigen::Vector2d> track;
    double electrons = 0.0;
};

// Number of equal-time sub-positions for a track of the given length [px]: spacing at
// most sigma/4, at least 8.
size_t render_substeps(double track_len_px, double psf_sigma_px);

// Renders one 16-bit frame (CV_16UC1): for each pixel, the expected electrons are
// sky*exposure plus every sub-position's pixel-integrated Gaussian,
//   E_ij = F/N sum_n [Phi((i+1/2-u_n)/s) - Phi((i-1/2-u_n)/s)] [same in v],
// then (spec.noise) Poisson photon noise and Gaussian read noise in electrons, then
// DN = dark_offset + e/gain (+ hot_pixel_dn on hot pixels), rounded, clipped to
// [0, 65535]. The exact mean position of the smeared PSF is the mean of the track.
cv::Mat render_frame(const ImageSpec &spec, uint32_t width, uint32_t height,
                     double exposure_s, const std::vector<RenderStar> &stars,
                     const std::vector<std::pair<int, int>> &hot_pixels, Rng &rng);

}  // namespace starcal_sim
