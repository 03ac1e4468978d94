// frames.csv images through OpenCV (see image.h).
#include "io/image.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/dataset.h"
#include "io/fs_util.h"

namespace starcal_io {

Image16 load_image(const std::string &path)
{
    if (!file_exists(path)) throw BadInput(path, 1, 1, "image file not found");
    cv::Mat m;
    try {
        m = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
    } catch (const cv::Exception &e) {
        throw BadInput(path, 1, 1, std::string("cannot decode image: ") + e.what());
    }
    if (m.empty()) throw BadInput(path, 1, 1, "cannot decode image (not a PNG, TIFF or JPEG?)");
    if (m.depth() != CV_8U && m.depth() != CV_16U) {
        throw BadInput(path, 1, 1, "unsupported sample type: only 8- or 16-bit images");
    }
    cv::Mat gray;
    switch (m.channels()) {
    case 1:
        gray = m;
        break;
    case 3:
        cv::cvtColor(m, gray, cv::COLOR_BGR2GRAY);
        break;
    case 4:
        cv::cvtColor(m, gray, cv::COLOR_BGRA2GRAY);
        break;
    default:
        throw BadInput(path, 1, 1,
                       "unsupported channel count " + std::to_string(m.channels()));
    }
    Image16 img;
    img.width = gray.cols;
    img.height = gray.rows;
    img.bit_depth = gray.depth() == CV_8U ? 8 : 16;
    img.data.resize(static_cast<size_t>(img.width) * static_cast<size_t>(img.height));
    for (int v = 0; v < img.height; ++v) {
        uint16_t *dst = img.data.data() + static_cast<size_t>(v) * static_cast<size_t>(img.width);
        if (img.bit_depth == 8) {
            const uint8_t *src = gray.ptr<uint8_t>(v);
            for (int u = 0; u < img.width; ++u) dst[u] = src[u];
        } else {
            const uint16_t *src = gray.ptr<uint16_t>(v);
            for (int u = 0; u < img.width; ++u) dst[u] = src[u];
        }
    }
    return img;
}

}  // namespace starcal_io
