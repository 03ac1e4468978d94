// Rendered frames: the brightness-weighted centroid of an isolated noise-free star (static
// and motion-smeared) equals its truth centroid to TOL_CENTROID_PX; with noise, the
// background mean/variance, the hot pixels, a star's photon noise and the centroid
// lists' flux noise match the configuration.
#include <algorithm>
#include <opencv2/imgcodecs.hpp>

#include "sim/scenario.h"
#include "sim/simulator.h"
#include "sim_test_util.h"

using simtest::check;
using simtest::fmt;

namespace {

constexpr double TOL_CENTROID_PX = 0.01;
constexpr double kSigmaBound = 4.0;

cv::Mat load(const std::string &dir, const starcal_io::Frame &f)
{
    const cv::Mat m = cv::imread(dir + "/" + f.image, cv::IMREAD_UNCHANGED);
    check(!m.empty() && m.type() == CV_16UC1, "frame is a 16-bit grayscale PNG: " + f.image);
    return m;
}

// Background-subtracted brightness-weighted centroid in a (2r+1)^2 window.
Eigen::Vector2d weighted_centroid(const cv::Mat &img, const Eigen::Vector2d &c, int r, double bg)
{
    const int u0 = static_cast<int>(std::lround(c.x())), v0 = static_cast<int>(std::lround(c.y()));
    double s = 0, su = 0, sv = 0;
    for (int v = v0 - r; v <= v0 + r; ++v) {
        for (int u = u0 - r; u <= u0 + r; ++u) {
            const double x = img.at<uint16_t>(v, u) - bg;
            s += x;
            su += x * u;
            sv += x * v;
        }
    }
    return Eigen::Vector2d(su / s, sv / s);
}

starcal_sim::ImageSpec clean_images()
{
    starcal_sim::ImageSpec im;
    im.enabled = true;
    im.noise = false;
    im.hot_pixels = 0;
    im.psf_sigma_px = 1.0;
    return im;
}

double background_dn(const starcal_sim::Scenario &sc)
{
    return sc.images.dark_offset_dn + sc.images.sky_e_px_s * sc.sensor.exposure_s / sc.images.gain_e_dn;
}

void test_static_star()
{
    starcal_sim::Scenario sc = starcal_sim::preset_scenario("lab");
    sc.table.grid = 3;
    sc.table.repeats = 1;
    sc.table.theta_max_rad = 0.05;
    sc.centroid_noise_px = 0.0;
    sc.images = clean_images();
    const std::string dir = simtest::scratch_dir("render_static");
    starcal_sim::simulate(sc, dir);
    const starcal_io::Dataset ds = starcal_io::read_dataset(dir);
    double worst = 0.0;
    for (const auto &c : *ds.centroids) {
        const cv::Mat img = load(dir, ds.frames.at(static_cast<size_t>(c.frame)));
        const Eigen::Vector2d t(c.u_px, c.v_px);
        worst = std::max(worst, (weighted_centroid(img, t, 8, background_dn(sc)) - t).norm());
    }
    check(worst < TOL_CENTROID_PX, fmt("static star centroid vs truth %.3g px", worst));
    std::printf("static star: brightness-weighted centroid vs truth %.3g px\n", worst);
    simtest::remove_dir(dir);
}

void test_smeared_stars()
{
    starcal_sim::Scenario sc = starcal_sim::preset_scenario("paper");
    sc.sensor.frames = 3;
    sc.centroid_noise_px = 0.0;
    sc.images = clean_images();
    const std::string dir = simtest::scratch_dir("render_smear");
    starcal_sim::simulate(sc, dir);
    const starcal_io::Dataset ds = starcal_io::read_dataset(dir);
    check(ds.frames_have_image, "frames.csv has the image column");
    double worst = 0.0;
    size_t n = 0;
    const auto &cs = *ds.centroids;
    for (const auto &c : cs) {
        if (c.flux < 5e4) continue;  // bright enough that 1-DN rounding stays negligible
        const Eigen::Vector2d t(c.u_px, c.v_px);
        if (t.x() < 25 || t.y() < 25 || t.x() > ds.sensor.width - 26 || t.y() > ds.sensor.height - 26)
            continue;
        bool isolated = true;
        for (const auto &o : cs) {
            if (&o != &c && o.frame == c.frame && (Eigen::Vector2d(o.u_px, o.v_px) - t).norm() < 50)
                isolated = false;
        }
        if (!isolated) continue;
        const cv::Mat img = load(dir, ds.frames.at(static_cast<size_t>(c.frame)));
        worst = std::max(worst, (weighted_centroid(img, t, 20, background_dn(sc)) - t).norm());
        ++n;
    }
    check(n >= 5, fmt("%.0f isolated bright stars checked", double(n)));
    check(worst < TOL_CENTROID_PX, fmt("smeared star centroid vs truth %.3g px", worst));
    std::printf("smeared stars (%zu): brightness-weighted centroid vs truth %.3g px\n", n, worst);
    simtest::remove_dir(dir);
}

void test_noise_statistics()
{
    starcal_sim::Scenario sc = starcal_sim::preset_scenario("paper");
    sc.sensor.frames = 1;
    sc.images.enabled = true;
    sc.images.noise = true;
    sc.images.hot_pixels = 20;
    const std::string dir = simtest::scratch_dir("render_noise");
    starcal_sim::simulate(sc, dir);
    const starcal_io::Dataset ds = starcal_io::read_dataset(dir);
    const cv::Mat img = load(dir, ds.frames.front());
    // Pixels away from every star (60 px) and not hot.
    cv::Mat mask(img.rows, img.cols, CV_8UC1, cv::Scalar(1));
    for (const auto &c : *ds.centroids) {
        const int u = static_cast<int>(c.u_px), v = static_cast<int>(c.v_px);
        for (int y = std::max(0, v - 60); y < std::min(img.rows, v + 60); ++y)
            for (int x = std::max(0, u - 60); x < std::min(img.cols, u + 60); ++x)
                mask.at<uint8_t>(y, x) = 0;
    }
    const double hot_threshold = background_dn(sc) + 0.5 * sc.images.hot_pixel_dn;
    double s1 = 0, s2 = 0, s4 = 0;
    size_t n = 0, hot = 0;
    std::vector<double> vals;
    for (int y = 0; y < img.rows; ++y) {
        for (int x = 0; x < img.cols; ++x) {
            const double d = img.at<uint16_t>(y, x);
            if (d > hot_threshold) {
                // A hot pixel stands alone; star cores have bright neighbours.
                bool alone = true;
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dx = -1; dx <= 1; ++dx) {
                        const int yy = y + dy, xx = x + dx;
                        if ((dx || dy) && yy >= 0 && xx >= 0 && yy < img.rows && xx < img.cols &&
                            img.at<uint16_t>(yy, xx) > hot_threshold)
                            alone = false;
                    }
                hot += alone ? 1 : 0;
                continue;
            }
            if (!mask.at<uint8_t>(y, x)) continue;
            vals.push_back(d);
        }
    }
    for (double d : vals) s1 += d;
    n = vals.size();
    const double mean = s1 / static_cast<double>(n);
    for (double d : vals) {
        s2 += (d - mean) * (d - mean);
        s4 += std::pow(d - mean, 4);
    }
    const double var = s2 / static_cast<double>(n), m4 = s4 / static_cast<double>(n);
    const auto &im = sc.images;
    const double e_sky = im.sky_e_px_s * sc.sensor.exposure_s;
    const double e_mean = background_dn(sc);
    // Poisson(e_sky) + N(0, read^2) electrons, /gain, rounded: + 1/12 DN^2 quantisation.
    const double e_var = (e_sky + im.read_noise_e * im.read_noise_e) / (im.gain_e_dn * im.gain_e_dn) +
                         1.0 / 12.0;
    const double se_mean = std::sqrt(var / static_cast<double>(n));
    const double se_var = std::sqrt((m4 - var * var) / static_cast<double>(n));
    check(n > 500000, "enough star-free pixels");
    check(std::fabs(mean - e_mean) < kSigmaBound * se_mean + 0.01,
          fmt("background mean %.4f DN, expected %.4f", mean, e_mean));
    check(std::fabs(var - e_var) < kSigmaBound * se_var,
          fmt("background variance %.4f DN^2, expected %.4f", var, e_var));
    check(hot >= 18 && hot <= 20, fmt("%.0f hot pixels (20 configured)", double(hot)));
    std::printf("noise: mean %.4f (expect %.4f) DN, variance %.4f (expect %.4f) DN^2, %zu hot\n",
                mean, e_mean, var, e_var, hot);
    simtest::remove_dir(dir);
}

