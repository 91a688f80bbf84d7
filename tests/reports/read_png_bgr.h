// A PNG decoded as OpenCV's imread(IMREAD_COLOR) gives it (B, G, R; alpha dropped), through
// lib/io's libpng reader: the report tests need no OpenCV codecs (and none of the libraries they
// pull in, which every test process would load at start).
#pragma once

#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "io/png_libpng.h"

namespace hdc::test {

inline cv::Mat read_png_bgr(const std::filesystem::path& file) {
  const cv::Mat stored = io::read_png_libpng(file);
  cv::Mat bgr;
  cv::cvtColor(stored, bgr, stored.channels() == 4 ? cv::COLOR_RGBA2BGR : cv::COLOR_RGB2BGR);
  return bgr;
}

}  // namespace hdc::test
