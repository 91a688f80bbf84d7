#include "io/image.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>

#include "io/atomic_file.h"
#include "io/error.h"
#include "io/image_codec.h"
#include "io/path_checks.h"
#include "io/png_gray.h"
#include "io/png_libpng.h"

namespace hdc::io {
namespace {

using codec::Sample;

struct OpenedImage {
  std::unique_ptr<codec::Reader> input;
  codec::ImageInfo spec;
};

// Formats other than PNG, through the general codec module (io/image_codec.h).
OpenedImage open_image(const std::filesystem::path& path) {
  require_regular_file(path);
  OpenedImage image;
  // Keep stored values as they are: without this OpenImageIO premultiplies RGB by alpha.
  image.input = open_with_codec(path, /*unassociated_alpha=*/true, "cannot decode image");
  image.spec = image.input->info();
  const auto& spec = image.spec;
  if (spec.width <= 0 || spec.height <= 0 || spec.channels <= 0 || spec.depth != 1)
    throw IoError(path.string(), "not a 2-D image");
  if (static_cast<long long>(spec.width) * spec.height > (1LL << 28))
    throw IoError(path.string(), "image too large (" + std::to_string(spec.width) + "x" +
                                     std::to_string(spec.height) + ")");
  return image;
}

std::string describe(const codec::ImageInfo& spec) {
  return std::to_string(spec.channels) + "-channel " + spec.sample_name;
}

// Reads channels [chbegin, chend) into a contiguous Mat of the matching type.
void read_channels(OpenedImage& image, const std::filesystem::path& path, int chbegin, int chend,
                   Sample type, cv::Mat& out) {
  std::string error;
  if (!image.input->read(chbegin, chend, type, out.data, error))
    throw IoError(path.string(), "corrupt or truncated image: " + error);
}

// Writes `pixels` (continuous, `given` per channel) atomically, in the format the extension
// names.
void write_image(const std::filesystem::path& path, codec::WriteSpec spec, const void* pixels) {
  AtomicFile file(path);
  write_with_codec(file.temp_path(), path, spec, pixels);
  file.commit();
}

codec::WriteSpec write_spec(const cv::Mat& m, int channels, Sample stored, Sample given,
                            std::string compression = {}) {
  codec::WriteSpec spec;
  spec.width = m.cols;
  spec.height = m.rows;
  spec.channels = channels;
  spec.stored = stored;
  spec.given = given;
  spec.compression = std::move(compression);
  return spec;
}

// Units usable as a float divisor: positive and finite in float.
bool valid_units(DepthUnits units) {
  const auto divisor = static_cast<float>(units.units_per_metre);
  return divisor > 0.0f && std::isfinite(divisor);
}

void check_depth_units(DepthUnits units, const std::filesystem::path& path) {
  if (!valid_units(units))
    throw IoError(path.string(),
                  "invalid depth units per metre " + std::to_string(units.units_per_metre));
}

// nonzero -> 255, in place (CV_8UC1).
void binarise_mask(cv::Mat& mask) {
  for (int row = 0; row < mask.rows; ++row) {
    std::uint8_t* p = mask.ptr<std::uint8_t>(row);
    for (int col = 0; col < mask.cols; ++col) p[col] = p[col] ? 255 : 0;
  }
}

void require(const cv::Mat& mat, int type, const std::filesystem::path& path, const char* what) {
  if (mat.empty() || mat.type() != type)
    throw IoError(path.string(), std::string("cannot write: ") + what);
}

// "3-channel uint16", as describe() says it for OpenImageIO's files.
std::string describe(const cv::Mat& m) {
  return std::to_string(m.channels()) + "-channel " + (m.depth() == CV_16U ? "uint16" : "uint8");
}

}  // namespace

cv::Mat read_rgb(const std::filesystem::path& path) {
  if (has_png_extension(path)) {
    require_regular_file(path);  // before the fast path opens it (a FIFO would block)
    if (cv::Mat rgb; read_png_rgb(path, rgb)) return rgb;
    cv::Mat png = read_png_libpng(path);
    if (png.depth() != CV_8U || png.channels() < 3)
      throw IoError(path.string(),
                    "expected an 8-bit RGB image (3 or 4 channels), got " + describe(png));
    if (png.channels() == 3) return png;
    cv::Mat rgb(png.size(), CV_8UC3);
    const int from_to[] = {0, 0, 1, 1, 2, 2};
    cv::mixChannels(&png, 1, &rgb, 1, from_to, 3);
    return rgb;
  }
  OpenedImage image = open_image(path);
  const auto& spec = image.spec;
  if (spec.sample != Sample::u8 || (spec.channels != 3 && spec.channels != 4))
    throw IoError(path.string(),
                  "expected an 8-bit RGB image (3 or 4 channels), got " + describe(spec));
  cv::Mat rgb(spec.height, spec.width, CV_8UC3);
  read_channels(image, path, 0, 3, Sample::u8, rgb);
  return rgb;
}

cv::Mat read_depth(const std::filesystem::path& path, DepthUnits units, std::size_t* non_finite) {
  require_regular_file(path);  // before the fast path opens it (a FIFO would block)
  // Invalid units are reported by the OpenImageIO path (after the file's own problems).
  if (cv::Mat depth; valid_units(units) && has_png_extension(path) &&
                     read_png_depth(path, static_cast<float>(units.units_per_metre), depth)) {
    if (non_finite) *non_finite = 0;
    return depth;
  }
  if (has_png_extension(path)) {
    const cv::Mat png = read_png_libpng(path);
    if (png.depth() == CV_8U)
      throw IoError(path.string(),
                    "8-bit image where 16-bit depth is expected (" + describe(png) + ")");
    if (png.channels() != 1)
      throw IoError(path.string(), "expected a 1-channel 16-bit depth image, got " + describe(png));
    check_depth_units(units, path);
    const auto divisor = static_cast<float>(units.units_per_metre);
    cv::Mat depth(png.size(), CV_32FC1);
    for (int row = 0; row < png.rows; ++row) {
      const std::uint16_t* src = png.ptr<std::uint16_t>(row);
      float* dst = depth.ptr<float>(row);
      for (int col = 0; col < png.cols; ++col) dst[col] = static_cast<float>(src[col]) / divisor;
    }
    if (non_finite) *non_finite = 0;
    return depth;
  }
  OpenedImage image = open_image(path);
  const auto& spec = image.spec;
  cv::Mat depth(spec.height, spec.width, CV_32FC1);
  std::size_t bad = 0;
  const Sample basetype = spec.sample;
  if (basetype == Sample::u16) {
    if (spec.channels != 1)
      throw IoError(path.string(),
                    "expected a 1-channel 16-bit depth image, got " + describe(spec));
    check_depth_units(units, path);
    cv::Mat raw(spec.height, spec.width, CV_16UC1);
    read_channels(image, path, 0, 1, Sample::u16, raw);
    // The same correctly rounded float division as the fast PNG path (not convertTo's multiply).
    const auto divisor = static_cast<float>(units.units_per_metre);
    for (int row = 0; row < raw.rows; ++row) {
      const std::uint16_t* src = raw.ptr<std::uint16_t>(row);
      float* dst = depth.ptr<float>(row);
      for (int col = 0; col < raw.cols; ++col) dst[col] = static_cast<float>(src[col]) / divisor;
    }
  } else if (basetype == Sample::f16 || basetype == Sample::f32 || basetype == Sample::f64) {
    int channel = 0;
    const int r = spec.channel_r;
    const int y = spec.channel_y;
    if (r >= 0)
      channel = r;
    else if (y >= 0)
      channel = y;
    read_channels(image, path, channel, channel + 1, Sample::f32, depth);
    for (int row = 0; row < depth.rows; ++row) {
      float* p = depth.ptr<float>(row);
      for (int col = 0; col < depth.cols; ++col) {
        if (!std::isfinite(p[col])) {
          ++bad;
          p[col] = 0.0f;
        } else if (p[col] < 0.0f) {
          p[col] = 0.0f;
        }
      }
    }
  } else if (basetype == Sample::u8) {
    throw IoError(path.string(),
                  "8-bit image where 16-bit depth is expected (" + describe(spec) + ")");
  } else {
    throw IoError(path.string(), "unsupported depth pixel format (" + describe(spec) +
                                     "); expected 16-bit PNG or half/float EXR");
  }
  if (non_finite) *non_finite = bad;
  return depth;
}

cv::Mat read_mask(const std::filesystem::path& path) {
  require_regular_file(path);  // before the fast path opens it (a FIFO would block)
  if (cv::Mat mask; has_png_extension(path) && read_png_mask(path, mask)) return mask;
  if (has_png_extension(path)) {
    const cv::Mat png = read_png_libpng(path);
    if (png.depth() != CV_8U)
      throw IoError(path.string(), "expected an 8-bit mask, got " + describe(png));
    cv::Mat mask(png.size(), CV_8UC1);
    const int from_to[] = {0, 0};
    cv::mixChannels(&png, 1, &mask, 1, from_to, 1);
    binarise_mask(mask);
    return mask;
  }
  OpenedImage image = open_image(path);
  const auto& spec = image.spec;
  if (spec.sample != Sample::u8)
    throw IoError(path.string(), "expected an 8-bit mask, got " + describe(spec));
  cv::Mat mask(spec.height, spec.width, CV_8UC1);
  read_channels(image, path, 0, 1, Sample::u8, mask);
  binarise_mask(mask);
  return mask;
}

cv::Mat read_float_channel_r(const std::filesystem::path& path) {
  OpenedImage image = open_image(path);
  const auto& spec = image.spec;
  if (spec.sample != Sample::f16 && spec.sample != Sample::f32 && spec.sample != Sample::f64)
    throw IoError(path.string(), "expected a half/float image, got " + describe(spec));
  if (spec.channel_r < 0) throw IoError(path.string(), "no channel named R", "", "R");
  cv::Mat out(spec.height, spec.width, CV_32FC1);
  read_channels(image, path, spec.channel_r, spec.channel_r + 1, Sample::f32, out);
  return out;
}

cv::Mat read_label_png(const std::filesystem::path& path) {
  require_regular_file(path);
  if (!has_png_extension(path)) throw IoError(path.string(), "expected a PNG label image");
  const cv::Mat png = read_png_libpng(path);
  if (png.channels() != 1)
    throw IoError(path.string(),
                  "expected a 1-channel 8- or 16-bit label image, got " + describe(png));
  cv::Mat labels;
  png.convertTo(labels, CV_32S);  // exact: every 8/16-bit value is an int32
  return labels;
}

cv::Size read_image_size(const std::filesystem::path& path) {
  if (has_png_extension(path)) {
    require_regular_file(path);
    return read_png_size(path);
  }
  OpenedImage image = open_image(path);
  return {image.spec.width, image.spec.height};
}

void write_depth_png16(const std::filesystem::path& path, const cv::Mat& metres,
                       double units_per_metre) {
  require(metres, CV_32FC1, path, "depth must be a non-empty CV_32FC1 image");
  cv::Mat coded(metres.size(), CV_16UC1);
  for (int row = 0; row < metres.rows; ++row) {
    const float* src = metres.ptr<float>(row);
    auto* dst = coded.ptr<std::uint16_t>(row);
    for (int col = 0; col < metres.cols; ++col) {
      const double v = src[col];
      if (!std::isfinite(v) || v <= 0.0) {
        dst[col] = 0;
        continue;
      }
      const double units = std::round(v * units_per_metre);
      if (units > std::numeric_limits<std::uint16_t>::max())
        throw IoError(path.string(),
                      "depth " + std::to_string(v) + " m does not fit a 16-bit PNG at this unit");
      dst[col] = static_cast<std::uint16_t>(units);
    }
  }
  if (has_png_extension(path)) {
    write_png(path, coded);
    return;
  }
  write_image(path, write_spec(coded, 1, Sample::u16, Sample::u16), coded.data);
}

void write_depth_exr(const std::filesystem::path& path, const cv::Mat& metres, bool half) {
  require(metres, CV_32FC1, path, "depth must be a non-empty CV_32FC1 image");
  cv::Mat rgb;
  cv::Mat planes[] = {metres, metres, metres};
  cv::merge(planes, 3, rgb);
  write_image(path, write_spec(rgb, 3, half ? Sample::f16 : Sample::f32, Sample::f32, "zip"),
              rgb.data);
}

void write_exr_rgb(const std::filesystem::path& path, const cv::Mat& rgb, bool half) {
  require(rgb, CV_32FC3, path, "image must be a non-empty CV_32FC3 image");
  const cv::Mat continuous = rgb.isContinuous() ? rgb : rgb.clone();
  write_image(path, write_spec(rgb, 3, half ? Sample::f16 : Sample::f32, Sample::f32, "zip"),
              continuous.data);
}

void write_rgb(const std::filesystem::path& path, const cv::Mat& rgb, int jpeg_quality) {
  require(rgb, CV_8UC3, path, "RGB must be a non-empty CV_8UC3 image");
  cv::Mat continuous = rgb.isContinuous() ? rgb : rgb.clone();
  if (has_png_extension(path)) {
    write_png(path, continuous);
    return;
  }
  write_image(path,
              write_spec(rgb, 3, Sample::u8, Sample::u8, "jpeg:" + std::to_string(jpeg_quality)),
              continuous.data);
}

void write_mask(const std::filesystem::path& path, const cv::Mat& mask) {
  require(mask, CV_8UC1, path, "mask must be a non-empty CV_8UC1 image");
  cv::Mat continuous = mask.isContinuous() ? mask : mask.clone();
  if (has_png_extension(path)) {
    write_png(path, continuous);
    return;
  }
  write_image(path, write_spec(mask, 1, Sample::u8, Sample::u8), continuous.data);
}

}  // namespace hdc::io
