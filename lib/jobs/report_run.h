// `hdc-eval report --from A [--from B ...] --out DIR`: the report of finished evaluations
// (reports/report.h) written into its own output folder with the jobs' life cycle
// (jobs/output_folder.h): locked while written, marked complete last, and never into a folder
// that holds another job's result or is one of its inputs.
#pragma once

#include <filesystem>
#include <vector>

#include "reports/report.h"

namespace hdc::jobs {

struct ReportRunOptions {
  std::vector<std::filesystem::path> from;  // complete evaluation OUTDIRs, each once
  reports::ReportOptions report;
  std::filesystem::path out;
  bool restart = false;  // replace another complete result in `out`
};

// Returns out/report.html. Throws JobError for an incomplete input (saying how to finish it),
// an input given twice, `out` among the inputs or held by another result; ReportsError for
// malformed inputs.
std::filesystem::path run_report(const ReportRunOptions& options);

}  // namespace hdc::jobs
