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

// What is wrong with `reported` for this selection, or "".
std::string reported_reason(const ComparisonOptions& options) {
  if (options.reported != "auto" && options.reported != "none" && options.reported != "transcg" &&
      options.reported != "cleargrasp_real")
    return "--reported '" + options.reported + "': expected auto, transcg, cleargrasp_real or none";
  if (options.reported == "auto" && table_for(options.run).empty())
    return "compare: no paper table for this selection (Table I is TransCG, Table II ClearGrasp "
           "real); give --reported none to compare measured methods only";
  return "";
}

}  // namespace

std::string ComparisonOptions::invalid_reason() const {
  if (std::string reason = reported_reason(*this); !reason.empty()) return reason;
  return run.invalid_reason();
}

std::string reported_table(const ComparisonOptions& options) {
  if (const std::string reason = reported_reason(options); !reason.empty()) throw JobError(reason);
  if (options.reported == "none") return "";
  return options.reported == "auto" ? table_for(options.run) : options.reported;
}

EvaluationRunResult run_comparison(const ComparisonOptions& options) {
  if (const std::string reason = options.invalid_reason(); !reason.empty()) throw JobError(reason);
  EvaluationRunOptions run = options.run;
  run.report.reported = reported_table(options);
  return run_evaluation(run);
}

}  // namespace hdc::jobs
