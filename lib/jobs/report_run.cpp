#include "jobs/report_run.h"

#include <system_error>

#include <nlohmann/json.hpp>

#include "io/path_checks.h"
#include "jobs/error.h"
#include "jobs/output_folder.h"

namespace hdc::jobs {
namespace fs = std::filesystem;

std::string ReportRunOptions::invalid_reason() const {
  if (from.empty()) return "report: give at least one --from folder";
  if (out.empty()) return "report: --out is required";
  return "";
}

fs::path run_report(const ReportRunOptions& options) {
  if (const std::string reason = options.invalid_reason(); !reason.empty()) throw JobError(reason);
  io::require_utf8_path(options.out, "--out");
  nlohmann::json inputs = nlohmann::json::array();
  for (std::size_t i = 0; i < options.from.size(); ++i) {
    const fs::path& dir = options.from[i];
    std::error_code ec;
    if (fs::equivalent(dir, options.out, ec))
      throw JobError("report: --out " + options.out.string() + " is one of the --from folders (" +
                     dir.string() + "); write the report to a folder of its own");
    for (std::size_t j = 0; j < i; ++j)
      if (fs::equivalent(options.from[j], dir, ec))
        throw JobError("report: --from " + dir.string() + " given twice (also as " +
                       options.from[j].string() + ")");
    const CompletionMarker marker = require_complete(dir, "report --from");
    if (marker.kind != kEvaluationKind)
      throw JobError("report --from " + dir.string() + ": holds " + marker.kind +
                     " results, not an evaluation");
    inputs.push_back(fs::absolute(dir).lexically_normal().string());
  }
  const reports::ReportOptions& r = options.report;
  nlohmann::json pairs = nlohmann::json::array();
  for (const auto& [a, b] : r.pairs) pairs.push_back({a, b});
  const nlohmann::json fingerprint = {
      {"from", inputs},
      {"reported", r.reported},
      {"ablation", r.ablation},
      {"ablation_reported", r.ablation_reported},
      {"bootstrap", {{"resamples", r.bootstrap.resamples}, {"seed", r.bootstrap.seed}}},
      {"pairs", pairs}};
  OutputFolder folder(options.out);
  folder.claim(kReportKind, fingerprint, {.restart = options.restart});
  folder.begin_outputs();
  reports::write_report(options.from, r, options.out);
  folder.mark_complete();
  return options.out / "report.html";
}

}  // namespace hdc::jobs
