#include "model/model.h"

#include <omp.h>
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <new>
#include <sstream>
#include <string>

#include "engine/dfnet.h"
#include "engine/hdcnet.h"
#include "engine/pass_memory.h"
#include "engine/weight_source.h"
#include "kernels/onednn.h"
#include "kernels/parallel.h"

namespace hdc::model {
namespace {

// Bytes from the first line of `file` ("max" or unreadable: -1).
std::int64_t read_bytes(const std::string& file) {
  std::ifstream in(file);
  std::string text;
  if (!(in >> text) || text == "max") return -1;
  try {
    return std::stoll(text);
  } catch (const std::exception&) {
    return -1;
  }
}

// A value of /proc/<file> ("MemAvailable:", "VmSize:"), in bytes; -1 where it does not say.
std::int64_t proc_kilobytes(const std::string& file, const std::string& wanted) {
  std::ifstream in(file);
  std::string key, unit;
  std::int64_t kb = 0;
  while (in >> key) {
    if (key == wanted && in >> kb) return kb * 1024;
    std::getline(in, unit);
  }
  return -1;
}

// What a forward pass may use, and which limit says so: the system's available memory, the
// address-space limit (ulimit -v) less what the process maps already, or the cgroup's
// memory.max less its use, whichever is least. A message about running out names that limit.
struct MemoryBudget {
  std::int64_t bytes = 0;  // 0: nothing known
  std::string limit;
};

MemoryBudget memory_budget() {
  MemoryBudget b;
  const auto consider = [&b](std::int64_t bytes, std::string limit) {
    if (bytes < 0) return;
    if (b.bytes == 0 || bytes < b.bytes) b = {std::max<std::int64_t>(bytes, 1), std::move(limit)};
  };
  consider(proc_kilobytes("/proc/meminfo", "MemAvailable:"), "the system's available memory");
  rlimit as{};
  if (::getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY) {
    const std::int64_t mapped =
        std::max<std::int64_t>(proc_kilobytes("/proc/self/status", "VmSize:"), 0);
    consider(static_cast<std::int64_t>(as.rlim_cur) - mapped,
             "the address-space limit RLIMIT_AS (ulimit -v " +
                 std::to_string(static_cast<long long>(as.rlim_cur / 1024)) + ")");
  }
  // cgroup v2: "0::/path" in /proc/self/cgroup.
  std::ifstream cgroup("/proc/self/cgroup");
  for (std::string line; std::getline(cgroup, line);) {
    if (line.rfind("0::", 0) != 0) continue;
    const std::string dir = "/sys/fs/cgroup" + line.substr(3);
    const std::int64_t max = read_bytes(dir + "/memory.max");
    const std::int64_t current = read_bytes(dir + "/memory.current");
    if (max > 0 && current >= 0)
      consider(max - current, "the cgroup memory limit (" + dir + "/memory.max)");
  }
  return b;
}

std::string megabytes(double bytes) {
  std::ostringstream s;
  s.precision(bytes < 10e6 ? 2 : 0);
  s << std::fixed << bytes / 1e6 << " MB";
  return s.str();
}

}  // namespace

std::string RunOptions::invalid_reason() const {
  if (threads < 0 || threads > kMaxThreads)
    return "threads " + std::to_string(threads) + " is out of range: use 1 to " +
           std::to_string(kMaxThreads) + ", or 0 for all cores";
  if (memory_limit < 0)
    return "memory_limit " + std::to_string(memory_limit) +
           " bytes is negative (0 = the memory available)";
  return "";
}

void Model::set_threads(int threads) {
  RunOptions o = options_;
  o.threads = threads;
  if (const std::string reason = o.invalid_reason(); !reason.empty()) throw ModelError(reason);
  options_ = o;
}

void Model::set_memory_limit(std::int64_t bytes) {
  RunOptions o = options_;
  o.memory_limit = bytes;
  if (const std::string reason = o.invalid_reason(); !reason.empty()) throw ModelError(reason);
  options_ = o;
}

std::int64_t Model::min_input_size() const { return network_->min_input_size(); }

Model::~Model() = default;
Model::Model(Model&&) noexcept = default;
Model& Model::operator=(Model&&) noexcept = default;

Model Model::load(const std::filesystem::path& weights) {
  WeightsFile file = read_weights_file(weights);
  Model m;
  m.plans_ = std::make_unique<MemoryPlans>();
  m.path_ = weights;
  m.arch_ = file.arch;
  m.config_ = file.config;
  WeightSource source(std::move(file));
  if (m.arch_ == "tdcnet" || m.arch_ == "hdcnet")
    m.network_ = std::make_unique<HdcNet>(source, m.arch_ == "tdcnet");
  else if (m.arch_ == "dfnet")
    m.network_ = std::make_unique<DfNet>(source);
  else
    throw ModelError("weights file '" + weights.string() + "': unknown arch '" + m.arch_ +
                     "' (expected tdcnet, hdcnet or dfnet)");
  source.finish();
  return m;
}

void Model::set_precision(Precision p) {
  if (p == Precision::BF16 && !bf16_supported())
    throw ModelError("precision bf16: this CPU has no native bf16 arithmetic (AVX512-BF16 or AMX)");
  precision_ = p;
}

MemoryPlanStats Model::memory_stats() const { return plans_->stats(); }

void Model::prepare(std::int64_t height, std::int64_t width) const {
  if (height <= 0 || width <= 0)
    throw ModelError("cannot prepare for input " + std::to_string(width) + "x" +
                     std::to_string(height) + " (width x height): not a size");
  // The pass is the same for any input of a size (its memory plan depends on the size alone).
  forward(Tensor({1, 3, height, width}, 0.5f), Tensor({1, 1, height, width}, 1.0f));
}

Tensor Model::forward(const Tensor& rgb, const Tensor& depth) const {
  return forward(rgb, depth, nullptr);
}

Tensor Model::forward(const Tensor& rgb_in, const Tensor& depth_in, ForwardStats* stats) const {
  const auto& rs = rgb_in.shape();
  const bool rgb_ok =
      (rs.size() == 4 && rs[0] == 1 && rs[1] == 3) || (rs.size() == 3 && rs[0] == 3);
  if (!rgb_ok)
    throw ModelError("rgb input has shape " + shape_string(rs) +
                     ", expected (1, 3, H, W) or (3, H, W)");
  const std::int64_t h = rs[rs.size() - 2], w = rs[rs.size() - 1];
  const auto& ds = depth_in.shape();
  const bool depth_ok = (ds.size() == 2 || (ds.size() == 3 && ds[0] == 1) ||
                         (ds.size() == 4 && ds[0] == 1 && ds[1] == 1)) &&
                        ds[ds.size() - 2] == h && ds[ds.size() - 1] == w;
  if (!depth_ok)
    throw ModelError("depth input has shape " + shape_string(ds) + ", expected (1, " +
                     std::to_string(h) + ", " + std::to_string(w) + ") to match rgb");
  const std::int64_t min = network_->min_input_size();
  if (h < min || w < min) {
    const std::string reason = network_->min_input_reason();
    throw ModelError("input " + std::to_string(w) + "x" + std::to_string(h) +
                     " (width x height) is smaller than " + arch_ + "'s minimum of " +
                     std::to_string(min) + "x" + std::to_string(min) +
                     (reason.empty() ? "" : " (" + reason + ")"));
  }
  Tensor rgb = rgb_in.reshaped({1, 3, h, w});
  for (std::int64_t i = 0; i < rgb.size(); ++i)
    if (!std::isfinite(rgb[i])) throw ModelError("rgb input holds a non-finite value (NaN or inf)");
  Tensor depth = depth_in.reshaped({1, 1, h, w});
  for (std::int64_t i = 0; i < depth.size(); ++i)
    if (!std::isfinite(depth[i])) depth[i] = 0.0f;  // NaN/inf = no depth, like 0
  Tensor out;
  const MemoryBudget budget = options_.memory_limit > 0 ? MemoryBudget{} : memory_budget();
  const std::int64_t limit =
      options_.memory_limit > 0 ? options_.memory_limit : (plan_memory_ ? budget.bytes : 0);
  const std::string size = std::to_string(w) + "x" + std::to_string(h);
  // 0 = all cores, at most kMaxThreads of them.
  const int threads = options_.threads == 0 && omp_get_max_threads() > RunOptions::kMaxThreads
                          ? RunOptions::kMaxThreads
                          : options_.threads;
  try {
    run_with_threads(threads, [&] {
      const ForwardStatsScope scope(stats);
      const PrecisionScope precision(precision_);
      if (!plan_memory_) {
        out = network_->forward(rgb, depth);
        return;
      }
      const MemoryPlans::Key key{h, w, omp_get_max_threads(),
                                 static_cast<std::int64_t>(precision_)};
      out = plans_->run<Tensor>(
          key, [&] { return network_->forward(rgb, depth); }, static_cast<std::size_t>(limit));
    });
  } catch (const PassMemory::LimitExceeded& e) {
    throw ModelError("input " + size + ": a forward pass needs more than " +
                     megabytes(static_cast<double>(e.needed)) + " of memory, " +
                     (options_.memory_limit > 0 ? "above the limit of " : "and only ") +
                     megabytes(static_cast<double>(e.limit)) +
                     (options_.memory_limit > 0 ? "" : " is left under " + budget.limit));
  } catch (const std::bad_alloc&) {
    throw ModelError(
        "input " + size + ": out of memory during the forward pass" +
        (options_.memory_limit > 0
             ? " (limit " + megabytes(static_cast<double>(limit)) + ")"
             : (budget.bytes > 0 ? " (" + megabytes(static_cast<double>(budget.bytes)) +
                                       " was left under " + budget.limit + ")"
                                 : std::string())));
  }
  return out.reshaped({1, h, w});
}

}  // namespace hdc::model
