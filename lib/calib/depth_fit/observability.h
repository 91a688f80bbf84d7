// Which parameter directions the geometry observes: eigen-analysis of the normalised
// Gauss-Newton information, the scale's separability from an offset along a normal, and the
// unobserved components in words.
#pragma once

#include <ceres/problem.h>

#include <Eigen/Core>
#include <string>
#include <vector>

#include "depth_fit/pose.h"

namespace hdc::calib::depth_fit {

// J^T J / N of the robustified residuals in the internal coordinates, at z = 0.
Matrix7 information(ceres::Problem& problem, int residuals);

// Which directions the geometry observes. Rigid directions come from the eigenvectors of the
// 6x6 rigid block; the scale is solved only where it is separable from them (its Schur
// complement given the observed rigid directions is not negligible), otherwise it stays fixed
// and an offset along a normal is reported as translation.
struct Observability {
  Matrix7 basis = Matrix7::Identity();  // observed columns first
  int observed = 0;
  bool scale_free = false;
  bool scale_inseparable = false;    // estimate_scale, but not separable here
  Eigen::MatrixXd unobserved_rigid;  // 6 x m, internal units
  double conditioning = 0.0;
};

// offset_as_scale: where the scale is not separable, solve it instead of the rigid direction it
// is confounded with (the offset along the normal), which is held then.
Observability analyse(const Matrix7& h, bool estimate_scale, double ratio, double scale_ratio,
                      bool offset_as_scale);

inline constexpr const char* kScaleNotSeparable =
    "scale (not separable from an offset along the surface normal: the two are judged together, "
    "as the depth change along the view ray)";

// The unobserved rigid directions in words, from the rotation and translation parts of the
// unobserved subspace (camera coordinates).
std::vector<std::string> describe_unobserved(const Observability& o);

}  // namespace hdc::calib::depth_fit
