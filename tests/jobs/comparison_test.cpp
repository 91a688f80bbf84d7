// jobs::reported_table: which paper table a comparison shows.
#include "jobs/comparison.h"

#include <gtest/gtest.h>

#include "jobs/error.h"

namespace {

hdc::jobs::ComparisonOptions comparison(const std::string& dataset, const std::string& reported,
                                        std::vector<std::string> subsets = {},
                                        const std::string& protocol = "") {
  hdc::jobs::ComparisonOptions o;
  o.reported = reported;
  o.run.dataset.dataset = dataset;
  o.run.dataset.subsets = std::move(subsets);
  o.run.protocol = protocol;
  return o;
}

TEST(ComparisonJob, AutoPicksTheTableOfTheSelection) {
  using hdc::jobs::reported_table;
  EXPECT_EQ(reported_table(comparison("transcg", "auto")), "transcg");
  EXPECT_EQ(reported_table(comparison("cleargrasp", "auto", {"real-val/d435", "real-test"})),
            "cleargrasp_real");
  EXPECT_EQ(reported_table(comparison("cleargrasp", "auto", {}, "cleargrasp-real-test")),
            "cleargrasp_real");
  EXPECT_THROW(reported_table(comparison("cleargrasp", "auto", {"synthetic-val"})),
               hdc::jobs::JobError);
  EXPECT_THROW(reported_table(comparison("cleargrasp", "auto")), hdc::jobs::JobError);
}

TEST(ComparisonJob, ExplicitChoicesAreTakenAsGiven) {
  using hdc::jobs::reported_table;
  EXPECT_EQ(reported_table(comparison("cleargrasp", "none", {"synthetic-val"})), "");
  EXPECT_EQ(reported_table(comparison("cleargrasp", "transcg")), "transcg");
  EXPECT_THROW(reported_table(comparison("transcg", "table-9")), hdc::jobs::JobError);
}

// run_comparison refuses its own options and the run's before any work, naming the option.
TEST(ComparisonJob, InvalidOptionsAreRefusedByOption) {
  const auto refusal = [](const hdc::jobs::ComparisonOptions& o) {
    try {
      hdc::jobs::run_comparison(o);
    } catch (const hdc::jobs::JobError& e) {
      EXPECT_EQ(o.invalid_reason(), e.what());
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_NE(refusal(comparison("transcg", "table-9")).find("--reported 'table-9'"),
            std::string::npos);
  EXPECT_NE(refusal(comparison("cleargrasp", "auto")).find("no paper table"), std::string::npos);
  // A valid choice, but the run has no --root.
  EXPECT_NE(refusal(comparison("transcg", "transcg")).find("--root is required"),
            std::string::npos);
}

}  // namespace
