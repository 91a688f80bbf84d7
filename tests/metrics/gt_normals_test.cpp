// GT normals readers (io/normals_reader.h): the encodings of both datasets, named errors for
// malformed files, and, on the real ClearGrasp sample frames, the axis convention measured
// against normals computed from the frames' own GT depth.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "io/dataset.h"
#include "io/error.h"
#include "io/image.h"
#include "io/normals_reader.h"
#include "io/png_libpng.h"
#include "metrics/object_geometry.h"
#include "metrics/surface_normals.h"
#include "support/test_support.h"

namespace hdc {
namespace {

TEST(GtNormals, ClearGraspExrIsOpenGlAxesWithASentinel) {
  test::TempDir dir;
  cv::Mat stored(2, 3, CV_32FC3, cv::Scalar(0.0f, 0.6f, 0.8f));  // R, G, B = x, y, z (OpenGL)
  stored.at<cv::Vec3f>(0, 1) = {-1.0f, -1.0f, -1.0f};            // no normal
  stored.at<cv::Vec3f>(1, 2) = {0.0f, 0.1f, 0.1f};               // far from unit: no normal
  stored.at<cv::Vec3f>(1, 0) = {0.0f, 0.0f, 1.02f};              // near unit: normalised
  io::write_exr_rgb(dir / "n.exr", stored, true);
  const cv::Mat n = io::read_cleargrasp_normals(dir / "n.exr");
  ASSERT_EQ(n.type(), CV_32FC3);
  EXPECT_NEAR(n.at<cv::Vec3f>(0, 0)[1], -0.6, 1e-3);  // y and z negated into OpenCV axes
  EXPECT_NEAR(n.at<cv::Vec3f>(0, 0)[2], -0.8, 1e-3);
  EXPECT_EQ(n.at<cv::Vec3f>(0, 1), cv::Vec3f(0, 0, 0));
  EXPECT_EQ(n.at<cv::Vec3f>(1, 2), cv::Vec3f(0, 0, 0));
  EXPECT_NEAR(n.at<cv::Vec3f>(1, 0)[2], -1.0, 1e-6);
}

TEST(GtNormals, TransCGPngIsOpenCvBgrOfHalfRange) {
  test::TempDir dir;
  // OpenCV wrote B, G, R = nx, ny, nz as (n + 1) / 2 * 255: n = (0, -0.6, -0.8) (facing the
  // camera, tilted up) is B 128 (rounded), G 51, R 25.5 -> 26.
  cv::Mat bgr(2, 2, CV_8UC3, cv::Scalar(128, 51, 26));
  bgr.at<cv::Vec3b>(1, 1) = {0, 0, 0};
  hdc::io::write_png(dir / "depth1-gt-sn.png", bgr, hdc::io::PngOrder::bgr);
  const cv::Mat n = io::read_transcg_normals(dir / "depth1-gt-sn.png");
  const cv::Vec3f a = n.at<cv::Vec3f>(0, 0);
  EXPECT_NEAR(a[0], 0.0, 0.01);
  EXPECT_NEAR(a[1], -0.6, 0.01);
  EXPECT_NEAR(a[2], -0.8, 0.01);
  EXPECT_NEAR(cv::norm(a), 1.0, 1e-5);
  EXPECT_EQ(n.at<cv::Vec3f>(1, 1), cv::Vec3f(0, 0, 0));
}

TEST(GtNormals, MalformedFilesAreNamedErrors) {
  test::TempDir dir;
  io::write_mask(dir / "grey.png", cv::Mat(4, 4, CV_8UC1, cv::Scalar(255)));
  try {
    io::read_transcg_normals(dir / "grey.png");
    FAIL() << "a grey PNG was accepted as normals";
  } catch (const io::IoError& e) {
    EXPECT_EQ(e.file(), (dir / "grey.png").string());
    EXPECT_NE(std::string(e.what()).find("8-bit 3-channel"), std::string::npos) << e.what();
  }
  EXPECT_THROW(io::read_cleargrasp_normals(dir / "grey.png"), io::IoError);
  EXPECT_THROW(io::read_cleargrasp_normals(dir / "missing.exr"), io::IoError);
  {
    std::ofstream junk(dir / "junk.exr");
    junk << "not an exr";
  }
  EXPECT_THROW(io::read_cleargrasp_normals(dir / "junk.exr"), io::IoError);
}

TEST(GtNormals, PathsFollowTheDatasetLayouts) {
  io::Frame f;
  f.dataset = "cleargrasp";
  f.sources.gt_depth = "/r/real-val/d435/000000080-opaque-depth-img.exr";
  EXPECT_EQ(io::gt_normals_path(f), "/r/real-val/d435/000000080-normals.exr");
  f.sources.gt_depth = "/r/synthetic-val/x-val/depth-imgs-rectified/000000002-depth-rectified.exr";
  EXPECT_EQ(io::gt_normals_path(f),
            "/r/synthetic-val/x-val/camera-normals/000000002-cameraNormals.exr");
  f.dataset = "transcg";
  f.sources.gt_depth = "/t/scene1/0/depth2-gt.png";
  EXPECT_EQ(io::gt_normals_path(f), "/t/scene1/0/depth2-gt-sn.png");
  std::string why;
  f.dataset = "other";
  EXPECT_TRUE(io::gt_normals_path(f, &why).empty());
  EXPECT_FALSE(why.empty());
}

// The measurement behind read_cleargrasp_normals' axis convention: normals computed from each
// sample frame's GT depth agree with the file's normals (read as documented) far better than
// chance, on every real and synthetic sample frame.
TEST(GtNormals, ClearGraspSampleNormalsAgreeWithTheirGtDepth) {
  const auto root = test::shared_fixture("cleargrasp-sample");
  if (!root) GTEST_SKIP() << "../shared/fixtures/cleargrasp-sample absent";
  io::DatasetOptions options;
  options.dataset = "cleargrasp";
  options.root = *root;
  const auto dataset = io::open_dataset(options);
  ASSERT_GE(dataset->size(), 7u);
  for (std::size_t i = 0; i < dataset->size(); ++i) {
    const io::Frame frame = dataset->load(i, io::LoadParts{false});
    const cv::Mat gt_normals = io::read_gt_normals(frame);
    ASSERT_EQ(gt_normals.size(), frame.size()) << frame.id;
    const cv::Mat from_depth = metrics::normals_from_depth(frame.gt_depth, frame.intrinsics);
    const cv::Mat all(frame.size(), CV_8UC1, cv::Scalar(255));
    const auto s = metrics::score_normals(from_depth, gt_normals, all);
    ASSERT_TRUE(s.has_value()) << frame.id;
    EXPECT_LT(s->median_deg, 30.0) << frame.id;
    EXPECT_GT(s->within_30, 50.0) << frame.id;
  }
}

}  // namespace
}  // namespace hdc
