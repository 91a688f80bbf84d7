// The dataset part of run.json (runs/run_record.h) and the default protocol, as the reader
// registry (io/dataset_registry.h) decides them: a reader's defaults are recorded, the fields of
// options a reader does not take keep the values earlier runs recorded, and they read back
// unset so that the selection opens again.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "io/dataset_registry.h"
#include "metrics/error.h"
#include "metrics/protocol.h"
#include "runs/run_record.h"

namespace hdc::runs {
namespace {

using nlohmann::json;

RunFingerprint fingerprint_of(io::DatasetOptions dataset, const std::string& protocol_name) {
  Protocol protocol = make_protocol(protocol_name);
  resolve_frame_set(protocol, dataset);
  return run_fingerprint(dataset, protocol, {{"raw", "raw", "sensor depth", "", "", ""}}, {}, {},
                         "fail", 0, 1);
}

TEST(RunRecordDataset, ClearGraspKeepsTheRecordedFieldsAndReadsBackWithoutThem) {
  const RunFingerprint f =
      fingerprint_of({"cleargrasp", "/data/cg", {}, {}, {"real-val"}}, "cleargrasp");
  const json j = to_json(f);
  EXPECT_EQ(j["dataset"], json({{"name", "cleargrasp"},
                                {"root", "/data/cg"},
                                {"split", "test"},
                                {"camera", "both"},
                                {"subsets", {"real-val"}}}));
  EXPECT_EQ(j["protocol"]["frame_set"], json({"real-val"}));
  const RunFingerprint back = run_fingerprint_from_json(j, "run.json");
  EXPECT_FALSE(back.dataset.split.has_value());
  EXPECT_FALSE(back.dataset.camera.has_value());
  EXPECT_EQ(back.dataset.subsets, std::vector<std::string>{"real-val"});
  EXPECT_NO_THROW(io::check_dataset_options(back.dataset));  // merge opens it again
  EXPECT_EQ(to_json(back), j);
}

TEST(RunRecordDataset, TransCgRecordsItsDefaults) {
  const json j = to_json(fingerprint_of({"transcg", "/data/t", {}, "l515", {}}, "transcg"));
  EXPECT_EQ(j["dataset"]["split"], "test");
  EXPECT_EQ(j["dataset"]["camera"], "l515");
  EXPECT_EQ(j["dataset"]["subsets"], json::array());
  EXPECT_EQ(j["protocol"]["frame_set"], json::array());
  const RunFingerprint back = run_fingerprint_from_json(j, "run.json");
  EXPECT_EQ(back.dataset.split, "test");
  EXPECT_EQ(back.dataset.camera, "l515");
}

TEST(RunRecordDataset, AFrameSetProtocolNeedsAReaderThatTakesSubsets) {
  io::DatasetOptions transcg{"transcg", "/data/t", {}, {}, {}};
  Protocol p = make_protocol("cleargrasp-real-val");
  EXPECT_THROW(resolve_frame_set(p, transcg), MetricsError);
  io::DatasetOptions cleargrasp{"cleargrasp", "/data/cg", {}, {}, {}};
  resolve_frame_set(p, cleargrasp);
  EXPECT_EQ(cleargrasp.subsets, p.frame_set);
}

TEST(RunRecordDataset, DefaultProtocolsComeFromTheRegistry) {
  for (const io::DatasetReaderInfo& reader : io::dataset_readers()) {
    EXPECT_EQ(default_protocol_for(reader.name), reader.default_protocol);
    EXPECT_NO_THROW(make_protocol(reader.default_protocol)) << reader.name;  // a known protocol
  }
  EXPECT_EQ(default_protocol_for("cleargrasp"), "cleargrasp");
  EXPECT_THROW(default_protocol_for("nyu"), MetricsError);
}

}  // namespace
}  // namespace hdc::runs
