// Accuracy curves of lib/centroid (error vs SNR, error vs PSF sigma) against the
// Cramér–Rao bound and OpenCV (threshold + connectedComponentsWithStats + moments), on
// frames rendered by tests/centroid/centroid_sim.hpp (B = 20 e-/px, R = 5 e-, gain 1).
//   centroid_accuracy OUTDIR            render, measure, write OUTDIR/stats.csv, the
//                                       frames (OUTDIR/frames/*.u16 + *.csv, for
//                                       sep_compare.py) and OUTDIR/centroid_accuracy.png
//   centroid_accuracy --plot-only OUTDIR  redraw the PNG from stats.csv (and
//                                       sep_stats.csv when sep_compare.py wrote it)
#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "../../tests/centroid/centroid_sim.hpp"

namespace {

const double kSigmas[] = {0.6, 0.8, 1.0, 1.2, 1.5};
const double kSnrs[] = {10, 15, 20, 30, 50, 70, 100, 150, 200};
constexpr int kW = 384, kH = 384, kFrames = 2, kSpacing = 36;
constexpr double kMatchPx = 1.5;

struct Acc {
    int n = 0, found = 0, n_false = 0;
    double se = 0, sum = 0, crb2 = 0;
};

struct Row {
    double sigma, snr;
    std::string method;
    double found, rms, crb, bias;
    int n_false;
};

void add(Acc &a, const csim::Star &s, const csim::Detection *d, double cu, double cv)
{
    ++a.n;
    a.crb2 += 0.5 * (cu * cu + cv * cv);
    if (!d) return;
    ++a.found;
    const double eu = d->u - s.u, ev = d->v - s.v;
    a.se += 0.5 * (eu * eu + ev * ev);
    a.sum += 0.5 * (eu + ev);
}

std::vector<Row> read_rows(const std::string &path)
{
    std::vector<Row> rows;
    std::ifstream in(path);
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
        std::stringstream ss(line);
        std::string f[8];
        for (auto &x : f) std::getline(ss, x, ',');
        if (f[2].empty()) continue;
        rows.push_back({std::stod(f[0]), std::stod(f[1]), f[2], std::stod(f[3]), std::stod(f[4]),
                        std::stod(f[5]), std::stod(f[6]), std::stoi(f[7])});
    }
    return rows;
}

// Panel with log or linear axes; data -> pixel mapping and tick drawing.
struct Panel {
    cv::Rect r;
    double x0, x1, y0, y1;
    bool logx, logy;
    cv::Point map(double x, double y) const
    {
        const double fx = logx ? (std::log10(x) - std::log10(x0)) / (std::log10(x1) - std::log10(x0))
                               : (x - x0) / (x1 - x0);
        const double fy = logy ? (std::log10(y) - std::log10(y0)) / (std::log10(y1) - std::log10(y0))
                               : (y - y0) / (y1 - y0);
        return {r.x + static_cast<int>(fx * r.width), r.y + r.height - static_cast<int>(fy * r.height)};
    }
};

void text(cv::Mat &img, const std::string &s, cv::Point p, double scale = 0.45,
          cv::Scalar col = {0, 0, 0})
{
    cv::putText(img, s, p, cv::FONT_HERSHEY_SIMPLEX, scale, col, 1, cv::LINE_AA);
}

void axes(cv::Mat &img, const Panel &p, const std::vector<double> &xt, const std::vector<double> &yt,
          const std::string &xl, const std::string &yl, const std::string &title)
{
    cv::rectangle(img, p.r, {0, 0, 0}, 1);
    for (double x : xt) {
        const cv::Point a = p.map(x, p.y0);
        cv::line(img, a, {a.x, p.r.y}, {225, 225, 225}, 1);
        cv::line(img, a, {a.x, a.y - 5}, {0, 0, 0}, 1);
        char b[32];
        std::snprintf(b, sizeof b, "%g", x);
        text(img, b, {a.x - 10, a.y + 18});
    }
    for (double y : yt) {
        const cv::Point a = p.map(p.x0, y);
        cv::line(img, a, {p.r.x + p.r.width, a.y}, {225, 225, 225}, 1);
        char b[32];
        std::snprintf(b, sizeof b, "%g", y);
        text(img, b, {a.x - 48, a.y + 5});
    }
    cv::rectangle(img, p.r, {0, 0, 0}, 1);
    text(img, xl, {p.r.x + p.r.width / 2 - 60, p.r.y + p.r.height + 40}, 0.5);
    text(img, yl, {p.r.x - 55, p.r.y - 10}, 0.5);
    text(img, title, {p.r.x, p.r.y - 30}, 0.55);
}

struct Style {
    const char *method;
    const char *label;
    cv::Scalar col;
};
const Style kStyles[] = {{"crb", "Cramer-Rao bound", {0, 0, 0}},
                         {"starcal_fit", "starcal Gaussian fit (default)", {0, 0, 220}},
                         {"starcal_windowed", "starcal windowed CoG", {0, 160, 0}},
                         {"starcal_mean", "starcal thresholded mean", {200, 120, 0}},
                         {"opencv_moments", "OpenCV threshold+CC+moments", {160, 0, 160}},
                         {"sep_winpos", "SEP extract+winpos", {0, 140, 255}}};

