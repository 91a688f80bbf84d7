// Internal to lib/io: shared pieces of the synthetic dataset writers.
#pragma once

#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <string>

#include "io/error.h"
#include "io/synth.h"

namespace hdc::io::synth::detail {

inline void check_options(const SynthOptions& o, const std::filesystem::path& out) {
  if (o.scenes < 1 || o.scenes > 1000) throw IoError(out.string(), "--scenes must be in 1..1000");
  if (o.perspectives < 1 || o.perspectives > 1000)
    throw IoError(out.string(), "--perspectives must be in 1..1000");
  if (o.width < 16 || o.height < 16 || o.width > 4096 || o.height > 4096)
    throw IoError(out.string(), "--width/--height must be in 16..4096");
}

// Depth as a reader decodes it from a uint16 file at `units_per_metre` (round, then scale).
inline cv::Mat quantise_units(const cv::Mat& metres, double units_per_metre) {
  cv::Mat coded(metres.size(), CV_16UC1);
  for (int y = 0; y < metres.rows; ++y)
    for (int x = 0; x < metres.cols; ++x) {
      const float m = metres.at<float>(y, x);
      coded.at<std::uint16_t>(y, x) =
          std::isfinite(m) && m > 0
              ? static_cast<std::uint16_t>(std::min(65535.0, std::round(m * units_per_metre)))
              : 0;
    }
  cv::Mat decoded;
  coded.convertTo(decoded, CV_32F, 1.0 / units_per_metre);
  return decoded;
}

// Depth as stored in a half-float EXR (NaN stays NaN).
inline cv::Mat quantise_half(const cv::Mat& metres) {
  cv::Mat half, back;
  metres.convertTo(half, CV_16F);
  half.convertTo(back, CV_32F);
  return back;
}

inline std::string frame_number(int n) {
  char buffer[16];
  std::snprintf(buffer, sizeof buffer, "%09d", n);
  return buffer;
}

// Normals as an 8-bit image: (n + 1) / 2 * 255 per component.
inline cv::Mat normals_to_8bit(const cv::Mat& normals, bool reversed_channels) {
  cv::Mat out(normals.size(), CV_8UC3);
  for (int y = 0; y < normals.rows; ++y)
    for (int x = 0; x < normals.cols; ++x) {
      const cv::Vec3f n = normals.at<cv::Vec3f>(y, x);
      for (int c = 0; c < 3; ++c) {
        const float v = n[reversed_channels ? 2 - c : c];
        out.at<cv::Vec3b>(y, x)[c] =
            static_cast<std::uint8_t>(std::lround(std::clamp((v + 1.0f) * 0.5f, 0.0f, 1.0f) * 255));
      }
    }
  return out;
}

}  // namespace hdc::io::synth::detail
