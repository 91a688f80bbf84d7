// Prediction stores: folder layouts (png/exr/npy, ids with sub-folders) and HDF5 stores.
#include "io/prediction_store.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>

#include "io/error.h"
#include "io/image.h"
#include "io/npy.h"
#include "support/test_support.h"

namespace hdc::io {
namespace {

cv::Mat ramp(int w, int h, float base) {
  cv::Mat m(h, w, CV_32FC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.at<float>(y, x) = base + 0.001f * static_cast<float>(x + 7 * y);
  return m;
}

TEST(PredictionStore, FolderWithNpyExrAndPngByFrameId) {
  test::TempDir dir;
  const cv::Mat a = ramp(32, 24, 0.5f);
  write_npy(dir / "scene1/0/d435.npy", {24, 32}, a.ptr<float>());
  const cv::Mat b = ramp(16, 12, 0.7f);
  write_depth_exr(dir.path() / "scene1/0/l515.exr", b, /*half=*/false);
  cv::Mat c(10, 20, CV_32FC1, cv::Scalar(0.25f));
  write_depth_png16(dir.path() / "real-val/d435/000000080.png", c, 1000.0);
  // A batch-first (1, H, W) array is accepted.
  write_npy(dir / "scene2/0/d435.npy", {1, 24, 32}, a.ptr<float>());

  const auto source = PredictionSource::open(dir.path());
  EXPECT_TRUE(source->contains("scene1/0/d435"));
  EXPECT_TRUE(source->contains("scene1/0/l515"));
  EXPECT_FALSE(source->contains("scene1/1/d435"));
  EXPECT_EQ(cv::norm(source->read("scene1/0/d435"), a, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(source->read("scene2/0/d435"), a, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(source->read("scene1/0/l515"), b, cv::NORM_INF), 0.0);
  const cv::Mat png = source->read("real-val/d435/000000080");
  ASSERT_EQ(png.type(), CV_32FC1);
  EXPECT_NEAR(png.at<float>(3, 4), 0.25f, 1e-7);  // 250 mm
}

TEST(PredictionStore, MissingAmbiguousAndBadFilesNameTheFileAndFrame) {
  test::TempDir dir;
  const cv::Mat a = ramp(8, 6, 1.0f);
  write_npy(dir / "s/0/d435.npy", {6, 8}, a.ptr<float>());
  write_depth_exr(dir.path() / "s/0/d435.exr", a);
  const std::vector<float> three(2 * 3 * 4, 1.0f);
  write_npy(dir / "s/1/d435.npy", {2, 3, 4}, three.data());
  const auto source = PredictionSource::open(dir.path());
  try {
    source->read("s/9/d435");
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_EQ(e.frame_id(), "s/9/d435");
    EXPECT_NE(std::string(e.what()).find("s/9/d435.{png,exr,npy}"), std::string::npos) << e.what();
  }
  try {
    source->read("s/0/d435");
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("ambiguous"), std::string::npos) << e.what();
  }
  try {
    source->read("s/1/d435");
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("2-D"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("s/1/d435.npy"), std::string::npos) << e.what();
  }
  EXPECT_THROW(source->read("../escape"), IoError);
  EXPECT_THROW(PredictionSource::open(dir / "nothing-here"), IoError);
  std::ofstream(dir / "notes.txt") << "x";
  EXPECT_THROW(PredictionSource::open(dir / "notes.txt"), IoError);
}

TEST(PredictionStore, Hdf5WriterIsAtomicAndRoundTrips) {
  test::TempDir dir;
  const auto target = dir / "preds.h5";
  const cv::Mat a = ramp(40, 30, 0.3f);
  const cv::Mat b = ramp(20, 10, 0.9f);
  {
    PredictionStoreWriter writer(target);
    writer.write("scene3/2/d435", a);
    writer.write("real-val/d435/000000123", b);
    EXPECT_THROW(writer.write("scene3/2/d435", a), IoError);  // twice
    EXPECT_FALSE(std::filesystem::exists(target));            // not before finish()
    writer.finish();
  }
  ASSERT_TRUE(std::filesystem::exists(target));
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 1u);  // no temporary left behind

  const auto source = PredictionSource::open(target);
  EXPECT_TRUE(source->contains("scene3/2/d435"));
  EXPECT_FALSE(source->contains("scene3/2"));  // a group, not a dataset
  EXPECT_FALSE(source->contains("scene3/9/d435"));
  EXPECT_EQ(cv::norm(source->read("scene3/2/d435"), a, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(source->read("real-val/d435/000000123"), b, cv::NORM_INF), 0.0);
  try {
    source->read("scene3/9/d435");
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_EQ(e.frame_id(), "scene3/9/d435");
    EXPECT_NE(std::string(e.what()).find("preds.h5"), std::string::npos) << e.what();
  }
}

TEST(PredictionStore, UnfinishedWriterLeavesNothing) {
  test::TempDir dir;
  {
    PredictionStoreWriter writer(dir / "partial.h5");
    writer.write("a/b", ramp(4, 4, 1.0f));
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
  EXPECT_THROW(PredictionStoreWriter(dir / "x.txt"), IoError);
}

TEST(PredictionStore, NonFiniteStoredValuesAreKept) {
  // .npy keeps NaN as stored (the metrics count it as a failed pixel, never as a NaN metric).
  test::TempDir dir;
  const std::vector<float> v = {1.0f, std::numeric_limits<float>::quiet_NaN(), 2.0f, 3.0f};
  write_npy(dir / "f.npy", {2, 2}, v.data());
  const cv::Mat m = PredictionSource::open(dir.path())->read("f");
  EXPECT_TRUE(std::isnan(m.at<float>(0, 1)));
}

}  // namespace
}  // namespace hdc::io