void plot(const std::string &dir)
{
    std::vector<Row> rows = read_rows(dir + "/stats.csv");
    const std::vector<Row> sep = read_rows(dir + "/sep_stats.csv");
    rows.insert(rows.end(), sep.begin(), sep.end());
    cv::Mat img(620, 1300, CV_8UC3, cv::Scalar(255, 255, 255));
    text(img, "starcal centroid accuracy: simulated 16-bit frames, pixel-integrated Gaussian PSF, "
              "B = 20 e-/px, R = 5 e-, SNR = F/sqrt(F + 4 pi sigma^2 (B + R^2))",
         {20, 25}, 0.5);
    const Panel a{{90, 100, 520, 420}, 8, 250, 0.002, 1.0, true, true};
    axes(img, a, {10, 20, 50, 100, 200}, {0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1},
         "SNR", "RMS error per axis [px]", "error vs SNR, PSF sigma = 1.0 px (found stars)");
    const Panel b{{740, 100, 520, 420}, 0.5, 1.6, 0.8, 2.0, false, false};
    axes(img, b, {0.6, 0.8, 1.0, 1.2, 1.4, 1.6}, {0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0},
         "PSF sigma [px]", "RMS error / Cramer-Rao bound", "error vs PSF sigma, SNR = 50");
    cv::line(img, b.map(0.5, 1.2), b.map(1.6, 1.2), {120, 120, 120}, 1, cv::LINE_AA);
    text(img, "issue limit 1.2x", {b.map(1.3, 1.2).x, b.map(1.3, 1.2).y - 5}, 0.4, {90, 90, 90});
    int ly = 130;
    for (const Style &st : kStyles) {
        std::vector<cv::Point> pa, pb;
        for (const Row &r : rows) {
            if (r.method == std::string("starcal_fit") && std::string(st.method) == "crb") {
                if (std::fabs(r.sigma - 1.0) < 1e-9) pa.push_back(a.map(r.snr, r.crb));
                if (std::fabs(r.snr - 50) < 1e-9) pb.push_back(b.map(r.sigma, 1.0));
            }
            if (r.method != st.method || r.found < 0.5) continue;
            if (std::fabs(r.sigma - 1.0) < 1e-9) pa.push_back(a.map(r.snr, std::max(r.rms, 0.0021)));
            if (std::fabs(r.snr - 50) < 1e-9 && r.crb > 0)
                pb.push_back(b.map(r.sigma, std::min(std::max(r.rms / r.crb, 0.81), 1.99)));
        }
        if (pa.empty() && pb.empty()) continue;
        for (size_t i = 1; i < pa.size(); ++i) cv::line(img, pa[i - 1], pa[i], st.col, 2, cv::LINE_AA);
        for (size_t i = 1; i < pb.size(); ++i) cv::line(img, pb[i - 1], pb[i], st.col, 2, cv::LINE_AA);
        for (const auto &p : pa) cv::circle(img, p, 3, st.col, cv::FILLED, cv::LINE_AA);
        for (const auto &p : pb) cv::circle(img, p, 3, st.col, cv::FILLED, cv::LINE_AA);
        cv::line(img, {400, ly - 4}, {425, ly - 4}, st.col, 2, cv::LINE_AA);
        text(img, st.label, {430, ly}, 0.42);
        ly += 18;
    }
    const std::string out = dir + "/centroid_accuracy.png";
    cv::imwrite(out, img);
    std::printf("wrote %s\n", out.c_str());
}

}  // namespace

