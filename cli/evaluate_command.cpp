// The main job: `hdc-eval --dataset transcg|cleargrasp --root DIR [--weights NAME=FILE.h5 ...]
// [--pred NAME=PATH ...] [--method raw|inpaint] --out OUTDIR` runs models, scores stored
// predictions and built-in baselines under a named protocol and writes the OUTDIR contract
// (jobs/evaluation_run.h). Options live on the root app; the run happens when no subcommand was
// given.
#include <memory>

#include "cli/commands.h"
#include "cli/evaluation_options.h"

namespace hdc::cli {

void add_evaluate_options(CLI::App& app) {
  auto args = std::make_shared<EvaluationArgs>();
  add_evaluation_options(app, *args, "Evaluation (the main job, no subcommand)", true);
  app.callback([&app, args] {
    if (!app.get_subcommands().empty()) return;
    if (args->dataset.dataset.empty()) throw CLI::CallForHelp();
    std::vector<ModelSpec> models;
    for (const std::string& w : args->weights) models.push_back(split_assignment(w, "--weights"));
    run_evaluation_job(job_options(*args, models, reports::ReportOptions{}));
  });
}

}  // namespace hdc::cli
