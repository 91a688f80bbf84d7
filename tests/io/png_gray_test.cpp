// The fast grey-PNG decoder (io/png_gray.h) against OpenImageIO, which io/image.h used for every
// file before and still uses for everything the fast path declines: same pixels on every PNG of
// both synthetic layouts, the real ClearGrasp fixtures and hand-built files (every filter type,
// odd sizes, split IDAT, ancillary chunks); declines for what it does not handle (other colour
// types and bit depths, transparency, interlacing), and damaged files still end in an IoError
// naming the file.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <libdeflate.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "io/error.h"
#include "io/image.h"
#include "io/png_gray.h"
#include "io/png_libpng.h"
#include "io/synth.h"
#include "support/test_support.h"

namespace hdc::io {
namespace {

namespace fs = std::filesystem;
namespace OIIO = OIIO_NAMESPACE;
using hdc::test::TempDir;
using Bytes = std::string;

// ---- Reference decoding: OpenImageIO, as io/image.cpp calls it --------------------------------

struct OiioImage {
  bool ok = false;
  int channels = 0;
  OIIO::TypeDesc format;
  cv::Mat first_channel;  // CV_8U or CV_16U, native values
};

OiioImage oiio_read(const fs::path& path) {
  OiioImage result;
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) {
    (void)OIIO::geterror();
    return result;
  }
  const OIIO::ImageSpec spec = in->spec();
  result.channels = spec.nchannels;
  result.format = spec.format;
  const bool sixteen = spec.format == OIIO::TypeDesc::UINT16;
  cv::Mat m(spec.height, spec.width, sixteen ? CV_16UC1 : CV_8UC1);
  result.ok =
      in->read_image(0, 0, 0, 1, sixteen ? OIIO::TypeDesc::UINT16 : OIIO::TypeDesc::UINT8, m.data);
  if (!result.ok) (void)in->geterror();
  result.first_channel = m;
  return result;
}

bool same(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int y = 0; y < a.rows; ++y)
    if (std::memcmp(a.ptr(y), b.ptr(y), a.cols * a.elemSize()) != 0) return false;
  return true;
}

// ---- A PNG encoder for hand-built test files ---------------------------------------------------

void put32(Bytes& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8)
    out.push_back(static_cast<char>((v >> shift) & 0xff));
}

void put_chunk(Bytes& out, const char* type, const Bytes& data) {
  put32(out, static_cast<std::uint32_t>(data.size()));
  Bytes body = std::string(type, 4) + data;
  out += body;
  put32(out, static_cast<std::uint32_t>(libdeflate_crc32(0, body.data(), body.size())));
}

Bytes zlib_compress(const Bytes& raw) {
  libdeflate_compressor* c = libdeflate_alloc_compressor(6);
  Bytes out(libdeflate_zlib_compress_bound(c, raw.size()), '\0');
  out.resize(libdeflate_zlib_compress(c, raw.data(), raw.size(), out.data(), out.size()));
  libdeflate_free_compressor(c);
  return out;
}

int paeth(int a, int b, int c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  return (pa <= pb && pa <= pc) ? a : (pb <= pc ? b : c);
}

// Filters one row (`filter` 0-4, the textbook definitions; other values are written as they are
// with an unfiltered row, to make invalid files).
Bytes filter_row(int filter, const Bytes& row, const Bytes& prev, int bpp) {
  Bytes out(1, static_cast<char>(filter));
  for (std::size_t i = 0; i < row.size(); ++i) {
    const int x = static_cast<unsigned char>(row[i]);
    const int a = i >= static_cast<std::size_t>(bpp) ? static_cast<unsigned char>(row[i - bpp]) : 0;
    const int b = static_cast<unsigned char>(prev[i]);
    const int c =
        i >= static_cast<std::size_t>(bpp) ? static_cast<unsigned char>(prev[i - bpp]) : 0;
    int v = x;
    if (filter == 1) v = x - a;
    if (filter == 2) v = x - b;
    if (filter == 3) v = x - ((a + b) >> 1);
    if (filter == 4) v = x - paeth(a, b, c);
    out.push_back(static_cast<char>(v & 0xff));
  }
  return out;
}

