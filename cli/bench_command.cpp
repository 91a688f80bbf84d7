// `hdc-eval bench`: the options of the model bench (jobs/model_bench.h) and its record printed
// as text or JSON.
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/commands.h"
#include "jobs/model_bench.h"
#include "model/precision.h"

namespace hdc::cli {
namespace {

struct BenchArgs {
  jobs::ModelBenchOptions options;
  std::string format = "text";
  std::string precision = "fp32";
  bool no_memory_plan = false;
};

// The bench record as text: the headline numbers, bf16's error, the per-kind profile.
void print_bench(const nlohmann::json& j, std::ostream& out) {
  const double med = j["median_s"].get<double>(), gflop = j["gflop"].get<double>();
  out << std::fixed << std::setprecision(4) << j["arch"].get<std::string>() << " "
      << j["height"].get<std::int64_t>() << "x" << j["width"].get<std::int64_t>() << ", "
      << j["threads"].get<int>() << " threads, " << j["iters"].get<int>() << " runs: median " << med
      << " s, min " << j["min_s"].get<double>() << " s, cpu " << j["cpu_s"].get<double>() << " s\n"
      << std::setprecision(2) << gflop << " GFLOP, " << gflop / med << " GFLOP/s, peak RSS "
      << j["peak_rss_mb"].get<double>() << " MB, arena " << j["arena_mb"].get<double>() << " MB, "
      << std::setprecision(1) << j["page_faults_per_pass"].get<double>()
      << " page faults per pass\n";
  if (j.contains("vs_fp32"))
    out << std::setprecision(6) << j["precision"].get<std::string>()
        << " vs fp32 output: max |diff| " << j["vs_fp32"]["max_abs_m"].get<double>()
        << " m, mean |diff| " << j["vs_fp32"]["mean_abs_m"].get<double>() << " m\n";
  if (j.contains("profile")) {
    out << "per layer kind (seconds per run, share of wall time, GFLOP/s):\n";
    for (const auto& [kind, v] : j["profile"].items()) {
      out << "  " << std::left << std::setw(16) << kind << std::right << std::setprecision(4)
          << std::setw(9) << v["s"].get<double>() << " s " << std::setprecision(1) << std::setw(6)
          << 100.0 * v["share"].get<double>() << " %";
      if (v.contains("gflops_per_s") && v["gflop"].get<double>() > 0)
        out << std::setw(9) << v["gflops_per_s"].get<double>() << " GFLOP/s";
      out << "\n";
    }
  }
}

}  // namespace

void add_bench_command(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  jobs::ModelBenchOptions* opts = &args->options;
  CLI::App* cmd = app.add_subcommand(
      "bench", "Time the CPU model runner's forward pass on a weights file (not a test)");
  cmd->add_option("--weights", opts->weights, "weights file (.h5, format v1)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--width", opts->width, "input width")->check(CLI::Range(1, 1 << 15));
  cmd->add_option("--height", opts->height, "input height")->check(CLI::Range(1, 1 << 15));
  cmd->add_option("--threads", opts->threads, "threads for the forward pass (<= 0: all cores)");
  cmd->add_option("--iters", opts->iters, "timed runs")->check(CLI::Range(1, 100000));
  cmd->add_option("--warmup", opts->warmup, "untimed runs first (at least 1)")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--format", args->format, "text or json")->check(CLI::IsMember({"text", "json"}));
  cmd->add_flag("--profile", opts->profile, "time per layer kind over the timed runs");
  cmd->add_flag("--no-memory-plan", args->no_memory_plan,
                "buffers from the pool in every pass instead of a planned arena (for comparison)");
  cmd->add_option("--precision", args->precision,
                  "fp32, or bf16 (convolutions and linear layers on the CPU's bf16 units; its "
                  "error against the fp32 output is reported)")
      ->check(CLI::IsMember({"fp32", "bf16"}));
  cmd->callback([args] {
    jobs::ModelBenchOptions options = args->options;
    options.precision = model::parse_precision(args->precision);
    options.memory_planning = !args->no_memory_plan;
    const nlohmann::json record = jobs::run_model_bench(options);
    if (args->format == "json") {
      std::cout << record.dump() << "\n";
    } else {
      print_bench(record, std::cout);
    }
  });
}

}  // namespace hdc::cli
