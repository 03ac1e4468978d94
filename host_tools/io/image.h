// Frame image loading for frames.csv's `image` column (CONVENTIONS §5): 8- or 16-bit
// grayscale PNG, TIFF or JPEG; colour images are read as their luminance.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace starcal_io {

/// A grayscale image, row-major, no padding: pixel (u, v) is data[v * width + u].
struct Image16 {
    int width = 0;
    int height = 0;
    int bit_depth = 0;            ///< 8 or 16: the file's sample depth
    std::vector<uint16_t> data;   ///< 8-bit files keep their values 0..255
};

/// Reads an image with OpenCV (IMREAD_ANYDEPTH | IMREAD_ANYCOLOR). Colour (3 or 4
/// channels) is converted to luminance with OpenCV's BGR->GRAY weights (0.299 R + 0.587
/// G + 0.114 B), rounded, at the file's depth. Throws BadInput (dataset.h) with line 1,
/// column 1 when the file is missing, not a decodable image, or has another depth
/// (e.g. 32-bit float) or channel count.
Image16 load_image(const std::string &path);

}  // namespace starcal_io