struct PngSpec {
  int width = 0, height = 0, bit_depth = 16, colour_type = 0, channels = 1;
  std::function<int(int row)> filter = [](int row) { return row % 5; };
  std::size_t idat_size = 0;  // split the zlib stream into IDATs of this size (0: one)
  std::vector<std::pair<std::string, Bytes>> ancillary;  // chunks written before IDAT
  bool interlace = false;                                // Adam7, every pass row unfiltered
  Bytes trailing_zlib;                                   // bytes appended to the zlib stream
};

// Samples in row-major order, channels interleaved; stored big-endian for 16-bit.
Bytes encode_png(const PngSpec& s, const std::vector<std::uint16_t>& samples) {
  const int bps = s.bit_depth / 8, bpp = bps * s.channels;
  auto pixel_bytes = [&](int x, int y) {
    Bytes b;
    for (int ch = 0; ch < s.channels; ++ch) {
      const std::uint16_t v =
          samples[(static_cast<std::size_t>(y) * s.width + x) * s.channels + ch];
      if (bps == 2) b.push_back(static_cast<char>(v >> 8));
      b.push_back(static_cast<char>(v & 0xff));
    }
    return b;
  };
  Bytes raw;
  if (!s.interlace) {
    Bytes prev(static_cast<std::size_t>(s.width) * bpp, '\0');
    for (int y = 0; y < s.height; ++y) {
      Bytes row;
      for (int x = 0; x < s.width; ++x) row += pixel_bytes(x, y);
      raw += filter_row(s.filter(y), row, prev, bpp);
      prev = row;
    }
  } else {
    const int x0[] = {0, 4, 0, 2, 0, 1, 0}, y0[] = {0, 0, 4, 0, 2, 0, 1};
    const int dx[] = {8, 8, 4, 4, 2, 2, 1}, dy[] = {8, 8, 8, 4, 4, 2, 2};
    for (int pass = 0; pass < 7; ++pass) {
      for (int y = y0[pass]; y < s.height; y += dy[pass]) {
        Bytes row;
        for (int x = x0[pass]; x < s.width; x += dx[pass]) row += pixel_bytes(x, y);
        if (!row.empty()) raw += '\0' + row;
      }
    }
  }
  Bytes stream = zlib_compress(raw) + s.trailing_zlib;
  Bytes png("\x89PNG\r\n\x1a\n", 8);
  Bytes ihdr;
  put32(ihdr, static_cast<std::uint32_t>(s.width));
  put32(ihdr, static_cast<std::uint32_t>(s.height));
  ihdr += static_cast<char>(s.bit_depth);
  ihdr += static_cast<char>(s.colour_type);
  ihdr += '\0';
  ihdr += '\0';
  ihdr += static_cast<char>(s.interlace ? 1 : 0);
  put_chunk(png, "IHDR", ihdr);
  for (const auto& [type, data] : s.ancillary) put_chunk(png, type.c_str(), data);
  const std::size_t step = s.idat_size ? s.idat_size : stream.size();
  for (std::size_t at = 0; at < stream.size(); at += step)
    put_chunk(png, "IDAT", stream.substr(at, step));
  put_chunk(png, "IEND", "");
  return png;
}

std::vector<std::uint16_t> test_samples(int width, int height, int channels, int bit_depth,
                                        unsigned seed) {
  std::mt19937 rng(seed);
  const int max = bit_depth == 16 ? 65535 : 255;
  std::vector<std::uint16_t> v(static_cast<std::size_t>(width) * height * channels);
  // Smooth ramps with noise and some zeros and extremes: every filter predictor is exercised.
  for (std::size_t i = 0; i < v.size(); ++i) {
    const int x = static_cast<int>(i / channels) % width,
              y = static_cast<int>(i / channels) / width;
    int value = (x * 397 + y * 131) % (max + 1) + static_cast<int>(rng() % 7) - 3;
    if (rng() % 17 == 0) value = 0;
    if (rng() % 23 == 0) value = max;
    v[i] = static_cast<std::uint16_t>(std::clamp(value, 0, max));
  }
  return v;
}