int main(int argc, char **argv)
{
    if (argc == 3 && std::string(argv[1]) == "--plot-only") {
        plot(argv[2]);
        return 0;
    }
    if (argc != 2) {
        std::fprintf(stderr, "usage: centroid_accuracy [--plot-only] OUTDIR\n");
        return 2;
    }
    const std::string dir = argv[1];
    ::mkdir(dir.c_str(), 0755);
    ::mkdir((dir + "/frames").c_str(), 0755);
    const csim::Noise noise;
    std::mt19937_64 gen(77);
    std::uniform_real_distribution<double> ph(-0.5, 0.5);
    const starcal_centroid_method_t methods[3] = {STARCAL_CENTROID_GAUSS_FIT, STARCAL_CENTROID_WINDOWED,
                                                  STARCAL_CENTROID_MEAN};
    const char *names[4] = {"starcal_fit", "starcal_windowed", "starcal_mean", "opencv_moments"};
    std::vector<std::unique_ptr<starcal_centroid_ctx_t>> ctx;
    for (auto m : methods) {
        ctx.push_back(std::make_unique<starcal_centroid_ctx_t>());
        starcal_centroid_config_t cfg;
        starcal_centroid_config_default(&cfg);
        cfg.method = m;
        if (starcal_centroid_init(ctx.back().get(), &cfg) != STARCAL_OK) return 1;
    }
    std::ofstream out(dir + "/stats.csv");
    out << "sigma_px,snr,method,found,rms_px,crb_px,bias_px,false_spots\n";
    for (double sg : kSigmas) {
        for (double snr : kSnrs) {
            const double flux = csim::flux_for_snr(snr, sg, noise);
            Acc acc[4];
            for (int fr = 0; fr < kFrames; ++fr) {
                std::vector<csim::Star> stars;
                for (int y = kSpacing / 2; y + kSpacing / 2 <= kH; y += kSpacing)
                    for (int x = kSpacing / 2; x + kSpacing / 2 <= kW; x += kSpacing)
                        stars.push_back({x + ph(gen), y + ph(gen), flux, sg});
                std::vector<uint16_t> img = csim::render(kW, kH, stars, noise, gen);
                char base[128];
                std::snprintf(base, sizeof base, "%s/frames/s%.1f_snr%03.0f_%d", dir.c_str(), sg, snr, fr);
                {
                    std::ofstream raw(std::string(base) + ".u16", std::ios::binary);
                    raw.write(reinterpret_cast<const char *>(img.data()),
                              static_cast<std::streamsize>(img.size() * 2));
                    std::ofstream tr(std::string(base) + ".csv");
                    tr << "u_px,v_px,flux_e,sigma_px,crb_u_px,crb_v_px,width,height\n";
                    for (const auto &s : stars) {
                        double cu, cv;
                        csim::crb(s, noise, &cu, &cv);
                        char l[256];
                        std::snprintf(l, sizeof l, "%.6f,%.6f,%.3f,%.3f,%.6g,%.6g,%d,%d\n", s.u, s.v,
                                      s.flux_e, s.sigma_px, cu, cv, kW, kH);
                        tr << l;
                    }
                }
                std::vector<std::vector<csim::Detection>> det(4);
                for (int k = 0; k < 3; ++k)
                    det[static_cast<size_t>(k)] = csim::run_starcal(ctx[static_cast<size_t>(k)].get(), img.data(), kW, kH, nullptr);
                const cv::Mat m(kH, kW, CV_16U, img.data());
                det[3] = csim::run_opencv(m, 5.0, 1);
                for (size_t k = 0; k < 4; ++k) {
                    std::vector<int> idx;
                    acc[k].n_false += csim::match(stars, det[k], kMatchPx, &idx);
                    for (size_t i = 0; i < stars.size(); ++i) {
                        double cu, cv;
                        csim::crb(stars[i], noise, &cu, &cv);
                        add(acc[k], stars[i], idx[i] >= 0 ? &det[k][static_cast<size_t>(idx[i])] : nullptr, cu, cv);
                    }
                }
            }
            for (size_t k = 0; k < 4; ++k) {
                const Acc &a = acc[k];
                char l[256];
                std::snprintf(l, sizeof l, "%.1f,%.0f,%s,%.4f,%.6f,%.6f,%.6f,%d\n", sg, snr, names[k],
                              double(a.found) / a.n, a.found ? std::sqrt(a.se / a.found) : 0.0,
                              std::sqrt(a.crb2 / a.n), a.found ? a.sum / a.found : 0.0, a.n_false);
                out << l;
            }
        }
    }
    out.close();
    std::printf("wrote %s/stats.csv\n", dir.c_str());
    {
        // 1 Mpx, 50 stars (SNR 50-200, sigma 0.8-1.5) + 50 hot pixels (300-30000 e-).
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
            const size_t p = static_cast<size_t>(pix(gen));
            img[p] = static_cast<uint16_t>(std::min(65535.0, img[p] + std::exp(lamp(gen))));
        }
        std::ofstream raw(dir + "/frames/hot_1mpx.u16", std::ios::binary);
        raw.write(reinterpret_cast<const char *>(img.data()), static_cast<std::streamsize>(img.size() * 2));
        std::ofstream tr(dir + "/frames/hot_1mpx.csv");
        tr << "u_px,v_px,flux_e,sigma_px,width,height\n";
        for (const auto &s : stars) tr << s.u << ',' << s.v << ',' << s.flux_e << ',' << s.sigma_px << ',' << W << ',' << H << '\n';
        const std::vector<csim::Detection> d0 = csim::run_starcal(ctx[0].get(), img.data(), W, H, nullptr);
        const cv::Mat m(H, W, CV_16U, img.data());
        const std::vector<csim::Detection> d1 = csim::run_opencv(m, 5.0, 1);
        std::vector<int> i0, i1;
        const int f0 = csim::match(stars, d0, kMatchPx, &i0), f1 = csim::match(stars, d1, kMatchPx, &i1);
        auto cnt = [](const std::vector<int> &v) { int n = 0; for (int i : v) n += i >= 0; return n; };
        std::printf("1 Mpx, 50 stars + 50 hot pixels: starcal found %d/50, false %d; OpenCV found %d/50, false %d\n",
                    cnt(i0), f0, cnt(i1), f1);
    }
    plot(dir);
    return 0;
}
