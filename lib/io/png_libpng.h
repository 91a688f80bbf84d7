// PNG decoding through libpng with its errors and warnings captured: the files the fast grey
// decoder (io/png_gray.h) declines (colour images, palettes, interlacing, damage). OpenImageIO
// decoded these before, but its PNG reader leaves libpng's default error handler in place,
// which prints "libpng error: ..." to stderr ahead of our own message.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>

namespace hdc::io {

// Pixels as stored, palettes and grey below 8 bits expanded (tRNS becomes an alpha channel):
// CV_8UC(n) or CV_16UC(n) (host byte order), n = 1..4 channels in the file's order (G, GA, RGB,
// RGBA). Throws IoError naming the file when it is not a PNG, is damaged or truncated (every
// chunk up to IEND must be intact), or is larger than 2^28 pixels.
cv::Mat read_png_libpng(const std::filesystem::path& path);

}  // namespace hdc::io
