// `hdc-eval synth`: writes a small synthetic dataset in the TransCG, ClearGrasp, DREDS or STD
// layout.
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>

#include "cli/commands.h"
#include "cli/number_options.h"
#include "io/synth.h"

namespace hdc::cli {
namespace {

struct SynthArgs {
  std::string layout;
  std::filesystem::path out;
  io::synth::SynthOptions options;
  int scenes = 0;  // 0: the layout's default
  bool force = false;
};

void run_synth(const SynthArgs& args) {
  std::error_code ec;
  if (std::filesystem::exists(args.out, ec) && !std::filesystem::is_empty(args.out, ec) &&
      !args.force)
    throw std::runtime_error(args.out.string() +
                             ": output folder exists and is not empty (use --force to write "
                             "into it anyway)");
  io::synth::SynthOptions options = args.options;
  options.scenes = args.scenes > 0 ? args.scenes : (args.layout == "transcg" ? 3 : 1);
  io::synth::SynthSummary summary;
  if (args.layout == "transcg")
    summary = io::synth::write_transcg(args.out, options);
  else if (args.layout == "cleargrasp")
    summary = io::synth::write_cleargrasp(args.out, options);
  else if (args.layout == "dreds")
    summary = io::synth::write_dreds(args.out, options);
  else
    summary = io::synth::write_std(args.out, options);
  std::cout << "wrote " << summary.frame_ids.size() << " " << args.layout << " frames ("
            << options.width << "x" << options.height << ", seed " << options.seed << ") to "
            << args.out.string() << "\n";
}

}  // namespace

void add_synth_command(CLI::App& app) {
  auto args = std::make_shared<SynthArgs>();
  CLI::App* cmd = app.add_subcommand(
      "synth", "Write a small synthetic dataset (tabletop scenes, ray cast) in a real layout");
  cmd->add_option("--layout", args->layout, "On-disk layout")
      ->required()
      ->check(CLI::IsMember({"transcg", "cleargrasp", "dreds", "std"}));
  cmd->add_option("--out", args->out, "Output folder (created; must be empty)")->required();
  cmd->add_option("--seed", args->options.seed, "Random seed (output is deterministic for it)")
      ->capture_default_str()
      ->check(unsigned_integer());
  cmd->add_option("--scenes", args->scenes,
                  "TransCG: scenes (default 3); ClearGrasp: scenes per subset folder, DREDS, STD: "
                  "scenes per split folder (default 1)")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--perspectives", args->options.perspectives, "Views per scene")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--width", args->options.width, "Image width (intrinsics scaled to it)")
      ->capture_default_str()
      ->check(CLI::Range(16, 4096));
  cmd->add_option("--height", args->options.height, "Image height")
      ->capture_default_str()
      ->check(CLI::Range(16, 4096));
  cmd->add_flag("--force", args->force, "Write into a non-empty output folder");
  cmd->callback([args] { run_synth(*args); });
}

}  // namespace hdc::cli
