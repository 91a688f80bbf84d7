// LoadParts: a frame loaded without RGB has the same depths, mask and intrinsics as the whole
// frame, takes its size from the depth maps, never opens the RGB file, and still checks that
// depth, GT and mask agree in size.
#include <gtest/gtest.h>

#include <fstream>

#include "io/dataset.h"
#include "io/error.h"
#include "io/load_policy.h"
#include "io/png_libpng.h"
#include "io/synth.h"
#include "support/test_support.h"

namespace hdc::io {
namespace {

namespace fs = std::filesystem;
using hdc::test::TempDir;

const LoadParts kNoRgb{.rgb = false};

double max_abs_diff(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return -1.0;
  return cv::norm(a, b, cv::NORM_INF);
}

void expect_same_without_rgb(const Frame& full, const Frame& part) {
  EXPECT_EQ(part.id, full.id);
  EXPECT_TRUE(part.rgb.empty()) << part.id;
  EXPECT_FALSE(full.rgb.empty()) << full.id;
  EXPECT_EQ(max_abs_diff(part.raw_depth, full.raw_depth), 0.0) << part.id;
  EXPECT_EQ(max_abs_diff(part.gt_depth, full.gt_depth), 0.0) << part.id;
  EXPECT_EQ(max_abs_diff(part.mask, full.mask), 0.0) << part.id;
  EXPECT_EQ(part.raw_non_finite, full.raw_non_finite) << part.id;
  EXPECT_EQ(part.gt_non_finite, full.gt_non_finite) << part.id;
  EXPECT_EQ(part.width(), full.width()) << part.id;
  EXPECT_EQ(part.height(), full.height()) << part.id;
  EXPECT_EQ(part.width(), full.rgb.cols) << part.id;
  EXPECT_EQ(part.height(), full.rgb.rows) << part.id;
  EXPECT_EQ(part.intrinsics.fx, full.intrinsics.fx) << part.id;
  EXPECT_EQ(part.intrinsics.fy, full.intrinsics.fy) << part.id;
  EXPECT_EQ(part.intrinsics.cx, full.intrinsics.cx) << part.id;
  EXPECT_EQ(part.intrinsics.cy, full.intrinsics.cy) << part.id;
  EXPECT_EQ(part.intrinsics.width, full.intrinsics.width) << part.id;
  EXPECT_EQ(part.intrinsics.height, full.intrinsics.height) << part.id;
  EXPECT_EQ(part.camera, full.camera);
  EXPECT_EQ(part.scene_type, full.scene_type);
  EXPECT_EQ(part.sources.rgb, full.sources.rgb) << "sources still name the RGB file";
}

void overwrite(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
}

TEST(LoadParts, FrameSizeComesFromDepthWithoutRgb) {
  Frame f;
  f.gt_depth = cv::Mat(30, 40, CV_32FC1, cv::Scalar(1.0));
  EXPECT_EQ(f.width(), 40);
  EXPECT_EQ(f.height(), 30);
  Frame raw_only;
  raw_only.raw_depth = cv::Mat(7, 9, CV_32FC1, cv::Scalar(1.0));
  EXPECT_EQ(raw_only.size(), cv::Size(9, 7));
  f.rgb = cv::Mat(30, 40, CV_8UC3);
  EXPECT_EQ(f.size(), cv::Size(40, 30));
  EXPECT_EQ(Frame().width(), 0);
}

TEST(LoadParts, TransCgWithoutRgbMatchesTheWholeFrame) {
  TempDir dir;
  synth::SynthOptions options;
  options.scenes = 2;
  options.perspectives = 1;
  options.width = 160;
  options.height = 90;
  synth::write_transcg(dir.path(), options);
  const auto dataset = open_dataset({"transcg", dir.path(), "all", "both", {}});
  ASSERT_GE(dataset->size(), 4u);
  for (std::size_t i = 0; i < dataset->size(); ++i)
    expect_same_without_rgb(dataset->load(i), dataset->load(i, kNoRgb));
  // By id, through the skip policy, and the default (whole frame) overloads.
  expect_same_without_rgb(dataset->load("scene1/0/l515"), dataset->load("scene1/0/l515", kNoRgb));
  const auto via_policy = load_frame(*dataset, 0, OnError::kSkip, nullptr, kNoRgb);
  ASSERT_TRUE(via_policy.has_value());
  EXPECT_TRUE(via_policy->rgb.empty());
  EXPECT_FALSE(load_frame(*dataset, 0, OnError::kFail)->rgb.empty());

  // The RGB file is not opened at all: a corrupt one only fails whole-frame loads.
  const fs::path folder = dir / "scene1" / "0";
  overwrite(folder / "rgb1.png", "not a PNG");
  EXPECT_NO_THROW(dataset->load("scene1/0/d435", kNoRgb));
  EXPECT_THROW(dataset->load("scene1/0/d435"), IoError);

  // Sizes are still checked, against the GT depth.
  hdc::io::write_png(folder / "depth2-gt-mask.png", cv::Mat(90, 150, CV_8UC1, cv::Scalar(1)));
  try {
    dataset->load("scene1/0/l515", kNoRgb);
    ADD_FAILURE() << "no IoError for a mask of the wrong size";
  } catch (const IoError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find((folder / "depth2-gt-mask.png").string()), std::string::npos) << message;
    EXPECT_NE(message.find("mask is 150x90 but the GT depth"), std::string::npos) << message;
    EXPECT_NE(message.find("depth2-gt.png) is 160x90"), std::string::npos) << message;
  }
  hdc::io::write_png(folder / "depth2.png", cv::Mat(80, 160, CV_16UC1, cv::Scalar(900)));
  EXPECT_THROW(dataset->load("scene1/0/l515", kNoRgb), IoError);
}

TEST(LoadParts, ClearGraspWithoutRgbMatchesTheWholeFrame) {
  TempDir dir;
  synth::SynthOptions options;
  options.scenes = 1;
  options.perspectives = 2;
  options.width = 128;
  options.height = 72;
  synth::write_cleargrasp(dir.path(), options);
  const auto dataset = open_dataset({"cleargrasp", dir.path(), {}, {}, {}});
  ASSERT_GE(dataset->size(), 8u);
  bool real = false, synthetic = false;
  for (std::size_t i = 0; i < dataset->size(); ++i) {
    const Frame full = dataset->load(i);
    (full.scene_type == "real" ? real : synthetic) = true;
    expect_same_without_rgb(full, dataset->load(i, kNoRgb));
  }
  EXPECT_TRUE(real && synthetic);

  const auto index = dataset->find("real-val/d435/000000000");
  ASSERT_TRUE(index.has_value());
  const FrameRecord& record = dataset->record(*index);
  overwrite(record.sources.rgb, "not a JPEG");
  EXPECT_NO_THROW(dataset->load(*index, kNoRgb));
  EXPECT_THROW(dataset->load(*index), IoError);
}

}  // namespace
}  // namespace hdc::io
