#include "jobs/model_bench.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "jobs/error.h"
#include "model/buffer_pool.h"
#include "model/model.h"

namespace hdc::jobs {

std::string ModelBenchOptions::invalid_reason() const {
  if (weights.empty()) return "weights: no file given";
  if (width < 1 || width > (1 << 15))
    return "width = " + std::to_string(width) + ": must be in [1, 32768]";
  if (height < 1 || height > (1 << 15))
    return "height = " + std::to_string(height) + ": must be in [1, 32768]";
  if (iters < 1) return "iters = " + std::to_string(iters) + ": must be at least 1";
  if (warmup < 1)
    return "warmup = " + std::to_string(warmup) +
           ": must be at least 1 (the first pass plans memory and kernels)";
  return {};
}

namespace {

// rgb = 0.5 + 0.5 sin(0.05 x + 0.07 y + c); depth = 0.5 + 0.3 y/H + 0.1 cos(0.03 x) with a
// zero hole over [H/3, H/2) x [W/3, W/2) (tools/bench_torch.py builds the same arrays).
void bench_input(std::int64_t h, std::int64_t w, model::Tensor& rgb, model::Tensor& depth) {
  rgb = model::Tensor::map(3, h, w);
  depth = model::Tensor({1, h, w});
  for (std::int64_t c = 0; c < 3; ++c)
    for (std::int64_t y = 0; y < h; ++y)
      for (std::int64_t x = 0; x < w; ++x)
        rgb.at(c, y, x) = static_cast<float>(0.5 + 0.5 * std::sin(0.05 * static_cast<double>(x) +
                                                                  0.07 * static_cast<double>(y) +
                                                                  static_cast<double>(c)));
  for (std::int64_t y = 0; y < h; ++y)
    for (std::int64_t x = 0; x < w; ++x) {
      const bool hole = y >= h / 3 && y < h / 2 && x >= w / 3 && x < w / 2;
      depth[y * w + x] =
          hole ? 0.0f
               : static_cast<float>(0.5 + 0.3 * static_cast<double>(y) / static_cast<double>(h) +
                                    0.1 * std::cos(0.03 * static_cast<double>(x)));
    }
}

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// VmHWM of /proc/self/status: this process's peak resident memory. (getrusage's ru_maxrss also
// counts the pre-exec image of a process started by a large parent, e.g. bench_torch.py.)
// Minor page faults of this process so far (getrusage).
long minor_faults() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_minflt;
}

double peak_rss_mb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;  // kB
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // KiB on Linux
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

nlohmann::json run_model_bench(const ModelBenchOptions& o) {
  if (const std::string why = o.invalid_reason(); !why.empty()) throw JobError("bench: " + why);
  const auto load_start = std::chrono::steady_clock::now();
  model::Model m = model::Model::load(o.weights);
  const double load_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - load_start).count();
  m.set_threads(o.threads);
  if (!o.memory_planning) m.set_memory_planning(false);
  const double loaded_rss_mb = peak_rss_mb();
  model::Tensor rgb, depth;
  bench_input(o.height, o.width, rgb, depth);

  // bf16 is measured against the float32 output of the same weights and input.
  const model::Precision precision = o.precision;
  model::Tensor reference;
  if (precision != model::Precision::F32) {
    reference = m.forward(rgb, depth);
    m.set_precision(precision);
  }

  // The FLOP count (and, with --profile, the per-kind times of the timed runs) come from the
  // layers themselves.
  // The first pass at a size also plans its memory and prepares each layer for it (weight
  // layouts, kernels): a fixed cost a run pays once, reported apart from the steady state.
  model::ForwardStats counted;
  const auto first_start = std::chrono::steady_clock::now();
  const model::Tensor first = m.forward(rgb, depth, &counted);
  const double first_pass_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - first_start).count();
  for (int i = 1; i < o.warmup; ++i) m.forward(rgb, depth);

  model::ForwardStats profile;
  std::vector<double> wall, cpu;
  const long faults_before = minor_faults();
  for (int i = 0; i < o.iters; ++i) {
    const double c0 = cpu_seconds();
    const auto t0 = std::chrono::steady_clock::now();
    m.forward(rgb, depth, o.profile ? &profile : nullptr);
    wall.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    cpu.push_back(cpu_seconds() - c0);
  }
  const double faults_per_pass =
      static_cast<double>(minor_faults() - faults_before) / static_cast<double>(o.iters);
  const double med = median(wall), gflop = counted.total_flop() / 1e9;
  double wall_total = 0.0;
  for (double t : wall) wall_total += t;

  nlohmann::json j;
  j["median_s"] = med;
  j["min_s"] = *std::min_element(wall.begin(), wall.end());
  j["cpu_s"] = median(cpu);
  j["times_s"] = wall;
  j["gflop"] = gflop;
  j["gflops_per_s"] = gflop / med;
  j["peak_rss_mb"] = peak_rss_mb();
  j["peak_rss_after_load_mb"] = loaded_rss_mb;
  j["load_s"] = load_s;
  j["first_pass_s"] = first_pass_s;
  j["page_faults_per_pass"] = faults_per_pass;
  {
    const model::MemoryPlanStats ms = m.memory_stats();
    j["arena_mb"] = static_cast<double>(ms.arena_bytes) / 1048576.0;
    j["memory_plan"] = {{"plans", ms.plans},
                        {"peak_live_mb", static_cast<double>(ms.peak_live_bytes) / 1048576.0},
                        {"buffers_from_arena", ms.last_from_arena},
                        {"buffers_from_pool", ms.last_from_pool},
                        {"replans", ms.replans}};
  }
  {
    const BufferPool::Counters pc = model::buffer_pool().counters();
    j["pool"] = {{"system_allocs", pc.system_allocs},
                 {"reuses", pc.reuses},
                 {"idle_mb", pc.idle_bytes / 1048576.0}};
  }
  j["precision"] = model::precision_name(precision);
  if (precision != model::Precision::F32) {
    double worst = 0.0, total = 0.0;
    for (std::int64_t i = 0; i < first.size(); ++i) {
      const double d = std::fabs(static_cast<double>(first[i]) - reference[i]);
      worst = std::max(worst, d);
      total += d;
    }
    j["vs_fp32"] = {
        {"max_abs_m", worst},
        {"mean_abs_m", total / static_cast<double>(std::max<std::int64_t>(1, first.size()))}};
  }
  j["weights"] = o.weights.string();
  j["arch"] = m.arch();
  j["smfm"] = m.config().value("smfm", false);
  j["btmfm"] = m.config().value("btmfm", false);
  j["height"] = o.height;
  j["width"] = o.width;
  j["threads"] = o.threads;
  j["iters"] = o.iters;
  if (o.profile) {
    nlohmann::json p = nlohmann::json::object();
    const double per_run = 1.0 / static_cast<double>(o.iters);
    for (const auto& [kind, s] : profile.kinds)
      p[kind] = {{"s", s.seconds * per_run},
                 {"share", s.seconds / wall_total},
                 {"gflop", s.flop * per_run / 1e9},
                 {"gflops_per_s", s.seconds > 0 ? s.flop / s.seconds / 1e9 : 0.0},
                 {"calls", s.calls / o.iters}};
    const double rest = wall_total - profile.total_seconds();
    p["untimed"] = {{"s", rest * per_run}, {"share", rest / wall_total}};
    j["profile"] = p;
  }

  return j;
}

}  // namespace hdc::jobs