cv::Mat to_mat(const std::vector<std::uint16_t>& samples, int width, int height, int bit_depth) {
  cv::Mat m(height, width, bit_depth == 16 ? CV_16UC1 : CV_8UC1);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const std::uint16_t v = samples[static_cast<std::size_t>(y) * width + x];
      if (bit_depth == 16)
        m.at<std::uint16_t>(y, x) = v;
      else
        m.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(v);
    }
  return m;
}

void write_bytes(const fs::path& p, const Bytes& b) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << b;
}

cv::Mat binarised(const cv::Mat& m) {
  cv::Mat out = m.clone();
  out.setTo(255, m != 0);
  return out;
}

// 16-bit samples -> metres as the official loaders compute them: float32(value) / N.
cv::Mat divided(const cv::Mat& samples16, double units_per_metre) {
  cv::Mat out(samples16.size(), CV_32FC1);
  const auto n = static_cast<float>(units_per_metre);
  for (int y = 0; y < samples16.rows; ++y)
    for (int x = 0; x < samples16.cols; ++x)
      out.at<float>(y, x) = static_cast<float>(samples16.at<std::uint16_t>(y, x)) / n;
  return out;
}

// OpenImageIO's samples, converted to metres.
cv::Mat oiio_depth(const fs::path& p, double units_per_metre) {
  return divided(oiio_read(p).first_channel, units_per_metre);
}

// ---- Equality on valid files -------------------------------------------------------------------

TEST(PngGray, HandBuiltFilesMatchOpenImageIO) {
  TempDir dir;
  int index = 0;
  for (const int bit_depth : {16, 8}) {
    for (const auto& [w, h] : std::vector<std::pair<int, int>>{{1, 1}, {3, 2}, {37, 23}, {64, 5}}) {
      for (const int idat_size : {0, 97}) {
        PngSpec s;
        s.width = w;
        s.height = h;
        s.bit_depth = bit_depth;
        s.idat_size = static_cast<std::size_t>(idat_size);
        if (idat_size)
          s.ancillary = {{"gAMA", Bytes("\0\0\xb1\x8f", 4)},
                         {"sBIT", Bytes(1, static_cast<char>(bit_depth == 16 ? 12 : 5))},
                         {"pHYs", Bytes("\0\0\x0b\x13\0\0\x0b\x13\x01", 9)},
                         {"tEXt", Bytes("Comment\0made by hdc-eval tests", 30)}};
        const auto samples = test_samples(w, h, 1, bit_depth, static_cast<unsigned>(index));
        const fs::path p = dir / ("f" + std::to_string(index++) + ".png");
        write_bytes(p, encode_png(s, samples));
        const cv::Mat expected = to_mat(samples, w, h, bit_depth);
        const OiioImage ref = oiio_read(p);
        ASSERT_TRUE(ref.ok) << p;
        EXPECT_TRUE(same(ref.first_channel, expected)) << "the test encoder is wrong: " << p;
        cv::Mat fast;
        ASSERT_TRUE(read_gray_png(p, bit_depth, fast)) << p;
        EXPECT_TRUE(same(fast, ref.first_channel)) << p;
        EXPECT_FALSE(read_gray_png(p, bit_depth == 16 ? 8 : 16, fast)) << p;
        if (bit_depth == 16) {
          for (const double units : {1000.0, 4000.0})
            EXPECT_TRUE(same(read_depth(p, DepthUnits(units)), oiio_depth(p, units))) << p;
        } else {
          EXPECT_TRUE(same(read_mask(p), binarised(ref.first_channel))) << p;
        }
      }
    }
  }
}

