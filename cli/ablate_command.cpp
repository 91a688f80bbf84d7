// `hdc-eval ablate`: the SMFM / BTMFM ablation (the paper's Table III), jobs/ablation.h. Each
// --variant LABEL=FILE names an HDCNet weights file whose recorded fusion flags must match
// LABEL; the main job runs over all variants (plus any --pred / --method) and writes the report
// with the Table III layout.
#include <memory>

#include "cli/commands.h"
#include "cli/evaluation_options.h"
#include "jobs/ablation.h"

namespace hdc::cli {

void add_ablate_command(CLI::App& app) {
  auto args = std::make_shared<EvaluationArgs>();
  auto variants = std::make_shared<std::vector<std::string>>();
  CLI::App* cmd = app.add_subcommand(
      "ablate", "SMFM/BTMFM ablation (Table III): evaluate HDCNet variants, check their flags");
  cmd->add_option("--variant", *variants,
                  "LABEL=FILE.h5 with LABEL none, smfm, btmfm or both (the fusion modules on)")
      ->required();
  add_evaluation_options(*cmd, *args, "Evaluation", false);
  cmd->callback([args, variants] {
    jobs::AblationOptions ablation;
    for (const std::string& v : *variants)
      ablation.variants.push_back(split_assignment(v, "--variant"));
    run_evaluation_job(job_options(*args, {}, reports::ReportOptions{}),
                       [&ablation](const jobs::EvaluationRunOptions& run) {
                         ablation.run = run;
                         return jobs::run_ablation(ablation);
                       });
  });
}

}  // namespace hdc::cli
