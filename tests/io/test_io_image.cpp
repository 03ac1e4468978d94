// load_image: 16-bit TIFF and PNG, 8-bit PNG and JPEG, colour PNG as luminance, a real
// frame of /work/shared/real, and the refusals (missing, not an image, float samples).
// Test images are written here with OpenCV's imwrite from a known pattern; the real frame
// is checked against its dimensions in sensor.json and an independent 8-bit decode.
#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "io/dataset.h"
#include "io/image.h"
#include "io_test_util.h"

using io_test::check;

namespace {

constexpr int kW = 37;  // odd sizes catch row-stride mistakes
constexpr int kH = 23;
constexpr double kTolLumaDn = 1.0;   // OpenCV's fixed-point BGR->GRAY vs the formula
constexpr double kTolLuma16Dn = 2.0;  // the same at 16 bits (1.3 DN seen: 3e-5 relative)
constexpr double kTolJpegDn = 3.0;   // JPEG quality 100 on a smooth 8-bit ramp
int g_checks = 0;

uint16_t pattern16(int u, int v) { return static_cast<uint16_t>((u * 1777 + v * 2503 + 17) & 0xFFFF); }
uint8_t pattern8(int u, int v) { return static_cast<uint8_t>((u * 7 + v * 11) & 0xFF); }

void expect_exact(const starcal_io::Image16 &img, int depth, bool sixteen, const char *what)
{
    ++g_checks;
    bool ok = img.width == kW && img.height == kH && img.bit_depth == depth &&
              img.data.size() == static_cast<size_t>(kW * kH);
    for (int v = 0; ok && v < kH; ++v) {
        for (int u = 0; ok && u < kW; ++u) {
            const uint16_t want = sixteen ? pattern16(u, v) : pattern8(u, v);
            ok = img.data[static_cast<size_t>(v * kW + u)] == want;
        }
    }
    check(ok, what);
}

bool rejects(const std::string &path, const std::string &problem_part)
{
    try {
        (void)starcal_io::load_image(path);
    } catch (const starcal_io::BadInput &e) {
        return e.file() == path && e.problem().find(problem_part) != std::string::npos;
    }
    return false;
}

}  // namespace