// 8-bit RGB (the colour images): every filter type, split IDATs and ancillary chunks, against
// the samples written and against libpng (which io::read_rgb used for them before).
TEST(PngGray, HandBuiltRgbFilesMatchTheSamplesAndLibpng) {
  TempDir dir;
  int index = 0;
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{{1, 1}, {3, 2}, {37, 23}, {64, 5}}) {
    for (const int idat_size : {0, 97}) {
      PngSpec s;
      s.width = w;
      s.height = h;
      s.bit_depth = 8;
      s.colour_type = 2;
      s.channels = 3;
      s.idat_size = static_cast<std::size_t>(idat_size);
      if (idat_size) s.ancillary = {{"gAMA", Bytes("\0\0\xb1\x8f", 4)}};
      const auto samples = test_samples(w, h, 3, 8, static_cast<unsigned>(200 + index));
      const fs::path p = dir / ("rgb" + std::to_string(index++) + ".png");
      write_bytes(p, encode_png(s, samples));
      cv::Mat expected(h, w, CV_8UC3);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          for (int c = 0; c < 3; ++c)
            expected.at<cv::Vec3b>(y, x)[c] = static_cast<std::uint8_t>(
                samples[(static_cast<std::size_t>(y) * w + x) * 3 + static_cast<std::size_t>(c)]);
      cv::Mat fast;
      ASSERT_TRUE(read_png_rgb(p, fast)) << p;
      EXPECT_TRUE(same(fast, expected)) << p;
      EXPECT_TRUE(same(read_png_libpng(p), expected)) << p;
      EXPECT_TRUE(same(read_rgb(p), expected)) << p;
      EXPECT_FALSE(read_gray_png(p, 8, fast)) << p;
    }
  }
  // Declined: RGB with tRNS, 16-bit RGB, grey; io::read_rgb still reads the RGB ones (libpng).
  PngSpec trns;
  trns.width = 9;
  trns.height = 4;
  trns.bit_depth = 8;
  trns.colour_type = 2;
  trns.channels = 3;
  trns.ancillary = {{"tRNS", Bytes("\0\0\0\0\0\0", 6)}};
  const fs::path pt = dir / "rgb-trns.png";
  write_bytes(pt, encode_png(trns, test_samples(9, 4, 3, 8, 5)));
  cv::Mat fast;
  EXPECT_FALSE(read_png_rgb(pt, fast));
  EXPECT_EQ(read_rgb(pt).type(), CV_8UC3);
  PngSpec grey;
  grey.width = 9;
  grey.height = 4;
  grey.bit_depth = 8;
  const fs::path pg = dir / "grey.png";
  write_bytes(pg, encode_png(grey, test_samples(9, 4, 1, 8, 6)));
  EXPECT_FALSE(read_png_rgb(pg, fast));
}

// Whether q is float32(v / n) correctly rounded (round to nearest, ties to even), checked in
// exact arithmetic rather than by a float division: q * n and v - q * n are exact in double (q
// has 24 significant bits, n and v at most 16), so |v - q n| is compared with the neighbours'.
bool correctly_rounded_quotient(std::uint16_t v, float n, float q) {
  const double exact_v = v, dn = n;
  const auto distance = [&](float c) { return std::fabs(exact_v - static_cast<double>(c) * dn); };
  const float below = std::nextafter(q, -1.0f), above = std::nextafter(q, 1e30f);
  const double d = distance(q), d_below = v == 0 ? 1e300 : distance(below),
               d_above = distance(above);
  if (d > d_below || d > d_above) return false;
  if (d == d_below || d == d_above) {  // a tie: the even significand wins
    std::uint32_t bits;
    std::memcpy(&bits, &q, sizeof bits);
    return (bits & 1u) == 0;
  }
  return true;
}

