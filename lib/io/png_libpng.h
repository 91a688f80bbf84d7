// PNG decoding and encoding through libpng with its errors and warnings captured: the files the
// fast grey decoder (io/png_gray.h) declines (colour images, palettes, interlacing, damage).
// OpenImageIO decoded these before, but its PNG reader leaves libpng's default error handler in
// place, which prints "libpng error: ..." to stderr ahead of our own message.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace hdc::io {

// Whether `path` ends in ".png" (any case): the files the readers give to libpng (grey depth and
// mask PNGs first to the faster decoder of io/png_gray.h) rather than to the general codec.
bool has_png_extension(const std::filesystem::path& path);

// Pixels as stored, palettes and grey below 8 bits expanded (tRNS becomes an alpha channel):
// CV_8UC(n) or CV_16UC(n) (host byte order), n = 1..4 channels in the file's order (G, GA, RGB,
// RGBA). Throws IoError naming the file when it is not a PNG, is damaged or truncated (every
// chunk up to IEND must be intact), or is larger than 2^28 pixels.
cv::Mat read_png_libpng(const std::filesystem::path& path);

// Width and height from the header, without decoding pixels. Throws IoError like the reader.
cv::Size read_png_size(const std::filesystem::path& path);

// Channel order of the pixels given to the encoder: R, G, B(, A) as PNG stores them, or OpenCV's
// B, G, R(, A).
enum class PngOrder { rgb, bgr };

// CV_8UC(n) or CV_16UC(n), n = 1..4 (grey, grey+alpha, colour, colour+alpha) -> PNG bytes
// (zlib's default level, libpng's adaptive filters). Throws IoError naming `named` for any other
// type or an encoder failure.
std::vector<unsigned char> encode_png(const cv::Mat& image, PngOrder order = PngOrder::rgb,
                                      const std::string& named = "PNG image");

// encode_png written atomically to `path` (temporary file + rename).
void write_png(const std::filesystem::path& path, const cv::Mat& image,
               PngOrder order = PngOrder::rgb);

}  // namespace hdc::io