int main()
{
    io_test::TempDir tmp("image");
    cv::Mat m16(kH, kW, CV_16UC1);
    cv::Mat m8(kH, kW, CV_8UC1);
    cv::Mat bgr(kH, kW, CV_8UC3);
    cv::Mat ramp(kH, kW, CV_8UC1);
    for (int v = 0; v < kH; ++v) {
        for (int u = 0; u < kW; ++u) {
            m16.at<uint16_t>(v, u) = pattern16(u, v);
            m8.at<uint8_t>(v, u) = pattern8(u, v);
            bgr.at<cv::Vec3b>(v, u) = cv::Vec3b(static_cast<uint8_t>(u * 6),
                                                static_cast<uint8_t>(v * 10),
                                                static_cast<uint8_t>(255 - u * 3));
            ramp.at<uint8_t>(v, u) = static_cast<uint8_t>(60 + u * 2 + v);
        }
    }
    cv::imwrite(tmp.file("a16.tif"), m16);
    cv::imwrite(tmp.file("a16.png"), m16);
    cv::imwrite(tmp.file("a8.png"), m8);
    cv::imwrite(tmp.file("a8.tif"), m8);
    cv::imwrite(tmp.file("colour.png"), bgr);
    cv::imwrite(tmp.file("ramp.jpg"), ramp, {cv::IMWRITE_JPEG_QUALITY, 100});

    expect_exact(starcal_io::load_image(tmp.file("a16.tif")), 16, true, "16-bit TIFF");
    expect_exact(starcal_io::load_image(tmp.file("a16.png")), 16, true, "16-bit PNG");
    expect_exact(starcal_io::load_image(tmp.file("a8.png")), 8, false, "8-bit PNG kept 0..255");
    expect_exact(starcal_io::load_image(tmp.file("a8.tif")), 8, false, "8-bit TIFF");

    const starcal_io::Image16 c = starcal_io::load_image(tmp.file("colour.png"));
    double worst = 0.0;
    for (int v = 0; v < kH; ++v) {
        for (int u = 0; u < kW; ++u) {
            const cv::Vec3b p = bgr.at<cv::Vec3b>(v, u);
            const double luma = 0.299 * p[2] + 0.587 * p[1] + 0.114 * p[0];  // ITU-R BT.601
            worst = std::fmax(worst, std::fabs(c.data[static_cast<size_t>(v * kW + u)] - luma));
        }
    }
    ++g_checks;
    check(c.width == kW && c.height == kH && c.bit_depth == 8 && worst <= kTolLumaDn,
          "colour PNG read as luminance (worst " + std::to_string(worst) + " DN)");

    // 16-bit colour and 8-bit colour with alpha.
    cv::Mat bgr16(kH, kW, CV_16UC3);
    cv::Mat bgra(kH, kW, CV_8UC4);
    for (int v = 0; v < kH; ++v) {
        for (int u = 0; u < kW; ++u) {
            bgr16.at<cv::Vec3w>(v, u) = cv::Vec3w(pattern16(u, v), pattern16(v, u),
                                                  static_cast<uint16_t>(u * 1000));
            const cv::Vec3b p = bgr.at<cv::Vec3b>(v, u);
            bgra.at<cv::Vec4b>(v, u) = cv::Vec4b(p[0], p[1], p[2], static_cast<uint8_t>(v));
        }
    }
    cv::imwrite(tmp.file("colour16.png"), bgr16);
    cv::imwrite(tmp.file("colour_alpha.png"), bgra);
    const starcal_io::Image16 c16 = starcal_io::load_image(tmp.file("colour16.png"));
    const starcal_io::Image16 ca = starcal_io::load_image(tmp.file("colour_alpha.png"));
    double worst16 = 0.0;
    double worst_a = 0.0;
    for (int v = 0; v < kH; ++v) {
        for (int u = 0; u < kW; ++u) {
            const cv::Vec3w p = bgr16.at<cv::Vec3w>(v, u);
            const double luma = 0.299 * p[2] + 0.587 * p[1] + 0.114 * p[0];
            worst16 = std::fmax(worst16,
                                std::fabs(c16.data[static_cast<size_t>(v * kW + u)] - luma));
            worst_a = std::fmax(worst_a, std::fabs(static_cast<double>(ca.data[static_cast<size_t>(v * kW + u)]) -
                                                   c.data[static_cast<size_t>(v * kW + u)]));
        }
    }
    g_checks += 2;
    check(c16.bit_depth == 16 && c16.width == kW && worst16 <= kTolLuma16Dn,
          "16-bit colour PNG read as 16-bit luminance (worst " + std::to_string(worst16) + " DN)");
    check(ca.bit_depth == 8 && ca.height == kH && worst_a == 0.0,
          "colour PNG with alpha: luminance of the colour, alpha ignored");

    const starcal_io::Image16 j = starcal_io::load_image(tmp.file("ramp.jpg"));
    worst = 0.0;
    for (int v = 0; v < kH; ++v) {
        for (int u = 0; u < kW; ++u) {
            worst = std::fmax(worst, std::fabs(j.data[static_cast<size_t>(v * kW + u)] -
                                               static_cast<double>(ramp.at<uint8_t>(v, u))));
        }
    }
    ++g_checks;
    check(j.width == kW && j.height == kH && j.bit_depth == 8 && worst <= kTolJpegDn,
          "8-bit JPEG (worst " + std::to_string(worst) + " DN)");

    // A real frame: the sizes of its sensor.json, values equal to a plain 8-bit decode.
    const std::string real = std::string(STARCAL_SHARED_DIR) + "/real/granasat";
    const starcal_io::Dataset ds = starcal_io::read_dataset(real);
    const std::string path = starcal_io::image_path(ds, ds.frames.front());
    const starcal_io::Image16 r = starcal_io::load_image(path);
    const cv::Mat ref = cv::imread(path, cv::IMREAD_GRAYSCALE);
    bool same = !ref.empty() && r.width == ref.cols && r.height == ref.rows;
    uint16_t peak = 0;
    for (int v = 0; same && v < r.height; ++v) {
        for (int u = 0; same && u < r.width; ++u) {
            const uint16_t x = r.data[static_cast<size_t>(v * r.width + u)];
            same = x == ref.at<uint8_t>(v, u);
            peak = std::max(peak, x);
        }
    }
    ++g_checks;
    check(same && r.width == ds.sensor.width && r.height == ds.sensor.height && r.bit_depth == 8 &&
              peak <= 255 && peak > 0,
          "real granasat frame " + path);

    // Refusals.
    cv::Mat f32(4, 4, CV_32FC1, cv::Scalar(0.5));
    cv::imwrite(tmp.file("float.tif"), f32);
    io_test::write_raw(tmp.file("not.png"), "this is text, not a PNG\n");
    g_checks += 3;
    check(rejects(tmp.file("missing.png"), "image file not found"), "missing image");
    check(rejects(tmp.file("not.png"), "cannot decode image"), "text file as image");
    check(rejects(tmp.file("float.tif"), "only 8- or 16-bit"), "32-bit float TIFF refused");
    return io_test::finish("test_io_image", g_checks);
}
