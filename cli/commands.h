// Each hdc-eval command lives in its own file and registers itself on the CLI11 app here.
// Libraries do the work; these files only parse options, call the libraries and print.
#pragma once

#include <CLI/CLI.hpp>

namespace hdc::cli {

// One declaration per command module, e.g. `void add_info_command(CLI::App& app);`.
// The main job (`hdc-eval --dataset ... --out ...`) puts its options on the root app itself.
void add_run_model_command(CLI::App& app);
void add_report_command(CLI::App& app);
void add_info_command(CLI::App& app);
void add_synth_command(CLI::App& app);
void add_align_command(CLI::App& app);
void add_bench_command(CLI::App& app);
void add_merge_command(CLI::App& app);
void add_ablate_command(CLI::App& app);
void add_compare_command(CLI::App& app);
void add_protocols_command(CLI::App& app);
// The main job's options and run (no subcommand, --dataset given), cli/evaluate_command.cpp.
void add_evaluate_options(CLI::App& app);

}  // namespace hdc::cli
