// `hdc-eval align`: camera/depth alignment checks over a dataset (jobs/alignment_run.h); writes
// alignment.csv/.json, flagged.txt and alignment.html into --out. The summary line counts the
// frames with a depth units error (also in alignment.csv's units_factor).
#include <iostream>
#include <memory>
#include <string>
#include <tuple>

#include "cli/commands.h"
#include "cli/dataset_options.h"
#include "cli/progress_meter.h"
#include "jobs/alignment_run.h"
#include "jobs/command_line.h"
#include "jobs/evaluation_run.h"

namespace hdc::cli {
namespace {

struct AlignArgs {
  jobs::AlignmentRunOptions job;
  std::string on_error = "fail";
  std::string shard;
};

void run_align(AlignArgs& args) {
  check_dataset_arguments(args.job.dataset);
  jobs::AlignmentRunOptions options = args.job;
  options.on_error = io::parse_on_error(args.on_error);
  options.command = jobs::process_command_line();
  std::tie(options.shard_index, options.shard_count) = jobs::parse_shard(args.shard);
  ProgressMeter meter("hdc-eval align");
  options.progress_interval_seconds = meter.interval_seconds();
  options.progress = [&meter](const runs::EvaluationProgress& p) { meter.update(p); };
  options.progress_done = [&meter] { meter.finish(); };
  options.notice = [](const std::string& text) { std::cerr << "hdc-eval: " << text << "\n"; };
  const jobs::AlignmentRunResult r = jobs::run_alignment(options);
  if (r.already_finished) return;
  std::cout << "aligned " << r.report.frames.size() << " frames: " << r.by_status[0] << " ok, "
            << r.by_status[1] << " flagged, " << r.by_status[2] << " insufficient, "
            << r.by_status[3] << " not_converged";
  if (r.units_errors > 0) std::cout << " (" << r.units_errors << " with a depth units error)";
  if (r.skipped > 0) std::cout << ", " << r.skipped << " skipped (unreadable)";
  std::cout << "; report in " << options.out.string() << "\n";
}

}  // namespace

void add_align_command(CLI::App& app) {
  auto args = std::make_shared<AlignArgs>();
  CLI::App* cmd = app.add_subcommand(
      "align",
      "Check camera/depth alignment per frame (rigid motion, depth scale, RGB offsets, "
      "intrinsics) and flag misaligned frames");
  add_dataset_options(*cmd, args->job.dataset, true);
  cmd->add_option("--out", args->job.out, "Output folder for the alignment report")->required();
  auto& t = args->job.checks.thresholds;
  cmd->add_option("--threshold-rot-deg", t.rot_deg, "Flag rotations above this (degrees)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--threshold-trans-mm", t.trans_mm, "Flag translations above this (mm)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--threshold-scale", t.scale, "Flag depth scales with |scale - 1| above this")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--threshold-px", t.px, "Flag RGB offsets above this (pixels, x or y)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--threads", args->job.threads, "Worker threads (0 = all cores)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--max-overlays", args->job.max_overlays,
                  "Overlay pictures for at most this many flagged frames")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--shard", args->shard,
                  "Check shard K of N (K/N): every N-th frame from the K-th; combine the shards' "
                  "folders with `hdc-eval merge`");
  cmd->add_flag("--restart", args->job.restart,
                "Discard an unfinished (or another finished) run in --out instead of resuming it");
  cmd->add_option("--checkpoint-seconds", args->job.checkpoint_seconds,
                  "Make finished frames durable at least this often (0: after every frame)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--on-error", args->on_error, "On an unreadable frame: fail, or skip and count")
      ->capture_default_str()
      ->check(CLI::IsMember({"fail", "skip"}));
  cmd->callback([args] { run_align(*args); });
}

}  // namespace hdc::cli
