#include "depth_fit/second_fit.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "depth_fit/correspondence.h"
#include "depth_fit/cost_comparison.h"
#include "depth_fit/fit.h"
#include "depth_fit/observability.h"
#include "depth_fit/round.h"

namespace hdc::calib::depth_fit {
namespace {

// How far `to` moves the points of `d` against `from` within the directions those points observe
// at `from`: the RMS residual motion sqrt(c^T (B^T H B) c), c = B^T dy the step in the observed
// subspace B (internal coordinates), H the information there.
double observed_part_motion(const LevelData& d, const Gauge& gauge, const Pose& from,
                            const Pose& to, const DepthAlignmentOptions& options) {
  const Round r = analyse_round(d, from, gauge, options.gate_m, options);
  const int m = r.observability.observed;
  if (m == 0) return 0.0;
  const Eigen::MatrixXd basis = r.observability.basis.leftCols(m);
  const Eigen::VectorXd c = basis.transpose() * (to_internal(to, gauge) - to_internal(from, gauge));
  return std::sqrt(std::max(0.0, c.dot(basis.transpose() * r.information * basis * c)));
}

}  // namespace

DepthAlignment try_second_fit(const cv::Mat& raw_in, const cv::Mat& gt_in, const cv::Mat& mask,
                              const io::Intrinsics& intrinsics,
                              const DepthAlignmentOptions& options, const PreparedFrame& frame,
                              DepthAlignment first, const Pose& pose) {
  const int rigid = rigid_parameters_observed(first, options.estimate_scale);
  // Directions left unobserved may be so only for want of correspondences: the first sample
  // keeps a pixel only where raw and GT see the same kind of surface at that same pixel, and a
  // projected correspondence lands on the table beside a small object's side, so where the
  // motion is wider than the sides (25 mm is 38 px at 0.6 m) none of them is matched and the
  // in-plane motion is unobserved though the objects fix it. The second fit samples pixels
  // whose normal the GT has anywhere within the reach and matches each to the nearest GT point
  // facing its way (closest points, as in ICP), starting from the first fit's pose, which has
  // the observed part right.
  const PreparedFrame wide =
      prepare_frame(raw_in, gt_in, mask, intrinsics, options, options.second_fit_reach_m);
  if (!wide.ready) {
    first.second_fit = "not taken: " + wide.result.reason;
    return first;
  }
  // The scale is held at 1 through it (traded for the offset it is confounded with, as for the
  // held-scale refit in fit_frame): on a table with a few objects it is barely separable from
  // the offset along the view rays, and solved while the sides are still being found it wanders
  // off (x0.955 with 18 mm of translation traded for it, on one object).
  Pose seed = pose;
  seed.t += (seed.scale - 1.0) * (rotation(seed.angle_axis) * frame.gauge.c);
  seed.scale = 1.0;
  DepthAlignmentOptions held = options;
  held.estimate_scale = false;
  Pose second_pose;
  DepthAlignment second = fit_prepared(wide, held, false, seed, &second_pose, true);
  if (second.status != CheckStatus::ok) {
    first.second_fit =
        "not taken: " + std::string(to_string(second.status)) + " (" + second.reason + ")";
    return first;
  }
  if (rigid_parameters_observed(second, false) <= rigid) {
    first.second_fit = "not taken: observes no more rigid directions (" +
                       std::to_string(rigid_parameters_observed(second, false)) + ")";
    return first;
  }
  // Closest points on a sampled surface carry the sampling's own error into the residual (a
  // curved side's samples are chords of it). From this pose the first fit's rules find the
  // sides: a pixel is sampled where raw and GT are alike where it lands, the raw depth is
  // replaced by its local planes where the GT is planar where it lands (at the same pixel, after
  // a motion, that is another surface, and the raw noise left on the sides biased the scale by
  // +0.2 %), and projected correspondences onto the interpolated GT hold on the sides. That fit,
  // with the scale solved again, gives the figures where it observes as much.
  bool scale_solved = false;
  const PreparedFrame at_pose =
      prepare_frame(raw_in, gt_in, mask, intrinsics, options, 0.0, &second_pose);
  if (at_pose.ready) {
    Pose polished_pose;
    DepthAlignment polished = fit_prepared(at_pose, options, false, second_pose, &polished_pose);
    if (polished.status == CheckStatus::ok &&
        rigid_parameters_observed(polished, options.estimate_scale) >=
            rigid_parameters_observed(second, false)) {
      scale_solved = options.estimate_scale && polished.scale_separable;
      second = std::move(polished);
      second_pose = polished_pose;
    }
  }
  // Guard: the wider sample admits more mismatched points, and a fit they pulled elsewhere
  // contradicts what the first fit measured. It is not taken where it both raises the robust
  // cost over the first fit's points (beyond the cost's scatter, as in the monotone acceptance)
  // and moves those points by more than huber_m RMS within the directions they observe. A rise
  // alone is no evidence: those points were sampled and matched as if nothing had moved in the
  // plane, so the first fit's pose is their optimum and the true one fits them a little worse
  // (0.17 -> 0.18 mm for a 1.9 deg rotation solved to 0.008 deg) while agreeing with the first
  // fit in what it observed (0.13 mm there); the fit the guard exists for moved them 83 mm there
  // (and raised their RMS from 2.5 to 4.0 mm).
  const LevelData& finest = frame.levels[0];
  const Comparison k =
      compare(residuals_at(finest, pose, options.gate_m),
              residuals_at(finest, second_pose, options.gate_m), options.huber_m, options.inlier_m);
  if (raises_cost(k, options)) {
    const double moved = observed_part_motion(finest, frame.gauge, pose, second_pose, options);
    if (moved > options.huber_m) {
      first.second_fit = "not taken: moves what the first fit observed by " + mm(moved) +
                         " RMS and raises the robust RMS over its points from " +
                         mm(std::sqrt(k.before)) + " to " + mm(std::sqrt(k.after)) + " (" +
                         std::to_string(k.matched_before) + " -> " +
                         std::to_string(k.matched_after) + " matched)";
      return first;
    }
  }
  if (options.estimate_scale && !scale_solved) {
    // Held at 1 (the closest-point fit's, or the polish found it not separable).
    second.scale_separable = false;
    second.unobserved.push_back(kScaleNotSeparable);
  }
  second.reason = partial_solve_reason(second, options.estimate_scale ? 7 : 6);
  second.second_fit = "taken";
  return second;
}

}  // namespace hdc::calib::depth_fit
