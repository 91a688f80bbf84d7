#include "io/png_gray.h"

#include <fcntl.h>
#include <libdeflate.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

#include "io/pixel_pool.h"

namespace hdc::io {
namespace {

// Images larger than this are left to libpng, whose reader rejects them with a message
// (the same limit as io/image.cpp's).
constexpr std::uint64_t kMaxPixels = 1ULL << 28;

std::uint32_t be32(const unsigned char* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

bool is_type(const unsigned char* type, const char* name) {
  return std::memcmp(type, name, 4) == 0;
}

struct DecompressorDeleter {
  void operator()(libdeflate_decompressor* d) const { libdeflate_free_decompressor(d); }
};

// A byte buffer that only grows (no value-initialisation: every byte used is written first).
struct Buffer {
  std::unique_ptr<unsigned char[]> data;
  std::size_t capacity = 0;
  unsigned char* reserve(std::size_t n) {
    if (n > capacity) {
      data.reset(new unsigned char[n]);
      capacity = n;
    }
    return data.get();
  }
  // Buffers of unusually large images are not kept.
  void trim() {
    if (capacity > (std::size_t{64} << 20)) {
      data.reset();
      capacity = 0;
    }
  }
};

// Per-thread buffers reused from one image to the next: fresh multi-megabyte allocations per
// file cost more in page faults than the unfiltering itself.
struct Scratch {
  Buffer file;
  Buffer inflated;
  std::unique_ptr<libdeflate_decompressor, DecompressorDeleter> decompressor{
      libdeflate_alloc_decompressor()};
};

// Reads the whole file into `buffer`; its size, or 0 on any error.
std::size_t read_whole_file(const std::filesystem::path& path, Buffer& buffer) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return 0;
  std::size_t result = 0;
  struct stat st {};
  if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
    const auto size = static_cast<std::size_t>(st.st_size);
    unsigned char* data = buffer.reserve(size);
    std::size_t done = 0;
    while (done < size) {
      const ssize_t n = ::read(fd, data + done, size - done);
      if (n <= 0) break;
      done += static_cast<std::size_t>(n);
    }
    if (done == size) result = size;
  }
  ::close(fd);
  return result;
}

// Reverses the PNG filter of one row in place (`prev` is the previous row, already unfiltered,
// or zeros for the first row; the two never overlap). Bpp: bytes per pixel; n, the row's bytes,
// is a multiple of it. The left neighbours are carried in registers (`a`, `c`): reading them
// back from the bytes just stored would put a store-to-load round trip on the serial path.
// False for an unknown filter type.
template <int Bpp>
bool unfilter_row(int filter, unsigned char* __restrict cur, const unsigned char* __restrict prev,
                  std::size_t n) {
  unsigned a[Bpp], c[Bpp];
  switch (filter) {
    case 0:
      return true;
    case 1:  // Sub
      for (int k = 0; k < Bpp; ++k) a[k] = cur[k];
      for (std::size_t i = Bpp; i < n; i += Bpp)
        for (int k = 0; k < Bpp; ++k) {
          a[k] = (cur[i + k] + a[k]) & 0xffu;
          cur[i + k] = static_cast<unsigned char>(a[k]);
        }
      return true;
    case 2:  // Up
      for (std::size_t i = 0; i < n; ++i) cur[i] = static_cast<unsigned char>(cur[i] + prev[i]);
      return true;
    case 3:  // Average
      for (int k = 0; k < Bpp; ++k) {
        a[k] = (cur[k] + (prev[k] >> 1)) & 0xffu;
        cur[k] = static_cast<unsigned char>(a[k]);
      }
      for (std::size_t i = Bpp; i < n; i += Bpp)
        for (int k = 0; k < Bpp; ++k) {
          a[k] = (cur[i + k] + ((a[k] + prev[i + k]) >> 1)) & 0xffu;
          cur[i + k] = static_cast<unsigned char>(a[k]);
        }
      return true;
    case 4:  // Paeth, a = left, b = up, c = up-left (zero outside the image)
      for (int k = 0; k < Bpp; ++k) {
        a[k] = (cur[k] + prev[k]) & 0xffu;
        c[k] = prev[k];
        cur[k] = static_cast<unsigned char>(a[k]);
      }
      for (std::size_t i = Bpp; i < n; i += Bpp)
        for (int k = 0; k < Bpp; ++k) {
          const int left = static_cast<int>(a[k]), up = prev[i + k], diag = static_cast<int>(c[k]);
          const int pa = std::abs(up - diag), pb = std::abs(left - diag),
                    pc = std::abs(left + up - 2 * diag);
          const int predictor = (pa <= pb && pa <= pc) ? left : (pb <= pc ? up : diag);
          a[k] = (cur[i + k] + static_cast<unsigned>(predictor)) & 0xffu;
          c[k] = static_cast<unsigned>(up);
          cur[i + k] = static_cast<unsigned char>(a[k]);
        }
      return true;
    default:
      return false;
  }
}

// The PNG kinds this decoder takes: IHDR bit depth and colour type, and samples per pixel.
struct Kind {
  int bit_depth;
  int colour_type;  // 0 grey, 2 RGB
  int channels;
};
constexpr Kind kGrey8{8, 0, 1}, kGrey16{16, 0, 1}, kRgb8{8, 2, 3};

// Decodes `path` if it is a PNG of `kind` (see read_gray_png); `out` is created with
// `out_type`, and sink(big-endian unfiltered row bytes, destination row, width) fills each row.
template <typename Sink>
bool decode(const std::filesystem::path& path, Kind kind, int out_type, cv::Mat& out, Sink sink) {
  thread_local Scratch scratch;
  struct Trim {
    Scratch& s;
    ~Trim() {
      s.file.trim();
      s.inflated.trim();
    }
  } trim{scratch};
  if (!scratch.decompressor) return false;
  const std::size_t size = read_whole_file(path, scratch.file);
  unsigned char* const bytes = scratch.file.data.get();
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (size < 8 || std::memcmp(bytes, kSignature, 8) != 0) return false;

  std::uint32_t width = 0, height = 0;
  std::vector<std::pair<unsigned char*, std::size_t>> idat;
  bool have_header = false, idat_ended = false, have_end = false;
  std::size_t pos = 8;
  while (!have_end) {
    if (size - pos < 12) return false;
    const std::uint32_t length = be32(bytes + pos);
    unsigned char* type = bytes + pos + 4;
    if (length > 0x7fffffffu || size - pos - 12 < length) return false;
    for (int i = 0; i < 4; ++i) {
      const unsigned char c = type[i];
      if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'))) return false;
    }
    unsigned char* data = type + 4;
    const std::uint32_t stored_crc = be32(data + length);
    if (static_cast<std::uint32_t>(libdeflate_crc32(0, type, length + 4)) != stored_crc)
      return false;
    const bool is_idat = is_type(type, "IDAT");
    if (!have_header) {
      // IHDR first: the wanted colour type and bit depth, compression and filter method 0, no
      // interlacing.
      if (!is_type(type, "IHDR") || length != 13) return false;
      width = be32(data);
      height = be32(data + 4);
      if (width == 0 || height == 0 || width > 0x7fffffffu || height > 0x7fffffffu) return false;
      if (data[8] != kind.bit_depth || data[9] != kind.colour_type || data[10] != 0 ||
          data[11] != 0 || data[12] != 0)
        return false;
      if (std::uint64_t{width} * height > kMaxPixels) return false;
      have_header = true;
    } else if (is_idat) {
      if (idat_ended) return false;  // IDAT chunks must be consecutive
      if (length > 0) idat.emplace_back(data, length);
    } else if (is_type(type, "IEND")) {
      have_end = true;
    } else if (is_type(type, "tRNS") || !(type[0] & 0x20)) {
      // Transparency (an alpha channel in libpng's reading), PLTE (invalid for grey, a
      // suggestion only for RGB), or another critical chunk: left to libpng.
      return false;
    }
    if (!idat.empty() && !is_idat) idat_ended = true;
    pos += 12 + std::size_t{length};
  }
  if (idat.empty()) return false;

  const int pixel_bytes = kind.channels * kind.bit_depth / 8;
  const std::size_t row_bytes = std::size_t{width} * static_cast<std::size_t>(pixel_bytes);
  const std::size_t stride = row_bytes + 1;  // filter byte + row
  const std::size_t inflated_size = stride * height;

  // The zlib stream is the IDAT payloads joined: moved together in place (they only move
  // towards the start of the file buffer, over the chunk headers already checked).
  unsigned char* const stream = idat.front().first;
  std::size_t stream_size = idat.front().second;
  for (std::size_t k = 1; k < idat.size(); ++k) {
    std::memmove(stream + stream_size, idat[k].first, idat[k].second);
    stream_size += idat[k].second;
  }

  unsigned char* const inflated = scratch.inflated.reserve(inflated_size);
  std::size_t in_used = 0, out_used = 0;
  // The zlib stream must fill the image exactly and end where the IDAT data ends.
  if (libdeflate_zlib_decompress_ex(scratch.decompressor.get(), stream, stream_size, inflated,
                                    inflated_size, &in_used, &out_used) != LIBDEFLATE_SUCCESS ||
      out_used != inflated_size || in_used != stream_size)
    return false;

  cv::Mat image;
  detail::create_pooled(image, static_cast<int>(height), static_cast<int>(width), out_type);
  const std::vector<unsigned char> zeros(row_bytes, 0);
  const unsigned char* prev = zeros.data();
  for (std::uint32_t y = 0; y < height; ++y) {
    unsigned char* row = inflated + std::size_t{y} * stride;
    unsigned char* cur = row + 1;
    const bool ok = pixel_bytes == 1   ? unfilter_row<1>(row[0], cur, prev, row_bytes)
                    : pixel_bytes == 2 ? unfilter_row<2>(row[0], cur, prev, row_bytes)
                                       : unfilter_row<3>(row[0], cur, prev, row_bytes);
    if (!ok) return false;
    sink(cur, image.ptr(static_cast<int>(y)), static_cast<std::size_t>(width));
    prev = cur;
  }
  out = std::move(image);
  return true;
}

// PNG samples are big-endian.
inline std::uint16_t sample16(const unsigned char* p) {
  return static_cast<std::uint16_t>((p[0] << 8) | p[1]);
}

}  // namespace

