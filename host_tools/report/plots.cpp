// Report plots drawn with OpenCV primitives: a small axis helper maps data to pixels.
#include "report/plots.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace starcal_report {
namespace {

const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kGrey(170, 170, 170);
const cv::Scalar kBlue(200, 90, 20);
const cv::Scalar kRed(40, 40, 210);
const int kFont = cv::FONT_HERSHEY_SIMPLEX;

// A rectangular plot area with linear x/y axes; y grows downwards when flip_y is false
// (image coordinates: v down, as the detector is displayed).
struct Axes {
    cv::Rect area;
    double x0, x1, y0, y1;
    bool y_down;

    cv::Point map(double x, double y) const
    {
        const double fx = (x - x0) / (x1 - x0);
        const double fy = (y - y0) / (y1 - y0);
        const int px = area.x + static_cast<int>(std::lround(fx * area.width));
        const int py = y_down ? area.y + static_cast<int>(std::lround(fy * area.height))
                              : area.y + area.height -
                                    static_cast<int>(std::lround(fy * area.height));
        return {px, py};
    }
};

std::string fmt(double v)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

double nice_step(double span)
{
    const double raw = span / 5.0;
    const double p = std::pow(10.0, std::floor(std::log10(raw)));
    for (double m : {1.0, 2.0, 5.0, 10.0}) {
        if (m * p >= raw) return m * p;
    }
    return 10.0 * p;
}

void text(cv::Mat &img, const std::string &s, cv::Point at, double scale = 0.45,
          int thick = 1, bool centre = false)
{
    int base = 0;
    const cv::Size sz = cv::getTextSize(s, kFont, scale, thick, &base);
    if (centre) at.x -= sz.width / 2;
    cv::putText(img, s, at, kFont, scale, kBlack, thick, cv::LINE_AA);
}

void draw_axes(cv::Mat &img, const Axes &ax, const std::string &xlabel,
               const std::string &ylabel, const std::string &title)
{
    cv::rectangle(img, ax.area, kBlack, 1);
    const double sx = nice_step(ax.x1 - ax.x0);
    for (double x = std::ceil(ax.x0 / sx) * sx; x <= ax.x1 + 1e-9; x += sx) {
        const cv::Point p = ax.map(x, ax.y_down ? ax.y1 : ax.y0);
        cv::line(img, p, p + cv::Point(0, 5), kBlack, 1);
        text(img, fmt(x), p + cv::Point(0, 20), 0.4, 1, true);
    }
    const double sy = nice_step(ax.y1 - ax.y0);
    for (double y = std::ceil(ax.y0 / sy) * sy; y <= ax.y1 + 1e-9; y += sy) {
        const cv::Point p = ax.map(ax.x0, y);
        cv::line(img, p, p - cv::Point(5, 0), kBlack, 1);
        text(img, fmt(y), p + cv::Point(-55, 5), 0.4);
    }
    text(img, xlabel, {ax.area.x + ax.area.width / 2, ax.area.y + ax.area.height + 42}, 0.5, 1,
         true);
    // Vertical label drawn horizontally above the y axis (OpenCV has no rotated text).
    text(img, ylabel, {ax.area.x - 60, ax.area.y - 10}, 0.5);
    text(img, title, {ax.area.x + ax.area.width / 2, ax.area.y - 32}, 0.6, 1, true);
}

void save(const std::string &path, const cv::Mat &img)
{
    if (!cv::imwrite(path, img)) throw std::runtime_error("cannot write plot " + path);
}

double rms(const std::vector<ResidualVector> &r)
{
    double s = 0.0;
    for (const auto &e : r) s += e.du_px * e.du_px + e.dv_px * e.dv_px;
    return r.empty() ? 0.0 : std::sqrt(s / static_cast<double>(r.size()));
}

}  // namespace

void plot_residual_maps(const std::string &path, const std::vector<ResidualVector> &before,
                        const std::vector<ResidualVector> &after, int width_px, int height_px,
                        double gain)
{
    const int panel = 560;
    cv::Mat img(panel + 150, 2 * panel + 190, CV_8UC3, cv::Scalar(255, 255, 255));
    const std::vector<ResidualVector> *sets[2] = {&before, &after};
    const char *names[2] = {"before calibration", "after calibration"};
    for (int k = 0; k < 2; ++k) {
        const std::vector<ResidualVector> &set = *sets[k];
        double g = gain;
        if (g <= 0.0) {
            // Make the RMS residual about 3 % of the detector width.
            const double r = std::max(rms(set), 1e-6);
            g = 0.03 * width_px / r;
        }
        Axes ax{cv::Rect(90 + k * (panel + 80), 70, panel, panel), 0.0, width_px - 1.0, 0.0,
                height_px - 1.0, true};
        char title[160];
        std::snprintf(title, sizeof title, "Residuals %s (RMS %.4f px, arrows x%.0f)", names[k],
                      rms(set), g);
        draw_axes(img, ax, "u [px]", "v [px]", title);
        for (const auto &e : set) {
            const cv::Point a = ax.map(e.u_px, e.v_px);
            const cv::Point b = ax.map(e.u_px + g * e.du_px, e.v_px + g * e.dv_px);
            cv::arrowedLine(img, a, b, k == 0 ? kRed : kBlue, 1, cv::LINE_AA, 0, 0.2);
        }
    }
    save(path, img);
}

