// `hdc-eval compare`: the comparison with published methods (the paper's Table I on TransCG,
// Table II on ClearGrasp real), jobs/comparison.h: the main job over the given methods, the
// report with the measured rows and, in their own block, the paper's reported rows.
#include <memory>
#include <stdexcept>

#include "cli/commands.h"
#include "cli/evaluation_options.h"
#include "jobs/comparison.h"

namespace hdc::cli {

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
    jobs::ComparisonOptions comparison;
    comparison.reported = *reported;
    comparison.run = job_options(*args, models, reports::ReportOptions{});
    run_evaluation_job(comparison.run, [&comparison](const jobs::EvaluationRunOptions& run) {
      comparison.run = run;
      return jobs::run_comparison(comparison);
    });
  });
}

}  // namespace hdc::cli
