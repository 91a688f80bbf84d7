// The CPU model runner: load a weights file (HDF5, format v1) of TDCNet, HDCNet or DFNet and
// complete a depth map from RGB + raw depth.
//
//   hdc::model::Model m = hdc::model::Model::load("hdcnet.h5");
//   m.set_threads(2);
//   hdc::model::Tensor pred = m.forward(rgb, depth);  // (1, H, W) metres
//
// Every problem (unreadable file, unknown arch, missing/extra/mis-shaped tensor, missing config
// field, unusable input) is a one-line hdc::model::ModelError.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "model/error.h"
#include "model/forward_stats.h"
#include "model/memory_plan.h"
#include "model/precision.h"
#include "model/tensor.h"

namespace hdc::model {

class MemoryPlans;
class Network;

// What forward() runs with, checked as Ceres checks its Solver::Options: invalid_reason() says
// what is wrong in one line ("" when valid), and Model's setters refuse such a value with that
// line as a ModelError.
struct RunOptions {
  static constexpr int kMaxThreads = 1024;  // as the main job caps --threads
  // 1..kMaxThreads, or 0 = all cores (at most kMaxThreads).
  int threads = 0;
  // The most bytes a pass's planned buffers may hold at once; 0 = what is left when an input size
  // is first planned: the least of the system's available memory (MemAvailable), the
  // address-space limit (RLIMIT_AS, ulimit -v) less what the process maps and the cgroup's
  // memory.max less its use. An input that needs more is a ModelError naming that limit
  // instead of std::bad_alloc or the out-of-memory killer.
  std::int64_t memory_limit = 0;
  std::string invalid_reason() const;
};

class Model {
 public:
  static Model load(const std::filesystem::path& weights);
  ~Model();
  Model(Model&&) noexcept;
  Model& operator=(Model&&) noexcept;

  const std::string& arch() const { return arch_; }  // "tdcnet" | "hdcnet" | "dfnet"
  const nlohmann::json& config() const { return config_; }
  const std::filesystem::path& path() const { return path_; }

  // Threads used by forward(): 1..1024, or 0 = all cores; anything else is a ModelError.
  void set_threads(int threads);
  // RunOptions::memory_limit; negative is a ModelError.
  void set_memory_limit(std::int64_t bytes);
  const RunOptions& run_options() const { return options_; }
  // Precision of the convolutions and linear layers (model/precision.h); F32 by default. BF16 on
  // a CPU without native bf16 arithmetic is a ModelError.
  void set_precision(Precision p);
  Precision precision() const { return precision_; }
  // Memory planning (model/memory_plan.h): the first pass at an input size records its buffers,
  // later passes take them from a planned arena (no allocation, no page fault). On by default
  // (off under AddressSanitizer, which then sees every buffer apart); results are bit-identical
  // either way.
  void set_memory_planning(bool on) { plan_memory_ = on; }
  MemoryPlanStats memory_stats() const;

  // rgb: (1, 3, H, W) or (3, H, W), values in [0, 1]; depth: (1, H, W), (H, W) or (1, 1, H, W),
  // metres, 0 or NaN = no depth (NaN/inf are treated as holes). Returns (1, H, W) metres.
  // Any H, W from min_input_size() up works (TDCNet/HDCNet: 49, where their smallest map, 1/16
  // of the input, is 4x4; DFNet: 1); a smaller input is a ModelError naming the minimum.
  Tensor forward(const Tensor& rgb, const Tensor& depth) const;
  // The same, also adding this call's time and FLOP per layer kind to *stats (may be nullptr).
  Tensor forward(const Tensor& rgb, const Tensor& depth, ForwardStats* stats) const;
  // Makes forward() at this input size cost its steady-state time from the first call: compiles
  // the kernels for the size, puts the weights into the layouts they take (blocked,
  // Winograd-transformed) and plans the pass's memory, by running one pass on a neutral input
  // (mid-grey RGB, 1 m depth) with the current threads and precision. What the first forward()
  // at a size would do anyway; worth calling ahead where the size is known and the time can be
  // spent before the frames come (the main job prepares each model for its protocol's input
  // size while it opens the dataset). Errors as forward() (a size below min_input_size(), a
  // pass over the memory limit).
  void prepare(std::int64_t height, std::int64_t width) const;
  // The smallest height and width forward() takes.
  std::int64_t min_input_size() const;

 private:
  Model() = default;
  std::filesystem::path path_;
  std::string arch_;
  nlohmann::json config_;
  std::unique_ptr<Network> network_;
  RunOptions options_;
  Precision precision_ = Precision::F32;
  std::unique_ptr<MemoryPlans> plans_;
#if defined(__SANITIZE_ADDRESS__)
  bool plan_memory_ = false;
#else
  bool plan_memory_ = true;
#endif
};

}  // namespace hdc::model