void plot_coverage(const std::string &path, const std::vector<Point2> &single_frame,
                   const std::vector<Point2> &correlated, int width_px, int height_px)
{
    const int panel = 560;
    cv::Mat img(panel + 150, 2 * panel + 190, CV_8UC3, cv::Scalar(255, 255, 255));
    const std::vector<Point2> *sets[2] = {&single_frame, &correlated};
    for (int k = 0; k < 2; ++k) {
        Axes ax{cv::Rect(90 + k * (panel + 80), 70, panel, panel), 0.0, width_px - 1.0, 0.0,
                height_px - 1.0, true};
        char title[160];
        std::snprintf(title, sizeof title, "%s: %zu star images",
                      k == 0 ? "Single frame" : "Correlated frame", sets[k]->size());
        draw_axes(img, ax, "u [px]", "v [px]", title);
        const int radius = k == 0 ? 4 : 1;
        for (const auto &p : *sets[k]) {
            cv::circle(img, ax.map(p.u_px, p.v_px), radius, k == 0 ? kRed : kBlue,
                       k == 0 ? 2 : cv::FILLED, cv::LINE_AA);
        }
    }
    save(path, img);
}

void plot_residual_histograms(const std::string &path, const std::vector<double> &du_px,
                              const std::vector<double> &dv_px)
{
    const int pw = 520, ph = 360;
    cv::Mat img(ph + 150, 2 * pw + 190, CV_8UC3, cv::Scalar(255, 255, 255));
    const std::vector<double> *sets[2] = {&du_px, &dv_px};
    const char *axis[2] = {"u", "v"};
    for (int k = 0; k < 2; ++k) {
        const std::vector<double> &d = *sets[k];
        double s2 = 0.0, lim = 1e-6;
        for (double x : d) {
            s2 += x * x;
            lim = std::max(lim, std::fabs(x));
        }
        const double r = d.empty() ? 0.0 : std::sqrt(s2 / static_cast<double>(d.size()));
        lim = std::min(lim, 5.0 * std::max(r, 1e-6));
        const int nb = 41;
        std::vector<int> counts(nb, 0);
        for (double x : d) {
            int b = static_cast<int>(std::floor((x + lim) / (2.0 * lim) * nb));
            b = std::clamp(b, 0, nb - 1);
            ++counts[static_cast<size_t>(b)];
        }
        const int cmax = std::max(1, *std::max_element(counts.begin(), counts.end()));
        Axes ax{cv::Rect(90 + k * (pw + 80), 70, pw, ph), -lim, lim, 0.0, cmax * 1.1, false};
        char title[160];
        std::snprintf(title, sizeof title, "Residual %s: RMS %.4f px, n = %zu", axis[k], r,
                      d.size());
        draw_axes(img, ax, std::string("residual ") + axis[k] + " [px]", "star images", title);
        for (int b = 0; b < nb; ++b) {
            const double xa = -lim + 2.0 * lim * b / nb;
            const double xb = -lim + 2.0 * lim * (b + 1) / nb;
            cv::rectangle(img, ax.map(xa, counts[static_cast<size_t>(b)]), ax.map(xb, 0.0),
                          kBlue, cv::FILLED);
            cv::rectangle(img, ax.map(xa, counts[static_cast<size_t>(b)]), ax.map(xb, 0.0),
                          kBlack, 1);
        }
    }
    save(path, img);
}

void plot_correlation(const std::string &path, const std::vector<std::string> &names,
                      const std::vector<std::vector<double>> &corr)
{
    const int n = static_cast<int>(names.size());
    const int cell = std::max(34, 560 / std::max(n, 1));
    const int left = 110, top = 90;
    cv::Mat img(top + n * cell + 90, left + n * cell + 150, CV_8UC3, cv::Scalar(255, 255, 255));
    text(img, "Parameter correlation matrix (-1 blue .. +1 red)",
         {left + n * cell / 2, 40}, 0.6, 1, true);
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
            const double c = std::clamp(corr[static_cast<size_t>(i)][static_cast<size_t>(j)], -1.0, 1.0);
            const int a = static_cast<int>(std::lround(255.0 * (1.0 - std::fabs(c))));
            const cv::Scalar col = c >= 0 ? cv::Scalar(a, a, 255) : cv::Scalar(255, a, a);
            const cv::Rect r(left + j * cell, top + i * cell, cell, cell);
            cv::rectangle(img, r, col, cv::FILLED);
            cv::rectangle(img, r, kGrey, 1);
            char buf[16];
            std::snprintf(buf, sizeof buf, "%.2f", c);
            text(img, buf, {r.x + cell / 2, r.y + cell / 2 + 4}, 0.3, 1, true);
        }
        text(img, names[static_cast<size_t>(i)], {8, top + i * cell + cell / 2 + 4}, 0.4);
        text(img, names[static_cast<size_t>(i)], {left + i * cell + cell / 2, top - 8}, 0.35, 1, true);
    }
    save(path, img);
}

}  // namespace starcal_report