bool read_gray_png(const std::filesystem::path& path, int bit_depth, cv::Mat& out) {
  if (bit_depth == 8)
    return decode(
        path, kGrey8, CV_8UC1, out,
        [](const unsigned char* src, uchar* dst, std::size_t n) { std::memcpy(dst, src, n); });
  if (bit_depth == 16)
    return decode(path, kGrey16, CV_16UC1, out,
                  [](const unsigned char* src, uchar* dst, std::size_t n) {
                    auto* d = reinterpret_cast<std::uint16_t*>(dst);
                    for (std::size_t x = 0; x < n; ++x) d[x] = sample16(src + 2 * x);
                  });
  return false;
}

bool read_png_depth(const std::filesystem::path& path, float units_per_metre, cv::Mat& metres) {
  // A division, not a multiplication by the reciprocal: only the quotient is correctly rounded.
  return decode(path, kGrey16, CV_32FC1, metres,
                [units_per_metre](const unsigned char* src, uchar* dst, std::size_t n) {
                  auto* d = reinterpret_cast<float*>(dst);
                  for (std::size_t x = 0; x < n; ++x)
                    d[x] = static_cast<float>(sample16(src + 2 * x)) / units_per_metre;
                });
}

bool read_png_mask(const std::filesystem::path& path, cv::Mat& mask) {
  return decode(path, kGrey8, CV_8UC1, mask,
                [](const unsigned char* src, uchar* dst, std::size_t n) {
                  for (std::size_t x = 0; x < n; ++x) dst[x] = src[x] ? 255 : 0;
                });
}

bool read_png_rgb(const std::filesystem::path& path, cv::Mat& rgb) {
  return decode(path, kRgb8, CV_8UC3, rgb, [](const unsigned char* src, uchar* dst, std::size_t n) {
    std::memcpy(dst, src, 3 * n);
  });
}

}  // namespace hdc::io
