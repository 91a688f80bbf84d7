// The general image codec module (io/image_codec.h): loaded only when a file needs it, and a
// missing module is a clear error naming the file and where it was looked for.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/core.hpp>
#include <string>

#include "io/error.h"
#include "io/image.h"
#include "support/test_support.h"

namespace {

using hdc::test::run_command;
using hdc::test::TempDir;

bool maps_contain(const std::string& needle) {
  std::ifstream maps("/proc/self/maps");
  for (std::string line; std::getline(maps, line);)
    if (line.find(needle) != std::string::npos) return true;
  return false;
}

cv::Mat ramp_depth() {
  cv::Mat depth(12, 16, CV_32FC1);
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) depth.at<float>(v, u) = 0.5f + 0.01f * float(u + v);
  return depth;
}

// One test for the whole sequence: the module, once loaded, stays for the process's life.
TEST(ImageCodecModule, PngFilesNeverLoadOpenImageIoAndOtherFormatsLoadItOnFirstUse) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "sanitizer builds link the codec module at start (lib/io/CMakeLists.txt)";
#endif
  ASSERT_FALSE(maps_contain("libOpenImageIO")) << "this test program must not link OpenImageIO";
  TempDir dir;
  const cv::Mat depth = ramp_depth();
  cv::Mat rgb(12, 16, CV_8UC3, cv::Scalar(10, 200, 30));
  cv::Mat mask(12, 16, CV_8UC1, cv::Scalar(255));
  hdc::io::write_depth_png16(dir / "d.png", depth, 1000.0);
  hdc::io::write_rgb(dir / "c.png", rgb);
  hdc::io::write_mask(dir / "m.png", mask);
  EXPECT_EQ(hdc::io::read_image_size(dir / "c.png"), cv::Size(16, 12));
  const cv::Mat back = hdc::io::read_depth(dir / "d.png", hdc::io::kMillimetres);
  EXPECT_NEAR(back.at<float>(3, 4), 0.57f, 1e-6);
  EXPECT_EQ(cv::norm(hdc::io::read_rgb(dir / "c.png"), rgb, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::countNonZero(hdc::io::read_mask(dir / "m.png")), 12 * 16);
  EXPECT_FALSE(maps_contain("libhdc_io_oiio")) << "PNG files loaded the codec module";
  EXPECT_FALSE(maps_contain("libOpenImageIO")) << "PNG files loaded OpenImageIO";

  hdc::io::write_depth_exr(dir / "d.exr", depth);
  EXPECT_TRUE(maps_contain("libhdc_io_oiio"));
  EXPECT_TRUE(maps_contain("libOpenImageIO"));
  const cv::Mat exr = hdc::io::read_depth(dir / "d.exr", hdc::io::kMillimetres);
  EXPECT_EQ(cv::norm(exr, depth, cv::NORM_INF), 0.0);
  hdc::io::write_rgb(dir / "c.jpg", rgb, 100);
  EXPECT_LE(cv::norm(hdc::io::read_rgb(dir / "c.jpg"), rgb, cv::NORM_INF), 3.0);
}

// Run through the CLI: the module is looked up once per process, so the missing case needs a
// process of its own.
TEST(ImageCodecModule, MissingModuleIsAnErrorNamingTheFileAndTheModule) {
  TempDir dir;
  const std::string root = (dir / "cg").string();
  std::string out;
  ASSERT_EQ(run_command("'" + hdc::test::hdc_eval_exe() + "' synth --layout cleargrasp --out '" +
                            root + "' --seed 2 --width 64 --height 36 2>&1",
                        &out),
            0)
      << out;
  const int status = run_command("HDC_IO_CODEC_MODULE=/nonexistent/libhdc_io_oiio.so '" +
                                     hdc::test::hdc_eval_exe() +
                                     "' info --dataset cleargrasp --root '" + root + "' 2>&1",
                                 &out);
  EXPECT_NE(status, 0) << out;
  // The first non-PNG file the command reads (a ClearGrasp JPEG or EXR), by its path.
  EXPECT_TRUE(out.find(root + "/") != std::string::npos &&
              (out.find(".jpg") != std::string::npos || out.find(".exr") != std::string::npos))
      << out;
  EXPECT_NE(out.find("cannot decode image"), std::string::npos) << out;
  EXPECT_NE(out.find("/nonexistent/libhdc_io_oiio.so"), std::string::npos) << out;
  EXPECT_NE(out.find("HDC_IO_CODEC_MODULE"), std::string::npos) << out;
}

}  // namespace
