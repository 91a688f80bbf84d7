#include "jobs/comparison.h"

#include "jobs/error.h"

namespace hdc::jobs {
namespace {

// Which paper table fits this run: TransCG -> Table I; ClearGrasp real frames -> Table II.
std::string table_for(const EvaluationRunOptions& run) {
  if (run.dataset.dataset == "transcg") return "transcg";
  if (run.protocol.rfind("cleargrasp-real", 0) == 0) return "cleargrasp_real";
  if (!run.dataset.subsets.empty()) {
    bool all_real = true;
    for (const auto& s : run.dataset.subsets) all_real = all_real && s.rfind("real-", 0) == 0;
    if (all_real) return "cleargrasp_real";
  }
  return "";
}

}  // namespace

std::string reported_table(const ComparisonOptions& options) {
  if (options.reported == "none") return "";
  if (options.reported == "transcg" || options.reported == "cleargrasp_real")
    return options.reported;
  if (options.reported != "auto")
    throw JobError("--reported '" + options.reported +
                   "': expected auto, transcg, cleargrasp_real or none");
  const std::string table = table_for(options.run);
  if (table.empty())
    throw JobError(
        "compare: no paper table for this selection (Table I is TransCG, Table II ClearGrasp "
        "real); give --reported none to compare measured methods only");
  return table;
}

EvaluationRunResult run_comparison(const ComparisonOptions& options) {
  EvaluationRunOptions run = options.run;
  run.report.reported = reported_table(options);
  return run_evaluation(run);
}

}  // namespace hdc::jobs
