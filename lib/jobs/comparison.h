// The comparison with published methods (the paper's Table I on TransCG, Table II on ClearGrasp
// real): the main job over the given methods, with the report showing the measured rows and, in
// their own block, the paper's reported rows.
#pragma once

#include <string>

#include "jobs/evaluation_run.h"

namespace hdc::jobs {

struct ComparisonOptions {
  // auto (TransCG -> Table I, ClearGrasp real frames -> Table II), transcg, cleargrasp_real or
  // none (measured methods only).
  std::string reported = "auto";
  EvaluationRunOptions run;  // its report.reported is set by the job

  // "" when the comparison can run, else what is wrong: an unknown --reported, auto where no
  // paper table fits the selection, or the run's own invalid_reason().
  std::string invalid_reason() const;
};

// The paper table `reported` names for this run (empty for none). Throws JobError for auto when
// no table fits the selection, or for an unknown name (the run itself is not checked).
std::string reported_table(const ComparisonOptions& options);

EvaluationRunResult run_comparison(const ComparisonOptions& options);

}  // namespace hdc::jobs
