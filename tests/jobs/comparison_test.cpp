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

}  // namespace
