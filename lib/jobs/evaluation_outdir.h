// The end of every evaluation OUTDIR (the main job, merge, hdc_eval.Evaluator.write), one
// sequence for all three: after the folder is claimed, the earlier result's files go and the
// folder stops being complete (OutputFolder::begin_outputs); the writer's own files come next
// (predictions.h5 and run.json: the main job from its journal, merge from its shards, Python from
// memory); then the metrics contract (runs/output_writer.h), the report when asked for
// (jobs/evaluation_report.h), and the completion marker last.
#pragma once

#include <filesystem>
#include <functional>

#include "io/dataset.h"
#include "jobs/output_folder.h"
#include "metrics/protocol.h"
#include "reports/report.h"
#include "runs/evaluation.h"
#include "runs/provenance.h"
#include "runs/run_record.h"

namespace hdc::jobs {

struct EvaluationOutputs {
  const runs::EvaluationResult* result = nullptr;
  const runs::Provenance* provenance = nullptr;
  // With a report: the run's fingerprint (its methods and kept predictions draw the error
  // maps), the dataset the panels are loaded from and the report's layout. Null: no report.
  const runs::RunFingerprint* fingerprint = nullptr;
  const io::Dataset* report_dataset = nullptr;
  reports::ReportOptions report;
};

// `folder` must be claimed. `write_run_files` writes predictions.h5 (if any) and run.json into
// folder.path(). Throws what the writers throw; the folder is then left incomplete, and the same
// command finishes it.
void finish_evaluation_outdir(OutputFolder& folder, const std::function<void()>& write_run_files,
                              const EvaluationOutputs& outputs);

}  // namespace hdc::jobs
