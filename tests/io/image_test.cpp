#include "io/image.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "io/error.h"
#include "support/test_support.h"

namespace hdc::io {
namespace {

using hdc::test::TempDir;

template <typename F>
void expect_io_error(F&& f, const std::filesystem::path& file, const std::string& what) {
  try {
    f();
    FAIL() << "no error for " << file;
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
}

cv::Mat ramp_depth(int w, int h) {
  cv::Mat d(h, w, CV_32FC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      d.at<float>(y, x) = (x + y) % 7 == 0 ? 0.0f : 0.3f + 0.001f * (x + 3 * y);
  return d;
}

TEST(Image, Png16DepthRoundTripInUnits) {
  TempDir dir;
  const cv::Mat depth = ramp_depth(40, 30);
  write_depth_png16(dir / "d.png", depth, 4000.0);
  const cv::Mat back = read_depth(dir / "d.png", DepthUnits(4000.0));
  ASSERT_EQ(back.type(), CV_32FC1);
  ASSERT_EQ(back.size(), depth.size());
  // Independently decoded with OpenCV: the stored integers are round(metres * 4000).
  const cv::Mat raw = cv::imread((dir / "d.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(raw.type(), CV_16UC1);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x) {
      const float m = depth.at<float>(y, x);
      EXPECT_EQ(raw.at<std::uint16_t>(y, x), static_cast<int>(std::lround(m * 4000.0)));
      EXPECT_NEAR(back.at<float>(y, x), m, 0.5 / 4000.0 + 1e-7);
    }
}

TEST(Image, ExrDepthFloatExactHalfClose) {
  TempDir dir;
  cv::Mat depth = ramp_depth(33, 17);
  depth.at<float>(1, 1) = std::numeric_limits<float>::quiet_NaN();
  depth.at<float>(2, 2) = std::numeric_limits<float>::infinity();
  write_depth_exr(dir / "f.exr", depth, false);
  write_depth_exr(dir / "h.exr", depth, true);
  std::size_t bad_f = 99, bad_h = 99;
  const cv::Mat f = read_depth(dir / "f.exr", DepthUnits(1.0), &bad_f);
  const cv::Mat h = read_depth(dir / "h.exr", DepthUnits(1.0), &bad_h);
  EXPECT_EQ(bad_f, 2u);
  EXPECT_EQ(bad_h, 2u);
  for (int y = 0; y < 17; ++y)
    for (int x = 0; x < 33; ++x) {
      const float m = (y == x && (y == 1 || y == 2)) ? 0.0f : depth.at<float>(y, x);
      EXPECT_EQ(f.at<float>(y, x), m);
      EXPECT_NEAR(h.at<float>(y, x), m, 1e-3);
    }
}

TEST(Image, RgbAndMask) {
  TempDir dir;
  cv::Mat rgb(20, 10, CV_8UC3, cv::Scalar(10, 120, 250));
  write_rgb(dir / "c.png", rgb);
  const cv::Mat back = read_rgb(dir / "c.png");
  EXPECT_EQ(cv::norm(back, rgb, cv::NORM_INF), 0.0);
  // OpenCV's decoder returns B,G,R: the file holds R=10 first.
  const cv::Mat bgr = cv::imread((dir / "c.png").string());
  EXPECT_EQ(bgr.at<cv::Vec3b>(0, 0)[2], 10);
  // RGBA: alpha is dropped, colours are not premultiplied by it.
  cv::Mat bgra(20, 10, CV_8UC4, cv::Scalar(250, 120, 10, 40));
  cv::imwrite((dir / "rgba.png").string(), bgra);
  EXPECT_EQ(cv::norm(read_rgb(dir / "rgba.png"), rgb, cv::NORM_INF), 0.0);
  write_rgb(dir / "c.jpg", rgb);
  EXPECT_LE(cv::norm(read_rgb(dir / "c.jpg"), rgb, cv::NORM_INF), 3.0);

  cv::Mat mask = cv::Mat::zeros(20, 10, CV_8UC1);
  mask(cv::Rect(2, 3, 4, 5)) = 1;
  write_mask(dir / "m.png", mask);
  const cv::Mat m = read_mask(dir / "m.png");
  EXPECT_EQ(cv::countNonZero(m == 255), 20);
  EXPECT_EQ(cv::countNonZero(m), 20);
  EXPECT_EQ(read_image_size(dir / "m.png"), cv::Size(10, 20));
}

TEST(Image, WrongKindsAreNamedErrors) {
  TempDir dir;
  const cv::Mat grey8(8, 8, CV_8UC1, cv::Scalar(7));
  cv::imwrite((dir / "grey8.png").string(), grey8);
  expect_io_error([&] { read_depth(dir / "grey8.png", kMillimetres); }, dir / "grey8.png",
                  "8-bit image where 16-bit depth is expected");
  expect_io_error([&] { read_rgb(dir / "grey8.png"); }, dir / "grey8.png", "expected an 8-bit RGB");
  const cv::Mat rgb16(8, 8, CV_16UC3, cv::Scalar(7, 8, 9));
  cv::imwrite((dir / "rgb16.png").string(), rgb16);
  expect_io_error([&] { read_depth(dir / "rgb16.png", kMillimetres); }, dir / "rgb16.png",
                  "expected a 1-channel 16-bit depth image");
  expect_io_error([&] { read_rgb(dir / "rgb16.png"); }, dir / "rgb16.png", "expected an 8-bit RGB");
  expect_io_error([&] { read_mask(dir / "rgb16.png"); }, dir / "rgb16.png",
                  "expected an 8-bit mask");
  expect_io_error([&] { read_depth(dir / "none.png", kMillimetres); }, dir / "none.png",
                  "not found");
  std::ofstream(dir / "junk.png") << "definitely not a png";
  expect_io_error([&] { read_mask(dir / "junk.png"); }, dir / "junk.png", "");
  expect_io_error(
      [&] { write_depth_png16(dir / "far.png", cv::Mat(2, 2, CV_32F, cv::Scalar(20.0)), 4000); },
      dir / "far.png", "does not fit");
}

TEST(Image, TruncatedFilesAreNamedErrors) {
  TempDir dir;
  write_depth_png16(dir / "d.png", ramp_depth(64, 48), 1000.0);
  write_depth_exr(dir / "d.exr", ramp_depth(64, 48), true);
  for (const char* name : {"d.png", "d.exr"}) {
    std::ifstream in(dir / name, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto cut = dir / (std::string("cut-") + name);
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() * 2 / 3);
    expect_io_error([&] { read_depth(cut, kMillimetres); }, cut, "");
  }
}

}  // namespace
}  // namespace hdc::io
