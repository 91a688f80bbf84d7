#include "depth_fit/round.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <algorithm>
#include <vector>

#include "calib/solver_options.h"

namespace hdc::calib::depth_fit {
namespace {

// The solve's parameterisation: y = y0 + B z, with B an orthonormal basis whose trailing
// columns (the unobserved directions) are held at z = 0 by a SubsetManifold.
struct Subspace {
  Vector7 y0 = Vector7::Zero();
  Matrix7 basis = Matrix7::Identity();
  Gauge gauge;
};

// Point-to-plane residual of one round: the corrected raw point q against the plane through the
// GT point g (the GT surface where q projected at the round's start, bicubically interpolated)
// with the GT normal n there. Fixing g and n per round keeps each round's problem smooth (the
// interpolated GT of a quantised depth image is bumpy at the quantisation scale, which would stop
// the solver short along weakly observed directions); the rounds re-select g and n.
struct PointToPlaneResidual {
  PointToPlaneResidual(const Subspace& space, const Eigen::Vector3d& p, const Eigen::Vector3d& g,
                       const Eigen::Vector3d& n)
      : space_(space), p_(p), g_(g), n_(n) {}

  template <typename T>
  bool operator()(const T* z, T* residual) const {
    T y[kParameters];
    for (int i = 0; i < kParameters; ++i) {
      y[i] = T(space_.y0[i]);
      for (int j = 0; j < kParameters; ++j) y[i] += T(space_.basis(i, j)) * z[j];
    }
    const Gauge& g = space_.gauge;
    const T w[3] = {y[0] / T(g.rot_unit), y[1] / T(g.rot_unit), y[2] / T(g.rot_unit)};
    const T s = T(1.0) + y[6] / T(g.scale_unit);
    const T centred[3] = {s * T(p_.x()) - T(g.c.x()), s * T(p_.y()) - T(g.c.y()),
                          s * T(p_.z()) - T(g.c.z())};
    T q[3];
    ceres::AngleAxisRotatePoint(w, centred, q);
    residual[0] = T(0.0);
    for (int i = 0; i < 3; ++i) residual[0] += T(n_[i]) * (q[i] + T(g.c[i]) + y[3 + i] - T(g_[i]));
    return true;
  }

  const Subspace& space_;
  Eigen::Vector3d p_;
  Eigen::Vector3d g_;
  Eigen::Vector3d n_;
};

}  // namespace

namespace {

// The round up to its solve (solve = false: matches and information only, `pose` unchanged).
Round run_round(const LevelData& d, Pose& pose, const Gauge& gauge, double gate,
                const DepthAlignmentOptions& o, bool offset_as_scale, bool closest_points,
                bool solve) {
  Round round;
  struct Match {
    Eigen::Vector3d point, gt, normal;
  };
  std::vector<Match> matches;
  // Normal compatibility: a raw point is matched only to GT surface facing the same way (within
  // 30 deg), so a box side is never pulled onto the table next to it.
  const Eigen::Matrix3d r_now = rotation(pose.angle_axis);
  if (closest_points && d.surface) {
    // Closest points: the GT sample nearest to the corrected raw point (facing its way), within
    // the gate.
    std::vector<Eigen::Vector3d> q(d.points.size()), m(d.points.size());
    for (std::size_t i = 0; i < d.points.size(); ++i) {
      q[i] = transform(pose, d.points[i]);
      m[i] = r_now * d.normals[i];
    }
    const std::vector<int> nearest = d.surface->nearest(q, m);
    for (std::size_t i = 0; i < d.points.size(); ++i) {
      if (nearest[i] < 0) continue;
      const Eigen::Vector3d& g = d.surface->point(nearest[i]);
      const Eigen::Vector3d& n = d.surface->normal(nearest[i]);
      if ((q[i] - g).norm() < gate && n.dot(m[i]) > 0.866) {
        matches.push_back({d.points[i], g, n});
      }
    }
  } else {
    for (std::size_t i = 0; i < d.points.size(); ++i) {
      Eigen::Vector3d n, g;
      double r;
      if (evaluate_point(d, pose, d.points[i], &n, &r, &g) && std::abs(r) < gate &&
          n.dot(r_now * d.normals[i]) > 0.866) {
        matches.push_back({d.points[i], g, n});
      }
    }
  }
  round.matches = static_cast<int>(matches.size());
  if (round.matches < o.min_points) return round;

  Subspace space;
  space.gauge = gauge;
  space.y0 = to_internal(pose, gauge);
  double z[kParameters] = {0, 0, 0, 0, 0, 0, 0};
  auto build = [&](ceres::Problem& problem) {
    ceres::LossFunction* loss = new ceres::HuberLoss(o.huber_m);
    for (const auto& m : matches) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<PointToPlaneResidual, 1, kParameters>(
              new PointToPlaneResidual(space, m.point, m.gt, m.normal)),
          loss, z);
    }
  };
  {
    ceres::Problem probe;
    build(probe);
    round.information = information(probe, round.matches);
    round.observability = analyse(round.information, o.estimate_scale, o.unobserved_ratio,
                                  o.scale_separable_ratio, offset_as_scale);
  }
  if (round.observability.observed == 0 || !solve) return round;
  space.basis = round.observability.basis;

  ceres::Problem problem;
  build(problem);
  if (round.observability.observed < kParameters) {
    std::vector<int> fixed;
    for (int i = round.observability.observed; i < kParameters; ++i) fixed.push_back(i);
    problem.SetManifold(z, new ceres::SubsetManifold(kParameters, fixed));
  }
  ceres::Solver::Summary summary;
  ceres::Solve(small_dense_solver_options(o.solver_iterations), &problem, &summary);
  if (summary.termination_type == ceres::FAILURE || !summary.IsSolutionUsable()) {
    round.failed = true;
    round.message = "Ceres failed: " + summary.message;
    return round;
  }
  Vector7 zv;
  for (int i = 0; i < kParameters; ++i) zv[i] = z[i];
  pose = to_pose(space.y0 + space.basis * zv, gauge);
  round.ok = true;
  round.converged = summary.termination_type == ceres::CONVERGENCE;
  return round;
}

}  // namespace

Round solve_round(const LevelData& d, Pose& pose, const Gauge& gauge, double gate,
                  const DepthAlignmentOptions& o, bool offset_as_scale, bool closest_points) {
  return run_round(d, pose, gauge, gate, o, offset_as_scale, closest_points, true);
}

Round analyse_round(const LevelData& d, const Pose& pose, const Gauge& gauge, double gate,
                    const DepthAlignmentOptions& o) {
  Pose at = pose;
  return run_round(d, at, gauge, gate, o, false, false, false);
}

}  // namespace hdc::calib::depth_fit
