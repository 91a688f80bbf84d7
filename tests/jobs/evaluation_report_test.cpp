// The main job builds its report from the in-memory result (reports::make_eval_run); `hdc-eval
// report --from` reads the same types back from the folder (reports::load_eval_run). Both must
// be the same evaluation, and so give the same report files byte for byte.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "job_fixture.h"
#include "jobs/evaluation_run.h"
#include "reports/eval_run.h"
#include "reports/report.h"
#include "runs/provenance.h"
#include "runs/summary.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;
using hdc::reports::EvalRun;

// Bit for bit (NaN equals NaN).
bool same(const hdc::reports::MetricValues& a, const hdc::reports::MetricValues& b) {
  for (std::size_t m = 0; m < a.size(); ++m)
    if (!(a[m] == b[m] || (std::isnan(a[m]) && std::isnan(b[m])))) return false;
  return true;
}

void expect_same_run(const EvalRun& memory, const EvalRun& disk) {
  EXPECT_EQ(memory.dir, disk.dir);
  EXPECT_EQ(to_json(memory.summary), to_json(disk.summary));
  ASSERT_EQ(memory.methods.size(), disk.methods.size());
  for (std::size_t i = 0; i < memory.methods.size(); ++i) {
    const auto &a = memory.methods[i], &b = disk.methods[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.frames, b.frames);
    EXPECT_EQ(a.skipped, b.skipped);
    EXPECT_EQ(a.empty_mask, b.empty_mask);
    EXPECT_TRUE(same(a.metrics, b.metrics)) << a.name;
    EXPECT_TRUE(same(a.whole_image, b.whole_image)) << a.name;
    EXPECT_TRUE(same(a.pooled, b.pooled)) << a.name;
    ASSERT_EQ(a.depth_bins.size(), b.depth_bins.size());
    for (std::size_t k = 0; k < a.depth_bins.size(); ++k)
      EXPECT_TRUE(same(a.depth_bins[k].values, b.depth_bins[k].values)) << a.name << " bin " << k;
    EXPECT_EQ(a.weights.has_value(), b.weights.has_value());
  }
  ASSERT_EQ(memory.per_frame.size(), disk.per_frame.size());
  for (std::size_t r = 0; r < memory.per_frame.size(); ++r) {
    const auto &a = memory.per_frame[r], &b = disk.per_frame[r];
    EXPECT_EQ(a.method + " " + a.frame_id, b.method + " " + b.frame_id);
    EXPECT_EQ(a.pixels, b.pixels);
    EXPECT_TRUE(same(a.values, b.values)) << a.method << " " << a.frame_id;
  }
  EXPECT_EQ(memory.summary_csv.header, disk.summary_csv.header);
  EXPECT_EQ(memory.summary_csv.rows, disk.summary_csv.rows);
  ASSERT_EQ(memory.frames.size(), disk.frames.size());
  for (const auto& [id, info] : memory.frames) {
    ASSERT_TRUE(disk.frames.count(id)) << id;
    EXPECT_EQ(info.camera, disk.frames.at(id).camera);
    EXPECT_EQ(info.scene_type, disk.frames.at(id).scene_type);
  }
}

void expect_same_report(const EvalRun& memory, const fs::path& out, const fs::path& temp) {
  hdc::reports::ReportOptions options;
  options.bootstrap.resamples = 100;
  options.ablation = true;
  hdc::reports::write_report(std::vector<EvalRun>{memory}, options, temp / "memory");
  hdc::reports::write_report(std::vector<fs::path>{out}, options, temp / "disk");
  std::size_t files = 0;
  for (const auto& entry : fs::directory_iterator(temp / "disk")) {
    const fs::path name = entry.path().filename();
    EXPECT_EQ(hdc::test::read_text(temp / "memory" / name), hdc::test::read_text(entry.path()))
        << name;
    ++files;
  }
  EXPECT_GE(files, 14u);
}

hdc::runs::Provenance written_provenance(const fs::path& out) {
  return hdc::runs::provenance_from_json(
      nlohmann::json::parse(hdc::test::read_text(out / "summary.json")).at("provenance"));
}

TEST(EvaluationReportJob, InMemoryRunIsTheFolderReadBack) {
  hdc::test::TempDir dir;
  hdc::jobs::EvaluationRunOptions o;
  o.dataset = hdc::test::small_transcg();
  o.models = {{"tdcnet", hdc::test::demo_weights("tdcnet-demo-smfm0-btmfm0.h5")}};
  o.methods = {"raw", "inpaint"};
  o.out = dir / "out";
  o.write_report = false;
  o.threads = 1;
  o.command = "test";
  const auto run = hdc::jobs::run_evaluation(o);
  const EvalRun memory = hdc::reports::make_eval_run(o.out, run.result, written_provenance(o.out));
  const EvalRun disk = hdc::reports::load_eval_run(o.out);
  expect_same_run(memory, disk);
  ASSERT_TRUE(memory.find_method("tdcnet")->weights.has_value());
  EXPECT_EQ(memory.find_method("tdcnet")->weights->arch, "tdcnet");
  expect_same_report(memory, o.out, dir.path());
}

// The extra and aligned metrics (summary.json methods.NAME.extra) take the same path.
TEST(EvaluationReportJob, InMemoryRunWithExtraMetricsIsTheFolderReadBack) {
  hdc::test::TempDir dir;
  hdc::jobs::EvaluationRunOptions o;
  o.dataset = hdc::test::small_transcg();
  o.methods = {"raw", "inpaint"};
  o.out = dir / "out";
  o.write_report = false;
  o.aligned = true;
  o.command = "test";
  const auto run = hdc::jobs::run_evaluation(o);
  const EvalRun memory = hdc::reports::make_eval_run(o.out, run.result, written_provenance(o.out));
  ASSERT_FALSE(memory.summary.methods.at("raw").extra.is_null());
  expect_same_run(memory, hdc::reports::load_eval_run(o.out));
  expect_same_report(memory, o.out, dir.path());
}

}  // namespace
