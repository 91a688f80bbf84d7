// `hdc-eval merge OUT1 OUT2 ... --out OUTDIR`: combines the OUTDIRs of `--shard K/N` runs into
// the result of one run over the whole selection (jobs/merge.h).
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli/commands.h"
#include "jobs/command_line.h"
#include "jobs/merge.h"

namespace hdc::cli {
namespace fs = std::filesystem;

void add_merge_command(CLI::App& app) {
  auto inputs = std::make_shared<std::vector<fs::path>>();
  auto out = std::make_shared<fs::path>();
  auto report = std::make_shared<bool>(true);
  auto restart = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand(
      "merge", "Combine the OUTDIRs of --shard K/N runs into the single-run result");
  cmd->add_option("inputs", *inputs,
                  "The shards' OUTDIRs (all N of them; of the main job or of align)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", *out, "Output folder")->required();
  cmd->add_flag("!--no-report", *report,
                "Skip the report (it needs the dataset at the root the shards recorded)");
  cmd->add_flag("--restart", *restart,
                "Replace the complete result of another command in --out (its files are "
                "removed first)");
  cmd->callback([inputs, out, report, restart] {
    const jobs::MergeResult merged =
        jobs::run_merge({*inputs, *out, *report, jobs::process_command_line(), *restart});
    if (merged.alignment) {
      std::cout << "merged " << merged.shards << " align shard(s), "
                << merged.alignment->report.frames.size() << " frames, into " << out->string()
                << "\n";
      return;
    }
    std::cout << "merged " << merged.shards << " shard(s), " << merged.result.frames.size()
              << " frames, into " << out->string() << "\n";
    if (!merged.report.empty()) std::cout << "wrote " << out->string() << "/report.html\n";
  });
}

}  // namespace hdc::cli
