#include "jobs/evaluation_outdir.h"

#include "jobs/error.h"
#include "jobs/evaluation_report.h"
#include "runs/output_writer.h"

namespace hdc::jobs {

void finish_evaluation_outdir(OutputFolder& folder, const std::function<void()>& write_run_files,
                              const EvaluationOutputs& outputs) {
  if (!outputs.result || !outputs.provenance)
    throw JobError(folder.path().string() + ": no result to write");
  folder.begin_outputs();
  write_run_files();
  runs::write_evaluation_outputs(*outputs.result, *outputs.provenance, folder.path());
  if (outputs.report_dataset) {
    if (!outputs.fingerprint) throw JobError(folder.path().string() + ": report without its run");
    write_evaluation_report(*outputs.report_dataset, *outputs.fingerprint, outputs.result->protocol,
                            *outputs.result, *outputs.provenance, folder.path(), outputs.report);
  }
  folder.mark_complete();
}

}  // namespace hdc::jobs
