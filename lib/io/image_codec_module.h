// The boundary between lib/io and its general image codec: OpenImageIO, built as a shared module
// of its own (libhdc_io_oiio.so) that lib/io loads on the first file the PNG decoders cannot
// take (EXR, JPEG, other formats). OpenImageIO maps about 200 further libraries (GDAL, OpenVDB,
// Poppler, ...): ~75 MB resident and a noticeable share of start-up in dynamic linking, which a
// process that reads only PNG datasets or runs a model should not pay.
// Internal to lib/io (io/image.h and io/normals_reader.h are the readers to use). Nothing throws
// across this boundary: calls return false (or null) and leave a one-line message in `error`.
#pragma once

#include <memory>
#include <string>

namespace hdc::io::codec {

// Raised whenever the layout of the types below changes; the loader refuses another version.
inline constexpr int kAbiVersion = 1;

// Per-channel sample types (OpenImageIO's base types that the readers distinguish).
enum class Sample { u8, u16, f16, f32, f64, other };

struct ImageInfo {
  int width = 0;
  int height = 0;
  int depth = 1;  // > 1 for volume images
  int channels = 0;
  Sample sample = Sample::other;
  std::string sample_name;  // "uint8", "half", ...: the decoder's spelling, for messages
  int channel_r = -1;       // index of the channel named "R", -1 when there is none
  int channel_y = -1;       // index of the channel named "Y"
};

// One opened file.
class Reader {
 public:
  virtual ~Reader() = default;
  virtual const ImageInfo& info() const = 0;
  // Channels [begin, end) of the first subimage, converted to `as`, into `out` (contiguous,
  // width * height * (end - begin) samples). False when the decoder fails or reports damage it
  // recovered from (libjpeg fills a truncated file with grey and reports success).
  virtual bool read(int begin, int end, Sample as, void* out, std::string& error) = 0;
};

struct WriteSpec {
  int width = 0;
  int height = 0;
  int channels = 0;
  Sample stored = Sample::u8;  // sample type in the file
  Sample given = Sample::u8;   // sample type of `pixels`
  std::string compression;     // OpenImageIO "compression" attribute ("zip", "jpeg:95"), or ""
};

struct Module {
  int abi_version = 0;
  // Null with `error` set when the file cannot be opened or decoded. `unassociated_alpha` keeps
  // stored colour values as they are (OpenImageIO premultiplies by alpha otherwise).
  std::unique_ptr<Reader> (*open)(const std::string& path, bool unassociated_alpha,
                                  std::string& error) = nullptr;
  // Writes `pixels` to `path` in the format its extension names.
  bool (*write)(const std::string& path, const WriteSpec& spec, const void* pixels,
                std::string& error) = nullptr;
};

}  // namespace hdc::io::codec

// The module's one exported symbol.
extern "C" const hdc::io::codec::Module* hdc_io_codec_module();
#define HDC_IO_CODEC_MODULE_SYMBOL "hdc_io_codec_module"
