#include "cli/progress_meter.h"

#include <unistd.h>

#include <cmath>

namespace hdc::cli {

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long s = std::lround(seconds);
  char buffer[32];
  if (s >= 3600)
    std::snprintf(buffer, sizeof buffer, "%ldh%02ldm", s / 3600, (s / 60) % 60);
  else if (s >= 60)
    std::snprintf(buffer, sizeof buffer, "%ldm%02lds", s / 60, s % 60);
  else
    std::snprintf(buffer, sizeof buffer, "%lds", s);
  return buffer;
}

ProgressMeter::ProgressMeter(std::string label, std::FILE* out)
    : label_(std::move(label)), out_(out), terminal_(::isatty(::fileno(out)) == 1) {}

void ProgressMeter::update(const runs::EvaluationProgress& p) {
  // Frames reused from an interrupted run took no time now: they count as done, not in the rate.
  const std::size_t computed = p.done - p.reused;
  const double rate = p.elapsed_seconds > 0 ? static_cast<double>(computed) / p.elapsed_seconds : 0;
  const double eta = rate > 0 ? static_cast<double>(p.total - p.done) / rate : NAN;
  const double fraction = p.total ? static_cast<double>(p.done) / static_cast<double>(p.total) : 1;
  if (terminal_) {
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(fraction * kWidth);
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.append(static_cast<std::size_t>(kWidth - filled), '.');
    std::fprintf(out_, "\r%s [%s] %zu/%zu frames, %.2f frames/s, ETA %s   ", label_.c_str(),
                 bar.c_str(), p.done, p.total, rate, format_duration(eta).c_str());
    drawn_ = true;
  } else {
    std::fprintf(out_, "%s: %zu/%zu frames (%.0f%%), %.2f frames/s, elapsed %s, ETA %s\n",
                 label_.c_str(), p.done, p.total, 100.0 * fraction, rate,
                 format_duration(p.elapsed_seconds).c_str(), format_duration(eta).c_str());
  }
  std::fflush(out_);
}

void ProgressMeter::finish() {
  if (terminal_ && drawn_) std::fputc('\n', out_);
  drawn_ = false;
  std::fflush(out_);
}

}  // namespace hdc::cli
