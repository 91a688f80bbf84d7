// Where a forward pass spends its time: wall seconds, FLOP and call counts per layer kind
// ("conv3x3", "linear", "attention", ...), collected only when the caller asks for them
// (Model::forward with a ForwardStats*). Used by `hdc-eval bench`.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <string>

namespace hdc::model {

struct LayerKindStats {
  double seconds = 0.0;
  double flop = 0.0;  // multiply and add counted separately (2 per MAC), as PyTorch's profiler
  std::int64_t calls = 0;
};

struct ForwardStats {
  std::map<std::string, LayerKindStats> kinds;
  double total_flop() const;
  double total_seconds() const;  // sum over kinds (excludes untimed glue)
};

// Collects into `stats` for the lifetime of this object on the current thread; the layers run
// their timed leaf operations on the thread that called forward (only their inner loops are
// spread over workers), so a thread-local sink sees every layer of this call and nothing of a
// concurrent call on another thread. nullptr disables collection.
class ForwardStatsScope {
 public:
  explicit ForwardStatsScope(ForwardStats* stats);
  ~ForwardStatsScope();
  ForwardStatsScope(const ForwardStatsScope&) = delete;
  ForwardStatsScope& operator=(const ForwardStatsScope&) = delete;

 private:
  ForwardStats* previous_;
};

// Times one operation of the given kind and adds its FLOP (when collection is on). A timer
// inside another one (a layer built from layers) only adds its FLOP to the outer one, so no
// time is counted twice.
class LayerTimer {
 public:
  LayerTimer(const char* kind, double flop);
  ~LayerTimer();
  LayerTimer(const LayerTimer&) = delete;
  LayerTimer& operator=(const LayerTimer&) = delete;

 private:
  ForwardStats* sink_;
  LayerTimer* outer_;
  const char* kind_;
  double flop_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace hdc::model
