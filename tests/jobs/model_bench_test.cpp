// jobs::run_model_bench called directly: the record's consistency (the timed runs, the text and
// JSON printing live in the CLI's test) and options refused with the field they violate.
#include "jobs/model_bench.h"

#include <gtest/gtest.h>

#include "jobs/error.h"
#include "support/test_support.h"

namespace {

hdc::jobs::ModelBenchOptions small_bench() {
  hdc::jobs::ModelBenchOptions o;
  o.weights = hdc::test::source_dir() / "tests/model/golden/hdcnet-smfm1-btmfm1-240x320.h5";
  o.width = 64;
  o.height = 64;
  o.threads = 1;
  o.iters = 2;
  o.warmup = 1;
  return o;
}

TEST(ModelBenchJob, RecordsTheTimedRunsAndTheModel) {
  const nlohmann::json j = hdc::jobs::run_model_bench(small_bench());
  EXPECT_EQ(j.at("times_s").size(), 2u);
  EXPECT_EQ(j.at("arch"), "hdcnet");
  EXPECT_EQ(j.at("width"), 64);
  EXPECT_EQ(j.at("height"), 64);
  EXPECT_FALSE(j.contains("profile"));
  EXPECT_FALSE(j.contains("vs_fp32"));
}

TEST(ModelBenchJob, InvalidOptionsNameTheField) {
  for (const auto& [set, field] :
       std::vector<std::pair<void (*)(hdc::jobs::ModelBenchOptions&), std::string>>{
           {[](hdc::jobs::ModelBenchOptions& o) { o.iters = 0; }, "iters = 0"},
           {[](hdc::jobs::ModelBenchOptions& o) { o.warmup = 0; }, "warmup = 0"},
           {[](hdc::jobs::ModelBenchOptions& o) { o.width = 0; }, "width = 0"},
           {[](hdc::jobs::ModelBenchOptions& o) { o.height = 1 << 16; }, "height = 65536"},
           {[](hdc::jobs::ModelBenchOptions& o) { o.weights.clear(); }, "weights"}}) {
    hdc::jobs::ModelBenchOptions o = small_bench();
    set(o);
    EXPECT_EQ(o.invalid_reason().rfind(field, 0), 0u) << o.invalid_reason();
    EXPECT_THROW(hdc::jobs::run_model_bench(o), hdc::jobs::JobError) << field;
  }
}

}  // namespace
