// jobs::dataset_info called directly.
#include "jobs/info.h"

#include <gtest/gtest.h>

#include "job_fixture.h"
#include "jobs/error.h"

namespace {

TEST(InfoJob, FactsOfEveryFrameAndTheSummary) {
  const auto& d = hdc::test::small_transcg();
  const auto dataset = hdc::io::open_dataset(d);
  const nlohmann::json info = hdc::jobs::dataset_info({d, hdc::io::OnError::kFail, 0});
  ASSERT_EQ(info["frames"].size(), dataset->size());
  EXPECT_EQ(info["summary"]["frames_indexed"].get<std::size_t>(), dataset->size());
  EXPECT_EQ(info["summary"]["skipped"].get<std::size_t>(), 0u);
  for (std::size_t i = 0; i < dataset->size(); ++i) {
    const auto& f = info["frames"][i];
    EXPECT_EQ(f["id"], dataset->record(i).id);  // dataset order
    EXPECT_EQ(f["width"], 320);
    EXPECT_EQ(f["height"], 240);
    EXPECT_GT(f["gt_valid"].get<long long>(), 0);
  }
  // One worker gives the same facts.
  EXPECT_EQ(hdc::jobs::dataset_info({d, hdc::io::OnError::kFail, 1}), info);
}

TEST(InfoJob, InvalidOptionsAreRefusedByOption) {
  const hdc::jobs::InfoOptions o{hdc::test::small_transcg(), hdc::io::OnError::kFail, -1};
  EXPECT_NE(o.invalid_reason().find("--threads"), std::string::npos) << o.invalid_reason();
  try {
    hdc::jobs::dataset_info(o);
    ADD_FAILURE() << "accepted";
  } catch (const hdc::jobs::JobError& e) {
    EXPECT_NE(std::string(e.what()).find("--threads"), std::string::npos) << e.what();
  }
}

}  // namespace
