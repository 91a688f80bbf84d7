// A fast decoder for the PNGs that make up most of a dataset's bytes: greyscale 8-bit (masks)
// and 16-bit (depth) images and 8-bit RGB (colour), inflated with libdeflate (about 2-3x zlib's
// speed) and unfiltered here. It decodes only well-formed, non-interlaced PNGs of these kinds
// without transparency or palette and declines everything else, so the readers in io/image.h
// fall back to libpng, which then decodes the file or gives the error message; both paths
// produce the same pixels.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>

namespace hdc::io {

// Decodes `path` into `out` (CV_8UC1 for bit_depth 8, CV_16UC1 for 16) if it is a PNG of exactly
// that kind: signature, IHDR colour type 0 (grey) with this bit depth, no interlacing, no tRNS,
// every chunk's CRC correct, the zlib stream (and its Adler-32) intact and of exactly the image's
// size, filter types 0-4, and an IEND. Returns false, leaving `out` untouched, for any other file
// (including a missing or unreadable one); never throws for bad input.
bool read_gray_png(const std::filesystem::path& path, int bit_depth, cv::Mat& out);

// The same decoding fused with the conversions io/image.h applies:
//  - a 16-bit grey PNG -> CV_32FC1 float(value) / units_per_metre, one correctly rounded float
//    division per pixel (io::DepthUnits: what numpy's float32 division gives);
//  - an 8-bit grey PNG -> CV_8UC1 mask, nonzero -> 255.
bool read_png_depth(const std::filesystem::path& path, float units_per_metre, cv::Mat& metres);
bool read_png_mask(const std::filesystem::path& path, cv::Mat& mask);

// An 8-bit RGB PNG (IHDR colour type 2, otherwise as read_gray_png) -> CV_8UC3 in R, G, B order.
bool read_png_rgb(const std::filesystem::path& path, cv::Mat& rgb);

}  // namespace hdc::io
