#include "io/normals_reader.h"

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <memory>
#include <system_error>

#include "io/error.h"

namespace hdc::io {
namespace {

namespace OIIO = OIIO_NAMESPACE;

std::string one_line(std::string message) {
  for (char& c : message)
    if (c == '\n') c = ' ';
  return message.empty() ? "unknown decoder error" : message;
}

// Opens `path`, checks its pixel type with `accept`, and reads its first three channels as
// `type` into a CV_<type>C3 Mat.
cv::Mat read_three_channels(const std::filesystem::path& path, OIIO::TypeDesc type, int cv_type,
                            bool (*accept)(const OIIO::ImageSpec&), const char* expected) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw IoError(path.string(), "file not found");
  auto input = OIIO::ImageInput::open(path.string());
  if (!input) throw IoError(path.string(), "cannot decode normals: " + one_line(OIIO::geterror()));
  const OIIO::ImageSpec spec = input->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.depth != 1 ||
      static_cast<long long>(spec.width) * spec.height > (1LL << 28))
    throw IoError(path.string(), "normals: not a 2-D image of a plausible size");
  if (!accept(spec))
    throw IoError(path.string(), std::string("normals: expected ") + expected + ", got " +
                                     std::to_string(spec.nchannels) + "-channel " +
                                     spec.format.c_str());
  cv::Mat out(spec.height, spec.width, cv_type);
  if (!input->read_image(0, 0, 0, 3, type, out.data))
    throw IoError(path.string(), "corrupt or truncated normals: " + one_line(input->geterror()));
  input->close();
  return out;
}

bool is_float_rgb(const OIIO::ImageSpec& spec) {
  const auto base = spec.format.basetype;
  return spec.nchannels >= 3 && (base == OIIO::TypeDesc::HALF || base == OIIO::TypeDesc::FLOAT ||
                                 base == OIIO::TypeDesc::DOUBLE);
}

bool is_u8_rgb(const OIIO::ImageSpec& spec) {
  return (spec.nchannels == 3 || spec.nchannels == 4) && spec.format == OIIO::TypeDesc::UINT8;
}

// A stored vector far from unit length is not a normal (background, sentinel, damage).
cv::Vec3f unit_or_none(float x, float y, float z) {
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) return {0, 0, 0};
  const double length = std::sqrt(double(x) * x + double(y) * y + double(z) * z);
  if (length < 0.5 || length > 1.5) return {0, 0, 0};
  return {static_cast<float>(x / length), static_cast<float>(y / length),
          static_cast<float>(z / length)};
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

cv::Mat read_cleargrasp_normals(const std::filesystem::path& path) {
  const cv::Mat stored = read_three_channels(path, OIIO::TypeDesc::FLOAT, CV_32FC3, is_float_rgb,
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
  const cv::Mat stored = read_three_channels(path, OIIO::TypeDesc::UINT8, CV_8UC3, is_u8_rgb,
                                             "an 8-bit 3-channel PNG");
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
  const std::filesystem::path gt = frame.sources.gt_depth;
  const std::string name = gt.filename().string();
  auto none = [&](const std::string& why) {
    if (reason) *reason = why;
    return std::filesystem::path();
  };
  if (gt.empty()) return none("the frame has no GT depth file to find its normals beside");
  if (frame.dataset == "cleargrasp") {
    const std::string real_suffix = "-opaque-depth-img.exr";
    const std::string synth_suffix = "-depth-rectified.exr";
    if (ends_with(name, real_suffix))
      return gt.parent_path() / (name.substr(0, name.size() - real_suffix.size()) + "-normals.exr");
    if (ends_with(name, synth_suffix))
      return gt.parent_path().parent_path() / "camera-normals" /
             (name.substr(0, name.size() - synth_suffix.size()) + "-cameraNormals.exr");
    return none("ClearGrasp GT depth file " + name + " has no known normals file beside it");
  }
  if (frame.dataset == "transcg") {
    const std::string suffix = "-gt.png";
    if (ends_with(name, suffix))
      return gt.parent_path() / (name.substr(0, name.size() - suffix.size()) + "-gt-sn.png");
    return none("TransCG GT depth file " + name + " has no known normals file beside it");
  }
  return none("dataset '" + frame.dataset + "' defines no GT normals");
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
    normals =
        frame.dataset == "transcg" ? read_transcg_normals(path) : read_cleargrasp_normals(path);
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
