// SurfaceIndex: exact nearest samples in the point-and-normal metric (calib/surface_index.h).
#include "calib/surface_index.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "calib/error.h"

namespace hdc::calib {
namespace {

// A table (normal +z) with a box side (normal +x) standing on it at x = 0.
void table_and_side(std::vector<Eigen::Vector3d>* p, std::vector<Eigen::Vector3d>* n) {
  for (int i = -20; i <= 20; ++i) {
    for (int j = -20; j <= 20; ++j) {
      p->emplace_back(0.002 * i, 0.002 * j, 0.0);
      n->emplace_back(0.0, 0.0, 1.0);
    }
  }
  for (int j = -20; j <= 20; ++j) {
    for (int k = 1; k <= 20; ++k) {
      p->emplace_back(0.0, 0.002 * j, 0.002 * k);
      n->emplace_back(1.0, 0.0, 0.0);
    }
  }
}

TEST(CalibSurfaceIndex, PrefersTheSampleFacingTheQuerysWay) {
  std::vector<Eigen::Vector3d> p, n;
  table_and_side(&p, &n);
  const SurfaceIndex index(p, n, 0.1);
  // A side point 25 mm off its side, 2 mm above the table: the table is nearer in space, the
  // side is nearest in the metric.
  const std::vector<int> found =
      index.nearest({Eigen::Vector3d(0.025, 0.0, 0.002)}, {Eigen::Vector3d(1.0, 0.0, 0.0)});
  ASSERT_EQ(found.size(), 1u);
  ASSERT_GE(found[0], 0);
  EXPECT_EQ(index.normal(found[0]), Eigen::Vector3d(1.0, 0.0, 0.0));
  EXPECT_NEAR(index.point(found[0]).z(), 0.002, 1e-12);
  // Without the normal term the table sample below it is the nearest.
  const SurfaceIndex plain(p, n, 0.0);
  const int below =
      plain.nearest({Eigen::Vector3d(0.025, 0.0, 0.002)}, {Eigen::Vector3d(1.0, 0.0, 0.0)})[0];
  EXPECT_EQ(plain.normal(below), Eigen::Vector3d(0.0, 0.0, 1.0));
}

TEST(CalibSurfaceIndex, SearchIsExact) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> p, n, q, m;
  for (int i = 0; i < 3000; ++i) {
    p.emplace_back(u(rng), u(rng), u(rng));
    n.push_back(Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized());
  }
  for (int i = 0; i < 200; ++i) {
    q.emplace_back(u(rng), u(rng), u(rng));
    m.push_back(Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized());
  }
  const double w = 0.3;
  const SurfaceIndex index(p, n, w);
  const std::vector<int> found = index.nearest(q, m);
  for (std::size_t i = 0; i < q.size(); ++i) {
    std::size_t best = 0;
    double best_d = 1e30;
    for (std::size_t j = 0; j < p.size(); ++j) {
      const double d = (q[i] - p[j]).squaredNorm() + w * w * (m[i] - n[j]).squaredNorm();
      if (d < best_d) best_d = d, best = j;
    }
    EXPECT_EQ(found[i], static_cast<int>(best)) << "query " << i;
  }
}

TEST(CalibSurfaceIndex, EmptyFindsNothingAndMismatchedInputIsAnError) {
  const SurfaceIndex empty({}, {}, 0.1);
  EXPECT_EQ(empty.nearest({Eigen::Vector3d::Zero()}, {Eigen::Vector3d::UnitZ()}),
            std::vector<int>{-1});
  EXPECT_THROW(SurfaceIndex({Eigen::Vector3d::Zero()}, {}, 0.1), CalibError);
}

}  // namespace
}  // namespace hdc::calib
