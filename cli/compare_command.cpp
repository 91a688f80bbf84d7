// `hdc-eval compare`: the comparison with published methods (the paper's Table I on TransCG,
// Table II on ClearGrasp real). Runs the main job over the given methods and writes the report
// with the measured rows and, in their own block, the paper's reported rows.
#include <memory>
#include <stdexcept>

#include "cli/commands.h"
#include "cli/evaluation_run.h"

namespace hdc::cli {
namespace {

// Which paper table fits this run: TransCG -> Table I; ClearGrasp real frames -> Table II.
std::string reported_table_for(const EvaluationArgs& args) {
  if (args.dataset.dataset == "transcg") return "transcg";
  if (args.protocol.rfind("cleargrasp-real", 0) == 0) return "cleargrasp_real";
  if (!args.dataset.subsets.empty()) {
    bool all_real = true;
    for (const auto& s : args.dataset.subsets) all_real = all_real && s.rfind("real-", 0) == 0;
    if (all_real) return "cleargrasp_real";
  }
  return "";
}

}  // namespace

void add_compare_command(CLI::App& app) {
  auto args = std::make_shared<EvaluationArgs>();
  auto reported = std::make_shared<std::string>("auto");
  CLI::App* cmd = app.add_subcommand(
      "compare", "Comparison table (Table I / II): measured methods beside the paper's rows");
  cmd->add_option("--reported", *reported,
                  "Paper rows: auto (TransCG -> Table I, ClearGrasp real -> Table II), transcg, "
                  "cleargrasp_real or none")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "transcg", "cleargrasp_real", "none"}));
  add_evaluation_options(*cmd, *args, "Evaluation", true);
  cmd->callback([args, reported] {
    if (args->dataset.dataset.empty()) throw std::runtime_error("compare needs --dataset");
    std::vector<ModelSpec> models;
    for (const std::string& w : args->weights) models.push_back(split_assignment(w, "--weights"));
    reports::ReportOptions report;
    if (*reported == "auto") {
      report.reported = reported_table_for(*args);
      if (report.reported.empty())
        throw std::runtime_error(
            "compare: no paper table for this selection (Table I is TransCG, Table II ClearGrasp "
            "real); give --reported none to compare measured methods only");
    } else if (*reported != "none") {
      report.reported = *reported;
    }
    run_evaluation(*args, models, report);
  });
}

}  // namespace hdc::cli
