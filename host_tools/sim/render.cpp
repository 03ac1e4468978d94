// Star-image rendering: pixel-integrated Gaussian PSF smeared along the track.
#include "sim/render.h"

#include <algorithm>
#include <cmath>

namespace starcal_sim {

size_t render_substeps(double track_len_px, double psf_sigma_px)
{
    const double n = std::ceil(track_len_px / (0.25 * psf_sigma_px));
    return static_cast<size_t>(std::clamp(n, 8.0, 4096.0));
}

// Phi(x) for the standard normal.
static double norm_cdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

cv::Mat render_frame(const ImageSpec &spec, uint32_t width, uint32_t height,
                     double exposure_s, const std::vector<RenderStar> &stars,
                     const std::vector<std::pair<int, int>> &hot_pixels, Rng &rng)
{
    const int w = static_cast<int>(width), h = static_cast<int>(height);
    cv::Mat e(h, w, CV_64FC1, cv::Scalar(spec.sky_e_px_s * exposure_s));
    const double s = spec.psf_sigma_px;
    const int rad = static_cast<int>(std::ceil(6.0 * s)) + 1;  // mass beyond 6 sigma < 2e-9
    std::vector<double> pu, pv;
    for (const RenderStar &st : stars) {
        if (st.track.empty()) continue;
        const double f = st.electrons / static_cast<double>(st.track.size());
        for (const Eigen::Vector2d &p : st.track) {
            const int u0 = static_cast<int>(std::lround(p.x())) - rad;
            const int v0 = static_cast<int>(std::lround(p.y())) - rad;
            const int n = 2 * rad + 1;
            pu.assign(static_cast<size_t>(n), 0.0);
            pv.assign(static_cast<size_t>(n), 0.0);
            for (int k = 0; k < n; ++k) {
                const double du = static_cast<double>(u0 + k) - p.x();
                const double dv = static_cast<double>(v0 + k) - p.y();
                pu[static_cast<size_t>(k)] = norm_cdf((du + 0.5) / s) - norm_cdf((du - 0.5) / s);
                pv[static_cast<size_t>(k)] = norm_cdf((dv + 0.5) / s) - norm_cdf((dv - 0.5) / s);
            }
            for (int j = 0; j < n; ++j) {
                const int v = v0 + j;
                if (v < 0 || v >= h) continue;
                double *row = e.ptr<double>(v);
                const double fv = f * pv[static_cast<size_t>(j)];
                for (int k = 0; k < n; ++k) {
                    const int u = u0 + k;
                    if (u < 0 || u >= w) continue;
                    row[u] += fv * pu[static_cast<size_t>(k)];
                }
            }
        }
    }
    cv::Mat dn(h, w, CV_64FC1, cv::Scalar(0.0));
    for (const auto &hp : hot_pixels) {
        if (hp.first >= 0 && hp.first < w && hp.second >= 0 && hp.second < h)
            dn.at<double>(hp.second, hp.first) += spec.hot_pixel_dn;
    }
    cv::Mat out(h, w, CV_16UC1);
    for (int v = 0; v < h; ++v) {
        const double *er = e.ptr<double>(v);
        const double *dr = dn.ptr<double>(v);
        uint16_t *o = out.ptr<uint16_t>(v);
        for (int u = 0; u < w; ++u) {
            double el = er[u];
            if (spec.noise) {
                el = static_cast<double>(rng.poisson(el)) + spec.read_noise_e * rng.normal();
            }
            const double val = spec.dark_offset_dn + el / spec.gain_e_dn + dr[u];
            o[u] = static_cast<uint16_t>(std::clamp(std::round(val), 0.0, 65535.0));
        }
    }
    return out;
}

}  // namespace starcal_sim
