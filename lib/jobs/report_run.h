// `hdc-eval report --from A [--from B ...] --out DIR`: the report of finished evaluations
// (reports/report.h) written into its own output folder with the jobs' life cycle
// (jobs/output_folder.h): locked while written, marked complete last, and never into a folder
// that holds another job's result or is one of its inputs.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "reports/report.h"

namespace hdc::jobs {

struct ReportRunOptions {
  std::vector<std::filesystem::path> from;  // complete evaluation OUTDIRs, each once
  reports::ReportOptions report;
  std::filesystem::path out;
  bool restart = false;  // replace another complete result in `out`

  // "" when valid, else the option at fault (no --from, no --out); `report` is checked by
  // reports::write_report, the inputs' contents by the job.
  std::string invalid_reason() const;
};

// Returns out/report.html. Throws JobError for an incomplete input (saying how to finish it),
// an input given twice, `out` among the inputs or held by another result; ReportsError for
// malformed inputs.
std::filesystem::path run_report(const ReportRunOptions& options);

}  // namespace hdc::jobs
