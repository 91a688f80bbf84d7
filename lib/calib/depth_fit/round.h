// One correspondence round of the fit: matches at the current pose, the observable subspace
// there, and the robust point-to-plane solve (Ceres) within it.
#pragma once

#include <string>

#include "calib/depth_alignment.h"
#include "depth_fit/correspondence.h"
#include "depth_fit/observability.h"
#include "depth_fit/pose.h"

namespace hdc::calib::depth_fit {

// One correspondence round on `d`: matches at `pose`, the observable subspace there, the solve.
struct Round {
  bool ok = false;      // a solve ran
  bool failed = false;  // Ceres failed (message in `message`)
  bool converged = false;
  int matches = 0;
  Matrix7 information = Matrix7::Zero();  // J^T J / N at the round's start, internal coordinates
  Observability observability;
  std::string message;
};

// Matches, analyses and solves from `pose`, which it updates where the solve ran.
// closest_points: correspondences from d.surface (the second fit) instead of by projection.
Round solve_round(const LevelData& d, Pose& pose, const Gauge& gauge, double gate,
                  const DepthAlignmentOptions& o, bool offset_as_scale, bool closest_points);

// The round's projective matches at `pose` and the information and observable subspace there,
// without a solve (`ok` false): what a fit's own correspondences measure at its solution.
Round analyse_round(const LevelData& d, const Pose& pose, const Gauge& gauge, double gate,
                    const DepthAlignmentOptions& o);

}  // namespace hdc::calib::depth_fit
