// The general image codec module (see io/image_codec_module.h): OpenImageIO behind an
// exception-free interface. Built as libhdc_io_oiio.so, loaded by lib/io on first use.
#include <OpenImageIO/imageio.h>

#include <exception>
#include <memory>
#include <string>

#include "io/image_codec_module.h"

namespace {

namespace OIIO = OIIO_NAMESPACE;
using hdc::io::codec::ImageInfo;
using hdc::io::codec::Sample;

// One line without trailing blanks: OpenImageIO messages sometimes span several.
std::string one_line(std::string message, const char* fallback) {
  for (char& c : message)
    if (c == '\n') c = ' ';
  while (!message.empty() && message.back() == ' ') message.pop_back();
  return message.empty() ? fallback : message;
}

Sample sample_of(OIIO::TypeDesc type) {
  switch (type.basetype) {
    case OIIO::TypeDesc::UINT8:
      return Sample::u8;
    case OIIO::TypeDesc::UINT16:
      return Sample::u16;
    case OIIO::TypeDesc::HALF:
      return Sample::f16;
    case OIIO::TypeDesc::FLOAT:
      return Sample::f32;
    case OIIO::TypeDesc::DOUBLE:
      return Sample::f64;
    default:
      return Sample::other;
  }
}

OIIO::TypeDesc type_of(Sample sample) {
  switch (sample) {
    case Sample::u8:
      return OIIO::TypeDesc::UINT8;
    case Sample::u16:
      return OIIO::TypeDesc::UINT16;
    case Sample::f16:
      return OIIO::TypeDesc::HALF;
    case Sample::f32:
      return OIIO::TypeDesc::FLOAT;
    case Sample::f64:
      return OIIO::TypeDesc::DOUBLE;
    case Sample::other:
      break;
  }
  return OIIO::TypeDesc::UNKNOWN;
}

class OiioReader final : public hdc::io::codec::Reader {
 public:
  explicit OiioReader(std::unique_ptr<OIIO::ImageInput> input) : input_(std::move(input)) {
    const OIIO::ImageSpec& spec = input_->spec();
    info_.width = spec.width;
    info_.height = spec.height;
    info_.depth = spec.depth;
    info_.channels = spec.nchannels;
    info_.sample = sample_of(spec.format);
    info_.sample_name = spec.format.c_str();
    info_.channel_r = spec.channelindex("R");
    info_.channel_y = spec.channelindex("Y");
  }
  const ImageInfo& info() const override { return info_; }

  bool read(int begin, int end, Sample as, void* out, std::string& error) override {
    try {
      if (!input_->read_image(0, 0, begin, end, type_of(as), out) || input_->has_error()) {
        error = one_line(input_->geterror(), "unknown decoder error");
        return false;
      }
      input_->close();
      return true;
    } catch (const std::exception& e) {
      error = one_line(e.what(), "unknown decoder error");
      return false;
    }
  }

 private:
  std::unique_ptr<OIIO::ImageInput> input_;
  ImageInfo info_;
};

std::unique_ptr<hdc::io::codec::Reader> open_image(const std::string& path, bool unassociated_alpha,
                                                   std::string& error) {
  try {
    OIIO::ImageSpec config;
    if (unassociated_alpha) config.attribute("oiio:UnassociatedAlpha", 1);
    auto input = OIIO::ImageInput::open(path, &config);
    if (!input) {
      error = one_line(OIIO::geterror(), "unknown decoder error");
      return nullptr;
    }
    return std::make_unique<OiioReader>(std::move(input));
  } catch (const std::exception& e) {
    error = one_line(e.what(), "unknown decoder error");
    return nullptr;
  }
}

bool write_image(const std::string& path, const hdc::io::codec::WriteSpec& w, const void* pixels,
                 std::string& error) {
  try {
    auto out = OIIO::ImageOutput::create(path);
    if (!out) {
      error =
          "no encoder for this extension: " + one_line(OIIO::geterror(), "unknown encoder error");
      return false;
    }
    OIIO::ImageSpec spec(w.width, w.height, w.channels, type_of(w.stored));
    if (!w.compression.empty()) spec.attribute("compression", w.compression);
    if (!out->open(path, spec) || !out->write_image(type_of(w.given), pixels) || !out->close()) {
      error = "cannot write image: " + one_line(out->geterror(), "unknown encoder error");
      return false;
    }
    return true;
  } catch (const std::exception& e) {
    error = "cannot write image: " + one_line(e.what(), "unknown encoder error");
    return false;
  }
}

}  // namespace

extern "C" __attribute__((visibility("default"))) const hdc::io::codec::Module*
hdc_io_codec_module() {
  static const hdc::io::codec::Module module{hdc::io::codec::kAbiVersion, open_image, write_image};
  return &module;
}
