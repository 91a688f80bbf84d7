// run.json's type (runs/run_record.h): to_json / from_json round trip, and the file the
// evaluation job writes reads back as the run it describes.
#include <gtest/gtest.h>

#include "job_fixture.h"
#include "jobs/evaluation_run.h"
#include "metrics/error.h"
#include "runs/run_record.h"
#include "support/test_support.h"

namespace {

using namespace hdc;

TEST(RunDescription, RoundTripsThroughJson) {
  runs::RunDescription r;
  r.fingerprint = runs::run_fingerprint(test::small_transcg(), metrics::make_protocol("transcg"),
                                        {{"m", "model", "/w/m.h5", "abc", "bf16", ""},
                                         {"s", "store", "/p", "", "", "/p"},
                                         {"raw", "raw", "sensor depth", "", "", ""}},
                                        {"m"}, {"scene1/0/d435"}, "skip", 1, 3);
  r.selection = {10, 1, 0};
  runs::WeightsProvenance w;
  w.file = "/w/m.h5";
  w.sha256 = "abc";
  w.arch = "hdcnet";
  w.smfm = true;
  w.btmfm = false;
  w.precision = "bf16";
  r.weights["m"] = w;
  r.report = {"transcg", true};
  r.merged_from = {"/a", "/b"};
  const nlohmann::json j = runs::to_json(r);
  EXPECT_TRUE(j["fingerprint"]["dataset"]["root"].get<std::string>().front() == '/');
  EXPECT_EQ(j["fingerprint"]["shard"]["index"], 2);
  EXPECT_FALSE(j["fingerprint"]["methods"][2].contains("sha256"));
  EXPECT_EQ(j["fingerprint"]["methods"][1]["file"], "/p");
  const runs::RunDescription back = runs::run_description_from_json(j, "run.json");
  EXPECT_EQ(runs::to_json(back), j);
  EXPECT_EQ(back.fingerprint.shard_index, 1u);
  EXPECT_TRUE(back.weights.at("m").smfm);
  EXPECT_EQ(back.report.reported, "transcg");

  nlohmann::json broken = j;
  broken["fingerprint"].erase("protocol");
  EXPECT_THROW(runs::run_description_from_json(broken, "run.json"), metrics::MetricsError);
  broken = j;
  broken["fingerprint"]["shard"]["index"] = 4;
  EXPECT_THROW(runs::run_description_from_json(broken, "run.json"), metrics::MetricsError);
}

TEST(RunDescription, TheEvaluationJobsRunJsonReadsBack) {
  test::TempDir dir;
  jobs::EvaluationRunOptions o;
  o.dataset = test::small_transcg();
  o.methods = {"raw"};
  o.out = dir / "out";
  o.write_report = false;
  jobs::run_evaluation(o);
  const runs::RunDescription r = runs::read_run_description(dir / "out");
  ASSERT_EQ(r.fingerprint.methods.size(), 1u);
  EXPECT_EQ(r.fingerprint.methods[0].kind, "raw");
  EXPECT_EQ(r.fingerprint.protocol.name, "transcg");
  EXPECT_EQ(r.selection.selected, hdc::io::open_dataset(o.dataset)->size());
  EXPECT_TRUE(r.merged_from.empty());
  EXPECT_EQ(runs::to_json(r).dump(1) + "\n", test::read_text(dir / "out" / "run.json"));
}

}  // namespace
