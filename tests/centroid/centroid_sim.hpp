// Host-side helpers shared by the centroid statistics test and the centroid benchmarks:
// a star-field renderer (pixel-integrated Gaussian PSF, Poisson shot noise, Gaussian read
// noise, gain 1 e-/ADU), the Cramér–Rao bound of the centroid for that model, the issue's
// SNR definition, matching of detections to truth, and the OpenCV reference centroider
// (threshold + connectedComponentsWithStats + intensity moments).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

extern "C" {
#include "starcal_centroid.h"
}

namespace csim {

struct Star {
    double u, v;      // truth [px], CONVENTIONS §3
    double flux_e;    // total electrons
    double sigma_px;  // PSF sigma
};

struct Noise {
    double sky_e = 20.0;    // B: sky per pixel [e-]
    double read_e = 5.0;    // R: read noise [e-]
    double bias_adu = 100;  // offset so that noise never clips at 0
};

// Issue's SNR: F / sqrt(F + 4 pi sigma^2 (B + R^2)); F for a given SNR (positive root).
inline double snr_of(double f, double sigma, const Noise &n)
{
    return f / std::sqrt(f + 4.0 * M_PI * sigma * sigma * (n.sky_e + n.read_e * n.read_e));
}
inline double flux_for_snr(double snr, double sigma, const Noise &n)
{
    const double a = snr * snr;
    const double c = 4.0 * M_PI * sigma * sigma * (n.sky_e + n.read_e * n.read_e);
    return 0.5 * (a + std::sqrt(a * a + 4.0 * a * c));
}

// Fraction of a unit Gaussian (centre c, width s) falling in pixel i (erf difference).
inline double pix_frac(int i, double c, double s)
{
    const double k = 1.0 / (std::sqrt(2.0) * s);
    return 0.5 * (std::erf((i + 0.5 - c) * k) - std::erf((i - 0.5 - c) * k));
}

// Expected electrons per pixel (sky + stars), row-major w x h.
inline std::vector<double> expected_e(int w, int h, const std::vector<Star> &stars,
                                      const Noise &n)
{
    std::vector<double> mu(static_cast<size_t>(w) * h, n.sky_e);
    for (const Star &s : stars) {
        const int r = static_cast<int>(std::ceil(7.0 * s.sigma_px)) + 1;
        const int cx = static_cast<int>(std::floor(s.u + 0.5));
        const int cy = static_cast<int>(std::floor(s.v + 0.5));
        for (int y = std::max(0, cy - r); y <= std::min(h - 1, cy + r); ++y) {
            const double ey = pix_frac(y, s.v, s.sigma_px);
            for (int x = std::max(0, cx - r); x <= std::min(w - 1, cx + r); ++x) {
                mu[static_cast<size_t>(y) * w + x] += s.flux_e * pix_frac(x, s.u, s.sigma_px) * ey;
            }
        }
    }
    return mu;
}

// Noisy 16-bit frame: Poisson(mu) + N(0, R), gain 1, plus bias, rounded and clipped.
inline std::vector<uint16_t> render(int w, int h, const std::vector<Star> &stars,
                                    const Noise &n, std::mt19937_64 &gen)
{
    const std::vector<double> mu = expected_e(w, h, stars, n);
    std::vector<uint16_t> img(mu.size());
    std::normal_distribution<double> rn(0.0, n.read_e);
    for (size_t i = 0; i < mu.size(); ++i) {
        std::poisson_distribution<long> pd(mu[i]);
        double v = static_cast<double>(pd(gen)) + rn(gen) + n.bias_adu;
        v = std::floor(v + 0.5);
        img[i] = static_cast<uint16_t>(std::clamp(v, 0.0, 65535.0));
    }
    return img;
}

// Cramér–Rao bound (per axis, [px]) of the centre of one star, jointly with its flux,
// width and the local background (5 parameters), for pixel variances mu + R^2 (Poisson +
// read noise, the Gaussian approximation of the Fisher information):
//   I_ab = sum_i (d mu_i/d a)(d mu_i/d b) / (mu_i + R^2),   CRB = sqrt(diag(I^-1)).
inline void crb(const Star &s, const Noise &n, double *crb_u, double *crb_v)
{
    const int r = static_cast<int>(std::ceil(6.0 * s.sigma_px)) + 2;
    const int cx = static_cast<int>(std::floor(s.u + 0.5));
    const int cy = static_cast<int>(std::floor(s.v + 0.5));
    const double sg = s.sigma_px;
    const double nrm = 1.0 / (std::sqrt(2.0 * M_PI) * sg);
    auto phi = [&](double t) { return nrm * std::exp(-t * t / (2.0 * sg * sg)); };
    double fi[5][5] = {};
    for (int y = cy - r; y <= cy + r; ++y) {
        const double ey = pix_frac(y, s.v, sg);
        const double tyl = y - 0.5 - s.v, tyh = y + 0.5 - s.v;
        const double dey = phi(tyl) - phi(tyh);
        const double dsy = -(tyh * phi(tyh) - tyl * phi(tyl)) / sg;
        for (int x = cx - r; x <= cx + r; ++x) {
            const double ex = pix_frac(x, s.u, sg);
            const double txl = x - 0.5 - s.u, txh = x + 0.5 - s.u;
            const double dex = phi(txl) - phi(txh);
            const double dsx = -(txh * phi(txh) - txl * phi(txl)) / sg;
            const double mu = n.sky_e + s.flux_e * ex * ey;
            const double var = mu + n.read_e * n.read_e;
            const double d[5] = {s.flux_e * dex * ey, s.flux_e * ex * dey, ex * ey,
                                 s.flux_e * (dsx * ey + ex * dsy), 1.0};
            for (int a = 0; a < 5; ++a) {
                for (int b = 0; b < 5; ++b) {
                    fi[a][b] += d[a] * d[b] / var;
                }
            }
        }
    }
    cv::Mat m(5, 5, CV_64F);
    for (int a = 0; a < 5; ++a) {
        for (int b = 0; b < 5; ++b) {
            m.at<double>(a, b) = fi[a][b];
        }
    }
    const cv::Mat inv = m.inv(cv::DECOMP_CHOLESKY);
    *crb_u = std::sqrt(inv.at<double>(0, 0));
    *crb_v = std::sqrt(inv.at<double>(1, 1));
}

struct Detection {
    double u, v, flux;
};

// Greedy nearest matching within r px: for each star, the index of its detection or -1;
// each detection used at most once. Returns the number of unmatched detections (false).
inline int match(const std::vector<Star> &stars, const std::vector<Detection> &det, double r,
                 std::vector<int> *idx)
{
    idx->assign(stars.size(), -1);
    std::vector<char> used(det.size(), 0);
    for (size_t i = 0; i < stars.size(); ++i) {
        double best = r * r;
        int bi = -1;
        for (size_t j = 0; j < det.size(); ++j) {
            if (used[j]) continue;
            const double du = det[j].u - stars[i].u, dv = det[j].v - stars[i].v;
            const double d2 = du * du + dv * dv;
            if (d2 <= best) {
                best = d2;
                bi = static_cast<int>(j);
            }
        }
        if (bi >= 0) {
            used[static_cast<size_t>(bi)] = 1;
            (*idx)[i] = bi;
        }
    }
    int n_false = 0;
    for (char u : used) n_false += u ? 0 : 1;
    return n_false;
}

// starcal on a 16-bit buffer.
inline std::vector<Detection> run_starcal(starcal_centroid_ctx_t *ctx, const uint16_t *img,
                                          int w, int h, starcal_centroid_result_t *res_out)
{
    starcal_frame_view_t f{};
    f.data16 = img;
    f.width_px = static_cast<uint32_t>(w);
    f.height_px = static_cast<uint32_t>(h);
    f.stride_px = static_cast<uint32_t>(w);
    f.bit_depth = 16;
    starcal_centroid_result_t res{};
    std::vector<Detection> out;
    if (starcal_centroid_run(ctx, &f, &res) != STARCAL_OK) return out;
    for (uint32_t i = 0; i < res.n_spots; ++i) {
        const starcal_centroid_spot_t *s = starcal_centroid_spot(ctx, i);
        out.push_back({s->spot.u_px, s->spot.v_px, s->spot.flux});
    }
    if (res_out) *res_out = res;
    return out;
}

// Global robust level and noise for the OpenCV reference: median and 1.4826 MAD.
inline void median_mad(const cv::Mat &img16, double *med, double *sig)
{
    std::vector<uint16_t> v(img16.begin<uint16_t>(), img16.end<uint16_t>());
    const size_t k = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
    const double m = v[k];
    std::vector<double> d(v.size());
    for (size_t i = 0; i < v.size(); ++i) d[i] = std::fabs(v[i] - m);
    std::nth_element(d.begin(), d.begin() + static_cast<long>(k), d.end());
    *med = m;
    *sig = std::max(0.5, 1.4826 * d[k]);
}

// OpenCV reference: binary threshold at median + k sigma, 8-connected components with
// stats, then per component the intensity moments of (image - median) over its pixels
// (cv::moments on the masked ROI). min_area 1 (OpenCV has no hot-pixel test).
inline std::vector<Detection> run_opencv(const cv::Mat &img16, double k_sigma, int min_area)
{
    double med, sig;
    median_mad(img16, &med, &sig);
    cv::Mat bin;
    cv::Mat imgf;
    img16.convertTo(imgf, CV_32F);
    cv::threshold(imgf, bin, med + k_sigma * sig, 255.0, cv::THRESH_BINARY);
    bin.convertTo(bin, CV_8U);
    cv::Mat labels, stats, cents;
    const int n = cv::connectedComponentsWithStats(bin, labels, stats, cents, 8, CV_32S);
    std::vector<Detection> out;
    cv::Mat sub = imgf - med;
    for (int i = 1; i < n; ++i) {
        if (stats.at<int>(i, cv::CC_STAT_AREA) < min_area) continue;
        const cv::Rect roi(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                           stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
        cv::Mat mask = labels(roi) == i;
        cv::Mat w;
        sub(roi).copyTo(w, mask);
        const cv::Moments mo = cv::moments(w, false);
        if (mo.m00 <= 0) continue;
        out.push_back({roi.x + mo.m10 / mo.m00, roi.y + mo.m01 / mo.m00, mo.m00});
    }
    return out;
}

}  // namespace csim
