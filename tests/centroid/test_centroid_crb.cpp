// The Cramér–Rao bound that test_centroid_stats gates against (csim::crb: analytic
// derivatives of the pixel-integrated Gaussian, OpenCV inverse), checked against an
// independent calculation: the Fisher matrix by brute force (central differences of the
// expected image from its own erf model) inverted with Eigen. Model and derivation:
// docs/centroid.md, "Cramér–Rao bound". Also checks the two textbook limits of a
// well-sampled PSF (star photons only: sigma/sqrt(F); sky-limited: sqrt(8 pi b) sigma^2/F)
// and that the centre's bound does not depend on which nuisance parameters are unknown
// (by symmetry the centre decouples from flux, width and background).
#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <vector>

#include "../centroid/centroid_sim.hpp"

// csim::crb and the brute-force matrix agree to this relative difference (central
// differences with h = 1e-5 are accurate to ~1e-9; the rest is rounding).
constexpr double kCrbRelTol = 1e-4;
// Limits of the pixelated bound for sigma = 4 px: pixelation changes sigma^2 by ~1/12.
constexpr double kLimitRelTol = 0.01;
// Centre bound with only x unknown vs with (x, y, F, sigma, B) unknown (pixel phases
// break the symmetry slightly: measured <= 0.6 %).
constexpr double kDecoupleRelTol = 0.01;
constexpr double kPi = 3.14159265358979323846;

static int g_fail = 0, g_checks = 0;
static void check(bool ok, const char *what, double value, double expect)
{
    ++g_checks;
    if (!ok) {
        ++g_fail;
        std::printf("FAIL: %s: %.6g (expected %.6g)\n", what, value, expect);
    }
}

namespace {

struct Model {
    double x, y, flux, sigma, sky;
};

double frac(int i, double c, double s)
{
    const double k = 1.0 / (std::sqrt(2.0) * s);
    return 0.5 * (std::erf((i + 0.5 - c) * k) - std::erf((i - 0.5 - c) * k));
}

double mean_e(const double p[5], int i, int j)
{
    return p[4] + p[2] * frac(i, p[0], p[3]) * frac(j, p[1], p[3]);
}

// Per-axis bound on x with (x, y, F, sigma, B) unknown, or with x alone unknown
// (x_only). Variance per pixel mu + R^2: I_ab = sum (dmu/da)(dmu/db) / (mu + R^2).
double crb_numeric(const Model &m, double read_e, bool x_only)
{
    const double p0[5] = {m.x, m.y, m.flux, m.sigma, m.sky};
    const int n = x_only ? 1 : 5;
    const int half = static_cast<int>(std::ceil(6.0 * m.sigma)) + 3;
    const int cx = static_cast<int>(std::lround(m.x)), cy = static_cast<int>(std::lround(m.y));
    Eigen::MatrixXd fim = Eigen::MatrixXd::Zero(n, n);
    for (int j = cy - half; j <= cy + half; ++j) {
        for (int i = cx - half; i <= cx + half; ++i) {
            const double var = mean_e(p0, i, j) + read_e * read_e;
            Eigen::VectorXd d(n);
            for (int a = 0; a < n; ++a) {
                const double h = a < 2 ? 1e-5 : 1e-5 * std::max(1.0, std::fabs(p0[a]));
                double pp[5], pm[5];
                for (int b = 0; b < 5; ++b) pp[b] = pm[b] = p0[b];
                pp[a] += h;
                pm[a] -= h;
                d(a) = (mean_e(pp, i, j) - mean_e(pm, i, j)) / (2.0 * h);
            }
            fim += d * d.transpose() / var;
        }
    }
    const Eigen::MatrixXd inv = fim.ldlt().solve(Eigen::MatrixXd::Identity(n, n));
    return std::sqrt(inv(0, 0));
}

}  // namespace

