// Test helper for tests/real: writes a 16-bit single-channel TIFF copy of an 8-bit PNG
// frame with OpenCV, values unchanged (0..255 in a 16-bit container, as a camera driver
// stores a low-bit-depth sensor), so that the same frame goes through the 16-bit path of
// the dataset reader and the centroiding.  Usage: real_png_to_tiff16 IN.png OUT.tif
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>

int main(int argc, char **argv)
{
    if (argc != 3) {
        std::fprintf(stderr, "usage: real_png_to_tiff16 IN.png OUT.tif\n");
        return 2;
    }
    const cv::Mat in = cv::imread(argv[1], cv::IMREAD_GRAYSCALE);
    if (in.empty() || in.depth() != CV_8U) {
        std::fprintf(stderr, "%s: not an 8-bit image\n", argv[1]);
        return 2;
    }
    cv::Mat out;
    in.convertTo(out, CV_16U);
    if (!cv::imwrite(argv[2], out)) {
        std::fprintf(stderr, "%s: cannot write\n", argv[2]);
        return 2;
    }
    const cv::Mat back = cv::imread(argv[2], cv::IMREAD_ANYDEPTH);
    if (back.depth() != CV_16U || back.channels() != 1 || cv::norm(back, out, cv::NORM_INF) != 0) {
        std::fprintf(stderr, "%s: 16-bit round trip failed\n", argv[2]);
        return 2;
    }
    return 0;
}
