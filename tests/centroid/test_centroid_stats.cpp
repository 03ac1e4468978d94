// Statistics of lib/centroid on simulated frames (issue #5, "What the tests must show"):
// PSF sigma 0.6-1.5 px, SNR 10-200 (SNR = F/sqrt(F + 4 pi sigma^2 (B + R^2))). Against the
// truth and against the Cramér–Rao bound computed per star from the Fisher information of
// a pixel-integrated Gaussian PSF with Poisson + read-noise variance and centre, flux,
// width and background unknown (csim::crb; checked against a brute-force Eigen Fisher
// matrix in test_centroid_crb; derivation and why the quoted 0.015 / 0.023 px
// are not the bound at SNR 50: docs/centroid.md); side by side with OpenCV (threshold +
// connectedComponentsWithStats + moments) on the same frames. Gates, for SNR >= 50 and
// sigma >= 0.8 px: >= 99 % found, RMS per axis <= 1.2x bound, |bias| <= 0.005 px (also the
// noise-free pixel-phase S-curve), at least as complete and as accurate as OpenCV; a
// 1 Mpx frame with 50 hot pixels (300-30000 e-) gives <= 2 false spots.
#include <cstdio>
#include <random>
#include <vector>

#include "../centroid/centroid_sim.hpp"

constexpr double kMinCompleteness = 0.99;
constexpr double kMaxRmsOverBound = 1.2;
constexpr double kMaxBiasPx = 0.005;
constexpr int kMaxFalseSpots = 2;
constexpr double kMatchRadiusPx = 1.5;

static starcal_centroid_ctx_t g_ctx;
static int g_fail = 0;
static int g_checks = 0;

static void check(bool ok, const char *what, double value, double limit)
{
    ++g_checks;
    if (!ok) {
        ++g_fail;
        std::printf("FAIL: %s: %.5g (limit %.5g)\n", what, value, limit);
    }
}

struct CellStats {
    int n_stars = 0, n_found = 0;
    double se_u = 0, se_v = 0, sum_u = 0, sum_v = 0, crb2_u = 0, crb2_v = 0;
    int n_false = 0;
    void add(const csim::Star &s, const csim::Detection *d, double cu, double cv)
    {
        ++n_stars;
        crb2_u += cu * cu;
        crb2_v += cv * cv;
        if (!d) return;
        ++n_found;
        const double eu = d->u - s.u, ev = d->v - s.v;
        se_u += eu * eu;
        se_v += ev * ev;
        sum_u += eu;
        sum_v += ev;
    }
    double completeness() const { return n_stars ? double(n_found) / n_stars : 0; }
    double rms_u() const { return n_found ? std::sqrt(se_u / n_found) : 0; }
    double rms_v() const { return n_found ? std::sqrt(se_v / n_found) : 0; }
    double bias_u() const { return n_found ? sum_u / n_found : 0; }
    double bias_v() const { return n_found ? sum_v / n_found : 0; }
    double bound_u() const { return std::sqrt(crb2_u / n_stars); }
    double bound_v() const { return std::sqrt(crb2_v / n_stars); }
};

static void init(starcal_centroid_method_t m)
{
    starcal_centroid_config_t cfg;
    starcal_centroid_config_default(&cfg);
    cfg.method = m;
    if (starcal_centroid_init(&g_ctx, &cfg) != STARCAL_OK) {
        std::printf("init failed\n");
        std::exit(1);
    }
}

static std::vector<csim::Star> grid(int w, int h, int spacing, double sigma, double flux,
                                    std::mt19937_64 &gen)
{
    std::uniform_real_distribution<double> ph(-0.5, 0.5);
    std::vector<csim::Star> s;
    for (int y = spacing / 2; y + spacing / 2 <= h; y += spacing) {
        for (int x = spacing / 2; x + spacing / 2 <= w; x += spacing) {
            s.push_back({x + ph(gen), y + ph(gen), flux, sigma});
        }
    }
    return s;
}

