#include "depth_fit/observability.h"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <algorithm>
#include <sstream>

namespace hdc::calib::depth_fit {
namespace {

std::string direction(const Eigen::Vector3d& v) {
  Eigen::Vector3d u = v.normalized();
  // Sign convention: largest component positive, so the same direction reads the same.
  Eigen::Index i;
  u.cwiseAbs().maxCoeff(&i);
  if (u[i] < 0) u = -u;
  std::ostringstream s;
  s.precision(2);
  s << std::fixed << "(" << u.x() << ", " << u.y() << ", " << u.z() << ")";
  return s.str();
}

}  // namespace

Matrix7 information(ceres::Problem& problem, int residuals) {
  ceres::CRSMatrix jacobian;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), nullptr, nullptr, nullptr, &jacobian);
  Matrix7 jtj = Matrix7::Zero();
  for (int row = 0; row < jacobian.num_rows; ++row) {
    for (int a = jacobian.rows[row]; a < jacobian.rows[row + 1]; ++a) {
      for (int b = jacobian.rows[row]; b < jacobian.rows[row + 1]; ++b) {
        jtj(jacobian.cols[a], jacobian.cols[b]) += jacobian.values[a] * jacobian.values[b];
      }
    }
  }
  return jtj / std::max(residuals, 1);
}

Observability analyse(const Matrix7& h, bool estimate_scale, double ratio, double scale_ratio,
                      bool offset_as_scale) {
  Observability o;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> rigid(h.topLeftCorner<6, 6>());
  const Eigen::Matrix<double, 6, 1> lambda = rigid.eigenvalues();  // ascending
  const double largest = std::max(h.diagonal().maxCoeff(), lambda.maxCoeff());
  if (!(largest > 0.0)) {
    o.unobserved_rigid = Eigen::MatrixXd::Identity(6, 6);
    o.scale_inseparable = estimate_scale;
    return o;
  }
  std::vector<int> seen, unseen;
  for (int i = 5; i >= 0; --i) (lambda[i] >= ratio * largest ? seen : unseen).push_back(i);
  const auto schur_of = [&](const std::vector<int>& rigid_set) {
    double schur = h(6, 6);
    for (int i : rigid_set) {
      const double g = rigid.eigenvectors().col(i).dot(h.block<6, 1>(0, 6));
      schur -= g * g / lambda[i];
    }
    return schur;
  };
  double schur = schur_of(seen);
  o.scale_free = estimate_scale && schur >= scale_ratio * largest;
  o.scale_inseparable = estimate_scale && !o.scale_free;
  if (o.scale_inseparable && offset_as_scale && !seen.empty()) {
    // The rigid direction the scale is confounded with: the one whose coupling to it removes
    // the most of its information.
    std::size_t k = 0;
    double most = -1.0;
    for (std::size_t j = 0; j < seen.size(); ++j) {
      const double g = rigid.eigenvectors().col(seen[j]).dot(h.block<6, 1>(0, 6));
      if (g * g / lambda[seen[j]] > most) {
        most = g * g / lambda[seen[j]];
        k = j;
      }
    }
    unseen.push_back(seen[k]);
    seen.erase(seen.begin() + static_cast<std::ptrdiff_t>(k));
    schur = schur_of(seen);
    o.scale_free = true;
  }
  int column = 0;
  for (int i : seen) {
    o.basis.col(column).setZero();
    o.basis.col(column).head<6>() = rigid.eigenvectors().col(i);
    ++column;
  }
  if (o.scale_free) o.basis.col(column++) = Vector7::Unit(6);
  o.observed = column;
  o.unobserved_rigid.resize(6, static_cast<Eigen::Index>(unseen.size()));
  for (std::size_t k = 0; k < unseen.size(); ++k) {
    o.basis.col(column).setZero();
    o.basis.col(column).head<6>() = rigid.eigenvectors().col(unseen[k]);
    o.unobserved_rigid.col(static_cast<Eigen::Index>(k)) = rigid.eigenvectors().col(unseen[k]);
    ++column;
  }
  if (!o.scale_free) o.basis.col(column++) = Vector7::Unit(6);
  // Conditioning over what is solved (1 = all equally observed).
  double smallest = largest;
  for (int i : seen) smallest = std::min(smallest, lambda[i]);
  if (o.scale_free) smallest = std::min(smallest, schur);
  o.conditioning = o.observed > 0 ? smallest / largest : 0.0;
  return o;
}

std::vector<std::string> describe_unobserved(const Observability& o) {
  std::vector<std::string> out;
  auto part = [&](int offset, const char* what) {
    if (o.unobserved_rigid.cols() == 0) return;
    const Eigen::MatrixXd block = o.unobserved_rigid.middleRows(offset, 3);
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(block, Eigen::ComputeFullU);
    int rank = 0;
    for (Eigen::Index i = 0; i < svd.singularValues().size(); ++i) {
      rank += svd.singularValues()[i] > 0.7;
    }
    if (rank == 1) {
      out.push_back(std::string(what) + (offset == 0 ? " about " : " along ") +
                    direction(svd.matrixU().col(0)));
    } else if (rank == 2) {
      const Eigen::Vector3d a = svd.matrixU().col(0), b = svd.matrixU().col(1);
      const Eigen::Vector3d normal = a.cross(b);
      out.push_back(std::string(what) + (offset == 0 ? " about axes normal to " : " normal to ") +
                    direction(normal));
    } else if (rank == 3) {
      out.push_back(std::string(what) + " (all axes)");
    }
  };
  part(0, "rotation");
  part(3, "translation");
  if (out.empty() && o.unobserved_rigid.cols() > 0) {
    out.push_back(std::to_string(o.unobserved_rigid.cols()) +
                  " coupled rotation/translation direction(s)");
  }
  if (o.scale_inseparable) out.push_back(kScaleNotSeparable);
  return out;
}

}  // namespace hdc::calib::depth_fit
