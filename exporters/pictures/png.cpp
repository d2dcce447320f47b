#include "exporters/pictures/png.h"

#include "core/atomic_file.h"
#include "core/io_error.h"

#include <png.h>

#include <cstring>
#include <stdexcept>

namespace blobflow {

RgbImage::RgbImage(int w, int h, uint8_t r, uint8_t g, uint8_t b) : width(w), height(h) {
    pixels.resize(size_t(w) * size_t(h) * 3);
    for (size_t i = 0; i < pixels.size(); i += 3) {
        pixels[i] = r;
        pixels[i + 1] = g;
        pixels[i + 2] = b;
    }
}

void writePng(const std::string& path, const RgbImage& image) {
    if (image.width <= 0 || image.height <= 0 ||
        image.pixels.size() != size_t(image.width) * size_t(image.height) * 3)
        throw std::invalid_argument("writePng: " + path + ": image of " +
                                    std::to_string(image.width) + " x " +
                                    std::to_string(image.height) + " with " +
                                    std::to_string(image.pixels.size()) + " bytes");
    // libpng's simplified API (1.6): no setjmp, errors come back in image.message.
    png_image png;
    std::memset(&png, 0, sizeof png);
    png.version = PNG_IMAGE_VERSION;
    png.width = static_cast<png_uint_32>(image.width);
    png.height = static_cast<png_uint_32>(image.height);
    png.format = PNG_FORMAT_RGB;
    AtomicFile file(path);
    if (!png_image_write_to_file(&png, file.tempPath().c_str(), 0, image.pixels.data(), 0, nullptr))
        throw IoError(path + ": cannot write PNG: " + png.message);
    png_image_free(&png);
    file.commit();
}

RgbImage readPng(const std::string& path) {
    png_image png;
    std::memset(&png, 0, sizeof png);
    png.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&png, path.c_str()))
        throw IoError(path + ": cannot read PNG: " + png.message);
    png.format = PNG_FORMAT_RGB;
    RgbImage image;
    image.width = static_cast<int>(png.width);
    image.height = static_cast<int>(png.height);
    image.pixels.resize(PNG_IMAGE_SIZE(png));
    png_color black{0, 0, 0};
    if (!png_image_finish_read(&png, &black, image.pixels.data(), 0, nullptr)) {
        const std::string message = png.message;
        png_image_free(&png);
        throw IoError(path + ": cannot decode PNG: " + message);
    }
    return image;
}

}  // namespace blobflow
