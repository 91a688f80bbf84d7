#include "model/forward_stats.h"

namespace hdc::model {
namespace {

thread_local ForwardStats* current_sink = nullptr;
thread_local LayerTimer* active_timer = nullptr;

}  // namespace

double ForwardStats::total_flop() const {
  double f = 0.0;
  for (const auto& [kind, s] : kinds) f += s.flop;
  return f;
}

double ForwardStats::total_seconds() const {
  double t = 0.0;
  for (const auto& [kind, s] : kinds) t += s.seconds;
  return t;
}

ForwardStatsScope::ForwardStatsScope(ForwardStats* stats) : previous_(current_sink) {
  current_sink = stats;
}

ForwardStatsScope::~ForwardStatsScope() { current_sink = previous_; }

LayerTimer::LayerTimer(const char* kind, double flop)
    : sink_(current_sink), outer_(active_timer), kind_(kind), flop_(flop) {
  if (!sink_) return;
  active_timer = this;
  if (!outer_) start_ = std::chrono::steady_clock::now();
}

LayerTimer::~LayerTimer() {
  if (!sink_) return;
  active_timer = outer_;
  if (outer_) {
    outer_->flop_ += flop_;
    return;
  }
  LayerKindStats& s = sink_->kinds[kind_];
  s.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  s.flop += flop_;
  ++s.calls;
}

}  // namespace hdc::model