// Every 16-bit value for both TransCG units (1000 D435, 4000 L515), through the fast decoder and
// through OpenImageIO (an interlaced PNG, which the fast path declines): each is the correctly
// rounded float32 quotient, i.e. what numpy's float32(value) / N gives, bit for bit; the
// multiplication by the reciprocal that the readers used before is not (counted, as a check
// that this test can tell them apart).
TEST(PngGray, DepthIsTheCorrectlyRoundedQuotientForEveryValue) {
  TempDir dir;
  PngSpec s;
  s.width = 256;
  s.height = 256;
  std::vector<std::uint16_t> all(65536);
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<std::uint16_t>(i);
  const fs::path fast_file = dir / "all.png";
  write_bytes(fast_file, encode_png(s, all));
  s.interlace = true;
  const fs::path oiio_file = dir / "all-interlaced.png";
  write_bytes(oiio_file, encode_png(s, all));
  cv::Mat declined;
  ASSERT_FALSE(read_gray_png(oiio_file, 16, declined));
  ASSERT_TRUE(read_gray_png(fast_file, 16, declined));

  for (const double units : {1000.0, 4000.0}) {
    const auto n = static_cast<float>(units);
    for (const fs::path& p : {fast_file, oiio_file}) {
      const cv::Mat metres = read_depth(p, DepthUnits(units));
      ASSERT_EQ(metres.type(), CV_32FC1) << p;
      ASSERT_EQ(metres.total(), all.size()) << p;
      const float* q = metres.ptr<float>();
      std::size_t wrong = 0, reciprocal_differs = 0;
      for (std::size_t v = 0; v < all.size(); ++v) {
        const auto value = static_cast<std::uint16_t>(v);
        if (!correctly_rounded_quotient(value, n, q[v]) ||
            q[v] != static_cast<float>(v) / n)  // the IEEE division numpy does
          ++wrong;
        if (static_cast<float>(v) * static_cast<float>(1.0 / units) != q[v]) ++reciprocal_differs;
      }
      EXPECT_EQ(wrong, 0u) << p << " units " << units;
      EXPECT_GT(reciprocal_differs, 0u) << "units " << units;
    }
  }
}

// Every PNG of both synthetic layouts and of the real ClearGrasp fixtures: grey 8/16-bit files
// decode on the fast path with OpenImageIO's pixels, others are declined.
void check_folder(const fs::path& root, int* fast_count, int* declined_count) {
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (entry.path().extension() != ".png") continue;
    const fs::path& p = entry.path();
    const OiioImage ref = oiio_read(p);
    ASSERT_TRUE(ref.ok) << p;
    const bool grey = ref.channels == 1 &&
                      (ref.format == OIIO::TypeDesc::UINT16 || ref.format == OIIO::TypeDesc::UINT8);
    const int bit_depth = ref.format == OIIO::TypeDesc::UINT16 ? 16 : 8;
    cv::Mat fast;
    if (grey) {
      ASSERT_TRUE(read_gray_png(p, bit_depth, fast)) << p;
      EXPECT_TRUE(same(fast, ref.first_channel)) << p;
      if (bit_depth == 16)
        EXPECT_TRUE(same(read_depth(p, kMillimetres), oiio_depth(p, 1000.0))) << p;
      else
        EXPECT_TRUE(same(read_mask(p), binarised(ref.first_channel))) << p;
      ++*fast_count;
    } else {
      EXPECT_FALSE(read_gray_png(p, 8, fast)) << p;
      EXPECT_FALSE(read_gray_png(p, 16, fast)) << p;
      ++*declined_count;
    }
  }
}

TEST(PngGray, DatasetFilesMatchOpenImageIO) {
  TempDir dir;
  synth::SynthOptions options;
  options.scenes = 2;
  options.perspectives = 1;
  options.width = 200;
  options.height = 120;
  synth::write_transcg(dir / "transcg", options);
  options.scenes = 1;
  synth::write_cleargrasp(dir / "cleargrasp", options);
  int fast = 0, declined = 0;
  check_folder(dir / "transcg", &fast, &declined);
  EXPECT_GE(fast, 12) << "depth, GT and mask of the 4 TransCG frames";
  EXPECT_GE(declined, 6) << "RGB and normals";
  const int transcg_fast = fast;
  check_folder(dir / "cleargrasp", &fast, &declined);
  EXPECT_GT(fast, transcg_fast) << "ClearGrasp masks";
}

