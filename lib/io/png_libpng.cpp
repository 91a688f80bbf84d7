#include "io/png_libpng.h"

#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <string>
#include <vector>

#include "io/error.h"

namespace hdc::io {
namespace {

// Where libpng's error callback leaves its message before it longjmps back.
struct ErrorSink {
  std::string message;
};

[[noreturn]] void on_error(png_structp png, png_const_charp message) {
  auto* sink = static_cast<ErrorSink*>(png_get_error_ptr(png));
  if (sink != nullptr && sink->message.empty())
    sink->message = message != nullptr ? message : "libpng error";
  png_longjmp(png, 1);
}

// Warnings (a wrong sRGB profile, an unknown ancillary chunk) do not make the pixels wrong.
void on_warning(png_structp, png_const_charp) {}

// Everything with a destructor lives here, outside the frame that setjmp returns to (a longjmp
// must not skip a destructor).
struct ReadState {
  std::FILE* file = nullptr;
  png_structp png = nullptr;
  png_infop info = nullptr;
  ErrorSink sink;
  std::vector<png_bytep> rows;
  cv::Mat pixels;
  ~ReadState() {
    if (png != nullptr) png_destroy_read_struct(&png, info != nullptr ? &info : nullptr, nullptr);
    if (file != nullptr) std::fclose(file);
  }
};

// False with state.sink.message set on any problem.
bool decode(ReadState& s) {
  if (setjmp(png_jmpbuf(s.png))) return false;
  png_init_io(s.png, s.file);
  png_read_info(s.png, s.info);
  png_uint_32 width = 0, height = 0;
  int bit_depth = 0, colour = 0, interlace = 0;
  png_get_IHDR(s.png, s.info, &width, &height, &bit_depth, &colour, &interlace, nullptr, nullptr);
  if (width == 0 || height == 0 || static_cast<unsigned long long>(width) * height > (1ULL << 28)) {
    s.sink.message =
        "image too large or empty (" + std::to_string(width) + "x" + std::to_string(height) + ")";
    return false;
  }
  png_set_expand(s.png);  // palette -> RGB, grey < 8 bits -> 8 bits, tRNS -> alpha
  if (bit_depth == 16) png_set_swap(s.png);  // PNG stores big-endian
  png_set_interlace_handling(s.png);
  png_read_update_info(s.png, s.info);
  const int channels = png_get_channels(s.png, s.info);
  const int depth = png_get_bit_depth(s.png, s.info);
  if (channels < 1 || channels > 4 || (depth != 8 && depth != 16)) {
    s.sink.message = "unsupported PNG layout";
    return false;
  }
  s.pixels.create(static_cast<int>(height), static_cast<int>(width),
                  CV_MAKETYPE(depth == 16 ? CV_16U : CV_8U, channels));
  if (png_get_rowbytes(s.png, s.info) != s.pixels.step[0]) {
    s.sink.message = "unsupported PNG layout";
    return false;
  }
  s.rows.resize(height);
  for (png_uint_32 y = 0; y < height; ++y) s.rows[y] = s.pixels.ptr<png_byte>(static_cast<int>(y));
  png_read_image(s.png, s.rows.data());
  png_read_end(s.png, nullptr);  // checks the rest of the stream up to IEND
  return true;
}

}  // namespace

cv::Mat read_png_libpng(const std::filesystem::path& path) {
  ReadState s;
  s.file = std::fopen(path.c_str(), "rb");
  if (s.file == nullptr) throw IoError(path.string(), "cannot open for reading");
  png_byte signature[8] = {};
  if (std::fread(signature, 1, 8, s.file) != 8 || png_sig_cmp(signature, 0, 8) != 0)
    throw IoError(path.string(), "cannot decode image: not a PNG file (bad signature)");
  s.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &s.sink, on_error, on_warning);
  if (s.png == nullptr) throw IoError(path.string(), "cannot decode image: out of memory");
  s.info = png_create_info_struct(s.png);
  if (s.info == nullptr) throw IoError(path.string(), "cannot decode image: out of memory");
  png_set_sig_bytes(s.png, 8);
  if (!decode(s)) throw IoError(path.string(), "corrupt or truncated image: " + s.sink.message);
  return s.pixels;
}

}  // namespace hdc::io
