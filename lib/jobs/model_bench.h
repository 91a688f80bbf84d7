// `hdc-eval bench`: times the model runner's whole forward pass on a weights file (warm-up, then
// N timed runs) and measures median/min wall seconds, CPU seconds, the model's GFLOP as counted
// by the layers, achieved GFLOP/s and peak resident memory; `profile` adds time per layer kind.
// The input is the same synthetic RGB-D pattern tools/bench_torch.py feeds PyTorch, so the two
// measure the same work. A bench command, not a test: nothing here asserts a speed.
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "model/precision.h"

namespace hdc::jobs {

struct ModelBenchOptions {
  std::filesystem::path weights;
  std::int64_t width = 320, height = 240;
  int threads = 2;  // <= 0: all cores
  int iters = 10;   // timed runs
  int warmup = 2;   // untimed runs first; the first of them also plans memory and kernels
  model::Precision precision = model::Precision::F32;
  bool profile = false;         // time per layer kind over the timed runs
  bool memory_planning = true;  // false: pool buffers in every pass (for comparison)

  // Empty when valid, else the field and the bound it violates.
  std::string invalid_reason() const;
};

// Runs the bench; throws JobError for invalid options and model::ModelError / io::IoError for
// the weights file. The record (printed by `hdc-eval bench --format json`):
//   median_s, min_s, cpu_s (median CPU seconds of a pass), times_s[], gflop, gflops_per_s,
//   peak_rss_mb, peak_rss_after_load_mb, load_s, first_pass_s, page_faults_per_pass, arena_mb,
//   memory_plan {plans, peak_live_mb, buffers_from_arena, buffers_from_pool, replans},
//   pool {system_allocs, reuses, idle_mb}, precision, vs_fp32 {max_abs_m, mean_abs_m} (bf16
//   only: against the float32 output of the same weights and input), weights, arch, smfm,
//   btmfm, height, width, threads, iters, and with `profile`: profile {KIND: {s, share, gflop,
//   gflops_per_s, calls}, untimed: {s, share}} per timed run.
nlohmann::json run_model_bench(const ModelBenchOptions& options);

}  // namespace hdc::jobs