TEST(PngGray, RealClearGraspFixturesMatchOpenImageIO) {
  const auto root = hdc::test::shared_fixture("cleargrasp-sample");
  if (!root) GTEST_SKIP() << "shared fixture cleargrasp-sample not found";
  int fast = 0, declined = 0;
  check_folder(*root, &fast, &declined);
  EXPECT_GE(fast + declined, 10);
  EXPECT_GE(fast, 4) << "the real-val masks are 8-bit grey";
}

// Decoded buffers are recycled (io/pixel_pool.h): an image that is still held keeps its pixels
// however many others are decoded after it, also from several threads at once.
TEST(PngGray, HeldImagesKeepTheirPixelsWhileBuffersAreRecycled) {
  TempDir dir;
  PngSpec s;
  s.width = 300;
  s.height = 200;
  std::vector<fs::path> files;
  for (unsigned i = 0; i < 4; ++i) {
    files.push_back(dir / ("d" + std::to_string(i) + ".png"));
    write_bytes(files.back(), encode_png(s, test_samples(s.width, s.height, 1, 16, 100 + i)));
  }
  std::vector<cv::Mat> expected;
  for (const fs::path& p : files) expected.push_back(oiio_depth(p, 1000.0));
  const cv::Mat held = read_depth(files[0], kMillimetres);
  const float* held_data = held.ptr<float>();
  std::vector<std::thread> threads;
  std::atomic<int> mismatches{0};
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (int k = 0; k < 40; ++k) {
        const std::size_t f = static_cast<std::size_t>(t + k) % files.size();
        cv::Mat m = read_depth(files[f], kMillimetres);
        if (!same(m, expected[f])) ++mismatches;
        if (k % 3 == 0) m.setTo(-1.0f);  // scribble on a buffer that goes back to the pool
      }
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(mismatches.load(), 0);
  EXPECT_EQ(held.ptr<float>(), held_data);
  EXPECT_TRUE(same(held, expected[0]));
  // A copy outlives the decoded image's own handle.
  cv::Mat copy;
  {
    const cv::Mat m = read_depth(files[1], kMillimetres);
    copy = m;
  }
  for (int k = 0; k < 5; ++k) (void)read_depth(files[1], kMillimetres);
  EXPECT_TRUE(same(copy, expected[1]));
}

// ---- What the fast path declines ---------------------------------------------------------------

