#include "depth_fit/fit.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "depth_fit/correspondence.h"
#include "depth_fit/cost_comparison.h"
#include "depth_fit/observability.h"
#include "depth_fit/round.h"

namespace hdc::calib::depth_fit {

std::string partial_solve_reason(const DepthAlignment& a, int parameters) {
  if (a.unobserved.empty()) return "";
  std::string list;
  for (const auto& u : a.unobserved) list += (list.empty() ? "" : "; ") + u;
  return "solved the observed part only (" + std::to_string(a.observed_parameters) + " of " +
         std::to_string(parameters) + " parameters); unobserved: " + list;
}

DepthAlignment fit_prepared(const PreparedFrame& frame, const DepthAlignmentOptions& options,
                            bool offset_as_scale, const Pose& start, Pose* solved,
                            bool closest_points) {
  DepthAlignment result = frame.result;
  const std::vector<LevelData>& levels = frame.levels;
  const LevelData& finest = levels[0];
  const Gauge& gauge = frame.gauge;
  const std::vector<double>& at_start = frame.at_start;
  const int min_points = options.min_points;

  // (3) Coarse to fine from `start` (identity unless seeded; the units factor is already
  // applied).

  Pose pose = start;
  bool converged = false;
  Round last;
  std::array<double, 3> last_change{0.0, 0.0, 0.0};
  std::vector<Vector7> fine_path;  // the finest level's poses, round by round (internal coords)
  // The finest level's round pose with the lowest robust cost relative to the start's, among
  // those that lower it (see the safeguard before step 5).
  struct Visited {
    bool valid = false;
    double ratio = 1.0;  // cost at the pose / cost at the start, over the points matched at both
    Pose pose;
  } best_visited;
  for (int li = static_cast<int>(levels.size()) - 1; li >= 0; --li) {
    const LevelData& d = levels[static_cast<std::size_t>(li)];
    const bool fine = li == 0;
    const double gate = fine ? options.gate_m : 2.0 * options.gate_m;
    if (!fine && static_cast<int>(d.points.size()) < min_points) continue;
    ++result.levels;
    converged = false;
    // fine_iterations >= outer_iterations (DepthAlignmentOptions::invalid_reason).
    const int budget = fine ? options.fine_iterations : options.outer_iterations;
    for (int round = 0; round < budget && !converged; ++round) {
      ++result.rounds;
      const Pose previous = pose;
      Round r = solve_round(d, pose, gauge, gate, options, offset_as_scale, closest_points);
      if (r.failed) {
        result.status = CheckStatus::not_converged;
        result.reason = r.message;
        return result;
      }
      if (!r.ok) {
        if (!fine) break;  // a coarse level without enough support: go on finer
        if (r.matches < min_points) {
          result.reason =
              "only " + std::to_string(r.matches) + " points found a usable GT correspondence";
        } else {
          result.reason = "the geometry outside the mask observes no direction of the motion";
        }
        result.status = CheckStatus::insufficient;
        return result;
      }
      last = r;
      const double change_rot = (pose.angle_axis - previous.angle_axis).cwiseAbs().maxCoeff();
      const double change_t = (pose.t - previous.t).cwiseAbs().maxCoeff();
      const double change_s = std::abs(pose.scale - previous.scale);
      const double tight = fine ? 2e-5 : 1e-4;
      converged = r.converged && change_rot < tight && change_t < tight && change_s < tight;
      if (fine) {
        fine_path.push_back(to_internal(pose, gauge));
        const Comparison k = compare(at_start, residuals_at(finest, pose, options.gate_m),
                                     options.huber_m, options.inlier_m);
        if (k.matched_after >= 0.5 * k.matched_before && k.before > 0.0 && k.after < k.before &&
            (!best_visited.valid || k.after / k.before < best_visited.ratio)) {
          best_visited = {true, k.after / k.before, pose};
        }
        if (!converged && r.converged) {
          // Convergence in what the data measure: the RMS motion of the residuals that a step
          // causes, sqrt(dy^T H dy) with H the round's information. A step along a direction the
          // data barely observe moves the parameters but not the fit; and where the
          // correspondence selection (gating, normal test, smooth-support test, depth
          // quantisation) alternates between two sets, the rounds visit two poses in turn: then
          // the two-round step is the one that vanishes, and the centre of the cycle is the
          // answer (each visited pose is the fixed-correspondence optimum of one of the sets).
          const auto motion = [&](const Vector7& a, const Vector7& b) {
            const Vector7 dy = a - b;
            return std::sqrt(std::max(dy.dot(r.information * dy), 0.0));
          };
          const std::size_t k = fine_path.size() - 1;
          // A drift is no convergence: where this round's step continues the previous one (in
          // the same direction, measured in the information metric), the fit is still sliding
          // along a weakly observed direction (a scale / normal-offset / rotation combination on
          // a near-planar scene moves the residuals little per round but the parameters far),
          // however small the step's motion. Two fine steps are needed to tell, so the motion
          // test starts at the third fine round.
          bool drifting = false;
          if (k >= 2) {
            const Vector7& previous = fine_path[k - 1];
            const Vector7& before = fine_path[k - 2];
            const double along = (fine_path[k] - previous).dot(r.information * (previous - before));
            drifting = along > options.drift_cosine * motion(fine_path[k], previous) *
                                   motion(previous, before);
          }
          if (drifting) {
            // keep going (within the finest level's round budget)
          } else if (k >= 2 &&
                     motion(fine_path[k], fine_path[k - 1]) < options.converged_motion_m) {
            converged = true;
          } else if (k >= 2 &&
                     motion(fine_path[k], fine_path[k - 2]) < options.converged_motion_m) {
            const Vector7 centre = 0.5 * (fine_path[k] + fine_path[k - 1]);
            const Vector7 half = 0.5 * (fine_path[k] - fine_path[k - 1]);
            const Pose c = to_pose(centre, gauge), e = to_pose(centre + half, gauge);
            // Accepted where the cycle is narrow against the tolerances (each visited
            // pose within 0.05 deg, 0.5 mm and 0.001 in scale of the centre).
            if ((e.angle_axis - c.angle_axis).cwiseAbs().maxCoeff() < 8.7e-4 &&
                (e.t - c.t).cwiseAbs().maxCoeff() < 5e-4 && std::abs(e.scale - c.scale) < 1e-3) {
              pose = c;
              converged = true;
            }
          }
        }
      }
      if (!converged && fine && round + 1 == budget) {
        // Out of rounds: on real data the correspondence set flickers between rounds; accept
        // movement far below the tolerances (0.015 deg, 0.25 mm, 2.5e-4 in scale).
        converged = r.converged && change_rot < 2.5e-4 && change_t < 2.5e-4 && change_s < 2.5e-4;
        last_change = {change_rot, change_t, change_s};
      }
    }
  }

  // (4) What was observed, at the solution.
  result.observed_parameters = last.observability.observed;
  result.unobserved = describe_unobserved(last.observability);
  result.conditioning = last.observability.conditioning;

  // (5) Monotone acceptance: the robust cost over the finest level's evaluation points matched
  // both at the start and at the solution must not rise, and the solution must keep at least
  // half the correspondences the start had (no "better" fit by losing the points).
  std::vector<double> at_solution = residuals_at(finest, pose, options.gate_m);
  // Safeguard: the rounds are no descent method (each re-selects its correspondences), and along
  // a weakly observed direction they can settle above a pose they passed (a bare table after a
  // units correction: 0.62 mm at the start, 0.61 mm two rounds in, 0.62 mm at the end). Where
  // the last pose raises the robust cost over the start's, the finest level's lowest-cost round
  // pose that lowered it is taken instead; the acceptance test below then judges that one.
  {
    const Comparison end = compare(at_start, at_solution, options.huber_m, options.inlier_m);
    if ((end.after > end.before || end.matched_after < 0.5 * end.matched_before) &&
        best_visited.valid) {
      pose = best_visited.pose;
      at_solution = residuals_at(finest, pose, options.gate_m);
    }
  }
  // Gauge: the solve rotates about the points' centroid, so a rotation shows up with a
  // translation (c - R c) partly along unobserved directions (in-plane, on a bare table). Those
  // components carry no information; report the pose without them where that fits as well.
  {
    // Pure translations within the unobserved subspace N: combinations a with no rotation part.
    const Eigen::MatrixXd& n = last.observability.unobserved_rigid;
    Pose gauged = pose;
    if (n.cols() > 0) {
      const Eigen::MatrixXd w = n.topRows(3);
      const Eigen::JacobiSVD<Eigen::MatrixXd> svd(w, Eigen::ComputeFullV);
      std::vector<Eigen::Vector3d> basis;
      for (Eigen::Index j = 0; j < n.cols(); ++j) {
        const double sv = j < svd.singularValues().size() ? svd.singularValues()[j] : 0.0;
        if (sv > 0.05) continue;
        Eigen::Vector3d u = n.bottomRows(3) * svd.matrixV().col(j);
        for (const auto& b : basis) u -= b * b.dot(u);
        if (u.norm() > 0.5) basis.push_back(u.normalized());
      }
      for (const auto& u : basis) gauged.t -= u * u.dot(gauged.t);
    }
    if ((gauged.t - pose.t).norm() > 0.0) {
      // Kept where it passes the same acceptance test as the solution itself.
      std::vector<double> at_gauged = residuals_at(finest, gauged, options.gate_m);
      const Comparison g = compare(at_start, at_gauged, options.huber_m, options.inlier_m);
      if (g.after <= g.before && g.matched_after >= 0.5 * g.matched_before) {
        pose = gauged;
        at_solution = std::move(at_gauged);
      }
    }
  }
  Comparison c = compare(at_start, at_solution, options.huber_m, options.inlier_m);
  bool rejected = false;
  if (c.after > c.before || c.matched_after < 0.5 * c.matched_before) {
    // Equal within the cost's own noise (the solve optimises over the round's matches, the
    // comparison runs over the evaluation points matched at both poses, so a fit that changed
    // nothing meaningful can end a hair above the start): the start is as good, and is what is
    // reported, with rms_after = rms_before. Only a real rise is a rejected fit.
    rejected = raises_cost(c, options);
    if (rejected) {
      result.status = CheckStatus::not_converged;
      result.reason = c.after > c.before
                          ? "the fit raised the robust RMS from " + mm(std::sqrt(c.before)) +
                                " to " + mm(std::sqrt(c.after)) + "; no correction is reported"
                          : "the fit lost correspondences (" + std::to_string(c.matched_before) +
                                " -> " + std::to_string(c.matched_after) +
                                "); no correction is reported";
    }
    pose = Pose{};
    c = compare(at_start, at_start, options.huber_m, options.inlier_m);
  }

  if (solved) *solved = pose;
  result.angle_axis = {pose.angle_axis[0], pose.angle_axis[1], pose.angle_axis[2]};
  result.translation_m = {pose.t[0], pose.t[1], pose.t[2]};
  result.fit_scale = pose.scale;
  result.scale = pose.scale * result.units.factor;
  result.rotation_deg = pose.angle_axis.norm() * 180.0 / std::numbers::pi;
  result.translation_mm = pose.t.norm() * 1000.0;
  result.points = c.matched_after;
  result.rms_before_mm = std::sqrt(c.before) * 1000.0;
  result.rms_after_mm = std::sqrt(c.after) * 1000.0;
  result.inlier_share =
      static_cast<double>(c.inliers_after) / static_cast<double>(finest.points.size());
  result.scale_separable = !last.observability.scale_inseparable;
  {
    // What a scale and an offset along the normal do together, whichever way the fit split them:
    // the median change of depth along the view ray over the points matched at the start.
    std::vector<double> change;
    change.reserve(finest.points.size());
    for (std::size_t i = 0; i < finest.points.size(); ++i) {
      if (!std::isfinite(at_start[i])) continue;
      change.push_back(transform(pose, finest.points[i]).z() - finest.points[i].z());
    }
    if (!change.empty()) {
      const auto mid = change.begin() + static_cast<std::ptrdiff_t>(change.size() / 2);
      std::nth_element(change.begin(), mid, change.end());
      result.depth_change_mm = *mid * 1000.0;
    }
  }
  if (rejected) return result;

  if (!converged) {
    result.status = CheckStatus::not_converged;
    result.reason = "parameters still moving after " + std::to_string(result.rounds) +
                    " correspondence rounds (last change " +
                    std::to_string(last_change[0] * 180.0 / std::numbers::pi) + " deg, " +
                    std::to_string(last_change[1] * 1000.0) + " mm, scale " +
                    std::to_string(last_change[2]) + ")";
    return result;
  }
  result.status = CheckStatus::ok;
  result.reason = partial_solve_reason(result, options.estimate_scale ? 7 : 6);
  return result;
}

DepthAlignment fit_frame(const PreparedFrame& frame, const DepthAlignmentOptions& options,
                         Pose* solved) {
  Pose a_pose;
  DepthAlignment a = fit_prepared(frame, options, false, Pose{}, &a_pose);
  *solved = a_pose;
  if (a.status != CheckStatus::ok || a.scale_separable || !options.estimate_scale) return a;
  if (std::abs(a.fit_scale - 1.0) > 1e-4) {
    // The scale was solved in rounds where it was separable (a coarse level, or before the pose
    // settled) and is held where the fit ended, at whatever it had drifted to: an early round
    // can carry it into another basin (x1.035 and 24 mm for a pure 0.8 deg rotation, robust RMS
    // 1.16 mm), which the held scale then never leaves. The fit with the scale held at 1
    // throughout is the model this one stands for; it is taken where it fits at least as well.
    DepthAlignmentOptions held = options;
    held.estimate_scale = false;
    Pose c_pose;
    DepthAlignment c = fit_prepared(frame, held, false, Pose{}, &c_pose);
    {
      // From identity the held fit can settle in another basin (1.98 mm against 0.44 mm for a
      // pure 1.9 deg rotation); it is also solved from the first fit's pose with the drifted
      // scale traded for the offset it is confounded with: R (s P) + t = R P + t' at the
      // points' centroid c, t' = t + (s - 1) R c, which on the table plane changes only its
      // unobserved in-plane position.
      Pose seed = a_pose;
      seed.t += (a_pose.scale - 1.0) * (rotation(a_pose.angle_axis) * frame.gauge.c);
      seed.scale = 1.0;
      Pose seeded_pose;
      DepthAlignment seeded = fit_prepared(frame, held, false, seed, &seeded_pose);
      if (seeded.status == CheckStatus::ok &&
          (c.status != CheckStatus::ok || seeded.rms_after_mm < c.rms_after_mm)) {
        c = std::move(seeded);
        c_pose = seeded_pose;
      }
    }
    if (c.status == CheckStatus::ok && c.rms_after_mm <= a.rms_after_mm) {
      // Reported as what it is: the scale not separable, held.
      c.scale_separable = false;
      c.unobserved.push_back(kScaleNotSeparable);
      c.reason = partial_solve_reason(c, 7);
      a = std::move(c);
      *solved = c_pose;
    }
  }
  // Where the scale is not separable from the offset along the normal, the fit above held the
  // scale and solved the offset. On a bare plane the two are the same; off it (an object on the
  // table) they differ slightly, and the wrong one leaves a mismatch on the object that the
  // weakly observed rotation absorbs (0.18 deg of tilt for a 2.8 % scale error). The other
  // model (the scale solved, the offset held) is solved too, and kept where it fits clearly
  // better.
  Pose b_pose;
  DepthAlignment b = fit_prepared(frame, options, true, Pose{}, &b_pose);
  if (b.status == CheckStatus::ok &&
      b.rms_after_mm < (1.0 - options.offset_as_scale_gain) * a.rms_after_mm) {
    *solved = b_pose;
    return b;
  }
  return a;
}

int rigid_parameters_observed(const DepthAlignment& a, bool scale_estimated) {
  return a.observed_parameters - (scale_estimated && a.scale_separable ? 1 : 0);
}

}  // namespace hdc::calib::depth_fit
