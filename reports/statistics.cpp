#include "reports/statistics.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "reports/error.h"

namespace hdc::reports {
namespace {

// Index in [0, n) from one 64-bit draw (multiply-shift): unlike std::uniform_int_distribution,
// whose algorithm is implementation-defined, this is the same on every standard library.
std::size_t draw_index(std::mt19937_64& rng, std::size_t n) {
  return static_cast<std::size_t>((static_cast<unsigned __int128>(rng()) * n) >> 64);
}

// Linear-interpolated quantile (type 7) of sorted data.
double quantile(const std::vector<double>& sorted, double q) {
  const double position = q * static_cast<double>(sorted.size() - 1);
  const std::size_t below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, sorted.size() - 1);
  const double t = position - static_cast<double>(below);
  return sorted[below] + t * (sorted[above] - sorted[below]);
}

void check_options(const BootstrapOptions& options) {
  if (options.resamples < 10) throw ReportsError("bootstrap resamples must be >= 10");
  if (!(options.level > 0.0 && options.level < 1.0))
    throw ReportsError("bootstrap level must be in (0, 1)");
}

// Bootstrap of the column means of a frames x metrics matrix, one index set per resample.
std::array<Interval, kMetricCount> bootstrap_columns(const std::vector<MetricValues>& rows,
                                                     const BootstrapOptions& options) {
  check_options(options);
  std::array<Interval, kMetricCount> result{};
  if (rows.empty()) {
    for (auto& r : result) r = {NAN, NAN, NAN};
    return result;
  }
  const std::size_t n = rows.size();
  MetricValues mean{};
  for (const auto& row : rows)
    for (std::size_t m = 0; m < kMetricCount; ++m) mean[m] += row[m];
  for (auto& v : mean) v /= static_cast<double>(n);

  std::array<std::vector<double>, kMetricCount> replicates;
  for (auto& r : replicates) r.reserve(options.resamples);
  std::mt19937_64 rng(options.seed);
  for (int b = 0; b < options.resamples; ++b) {
    MetricValues sum{};
    for (std::size_t i = 0; i < n; ++i) {
      const MetricValues& row = rows[draw_index(rng, n)];
      for (std::size_t m = 0; m < kMetricCount; ++m) sum[m] += row[m];
    }
    for (std::size_t m = 0; m < kMetricCount; ++m)
      replicates[m].push_back(sum[m] / static_cast<double>(n));
  }
  const double alpha = 1.0 - options.level;
  for (std::size_t m = 0; m < kMetricCount; ++m) {
    std::sort(replicates[m].begin(), replicates[m].end());
    result[m] = {mean[m], quantile(replicates[m], alpha / 2),
                 quantile(replicates[m], 1 - alpha / 2)};
  }
  return result;
}

bool scored(const PerFrameRow& row) {
  if (row.pixels <= 0) return false;
  for (double v : row.values)
    if (!std::isfinite(v)) return false;
  return true;
}

void require_method(const EvalRun& run, const std::string& method) {
  if (!run.find_method(method))
    throw ReportsError((run.dir / "summary.json").string(), "no method '" + method + "'");
}

}  // namespace

Interval bootstrap_mean_ci(std::span<const double> values, const BootstrapOptions& options) {
  if (values.empty()) throw ReportsError("bootstrap of an empty sample");
  std::vector<MetricValues> rows(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) throw ReportsError("bootstrap sample holds a non-finite value");
    rows[i].fill(values[i]);
  }
  return bootstrap_columns(rows, options)[0];
}

MethodIntervals bootstrap_method(const EvalRun& run, const std::string& method,
                                 const BootstrapOptions& options) {
  require_method(run, method);
  std::vector<MetricValues> rows;
  for (const auto& row : run.per_frame)
    if (row.method == method && scored(row)) rows.push_back(row.values);
  MethodIntervals result;
  result.method = method;
  result.frames = rows.size();
  result.metrics = bootstrap_columns(rows, options);
  return result;
}

PairedDifference paired_difference(const EvalRun& run, const std::string& method_a,
                                   const std::string& method_b, const BootstrapOptions& options) {
  require_method(run, method_a);
  require_method(run, method_b);
  std::map<std::string, const PerFrameRow*> b_rows;
  for (const auto& row : run.per_frame)
    if (row.method == method_b && scored(row)) b_rows[row.frame_id] = &row;
  std::vector<MetricValues> differences;
  for (const auto& row : run.per_frame) {
    if (row.method != method_a || !scored(row)) continue;
    auto it = b_rows.find(row.frame_id);
    if (it == b_rows.end()) continue;
    MetricValues d;
    for (std::size_t m = 0; m < kMetricCount; ++m) d[m] = row.values[m] - it->second->values[m];
    differences.push_back(d);
  }
  PairedDifference result;
  result.method_a = method_a;
  result.method_b = method_b;
  result.frames = differences.size();
  result.difference = bootstrap_columns(differences, options);
  return result;
}

std::vector<GroupMetrics> breakdown(const EvalRun& run, GroupBy by) {
  std::map<std::pair<std::string, std::string>, GroupMetrics> groups;
  for (const auto& row : run.per_frame) {
    if (!scored(row)) continue;
    const auto it = run.frames.find(row.frame_id);
    std::vector<std::string> names;
    if (by == GroupBy::Object) {
      if (it != run.frames.end()) names = it->second.objects;
    } else {
      names.push_back(it == run.frames.end()  ? std::string("unknown")
                      : by == GroupBy::Camera ? it->second.camera
                                              : it->second.scene_type);
    }
    for (const auto& group : names) {
      auto& g = groups[{row.method, group}];
      g.method = row.method;
      g.group = group;
      ++g.frames;
      for (std::size_t m = 0; m < kMetricCount; ++m) g.values[m] += row.values[m];
    }
  }
  std::vector<GroupMetrics> result;
  // Methods in summary.json order, groups alphabetical within a method (object ids that are
  // numbers in numeric order: 2 before 10).
  const auto natural = [](const GroupMetrics& a, const GroupMetrics& b) {
    const bool na =
        !a.group.empty() && a.group.find_first_not_of("0123456789") == std::string::npos;
    const bool nb =
        !b.group.empty() && b.group.find_first_not_of("0123456789") == std::string::npos;
    if (na && nb && a.group.size() != b.group.size()) return a.group.size() < b.group.size();
    if (na != nb) return na;
    return a.group < b.group;
  };
  for (const auto& method : run.methods) {
    const std::size_t first = result.size();
    for (auto& [key, g] : groups) {
      if (key.first != method.name) continue;
      for (auto& v : g.values) v /= static_cast<double>(g.frames);
      result.push_back(g);
    }
    if (by == GroupBy::Object) std::sort(result.begin() + first, result.end(), natural);
  }
  return result;
}

}  // namespace hdc::reports