TEST(PngGray, DeclinedKindsAreReadByOpenImageIO) {
  TempDir dir;
  const int w = 19, h = 11;
  // Interlaced: declined, OpenImageIO reads it; io::read_depth returns its values.
  {
    PngSpec s;
    s.width = w;
    s.height = h;
    s.interlace = true;
    const auto samples = test_samples(w, h, 1, 16, 7);
    const fs::path p = dir / "interlaced.png";
    write_bytes(p, encode_png(s, samples));
    cv::Mat fast;
    EXPECT_FALSE(read_gray_png(p, 16, fast));
    const cv::Mat expected = divided(to_mat(samples, w, h, 16), 1000.0);
    EXPECT_TRUE(same(read_depth(p, kMillimetres), expected));
  }
  // Grey with tRNS (OpenImageIO adds an alpha channel): declined; read_mask takes channel 0.
  {
    PngSpec s;
    s.width = w;
    s.height = h;
    s.bit_depth = 8;
    s.ancillary = {{"tRNS", Bytes("\0\0", 2)}};
    const auto samples = test_samples(w, h, 1, 8, 8);
    const fs::path p = dir / "trns.png";
    write_bytes(p, encode_png(s, samples));
    cv::Mat fast;
    EXPECT_FALSE(read_gray_png(p, 8, fast));
    EXPECT_TRUE(same(read_mask(p), binarised(to_mat(samples, w, h, 8))));
  }
  // Other colour types and bit depths: declined, and the readers' errors are OpenImageIO's.
  struct Kind {
    const char* name;
    int bit_depth, colour_type, channels;
  };
  for (const Kind& k : {Kind{"rgb8", 8, 2, 3}, Kind{"grey-alpha8", 8, 4, 2},
                        Kind{"rgb16", 16, 2, 3}, Kind{"grey-alpha16", 16, 4, 2}}) {
    PngSpec s;
    s.width = w;
    s.height = h;
    s.bit_depth = k.bit_depth;
    s.colour_type = k.colour_type;
    s.channels = k.channels;
    const fs::path p = dir / (std::string(k.name) + ".png");
    write_bytes(p, encode_png(s, test_samples(w, h, k.channels, k.bit_depth, 9)));
    ASSERT_TRUE(oiio_read(p).ok) << p;
    cv::Mat fast;
    EXPECT_FALSE(read_gray_png(p, 8, fast)) << p;
    EXPECT_FALSE(read_gray_png(p, 16, fast)) << p;
    if (k.bit_depth == 16) {
      EXPECT_THROW(read_mask(p), IoError) << p;
    }
    EXPECT_THROW(read_depth(p, kMillimetres), IoError) << p;  // several channels or 8-bit
  }
  // 8-bit grey where depth is expected, 16-bit where a mask is: the same messages as before.
  PngSpec s8;
  s8.width = w;
  s8.height = h;
  s8.bit_depth = 8;
  const fs::path p8 = dir / "grey8.png";
  write_bytes(p8, encode_png(s8, test_samples(w, h, 1, 8, 10)));
  try {
    read_depth(p8, kMillimetres);
    ADD_FAILURE() << "no IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("8-bit image where 16-bit depth is expected"),
              std::string::npos)
        << e.what();
  }
  PngSpec s16 = s8;
  s16.bit_depth = 16;
  const fs::path p16 = dir / "grey16.png";
  write_bytes(p16, encode_png(s16, test_samples(w, h, 1, 16, 11)));
  EXPECT_THROW(read_mask(p16), IoError);
  // A non-PNG named .png, and a missing file.
  write_bytes(dir / "text.png", "hello");
  cv::Mat fast;
  EXPECT_FALSE(read_gray_png(dir / "text.png", 16, fast));
  EXPECT_FALSE(read_gray_png(dir / "missing.png", 16, fast));
  EXPECT_THROW(read_depth(dir / "text.png", kMillimetres), IoError);
  EXPECT_THROW(read_depth(dir / "missing.png", kMillimetres), IoError);
  // An invalid scale is still reported for a valid 16-bit PNG.
  EXPECT_THROW(read_depth(p16, DepthUnits(0.0)), IoError);
  EXPECT_THROW(read_depth(p16, DepthUnits(std::nan(""))), IoError);
  EXPECT_THROW(read_depth(p16, DepthUnits(1e300)), IoError);  // infinite as a float divisor
}

// ---- Damaged files -----------------------------------------------------------------------------

void expect_io_error_naming(const std::function<void()>& f, const fs::path& p,
                            const std::string& what) {
  try {
    f();
    ADD_FAILURE() << what << ": no IoError for " << p;
  } catch (const IoError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(p.string()), std::string::npos) << what << ": " << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << what << ": " << message;
  }
}

// Offsets of each chunk's type field in a PNG.
std::size_t chunk_offset(const Bytes& png, const char* type, int which = 0) {
  std::size_t pos = 8;
  while (pos + 8 <= png.size()) {
    const std::uint32_t len =
        (static_cast<std::uint32_t>(static_cast<unsigned char>(png[pos])) << 24) |
        (static_cast<unsigned char>(png[pos + 1]) << 16) |
        (static_cast<unsigned char>(png[pos + 2]) << 8) | static_cast<unsigned char>(png[pos + 3]);
    if (png.compare(pos + 4, 4, type) == 0 && which-- == 0) return pos;
    pos += 12 + len;
  }
  return Bytes::npos;
}

