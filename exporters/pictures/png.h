// PNG images (libpng): previews of frames and contact sheets.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace blobflow {

/// An 8-bit sRGB image, rows top to bottom, 3 bytes (r, g, b) per pixel.
struct RgbImage {
    int width = 0;
    int height = 0;
    std::vector<uint8_t> pixels;  ///< width * height * 3 bytes

    RgbImage() = default;
    RgbImage(int w, int h, uint8_t r = 0, uint8_t g = 0, uint8_t b = 0);
    uint8_t* at(int x, int y) { return &pixels[(size_t(y) * size_t(width) + size_t(x)) * 3]; }
    const uint8_t* at(int x, int y) const {
        return &pixels[(size_t(y) * size_t(width) + size_t(x)) * 3];
    }
};

/// Writes the image as an 8-bit RGB PNG, atomically.
/// @throw std::invalid_argument for an empty image or one whose pixels do not match its size;
///        IoError if libpng cannot write the file (the target is then left as it was).
void writePng(const std::string& path, const RgbImage& image);

/// Reads a PNG of any colour type, converted to 8-bit RGB (alpha composited on black).
/// @throw IoError if the file is missing or not a PNG libpng can decode.
RgbImage readPng(const std::string& path);

}  // namespace blobflow