// Sample mean, variance and the standard errors of both.
struct Moments {
    double mean = 0, var = 0, se_mean = 0, se_var = 0;
};

Moments moments(const std::vector<double> &x)
{
    Moments m;
    const double n = static_cast<double>(x.size());
    for (double v : x) m.mean += v;
    m.mean /= n;
    double s2 = 0, s4 = 0;
    for (double v : x) {
        s2 += (v - m.mean) * (v - m.mean);
        s4 += std::pow(v - m.mean, 4);
    }
    m.var = s2 / (n - 1.0);
    m.se_mean = std::sqrt(m.var / n);
    m.se_var = std::sqrt((s4 / n - m.var * m.var) / n);
    return m;
}

// A single star of known magnitude, many frames: the lab preset with `repeats` frames
// per table position (every spot has the same expected flux F).
starcal_sim::Scenario one_star(double hp, uint32_t repeats)
{
    starcal_sim::Scenario sc = starcal_sim::preset_scenario("lab");
    sc.table.spot_hp = hp;
    sc.table.repeats = repeats;
    sc.centroid_noise_px = 0.0;
    return sc;
}

// centroids.csv flux: expected value without flux noise; with photon noise the measured
// aperture flux has mean F and variance F + n_ap (sky exposure + read^2); the relative
// scatter option adds sigma_rel F.
void test_flux_column()
{
    starcal_sim::Scenario sc = one_star(8.0, 20);
    const double f = sc.flux0_e_s * sc.sensor.exposure_s * std::pow(10.0, -0.4 * 8.0);
    {
        const auto r = starcal_sim::simulate(sc, "");
        bool exact = !r.centroids.empty();
        for (const auto &c : r.centroids) exact = exact && c.flux == f;
        check(exact, "without flux noise the flux column is flux0 * exposure * 10^(-0.4 Hp)");
    }
    sc.flux_photon_noise = true;
    const auto r = starcal_sim::simulate(sc, "");
    std::vector<double> x;
    for (const auto &c : r.centroids) x.push_back(c.flux);
    const Moments m = moments(x);
    const auto &im = sc.images;
    const double e_var =
        f + sc.flux_aperture_px * (im.sky_e_px_s * sc.sensor.exposure_s + im.read_noise_e * im.read_noise_e);
    check(x.size() > 3000, "enough lab frames");
    check(std::fabs(m.mean - f) < kSigmaBound * m.se_mean,
          fmt("flux mean %.2f e-, expected %.2f", m.mean, f));
    check(std::fabs(m.var - e_var) < kSigmaBound * m.se_var,
          fmt("flux variance %.1f e-^2, expected %.1f", m.var, e_var));
    std::printf("flux photon noise (%zu spots): mean %.1f (F %.1f) e-, variance %.0f (expected "
                "%.0f = F + n_ap (sky t + read^2)) e-^2\n",
                x.size(), m.mean, f, m.var, e_var);

    sc.flux_photon_noise = false;
    sc.flux_rel_sigma = 0.02;
    const auto q = starcal_sim::simulate(sc, "");
    x.clear();
    for (const auto &c : q.centroids) x.push_back(c.flux / f - 1.0);
    const Moments mr = moments(x);
    const double sd = std::sqrt(mr.var), se_sd = mr.se_var / (2.0 * sd);
    check(std::fabs(mr.mean) < kSigmaBound * mr.se_mean && std::fabs(sd - 0.02) < kSigmaBound * se_sd,
          fmt("relative flux scatter mean %.2g, sd %.4f (configured 0.02)", mr.mean, sd));
    // Flux noise draws its own random stream: positions and ids are unchanged.
    bool same = q.centroids.size() == r.centroids.size();
    for (size_t i = 0; same && i < q.centroids.size(); ++i)
        same = q.centroids[i].u_px == r.centroids[i].u_px && q.centroids[i].hip == r.centroids[i].hip;
    check(same, "flux noise leaves positions unchanged");
}

