// The SMFM / BTMFM ablation (the paper's Table III): HDCNet weights files labelled none, smfm,
// btmfm or both (the fusion modules on). Each label must match the fusion flags recorded in its
// weights (a mislabelled file would put a wrong row in the table); the variants then run as the
// main job's models (method hdcnet-LABEL), with the report in the Table III layout.
#pragma once

#include <string>
#include <vector>

#include "jobs/evaluation_run.h"

namespace hdc::jobs {

struct AblationOptions {
  std::vector<NamedPath> variants;  // (LABEL, weights file)
  // Everything else of the run (stored predictions, built-in methods, dataset, OUTDIR...);
  // its models and report.ablation are set by the job.
  EvaluationRunOptions run;

  // "" when the ablation can run, else what is wrong: no --variant, an unknown or repeated
  // label, or the run's own invalid_reason(). (The weights files are checked by the job.)
  std::string invalid_reason() const;
};

// The variants checked (labels known and given once, architecture hdcnet, or tdcnet as 'none';
// recorded flags equal to the label) as model methods hdcnet-LABEL, in order. Throws JobError
// naming the --variant and what its weights record.
std::vector<NamedPath> ablation_models(const std::vector<NamedPath>& variants);

EvaluationRunResult run_ablation(const AblationOptions& options);

}  // namespace hdc::jobs
