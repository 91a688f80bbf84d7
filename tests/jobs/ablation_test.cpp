// jobs::ablation_models: each variant's label must match the fusion flags its weights record.
#include "jobs/ablation.h"

#include <gtest/gtest.h>

#include "job_fixture.h"
#include "jobs/error.h"

namespace {

using hdc::jobs::ablation_models;
using hdc::jobs::JobError;
using hdc::test::demo_weights;

std::string refusal(const std::vector<hdc::jobs::NamedPath>& variants) {
  try {
    ablation_models(variants);
  } catch (const JobError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(AblationJob, LabelsMatchingTheRecordedFlagsBecomeModelMethods) {
  const auto models = ablation_models({{"none", demo_weights("tdcnet-demo-smfm0-btmfm0.h5")},
                                       {"both", demo_weights("hdcnet-demo-smfm1-btmfm1.h5")}});
  ASSERT_EQ(models.size(), 2u);
  EXPECT_EQ(models[0].first, "hdcnet-none");
  EXPECT_EQ(models[1].first, "hdcnet-both");
  EXPECT_EQ(models[1].second, demo_weights("hdcnet-demo-smfm1-btmfm1.h5"));
}

TEST(AblationJob, MislabelledUnknownRepeatedOrWrongArchitectureIsRefused) {
  EXPECT_NE(
      refusal({{"smfm", demo_weights("hdcnet-demo-smfm0-btmfm1.h5")}}).find("label it 'btmfm'"),
      std::string::npos);
  EXPECT_NE(refusal({{"half", demo_weights("hdcnet-demo-smfm0-btmfm1.h5")}})
                .find("the label must be none, smfm, btmfm or both"),
            std::string::npos);
  EXPECT_NE(refusal({{"btmfm", demo_weights("hdcnet-demo-smfm0-btmfm1.h5")},
                     {"btmfm", demo_weights("hdcnet-demo-smfm0-btmfm1.h5")}})
                .find("label given twice"),
            std::string::npos);
  EXPECT_NE(refusal({{"smfm", demo_weights("tdcnet-demo-smfm0-btmfm0.h5")}})
                .find("the ablation is of hdcnet"),
            std::string::npos);
}

// run_ablation refuses its options before reading any weights file, naming the option.
TEST(AblationJob, InvalidOptionsAreRefusedByOption) {
  const auto refusal = [](const hdc::jobs::AblationOptions& o) {
    try {
      hdc::jobs::run_ablation(o);
    } catch (const JobError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  hdc::jobs::AblationOptions o;
  o.run.dataset = hdc::test::small_transcg();
  o.run.out = "never-written";
  EXPECT_NE(refusal(o).find("at least one --variant"), std::string::npos);
  o.variants = {{"half", "missing.h5"}};
  EXPECT_NE(refusal(o).find("the label must be none, smfm, btmfm or both"), std::string::npos);
  o.variants = {{"none", "missing.h5"}};
  o.run.shard_count = 0;
  EXPECT_NE(refusal(o).find("--shard"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists("never-written"));
}

}  // namespace