// Rendered star pixels carry photon noise: over many frames of one static star on a
// small detector, the background-subtracted electrons in a 9x9 box have mean F and
// variance F + n (sky exposure + read^2) + n gain^2 / 12 (DN rounding).
void test_star_photon_noise()
{
    starcal_sim::Scenario sc = one_star(4.0, 1000);
    sc.sensor.width = sc.sensor.height = 48;
    sc.sensor.camera_true.cx = sc.sensor.camera_true.cy = 23.5;
    sc.table.gamma_rad = 89.9 * 3.14159265358979323846 / 180.0;  // spot ~7 px off centre
    sc.sensor.camera_initial = sc.sensor.camera_true;
    sc.table.grid = 1;
    sc.table.theta_max_rad = 0.0;
    sc.images = clean_images();
    sc.images.noise = true;
    const std::string dir = simtest::scratch_dir("render_photon");
    starcal_sim::simulate(sc, dir);
    const starcal_io::Dataset ds = starcal_io::read_dataset(dir);
    const auto &im = sc.images;
    const double f = sc.flux0_e_s * sc.sensor.exposure_s * std::pow(10.0, -0.4 * 4.0);
    constexpr int kHalf = 4;  // 9x9 box: PSF mass outside < 2e-5 at sigma 1 px
    const double npx = (2 * kHalf + 1) * (2 * kHalf + 1);
    std::vector<double> x;
    for (const auto &c : *ds.centroids) {
        const cv::Mat img = load(dir, ds.frames.at(static_cast<size_t>(c.frame)));
        const int u0 = static_cast<int>(std::lround(c.u_px)), v0 = static_cast<int>(std::lround(c.v_px));
        double dn = 0.0;
        for (int v = v0 - kHalf; v <= v0 + kHalf; ++v)
            for (int u = u0 - kHalf; u <= u0 + kHalf; ++u) dn += img.at<uint16_t>(v, u) - background_dn(sc);
        x.push_back(dn * im.gain_e_dn);
    }
    const Moments m = moments(x);
    const double e_var = f + npx * (im.sky_e_px_s * sc.sensor.exposure_s + im.read_noise_e * im.read_noise_e) +
                         npx * im.gain_e_dn * im.gain_e_dn / 12.0;
    check(x.size() == 1000, fmt("%.0f frames of the star", double(x.size())));
    check(std::fabs(m.mean - f) < kSigmaBound * m.se_mean + 2e-5 * f,
          fmt("star electrons mean %.1f, expected %.1f", m.mean, f));
    check(std::fabs(m.var - e_var) < kSigmaBound * m.se_var,
          fmt("star electrons variance %.0f, expected %.0f", m.var, e_var));
    std::printf("rendered star photon noise (%zu frames): mean %.1f (F %.1f) e-, variance %.0f "
                "(expected %.0f) e-^2\n",
                x.size(), m.mean, f, m.var, e_var);
    simtest::remove_dir(dir);
}

}  // namespace

int main()
{
    test_static_star();
    test_smeared_stars();
    test_noise_statistics();
    test_flux_column();
    test_star_photon_noise();
    if (simtest::g_failures == 0) std::printf("PASS test_sim_render\n");
    return simtest::g_failures == 0 ? 0 : 1;
}