// Recomputes the CRC of the chunk at `pos` (so a change to its data is not caught by the CRC).
void fix_crc(Bytes& png, std::size_t pos) {
  const std::uint32_t len =
      (static_cast<std::uint32_t>(static_cast<unsigned char>(png[pos])) << 24) |
      (static_cast<unsigned char>(png[pos + 1]) << 16) |
      (static_cast<unsigned char>(png[pos + 2]) << 8) | static_cast<unsigned char>(png[pos + 3]);
  const std::uint32_t crc =
      static_cast<std::uint32_t>(libdeflate_crc32(0, png.data() + pos + 4, len + 4));
  for (int i = 0; i < 4; ++i) png[pos + 8 + len + i] = static_cast<char>(crc >> (24 - 8 * i));
}

TEST(PngGray, DamagedFilesGiveAnIoErrorNamingTheFile) {
  TempDir dir;
  const int w = 61, h = 40;
  PngSpec s;
  s.width = w;
  s.height = h;
  s.idat_size = 500;
  const auto samples = test_samples(w, h, 1, 16, 12);
  const Bytes good = encode_png(s, samples);
  const cv::Mat expected = divided(to_mat(samples, w, h, 16), 1000.0);
  int index = 0;
  auto check = [&](const Bytes& bytes, const std::string& what, bool may_still_decode = false) {
    const fs::path p = dir / ("bad" + std::to_string(index++) + ".png");
    write_bytes(p, bytes);
    cv::Mat fast;
    EXPECT_FALSE(read_gray_png(p, 16, fast)) << what;
    if (may_still_decode) {
      // Damage past the image data: OpenImageIO may decode it; then with the right pixels.
      try {
        EXPECT_TRUE(same(read_depth(p, kMillimetres), expected)) << what;
      } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
      }
    } else {
      expect_io_error_naming([&] { read_depth(p, kMillimetres); }, p, what);
    }
  };
  for (const double keep : {0.05, 0.3, 0.6, 0.9})
    check(good.substr(0, static_cast<std::size_t>(good.size() * keep)), "truncated");
  check(good.substr(0, 30), "truncated in IHDR");
  check(good.substr(0, good.size() - 12), "no IEND", true);
  check(good.substr(0, good.size() - 2), "IEND cut", true);

  const std::size_t idat = chunk_offset(good, "IDAT", 1);
  ASSERT_NE(idat, Bytes::npos);
  Bytes bad_crc = good;
  bad_crc[idat + 8 + 17] ^= 0x40;
  check(bad_crc, "IDAT byte flipped, CRC mismatch");
  Bytes bad_deflate = bad_crc;
  fix_crc(bad_deflate, idat);
  check(bad_deflate, "IDAT byte flipped, CRC fixed (corrupt deflate data)");
  Bytes bad_ihdr = good;
  bad_ihdr[8 + 8 + 3] ^= 0x01;  // width changes, IHDR CRC no longer matches
  check(bad_ihdr, "IHDR CRC mismatch");

  // A filter type byte of 7 in row 3 (chunks and checksums all valid).
  PngSpec bad_filter = s;
  bad_filter.filter = [](int row) { return row == 3 ? 7 : row % 5; };
  check(encode_png(bad_filter, samples), "invalid filter type");
  // Fewer rows of data than the header says: the stream is short.
  Bytes short_data = encode_png(s, samples);
  {
    PngSpec taller = s;
    taller.height = h + 5;
    const Bytes header_of_taller = encode_png(taller, test_samples(w, h + 5, 1, 16, 12));
    // IHDR of the taller image (33 bytes after the signature) with the shorter image's data.
    short_data.replace(8, 25, header_of_taller.substr(8, 25));
  }
  check(short_data, "too little image data");
  // Bytes after the end of the zlib stream inside IDAT (libpng warns and decodes).
  PngSpec trailing = s;
  trailing.trailing_zlib = Bytes(16, '\x5a');
  check(encode_png(trailing, samples), "data after the zlib stream", true);
}

}  // namespace
}  // namespace hdc::io
