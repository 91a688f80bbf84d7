#include "io/normals_reader.h"

#include <opencv2/core.hpp>

#include <cmath>
#include <memory>
#include <system_error>

#include "io/dataset_registry.h"
#include "io/error.h"
#include "io/image_codec.h"
#include "io/png_libpng.h"

namespace hdc::io {
namespace {

using codec::Sample;

// Opens `path`, checks its sample type and channel count with `accept`, and reads its first three
// channels as `sample` into a CV_<type>C3 Mat. PNGs go through libpng, the rest through the
// general codec module.
cv::Mat read_three_channels(const std::filesystem::path& path, Sample sample, int cv_type,
                            bool (*accept)(Sample, int channels), const char* expected) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw IoError(path.string(), "file not found");
  if (has_png_extension(path)) {
    const cv::Mat png = read_png_libpng(path);
    const Sample stored = png.depth() == CV_16U ? Sample::u16 : Sample::u8;
    if (!accept(stored, png.channels()))
      throw IoError(path.string(), std::string("normals: expected ") + expected + ", got " +
                                       std::to_string(png.channels()) + "-channel " +
                                       (stored == Sample::u16 ? "uint16" : "uint8"));
    if (png.type() == cv_type) return png;
    cv::Mat out(png.size(), cv_type);
    const int from_to[] = {0, 0, 1, 1, 2, 2};
    cv::mixChannels(&png, 1, &out, 1, from_to, 3);
    return out;
  }
  auto input = open_with_codec(path, /*unassociated_alpha=*/false, "cannot decode normals");
  const codec::ImageInfo& spec = input->info();
  if (spec.width <= 0 || spec.height <= 0 || spec.depth != 1 ||
      static_cast<long long>(spec.width) * spec.height > (1LL << 28))
    throw IoError(path.string(), "normals: not a 2-D image of a plausible size");
  if (!accept(spec.sample, spec.channels))
    throw IoError(path.string(), std::string("normals: expected ") + expected + ", got " +
                                     std::to_string(spec.channels) + "-channel " +
                                     spec.sample_name);
  cv::Mat out(spec.height, spec.width, cv_type);
  std::string error;
  if (!input->read(0, 3, sample, out.data, error))
    throw IoError(path.string(), "corrupt or truncated normals: " + error);
  return out;
}

bool is_float_rgb(Sample sample, int channels) {
  return channels >= 3 && (sample == Sample::f16 || sample == Sample::f32 || sample == Sample::f64);
}

bool is_u8_rgb(Sample sample, int channels) {
  return (channels == 3 || channels == 4) && sample == Sample::u8;
}

// A stored vector far from unit length is not a normal (background, sentinel, damage).
cv::Vec3f unit_or_none(float x, float y, float z) {
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) return {0, 0, 0};
  const double length = std::sqrt(double(x) * x + double(y) * y + double(z) * z);
  if (length < 0.5 || length > 1.5) return {0, 0, 0};
  return {static_cast<float>(x / length), static_cast<float>(y / length),
          static_cast<float>(z / length)};
}

}  // namespace

cv::Mat read_cleargrasp_normals(const std::filesystem::path& path) {
  const cv::Mat stored = read_three_channels(path, Sample::f32, CV_32FC3, is_float_rgb,
                                             "a float or half EXR with 3 channels (R, G, B)");
  cv::Mat normals(stored.size(), CV_32FC3);
  for (int v = 0; v < stored.rows; ++v) {
    const auto* in = stored.ptr<cv::Vec3f>(v);
    auto* out = normals.ptr<cv::Vec3f>(v);
    for (int u = 0; u < stored.cols; ++u) {
      const cv::Vec3f& n = in[u];
      const bool sentinel = n[0] == -1.0f && n[1] == -1.0f && n[2] == -1.0f;
      out[u] = sentinel ? cv::Vec3f(0, 0, 0) : unit_or_none(n[0], -n[1], -n[2]);
    }
  }
  return normals;
}

cv::Mat read_transcg_normals(const std::filesystem::path& path) {
  const cv::Mat stored =
      read_three_channels(path, Sample::u8, CV_8UC3, is_u8_rgb, "an 8-bit 3-channel PNG");
  cv::Mat normals(stored.size(), CV_32FC3);
  for (int v = 0; v < stored.rows; ++v) {
    const auto* in = stored.ptr<cv::Vec3b>(v);
    auto* out = normals.ptr<cv::Vec3f>(v);
    for (int u = 0; u < stored.cols; ++u) {
      const cv::Vec3b& c = in[u];
      if (c[0] == 0 && c[1] == 0 && c[2] == 0) {
        out[u] = {0, 0, 0};
        continue;
      }
      // File R, G, B = nz, ny, nx.
      const auto decode = [](unsigned char b) { return static_cast<float>(b / 255.0 * 2.0 - 1.0); };
      out[u] = unit_or_none(decode(c[2]), decode(c[1]), decode(c[0]));
    }
  }
  return normals;
}

std::filesystem::path gt_normals_path(const Frame& frame, std::string* reason) {
  auto none = [&](const std::string& why) {
    if (reason) *reason = why;
    return std::filesystem::path();
  };
  if (frame.sources.gt_depth.empty())
    return none("the frame has no GT depth file to find its normals beside");
  // Where the files are is the reader's knowledge (its registration, io/dataset_registry.h).
  const DatasetReaderInfo* reader = dataset_reader(frame.dataset);
  if (!reader || !reader->gt_normals.path)
    return none("dataset '" + frame.dataset + "' defines no GT normals");
  return reader->gt_normals.path(frame, reason);
}

cv::Mat read_gt_normals(const Frame& frame, std::string* reason) {
  const auto path = gt_normals_path(frame, reason);
  if (path.empty()) return {};
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    if (reason) *reason = "no GT normals file (" + path.filename().string() + ")";
    return {};
  }
  cv::Mat normals;
  try {
    normals = dataset_reader(frame.dataset)->gt_normals.read(path);
  } catch (const IoError& e) {
    throw IoError(e.file(), e.problem(), frame.id, "gt_normals");
  }
  if (normals.size() != frame.size())
    throw IoError(path.string(),
                  "normals are " + std::to_string(normals.cols) + "x" +
                      std::to_string(normals.rows) + ", the frame is " +
                      std::to_string(frame.width()) + "x" + std::to_string(frame.height()),
                  frame.id, "gt_normals");
  return normals;
}

}  // namespace hdc::io
