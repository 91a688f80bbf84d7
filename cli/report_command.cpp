// `hdc-eval report`: tables, statistics and report.html from one or more evaluation folders.
#include <iostream>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/number_options.h"
#include "jobs/report_run.h"
#include "reports/error.h"
#include "reports/report.h"

namespace hdc::cli {

void add_report_command(CLI::App& app) {
  struct Options {
    std::vector<std::string> from;
    std::string reported = "none";
    bool ablation = false;
    bool no_reported_ablation = false;
    std::string out;
    bool restart = false;
    int resamples = 2000;
    std::uint64_t seed = reports::BootstrapOptions{}.seed;
    std::vector<std::string> pairs;
  };
  auto options = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "report",
      "Comparison/ablation tables (CSV, Markdown, LaTeX, HTML), bootstrap intervals, "
      "breakdowns and a self-contained report.html from evaluation folders");
  cmd->add_option("--from", options->from, "evaluation folder (OUTDIR of the main job); repeatable")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--reported", options->reported,
                  "paper rows to show beside the measured ones: transcg (HDCNet Table I), "
                  "cleargrasp_real (Table II) or none")
      ->check(CLI::IsMember({"none", "transcg", "cleargrasp_real"}))
      ->capture_default_str();
  cmd->add_flag("--ablation", options->ablation,
                "also write the SMFM/BTMFM ablation table (layout of HDCNet Table III)");
  cmd->add_flag("--no-reported-ablation", options->no_reported_ablation,
                "leave the paper's ablation rows out of the ablation table");
  cmd->add_option("--bootstrap", options->resamples, "bootstrap resamples")
      ->check(CLI::Range(10, 1000000))
      ->capture_default_str();
  cmd->add_option("--seed", options->seed, "bootstrap seed (std::mt19937_64)")
      ->capture_default_str()
      ->check(unsigned_integer());
  cmd->add_option("--pair", options->pairs,
                  "A,B: paired difference A - B (repeatable; default: every pair of methods)");
  cmd->add_option("--out", options->out, "report folder (created if missing)")->required();
  cmd->add_flag("--restart", options->restart,
                "replace another command's complete result in --out (its files are removed "
                "first; other files are kept)");

  cmd->callback([options] {
    reports::ReportOptions report;
    report.reported = options->reported == "none" ? "" : options->reported;
    report.ablation = options->ablation;
    report.ablation_reported = !options->no_reported_ablation;
    report.bootstrap.resamples = options->resamples;
    report.bootstrap.seed = options->seed;
    for (const auto& pair : options->pairs) {
      const auto comma = pair.find(',');
      if (comma == std::string::npos || comma == 0 || comma + 1 == pair.size())
        throw reports::ReportsError("--pair '" + pair + "': expected METHOD_A,METHOD_B");
      report.pairs.emplace_back(pair.substr(0, comma), pair.substr(comma + 1));
    }
    jobs::ReportRunOptions run;
    run.from.assign(options->from.begin(), options->from.end());
    run.report = report;
    run.out = options->out;
    run.restart = options->restart;
    std::cout << "report written to " << jobs::run_report(run).string() << "\n";
  });
}

}  // namespace hdc::cli