int main()
{
    const csim::Noise noise;
    const double sigmas[] = {0.6, 0.8, 1.0, 1.2, 1.5};
    const double snrs[] = {10, 20, 50, 100, 200};
    const int w = 384, h = 384, frames = 4;
    std::mt19937_64 gen(20261215);
    init(STARCAL_CENTROID_GAUSS_FIT);
    std::printf("B = %.0f e-/px, R = %.0f e-, gain 1, 384x384 frames, %d per cell\n",
                noise.sky_e, noise.read_e, frames);
    std::printf("%5s %5s | %7s %7s %7s %8s %8s | %7s %7s %8s\n", "sigma", "SNR", "found",
                "CRB", "rms", "rms/CRB", "bias", "cv_fnd", "cv_rms", "cv/CRB");
    for (double sg : sigmas) {
        for (double snr : snrs) {
            const double flux = csim::flux_for_snr(snr, sg, noise);
            CellStats ours, cv;
            for (int fr = 0; fr < frames; ++fr) {
                const std::vector<csim::Star> stars = grid(w, h, 36, sg, flux, gen);
                const std::vector<uint16_t> img = csim::render(w, h, stars, noise, gen);
                const std::vector<csim::Detection> det =
                    csim::run_starcal(&g_ctx, img.data(), w, h, nullptr);
                const cv::Mat m(h, w, CV_16U, const_cast<uint16_t *>(img.data()));
                const std::vector<csim::Detection> dcv = csim::run_opencv(m, 5.0, 1);
                std::vector<int> idx, idx_cv;
                ours.n_false += csim::match(stars, det, kMatchRadiusPx, &idx);
                cv.n_false += csim::match(stars, dcv, kMatchRadiusPx, &idx_cv);
                for (size_t i = 0; i < stars.size(); ++i) {
                    double cu, cvv;
                    csim::crb(stars[i], noise, &cu, &cvv);
                    ours.add(stars[i], idx[i] >= 0 ? &det[static_cast<size_t>(idx[i])] : nullptr,
                             cu, cvv);
                    cv.add(stars[i], idx_cv[i] >= 0 ? &dcv[static_cast<size_t>(idx_cv[i])] : nullptr,
                           cu, cvv);
                }
            }
            const double rms = std::max(ours.rms_u(), ours.rms_v());
            const double bnd = std::max(ours.bound_u(), ours.bound_v());
            std::printf("%5.1f %5.0f | %7.4f %7.4f %7.4f %8.3f %8.4f | %7.4f %7.4f %8.3f\n", sg,
                        snr, ours.completeness(), bnd, rms,
                        std::max(ours.rms_u() / ours.bound_u(), ours.rms_v() / ours.bound_v()),
                        std::max(std::fabs(ours.bias_u()), std::fabs(ours.bias_v())),
                        cv.completeness(), std::max(cv.rms_u(), cv.rms_v()),
                        std::max(cv.rms_u() / cv.bound_u(), cv.rms_v() / cv.bound_v()));
            if (snr >= 50 && sg >= 0.8) {
                check(ours.completeness() >= kMinCompleteness, "completeness",
                      ours.completeness(), kMinCompleteness);
                check(ours.rms_u() <= kMaxRmsOverBound * ours.bound_u(), "rms_u / CRB",
                      ours.rms_u() / ours.bound_u(), kMaxRmsOverBound);
                check(ours.rms_v() <= kMaxRmsOverBound * ours.bound_v(), "rms_v / CRB",
                      ours.rms_v() / ours.bound_v(), kMaxRmsOverBound);
                check(std::fabs(ours.bias_u()) <= kMaxBiasPx, "bias_u", ours.bias_u(), kMaxBiasPx);
                check(std::fabs(ours.bias_v()) <= kMaxBiasPx, "bias_v", ours.bias_v(), kMaxBiasPx);
                check(ours.completeness() >= cv.completeness(), "completeness vs OpenCV",
                      ours.completeness(), cv.completeness());
                check(rms <= std::max(cv.rms_u(), cv.rms_v()), "rms vs OpenCV", rms,
                      std::max(cv.rms_u(), cv.rms_v()));
            }
        }
    }

    // Pixel-phase S-curve without noise (systematic error only), at the SNR-50 flux.
    std::printf("noise-free pixel-phase S-curve, max |u error| over 21 phases:\n");
    for (double sg : sigmas) {
        const double flux = csim::flux_for_snr(50, sg, noise);
        double worst = 0.0;
        std::vector<csim::Star> stars;
        for (int k = 0; k <= 20; ++k) {
            const double phase = -0.5 + 0.05 * k;
            stars.push_back({30.0 + 40.0 * (k % 10) + phase, 30.0 + 40.0 * (k / 10) + 0.25, flux, sg});
        }
        const int ws = 448;
        const std::vector<double> mu = csim::expected_e(ws, 160, stars, noise);
        std::vector<uint16_t> img(mu.size());
        for (size_t i = 0; i < mu.size(); ++i) {
            img[i] = static_cast<uint16_t>(std::floor(mu[i] + noise.bias_adu + 0.5));
        }
        const std::vector<csim::Detection> det =
            csim::run_starcal(&g_ctx, img.data(), ws, 160, nullptr);
        std::vector<int> idx;
        csim::match(stars, det, kMatchRadiusPx, &idx);
        for (size_t i = 0; i < stars.size(); ++i) {
            if (idx[i] < 0) {
                worst = 1.0;
                continue;
            }
            worst = std::max(worst, std::fabs(det[static_cast<size_t>(idx[i])].u - stars[i].u));
        }
        std::printf("  sigma %.1f: %.5f px\n", sg, worst);
        if (sg >= 0.8) check(worst <= kMaxBiasPx, "S-curve amplitude", worst, kMaxBiasPx);
    }

    // 1 Mpx, 50 stars (SNR 50-200, sigma 0.8-1.5) and 50 hot pixels of 300-30000 e-.
    {
        const int W = 1024, H = 1024;
        std::uniform_real_distribution<double> uu(20, W - 20), lsnr(std::log(50.0), std::log(200.0)),
            usg(0.8, 1.5), lamp(std::log(300.0), std::log(30000.0));
        std::vector<csim::Star> stars;
        for (int i = 0; i < 50; ++i) {
            const double sg = usg(gen);
            stars.push_back({uu(gen), uu(gen), csim::flux_for_snr(std::exp(lsnr(gen)), sg, noise), sg});
        }
        std::vector<uint16_t> img = csim::render(W, H, stars, noise, gen);
        std::uniform_int_distribution<int> pix(0, W * H - 1);
        for (int i = 0; i < 50; ++i) {
            const int p = pix(gen);
            img[static_cast<size_t>(p)] = static_cast<uint16_t>(
                std::min(65535.0, img[static_cast<size_t>(p)] + std::exp(lamp(gen))));
        }
        starcal_centroid_result_t res{};
        const std::vector<csim::Detection> det = csim::run_starcal(&g_ctx, img.data(), W, H, &res);
        const cv::Mat m(H, W, CV_16U, img.data());
        const std::vector<csim::Detection> dcv = csim::run_opencv(m, 5.0, 1);
        std::vector<int> idx;
        const int n_false = csim::match(stars, det, kMatchRadiusPx, &idx);
        const int n_found = static_cast<int>(std::count_if(idx.begin(), idx.end(), [](int i) { return i >= 0; }));
        const int n_false_cv = csim::match(stars, dcv, kMatchRadiusPx, &idx);
        std::printf("1 Mpx + 50 hot pixels: found %d/50, false %d (OpenCV false %d), "
                    "rejected hot %u cosmic %u faint %u\n",
                    n_found, n_false, n_false_cv, res.rejected_by_reason[STARCAL_CENTROID_REJ_HOT_PIXEL],
                    res.rejected_by_reason[STARCAL_CENTROID_REJ_COSMIC],
                    res.rejected_by_reason[STARCAL_CENTROID_REJ_FAINT]);
        check(n_false <= kMaxFalseSpots, "false spots with 50 hot pixels", n_false, kMaxFalseSpots);
        check(n_found == 50, "stars found with 50 hot pixels", n_found, 50);
    }

    // Largest frame, 4096 x 4096: a few stars are found where they are.
    {
        const int W = STARCAL_CENTROID_MAX_DIM, H = STARCAL_CENTROID_MAX_DIM;
        std::vector<csim::Star> stars = {{5.3, 7.7, 20000, 1.0}, {4090.2, 4088.6, 20000, 1.0},
                                         {2047.5, 1023.25, 20000, 1.0}};
        const std::vector<uint16_t> img = csim::render(W, H, stars, noise, gen);
        const std::vector<csim::Detection> det = csim::run_starcal(&g_ctx, img.data(), W, H, nullptr);
        std::vector<int> idx;
        const int n_false = csim::match(stars, det, 0.2, &idx);
        const int n_found = static_cast<int>(std::count_if(idx.begin(), idx.end(), [](int i) { return i >= 0; }));
        std::printf("4096x4096: found %d/3 within 0.2 px, false %d\n", n_found, n_false);
        check(n_found == 3, "4096x4096 stars found", n_found, 3);
        check(n_false <= 1, "4096x4096 false spots", n_false, 1);
    }
    std::printf("%d passed, %d failed\n", g_checks - g_fail, g_fail);
    return g_fail == 0 ? 0 : 1;
}
