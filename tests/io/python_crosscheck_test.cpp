// The readers' depth and mask decoding against an independent decoder (Debian's python3 with
// OpenCV): real ClearGrasp sample frames and a synthetic TransCG dataset (uint16 PNG units).
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "io/dataset.h"
#include "io/synth.h"
#include "support/test_support.h"

namespace hdc::io {
namespace {

using nlohmann::json;

struct Stats {
  long long valid = 0;
  double min = 1e9, max = -1e9;
};

Stats stats(const cv::Mat& depth) {
  Stats s;
  for (int y = 0; y < depth.rows; ++y)
    for (int x = 0; x < depth.cols; ++x) {
      const double v = depth.at<float>(y, x);
      if (std::isfinite(v) && v > 0) {
        ++s.valid;
        s.min = std::min(s.min, v);
        s.max = std::max(s.max, v);
      }
    }
  return s;
}

// Runs depth_stats.py on (scale, file) pairs; one JSON object per pair.
std::vector<json> python_stats(const std::vector<std::pair<std::string, std::string>>& files) {
  std::string command = hdc::test::python3() + " '" +
                        (hdc::test::source_dir() / "tests/io/depth_stats.py").string() + "'";
  for (const auto& [scale, file] : files) command += " " + scale + " '" + file + "'";
  std::string out;
  if (hdc::test::run_command(command + " 2>/dev/null", &out) != 0) return {};
  std::vector<json> result;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) result.push_back(json::parse(line));
  return result;
}

void compare(const Frame& f, const std::vector<json>& py, std::size_t at, std::size_t gt_nan) {
  SCOPED_TRACE(f.id);
  const Stats raw = stats(f.raw_depth), gt = stats(f.gt_depth);
  ASSERT_FALSE(py[at].contains("error")) << py[at];
  EXPECT_EQ(raw.valid, py[at]["valid"].get<long long>());
  EXPECT_NEAR(raw.min, py[at]["min"].get<double>(), 1e-6);
  EXPECT_NEAR(raw.max, py[at]["max"].get<double>(), 1e-6);
  EXPECT_EQ(gt.valid, py[at + 1]["valid"].get<long long>());
  EXPECT_EQ(gt_nan, py[at + 1]["non_finite"].get<std::size_t>());
  EXPECT_NEAR(gt.min, py[at + 1]["min"].get<double>(), 1e-6);
  EXPECT_NEAR(gt.max, py[at + 1]["max"].get<double>(), 1e-6);
  EXPECT_EQ(cv::countNonZero(f.mask), py[at + 2]["nonzero"].get<int>());
}

TEST(PythonCrossCheck, ClearGraspRealSample) {
  const auto root = hdc::test::shared_fixture("cleargrasp-sample");
  if (!root) GTEST_SKIP() << "../shared/fixtures/cleargrasp-sample is not present";
  const auto dataset = open_dataset({"cleargrasp", *root, {}, {}, {"real-val"}});
  std::vector<std::pair<std::string, std::string>> files;
  for (std::size_t i = 0; i < dataset->size(); ++i) {
    const FrameSources& s = dataset->record(i).sources;
    files.insert(files.end(), {{"1", s.raw_depth}, {"1", s.gt_depth}, {"mask", s.mask}});
  }
  const std::vector<json> py = python_stats(files);
  if (py.empty()) GTEST_SKIP() << "python3 with OpenCV not available";
  ASSERT_EQ(py.size(), files.size());
  for (std::size_t i = 0; i < dataset->size(); ++i) {
    const Frame f = dataset->load(i);
    compare(f, py, 3 * i, f.gt_non_finite);
  }
}

TEST(PythonCrossCheck, SyntheticTransCgUnits) {
  hdc::test::TempDir dir;
  synth::SynthOptions options;
  options.scenes = 2;
  options.perspectives = 1;
  options.width = 128;
  options.height = 72;
  synth::write_transcg(dir.path(), options);
  const auto dataset = open_dataset({"transcg", dir.path(), "all", "both", {}});
  std::vector<std::pair<std::string, std::string>> files;
  for (std::size_t i = 0; i < dataset->size(); ++i) {
    const FrameRecord& r = dataset->record(i);
    const std::string scale = r.camera == "d435" ? "0.001" : "0.00025";
    files.insert(
        files.end(),
        {{scale, r.sources.raw_depth}, {scale, r.sources.gt_depth}, {"mask", r.sources.mask}});
  }
  const std::vector<json> py = python_stats(files);
  if (py.empty()) GTEST_SKIP() << "python3 with OpenCV not available";
  ASSERT_EQ(py.size(), files.size());
  for (std::size_t i = 0; i < dataset->size(); ++i) compare(dataset->load(i), py, 3 * i, 0);
}

}  // namespace
}  // namespace hdc::io