int main()
{
    // 1. csim::crb against the brute-force matrix, over the statistics test's range.
    double worst = 0.0, worst_dec = 0.0;
    for (double sg : {0.6, 0.8, 1.2, 1.5}) {
        for (double snr : {10.0, 50.0, 200.0}) {
            for (double ph : {0.0, 0.23, -0.41}) {
                csim::Noise nz;
                const csim::Star s{40.0 + ph, 40.0 - 0.5 * ph, csim::flux_for_snr(snr, sg, nz), sg};
                double cu = 0, cv = 0;
                csim::crb(s, nz, &cu, &cv);
                const Model m{s.u, s.v, s.flux_e, sg, nz.sky_e};
                const double ref = crb_numeric(m, nz.read_e, false);
                const double rel = std::fabs(cu / ref - 1.0);
                worst = std::max(worst, rel);
                check(rel <= kCrbRelTol, "csim::crb vs brute-force Fisher (rel)", rel, kCrbRelTol);
                const double dec = std::fabs(crb_numeric(m, nz.read_e, true) / ref - 1.0);
                worst_dec = std::max(worst_dec, dec);
                check(dec <= kDecoupleRelTol, "x-only vs 5-parameter bound (rel)", dec,
                      kDecoupleRelTol);
            }
        }
    }
    std::printf("csim::crb vs brute-force Eigen Fisher: max rel. diff %.2e; x-only vs all "
                "five unknown: %.2e\n", worst, worst_dec);

    // 2. Limits for a well-sampled PSF (sigma 4 px).
    {
        const double sg = 4.0, flux = 1e5;
        const double photon = crb_numeric({30.2, 30.0, flux, sg, 1e-9}, 0.0, false);
        const double expect = sg / std::sqrt(flux);
        check(std::fabs(photon / expect - 1.0) <= kLimitRelTol, "photon-limited sigma/sqrt(F)",
              photon, expect);
        const double b = 1e4, f2 = 2000.0;
        const double sky = crb_numeric({30.2, 30.0, f2, sg, b}, 0.0, false);
        const double expect2 = std::sqrt(8.0 * kPi * b) * sg * sg / f2;
        check(std::fabs(sky / expect2 - 1.0) <= kLimitRelTol, "sky-limited sqrt(8 pi b) s^2/F",
              sky, expect2);
        std::printf("sigma 4 px: photon-limited %.5f (sigma/sqrt(F) %.5f), sky-limited %.5f "
                    "(sqrt(8 pi b) sigma^2/F %.5f)\n", photon, expect, sky, expect2);
    }

    // 3. At the SNR 50 the bound rises with sky + read noise from the photon-only
    //    floor; the quoted 0.015 / 0.0225 px lie below that floor.
    for (double sg : {0.8, 1.2}) {
        double prev = 0.0;
        std::printf("sigma %.1f, SNR 50:", sg);
        for (double b : {0.0, 5.0, 20.0, 45.0, 200.0}) {
            csim::Noise nz;
            nz.sky_e = b > 0 ? b : 1e-9;
            nz.read_e = 0.0;
            const double flux = csim::flux_for_snr(50.0, sg, nz);
            double acc = 0.0;
            const double phases[4] = {-0.375, -0.125, 0.125, 0.375};
            for (double pu : phases) {
                for (double pv : phases) {
                    acc += std::pow(crb_numeric({40 + pu, 40 + pv, flux, sg, nz.sky_e}, 0.0, false), 2);
                }
            }
            const double rms = std::sqrt(acc / 16.0);
            std::printf("  b=%g: %.4f", b, rms);
            check(rms > prev, "bound rises with sky at fixed SNR", rms, prev);
            prev = rms;
            if (b == 0.0) {
                const double quoted = sg == 0.8 ? 0.015 : 0.0225;
                check(rms > quoted, "photon-only floor above the issue's quoted value", rms, quoted);
            }
        }
        std::printf(" px\n");
    }
    std::printf("%d passed, %d failed\n", g_checks - g_fail, g_fail);
    return g_fail == 0 ? 0 : 1;
}
