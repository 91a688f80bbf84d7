// The robust cost of two poses compared over the same points, and the test of whether the second
// really raises it (the monotone acceptance and the second fit's guard).
#pragma once

#include <string>
#include <vector>

#include "calib/depth_alignment.h"

namespace hdc::calib::depth_fit {

// Huber's rho: r^2 below delta, 2 delta |r| - delta^2 above.
double huber(double r, double delta);

// The robust cost of two poses compared over the points matched at both (a point entering or
// leaving the matched set would otherwise move the figure more than the fit does).
struct Comparison {
  double before = 0.0;  // mean rho at the first pose
  double after = 0.0;   // mean rho at the second pose
  int common = 0;
  int matched_before = 0;
  int matched_after = 0;
  int inliers_after = 0;
  double change_se = 0.0;  // standard error of the mean per-point change of rho
};

// a, b: residuals of the same points at the two poses (residuals_at).
Comparison compare(const std::vector<double>& a, const std::vector<double>& b, double huber_m,
                   double inlier_m);

// Whether the second pose of `c` really raises the robust cost, beyond the cost's own scatter
// (equal_cost_*), or keeps fewer than half the correspondences the first had.
bool raises_cost(const Comparison& c, const DepthAlignmentOptions& o);

// Metres as millimetres, in words ("1.25 mm").
std::string mm(double metres);

}  // namespace hdc::calib::depth_fit
