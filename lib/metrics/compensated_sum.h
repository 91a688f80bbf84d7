// A floating-point sum whose value does not depend (beyond ~1e-15 relative) on the order in
// which terms are added or partial sums are merged.
#pragma once

#include <cmath>

namespace hdc::metrics {

// Neumaier's variant of Kahan summation. Every aggregate in this library is built from these, so
// that merging shards (or a different thread schedule) reproduces a single run to ~2 ulp of the
// total instead of the O(n) ulp drift of a plain running sum.
class CompensatedSum {
 public:
  void add(double x) {
    const double t = sum_ + x;
    if (std::fabs(sum_) >= std::fabs(x)) {
      compensation_ += (sum_ - t) + x;
    } else {
      compensation_ += (x - t) + sum_;
    }
    sum_ = t;
  }
  void merge(const CompensatedSum& other) {
    add(other.sum_);
    add(other.compensation_);
  }
  double value() const { return sum_ + compensation_; }

 private:
  double sum_ = 0.0;
  double compensation_ = 0.0;
};

}  // namespace hdc::metrics
