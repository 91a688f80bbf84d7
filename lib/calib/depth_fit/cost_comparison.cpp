#include "depth_fit/cost_comparison.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace hdc::calib::depth_fit {

double huber(double r, double delta) {
  const double a = std::abs(r);
  return a <= delta ? a * a : 2.0 * delta * a - delta * delta;
}

Comparison compare(const std::vector<double>& a, const std::vector<double>& b, double huber_m,
                   double inlier_m) {
  Comparison c;
  double sum_a = 0.0, sum_b = 0.0, sum_change2 = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    c.matched_before += std::isfinite(a[i]);
    c.matched_after += std::isfinite(b[i]);
    c.inliers_after += std::isfinite(b[i]) && std::abs(b[i]) < inlier_m;
    if (!std::isfinite(a[i]) || !std::isfinite(b[i])) continue;
    ++c.common;
    const double rho_a = huber(a[i], huber_m), rho_b = huber(b[i], huber_m);
    sum_a += rho_a;
    sum_b += rho_b;
    sum_change2 += (rho_b - rho_a) * (rho_b - rho_a);
  }
  if (c.common > 0) {
    c.before = sum_a / c.common;
    c.after = sum_b / c.common;
    const double mean = c.after - c.before;
    const double variance = std::max(sum_change2 / c.common - mean * mean, 0.0);
    c.change_se = std::sqrt(variance / c.common);
  }
  return c;
}

bool raises_cost(const Comparison& c, const DepthAlignmentOptions& o) {
  const double tolerance =
      std::max(o.equal_cost_relative * c.before + o.equal_cost_absolute_m * o.equal_cost_absolute_m,
               o.equal_cost_standard_errors * c.change_se);
  return c.after > c.before + tolerance || c.matched_after < 0.5 * c.matched_before;
}

std::string mm(double metres) {
  std::ostringstream s;
  s.precision(2);
  s << std::fixed << metres * 1000.0 << " mm";
  return s.str();
}

}  // namespace hdc::calib::depth_fit
