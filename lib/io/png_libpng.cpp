#include "io/png_libpng.h"

#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <string>
#include <vector>

#include "io/atomic_file.h"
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

// Opens `path` and checks the signature; the caller then reads through `s.png`.
void open_png(ReadState& s, const std::filesystem::path& path) {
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
}

bool read_header(ReadState& s, png_uint_32& width, png_uint_32& height) {
  if (setjmp(png_jmpbuf(s.png))) return false;
  png_init_io(s.png, s.file);
  png_read_info(s.png, s.info);
  width = png_get_image_width(s.png, s.info);
  height = png_get_image_height(s.png, s.info);
  return true;
}

struct WriteState {
  png_structp png = nullptr;
  png_infop info = nullptr;
  ErrorSink sink;
  std::vector<png_const_bytep> rows;
  std::vector<unsigned char> bytes;
  ~WriteState() {
    if (png != nullptr) png_destroy_write_struct(&png, info != nullptr ? &info : nullptr);
  }
};

void append_bytes(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::vector<unsigned char>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + length);
}

void no_flush(png_structp) {}

bool encode(WriteState& s, const cv::Mat& image, PngOrder order) {
  if (setjmp(png_jmpbuf(s.png))) return false;
  static constexpr int kColour[] = {PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA,
                                    PNG_COLOR_TYPE_RGB, PNG_COLOR_TYPE_RGB_ALPHA};
  const int channels = image.channels();
  const int bit_depth = image.depth() == CV_16U ? 16 : 8;
  png_set_write_fn(s.png, &s.bytes, append_bytes, no_flush);
  png_set_IHDR(s.png, s.info, static_cast<png_uint_32>(image.cols),
               static_cast<png_uint_32>(image.rows), bit_depth, kColour[channels - 1],
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(s.png, s.info);
  if (bit_depth == 16) png_set_swap(s.png);  // host order in, big-endian in the file
  if (order == PngOrder::bgr && channels >= 3) png_set_bgr(s.png);
  s.rows.resize(static_cast<std::size_t>(image.rows));
  for (int y = 0; y < image.rows; ++y) s.rows[static_cast<std::size_t>(y)] = image.ptr<png_byte>(y);
  png_write_image(s.png, const_cast<png_bytepp>(s.rows.data()));
  png_write_end(s.png, nullptr);
  return true;
}

}  // namespace

bool has_png_extension(const std::filesystem::path& path) {
  const std::string ext = path.extension().string();
  return ext.size() == 4 && ext[0] == '.' && (ext[1] | 0x20) == 'p' && (ext[2] | 0x20) == 'n' &&
         (ext[3] | 0x20) == 'g';
}

cv::Size read_png_size(const std::filesystem::path& path) {
  ReadState s;
  open_png(s, path);
  png_uint_32 width = 0, height = 0;
  if (!read_header(s, width, height))
    throw IoError(path.string(), "corrupt or truncated image: " + s.sink.message);
  return {static_cast<int>(width), static_cast<int>(height)};
}

std::vector<unsigned char> encode_png(const cv::Mat& image, PngOrder order,
                                      const std::string& named) {
  if (image.empty() || image.dims != 2 || image.channels() < 1 || image.channels() > 4 ||
      (image.depth() != CV_8U && image.depth() != CV_16U))
    throw IoError(named,
                  "cannot encode PNG: expected a non-empty 8- or 16-bit image with 1 to 4 "
                  "channels");
  WriteState s;
  s.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &s.sink, on_error, on_warning);
  if (s.png == nullptr) throw IoError(named, "cannot encode PNG: out of memory");
  s.info = png_create_info_struct(s.png);
  if (s.info == nullptr) throw IoError(named, "cannot encode PNG: out of memory");
  if (!encode(s, image, order)) throw IoError(named, "cannot encode PNG: " + s.sink.message);
  return std::move(s.bytes);
}

void write_png(const std::filesystem::path& path, const cv::Mat& image, PngOrder order) {
  const std::vector<unsigned char> bytes = encode_png(image, order, path.string());
  write_file_atomically(
      path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

cv::Mat read_png_libpng(const std::filesystem::path& path) {
  ReadState s;
  open_png(s, path);
  if (!decode(s)) throw IoError(path.string(), "corrupt or truncated image: " + s.sink.message);
  return s.pixels;
}

}  // namespace hdc::io
