// The DREDS and STD readers against the upstream loader's decoding, re-implemented in numpy with
// Debian's python3 + OpenCV + PIL (tests/io/dreds_upstream_decode.py): depth, instance ids and
// the material-derived object region, bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "io/atomic_file.h"
#include "io/dataset.h"
#include "io/image.h"
#include "io/synth.h"
#include "support/test_support.h"

namespace hdc::io {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

bool bytes_equal(const cv::Mat& m, const std::string& bytes) {
  if (!m.isContinuous() || m.total() * m.elemSize() != bytes.size()) return false;
  return std::memcmp(m.data, bytes.data(), bytes.size()) == 0;
}

void cross_check(const std::string& dataset, const fs::path& root, const std::string& split) {
  const auto d = open_dataset({dataset, root, split, {}, {}});
  hdc::test::TempDir out;
  std::string command = hdc::test::python3() + " '" +
                        (hdc::test::source_dir() / "tests/io/dreds_upstream_decode.py").string() +
                        "'";
  for (std::size_t i = 0; i < d->size(); ++i) {
    const FrameSources& s = d->record(i).sources;
    command += " '" + (out / std::to_string(i)).string() + "' '" + s.raw_depth + "' '" +
               s.gt_depth + "' '" + s.mask + "' '" + s.metadata + "'";
  }
  std::string text;
  if (hdc::test::run_command(command + " 2>&1", &text) != 0) {
    if (text.find("ModuleNotFoundError") != std::string::npos)
      GTEST_SKIP() << "python3 with numpy, OpenCV and PIL not available: " << text;
    FAIL() << text;
  }
  std::istringstream lines(text);
  for (std::size_t i = 0; i < d->size(); ++i) {
    std::string line;
    ASSERT_TRUE(std::getline(lines, line)) << text;
    const json py = json::parse(line);
    const Frame f = d->load(i);
    SCOPED_TRACE(f.id);
    ASSERT_EQ(py["rows"].get<int>(), f.height());
    ASSERT_EQ(py["cols"].get<int>(), f.width());
    const std::string base = (out / std::to_string(i)).string();
    EXPECT_TRUE(bytes_equal(f.raw_depth, read_file(base + ".raw.f32")));
    EXPECT_TRUE(bytes_equal(f.gt_depth, read_file(base + ".gt.f32")));
    EXPECT_TRUE(bytes_equal(f.instances, read_file(base + ".ids.i32")));
    EXPECT_TRUE(bytes_equal(f.mask, read_file(base + ".region.u8")));
    EXPECT_EQ(f.raw_non_finite, py["raw_non_finite"].get<std::size_t>());
    EXPECT_EQ(f.gt_non_finite, py["gt_non_finite"].get<std::size_t>());
  }
}

synth::SynthOptions cross_check_options() {
  synth::SynthOptions o;
  o.seed = 11;
  o.scenes = 1;
  o.perspectives = 2;  // the odd frame stores NaN / +Inf where there is no depth
  o.width = 96;
  o.height = 54;
  return o;
}

TEST(PythonCrossCheck, DredsSynthMatchesTheUpstreamRules) {
  hdc::test::TempDir dir;
  synth::write_dreds(dir.path(), cross_check_options());
  cross_check("dreds", dir.path(), "catknown-test");
  cross_check("dreds", dir.path(), "catnovel");
}

TEST(PythonCrossCheck, DredsMaskValueJustBelowAnId) {
  hdc::test::TempDir dir;
  synth::write_dreds(dir.path(), cross_check_options());
  // Rewrite one mask with every value nudged one float down: ids become id - 1 where the
  // product falls below the integer, in both decoders alike.
  const auto d = open_dataset({"dreds", dir.path(), "catknown-val", {}, {}});
  const Frame f = d->load(std::size_t{0});
  cv::Mat stored(f.instances.size(), CV_32FC3, cv::Scalar(0, 0, 0));
  for (int y = 0; y < stored.rows; ++y)
    for (int x = 0; x < stored.cols; ++x)
      stored.at<cv::Vec3f>(y, x)[0] =
          std::nextafter(static_cast<float>(f.instances.at<int>(y, x)) / 255.0f, 0.0f);
  write_exr_rgb(f.sources.mask, stored);
  cross_check("dreds", dir.path(), "catknown-val");
  const Frame g = d->load(std::size_t{0});
  EXPECT_GT(cv::countNonZero(g.instances != f.instances), 0);
}

TEST(PythonCrossCheck, StdSynthMatchesTheUpstreamRules) {
  hdc::test::TempDir dir;
  synth::write_std(dir.path(), cross_check_options());
  cross_check("std", dir.path(), "catknown");
  cross_check("std", dir.path(), "catnovel");
}

}  // namespace
}  // namespace hdc::io
