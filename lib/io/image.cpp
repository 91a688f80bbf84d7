#include "io/image.h"

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>

#include "io/atomic_file.h"
#include "io/error.h"
#include "io/path_checks.h"
#include "io/png_gray.h"
#include "io/png_libpng.h"

namespace hdc::io {
namespace {

namespace OIIO = OIIO_NAMESPACE;

std::string oiio_error(const OIIO::ImageInput* in) {
  std::string message = in ? in->geterror() : std::string();
  if (message.empty()) message = OIIO::geterror();
  // One line: OpenImageIO messages sometimes span several.
  for (char& c : message)
    if (c == '\n') c = ' ';
  while (!message.empty() && message.back() == ' ') message.pop_back();
  return message.empty() ? "unknown decoder error" : message;
}

struct OpenedImage {
  std::unique_ptr<OIIO::ImageInput> input;
  OIIO::ImageSpec spec;
};

OpenedImage open_image(const std::filesystem::path& path) {
  require_regular_file(path);
  OpenedImage image;
  // Keep stored values as they are: without this OpenImageIO premultiplies RGB by alpha.
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  image.input = OIIO::ImageInput::open(path.string(), &config);
  if (!image.input) throw IoError(path.string(), "cannot decode image: " + oiio_error(nullptr));
  image.spec = image.input->spec();
  const auto& spec = image.spec;
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth != 1)
    throw IoError(path.string(), "not a 2-D image");
  if (static_cast<long long>(spec.width) * spec.height > (1LL << 28))
    throw IoError(path.string(), "image too large (" + std::to_string(spec.width) + "x" +
                                     std::to_string(spec.height) + ")");
  return image;
}

std::string describe(const OIIO::ImageSpec& spec) {
  return std::to_string(spec.nchannels) + "-channel " + spec.format.c_str();
}

// Reads channels [ch, ch+1) or [0, nchannels) into a contiguous Mat of the given type.
void read_channels(OpenedImage& image, const std::filesystem::path& path, int chbegin, int chend,
                   OIIO::TypeDesc type, cv::Mat& out) {
  if (!image.input->read_image(0, 0, chbegin, chend, type, out.data)) {
    throw IoError(path.string(), "corrupt or truncated image: " + oiio_error(image.input.get()));
  }
  // Some decoders recover from damage and only leave a message: libjpeg fills the rest of a
  // truncated JPEG with grey ("Premature end of JPEG file") and reports success. Pixels that are
  // partly invented are no data to score.
  if (image.input->has_error()) {
    throw IoError(path.string(), "corrupt or truncated image: " + oiio_error(image.input.get()));
  }
  image.input->close();
}

std::string oiio_out_error(const OIIO::ImageOutput* out) {
  std::string message = out ? out->geterror() : OIIO::geterror();
  for (char& c : message)
    if (c == '\n') c = ' ';
  return message.empty() ? "unknown encoder error" : message;
}

// Writes `pixels` (continuous, `type` per channel) with the given spec, atomically.
void write_image(const std::filesystem::path& path, const OIIO::ImageSpec& spec,
                 OIIO::TypeDesc type, const void* pixels) {
  AtomicFile file(path);
  auto out = OIIO::ImageOutput::create(file.temp_path().string());
  if (!out)
    throw IoError(path.string(), "no encoder for this extension: " + oiio_out_error(nullptr));
  if (!out->open(file.temp_path().string(), spec) || !out->write_image(type, pixels) ||
      !out->close()) {
    throw IoError(path.string(), "cannot write image: " + oiio_out_error(out.get()));
  }
  out.reset();
  file.commit();
}

// Grey PNGs (depth, masks) go through the fast decoder first; it declines anything unusual or
// damaged, which OpenImageIO then decodes or reports.
bool has_png_extension(const std::filesystem::path& path) {
  const std::string ext = path.extension().string();
  return ext.size() == 4 && ext[0] == '.' && (ext[1] | 0x20) == 'p' && (ext[2] | 0x20) == 'n' &&
         (ext[3] | 0x20) == 'g';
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
    require_regular_file(path);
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
  if (spec.format != OIIO::TypeDesc::UINT8 || (spec.nchannels != 3 && spec.nchannels != 4))
    throw IoError(path.string(),
                  "expected an 8-bit RGB image (3 or 4 channels), got " + describe(spec));
  cv::Mat rgb(spec.height, spec.width, CV_8UC3);
  read_channels(image, path, 0, 3, OIIO::TypeDesc::UINT8, rgb);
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
  const auto basetype = spec.format.basetype;
  if (basetype == OIIO::TypeDesc::UINT16) {
    if (spec.nchannels != 1)
      throw IoError(path.string(),
                    "expected a 1-channel 16-bit depth image, got " + describe(spec));
    check_depth_units(units, path);
    cv::Mat raw(spec.height, spec.width, CV_16UC1);
    read_channels(image, path, 0, 1, OIIO::TypeDesc::UINT16, raw);
    // The same correctly rounded float division as the fast PNG path (not convertTo's multiply).
    const auto divisor = static_cast<float>(units.units_per_metre);
    for (int row = 0; row < raw.rows; ++row) {
      const std::uint16_t* src = raw.ptr<std::uint16_t>(row);
      float* dst = depth.ptr<float>(row);
      for (int col = 0; col < raw.cols; ++col) dst[col] = static_cast<float>(src[col]) / divisor;
    }
  } else if (basetype == OIIO::TypeDesc::HALF || basetype == OIIO::TypeDesc::FLOAT ||
             basetype == OIIO::TypeDesc::DOUBLE) {
    int channel = 0;
    const int r = spec.channelindex("R");
    const int y = spec.channelindex("Y");
    if (r >= 0)
      channel = r;
    else if (y >= 0)
      channel = y;
    read_channels(image, path, channel, channel + 1, OIIO::TypeDesc::FLOAT, depth);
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
  } else if (basetype == OIIO::TypeDesc::UINT8) {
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
  if (spec.format != OIIO::TypeDesc::UINT8)
    throw IoError(path.string(), "expected an 8-bit mask, got " + describe(spec));
  cv::Mat mask(spec.height, spec.width, CV_8UC1);
  read_channels(image, path, 0, 1, OIIO::TypeDesc::UINT8, mask);
  binarise_mask(mask);
  return mask;
}

cv::Size read_image_size(const std::filesystem::path& path) {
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
  OIIO::ImageSpec spec(coded.cols, coded.rows, 1, OIIO::TypeDesc::UINT16);
  write_image(path, spec, OIIO::TypeDesc::UINT16, coded.data);
}

void write_depth_exr(const std::filesystem::path& path, const cv::Mat& metres, bool half) {
  require(metres, CV_32FC1, path, "depth must be a non-empty CV_32FC1 image");
  cv::Mat rgb;
  cv::Mat planes[] = {metres, metres, metres};
  cv::merge(planes, 3, rgb);
  OIIO::ImageSpec spec(rgb.cols, rgb.rows, 3, half ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT);
  spec.attribute("compression", "zip");
  write_image(path, spec, OIIO::TypeDesc::FLOAT, rgb.data);
}

void write_exr_rgb(const std::filesystem::path& path, const cv::Mat& rgb, bool half) {
  require(rgb, CV_32FC3, path, "image must be a non-empty CV_32FC3 image");
  const cv::Mat continuous = rgb.isContinuous() ? rgb : rgb.clone();
  OIIO::ImageSpec spec(rgb.cols, rgb.rows, 3, half ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT);
  spec.attribute("compression", "zip");
  write_image(path, spec, OIIO::TypeDesc::FLOAT, continuous.data);
}

void write_rgb(const std::filesystem::path& path, const cv::Mat& rgb, int jpeg_quality) {
  require(rgb, CV_8UC3, path, "RGB must be a non-empty CV_8UC3 image");
  cv::Mat continuous = rgb.isContinuous() ? rgb : rgb.clone();
  OIIO::ImageSpec spec(rgb.cols, rgb.rows, 3, OIIO::TypeDesc::UINT8);
  spec.attribute("Compression", "jpeg:" + std::to_string(jpeg_quality));
  write_image(path, spec, OIIO::TypeDesc::UINT8, continuous.data);
}

void write_mask(const std::filesystem::path& path, const cv::Mat& mask) {
  require(mask, CV_8UC1, path, "mask must be a non-empty CV_8UC1 image");
  cv::Mat continuous = mask.isContinuous() ? mask : mask.clone();
  OIIO::ImageSpec spec(mask.cols, mask.rows, 1, OIIO::TypeDesc::UINT8);
  write_image(path, spec, OIIO::TypeDesc::UINT8, continuous.data);
}

}  // namespace hdc::io
