// Known answers for the 3D, surface-normal, boundary and scale/shift-aligned metrics, on
// synthetic frames whose correct values follow from their construction.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "metrics/boundary_metrics.h"
#include "metrics/error.h"
#include "metrics/frame_metrics.h"
#include "metrics/object_geometry.h"
#include "metrics/scale_shift_alignment.h"
#include "metrics/scoring_reference.h"
#include "metrics/surface_normals.h"

namespace hdc::metrics {
namespace {

constexpr int kW = 64, kH = 48;

io::Intrinsics camera() { return {60.0, 60.0, 31.5, 23.5, kW, kH}; }

// Depth of the plane through (0, 0, z0) with unit normal n, seen through each pixel's ray.
cv::Mat plane_depth(double z0, const cv::Vec3d& n) {
  const io::Intrinsics k = camera();
  cv::Mat depth(kH, kW, CV_32FC1);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const cv::Vec3d ray((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      depth.at<float>(v, u) = static_cast<float>(n.dot(cv::Vec3d(0, 0, z0)) / n.dot(ray));
    }
  return depth;
}

cv::Vec3d tilted(double degrees) {
  const double a = degrees * std::numbers::pi / 180.0;
  return {std::sin(a), 0.0, -std::cos(a)};
}

cv::Mat full(uchar value = 255) { return cv::Mat(kH, kW, CV_8UC1, cv::Scalar(value)); }

TEST(SurfaceNormals, FrontoParallelPlaneFacesTheCamera) {
  const cv::Mat n = normals_from_depth(plane_depth(1.0, tilted(0)), camera());
  const cv::Vec3f c = n.at<cv::Vec3f>(20, 30);
  EXPECT_NEAR(c[0], 0.0, 1e-6);
  EXPECT_NEAR(c[1], 0.0, 1e-6);
  EXPECT_NEAR(c[2], -1.0, 1e-6);
  // Border pixels have no central difference.
  EXPECT_EQ(n.at<cv::Vec3f>(0, 5), cv::Vec3f(0, 0, 0));
}

class TiltedPlane : public ::testing::TestWithParam<double> {};

TEST_P(TiltedPlane, GivesItsTiltAsTheNormalError) {
  const double tilt = GetParam();
  const cv::Mat predicted = normals_from_depth(plane_depth(1.0, tilted(tilt)), camera());
  const cv::Mat gt(kH, kW, CV_32FC3, cv::Scalar(0, 0, -1));
  const auto s = score_normals(predicted, gt, full());
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->pixels, static_cast<std::uint64_t>((kW - 2) * (kH - 2)));
  EXPECT_NEAR(s->mean_deg, tilt, 1e-3);
  EXPECT_NEAR(s->median_deg, tilt, 1e-3);
  EXPECT_DOUBLE_EQ(s->within_11_25, tilt < 11.25 ? 100.0 : 0.0);
  EXPECT_DOUBLE_EQ(s->within_22_5, tilt < 22.5 ? 100.0 : 0.0);
  EXPECT_DOUBLE_EQ(s->within_30, tilt < 30.0 ? 100.0 : 0.0);
}
INSTANTIATE_TEST_SUITE_P(Tilts, TiltedPlane, ::testing::Values(5.0, 15.0, 25.0, 40.0));

TEST(SurfaceNormals, HolesLeaveNeighboursUndefinedAndUnscored) {
  cv::Mat depth = plane_depth(1.0, tilted(0));
  depth.at<float>(10, 10) = 0.0f;
  depth.at<float>(11, 11) = std::numeric_limits<float>::quiet_NaN();
  const cv::Mat n = normals_from_depth(depth, camera());
  EXPECT_EQ(n.at<cv::Vec3f>(10, 11), cv::Vec3f(0, 0, 0));  // right neighbour of the hole
  EXPECT_EQ(n.at<cv::Vec3f>(11, 11), cv::Vec3f(0, 0, 0));
  const cv::Mat gt(kH, kW, CV_32FC3, cv::Scalar(0, 0, -1));
  const auto s = score_normals(n, gt, full());
  ASSERT_TRUE(s.has_value());
  EXPECT_GT(s->undefined, 0u);
  EXPECT_NEAR(s->mean_deg, 0.0, 1e-3);
  // No GT normal anywhere: undefined, not zero.
  EXPECT_FALSE(score_normals(n, cv::Mat(kH, kW, CV_32FC3, cv::Scalar::all(0)), full()));
}

TEST(SurfaceNormals, OrientTowardsCameraFlipsBackFacingNormals) {
  cv::Mat n(kH, kW, CV_32FC3, cv::Scalar(0, 0, 1));
  orient_towards_camera(n, camera());
  EXPECT_EQ(n.at<cv::Vec3f>(3, 4), cv::Vec3f(0, 0, -1));
}

TEST(ObjectGeometry, TwoCentimetresBehindIsATwentyMillimetreBias) {
  const cv::Mat gt = plane_depth(1.0, tilted(20));
  const cv::Mat pred = gt + 0.02f;
  const auto g = object_geometry(pred, gt, full(), camera());
  ASSERT_TRUE(g.has_value());
  EXPECT_NEAR(g->bias_mm, 20.0, 1e-3);
  EXPECT_EQ(g->bias_pixels, static_cast<std::uint64_t>(kW * kH));
  // Towards the camera: negative.
  EXPECT_NEAR(object_geometry(gt - 0.02f, gt, full(), camera())->bias_mm, -20.0, 1e-3);
  // A fronto-parallel plane 2 cm behind: every predicted point is exactly 20 mm from the GT
  // plane, and its nearest GT sample is at most half a sample diagonal (1/60 m spacing) aside.
  const cv::Mat wall = plane_depth(1.0, tilted(0));
  const auto w = object_geometry(wall + 0.02f, wall, full(), camera());
  const double half_diagonal_mm = 1000.0 / 60.0 * std::sqrt(2.0) / 2.0;
  EXPECT_GE(w->chamfer_mm, 20.0 - 1e-3);
  EXPECT_LE(w->chamfer_mm, std::hypot(20.4, half_diagonal_mm));
}

TEST(ObjectGeometry, IdenticalCloudsHaveZeroChamferAndSubsamplingIsDeterministic) {
  const cv::Mat gt = plane_depth(0.8, tilted(10));
  const auto g = object_geometry(gt, gt, full(), camera(), {100});
  ASSERT_TRUE(g.has_value());
  EXPECT_EQ(g->gt_points, 100u);
  EXPECT_EQ(g->predicted_points, 100u);
  EXPECT_DOUBLE_EQ(g->chamfer_mm, 0.0);
  const auto points = back_project(gt, full(), camera(), 100);
  ASSERT_EQ(points.size(), 100u);
  // j = 1 keeps pixel floor(1 * 3072 / 100) = 30: (u 30, v 0).
  const double z = gt.at<float>(0, 30);
  EXPECT_FLOAT_EQ(points[1].x, static_cast<float>((30 - 31.5) * z / 60.0));
  EXPECT_FLOAT_EQ(points[1].y, static_cast<float>((0 - 23.5) * z / 60.0));
}

TEST(ObjectGeometry, NearestDistancesAreExact) {
  cv::RNG rng(7);
  std::vector<cv::Point3f> a(300), b(400);
  for (auto& p : a) p = {rng.uniform(-1.f, 1.f), rng.uniform(-1.f, 1.f), rng.uniform(0.5f, 2.f)};
  for (auto& p : b) p = {rng.uniform(-1.f, 1.f), rng.uniform(-1.f, 1.f), rng.uniform(0.5f, 2.f)};
  const auto d = nearest_distances(a, b);
  for (std::size_t i = 0; i < a.size(); ++i) {
    double best = 1e9;
    for (const auto& q : b)
      best = std::min(best,
                      std::hypot(double(a[i].x) - q.x, double(a[i].y) - q.y, double(a[i].z) - q.z));
    // Exact up to the float rounding of FLANN's squared distances in near-ties.
    ASSERT_NEAR(d[i], best, 1e-6 * best + 1e-12) << i;
  }
}

TEST(ObjectGeometry, AbsentWithAReasonNeverZero) {
  const cv::Mat gt = plane_depth(1.0, tilted(0));
  std::string why;
  EXPECT_FALSE(object_geometry(gt, gt, full(), io::Intrinsics{}, {}, &why));
  EXPECT_EQ(why, "no intrinsics to back-project with");
  EXPECT_FALSE(object_geometry(gt, gt, full(0), camera(), {}, &why));
  EXPECT_EQ(why, "empty object set");
  EXPECT_FALSE(
      object_geometry(cv::Mat(kH, kW, CV_32FC1, cv::Scalar(0)), gt, full(), camera(), {}, &why));
  EXPECT_EQ(why, "no valid prediction on the object set");
}

TEST(ScaleShiftAlignment, RemovesAShiftAndAScale) {
  const cv::Mat gt = plane_depth(1.0, tilted(20));
  const cv::Mat shifted = gt + 0.02f;
  const auto fit = fit_scale_shift(shifted, gt, full());
  ASSERT_TRUE(fit.has_value());
  EXPECT_NEAR(fit->scale, 1.0, 1e-5);
  EXPECT_NEAR(fit->shift, -0.02, 1e-5);
  const cv::Mat aligned = apply_scale_shift(shifted, *fit);
  EXPECT_NEAR(object_geometry(aligned, gt, full(), camera())->bias_mm, 0.0, 1e-2);

  // Through the usual metrics: the absolute RMSE is 20 mm, the aligned one ~0.
  Protocol p = make_protocol("cleargrasp");
  p.score_width = kW;
  p.score_height = kH;
  io::Frame f;
  f.id = "t";
  f.gt_depth = gt;
  f.mask = full();
  f.raw_depth = gt.clone();
  const ScoringReference ref = prepare_reference(f, p);
  const auto absolute = metric_values(score_frame(shifted, ref, p).object);
  const auto fitted = metric_values(score_frame(aligned, ref, p).object);
  EXPECT_NEAR(absolute->rmse, 0.02, 1e-6);
  EXPECT_LT(fitted->rmse, 1e-5);
  EXPECT_DOUBLE_EQ(fitted->d105, 100.0);

  const cv::Mat scaled = gt * 1.1f;
  const auto s = fit_scale_shift(scaled, gt, full());
  EXPECT_NEAR(s->scale, 1.0 / 1.1, 1e-5);
  EXPECT_NEAR(s->shift, 0.0, 1e-5);
}

TEST(ScaleShiftAlignment, ConstantPredictionOrTooFewPixelsCannotBeFitted) {
  const cv::Mat gt = plane_depth(1.0, tilted(20));
  EXPECT_FALSE(fit_scale_shift(cv::Mat(kH, kW, CV_32FC1, cv::Scalar(1.0f)), gt, full()));
  cv::Mat one = full(0);
  one.at<uchar>(3, 3) = 255;
  EXPECT_FALSE(fit_scale_shift(gt, gt, one));
  // Invalid predictions stay invalid.
  cv::Mat pred = gt.clone();
  pred.at<float>(0, 0) = 0.0f;
  const cv::Mat aligned = apply_scale_shift(pred, {2.0, 0.5, 10});
  EXPECT_EQ(aligned.at<float>(0, 0), 0.0f);
  EXPECT_FLOAT_EQ(aligned.at<float>(1, 1), 2.0f * gt.at<float>(1, 1) + 0.5f);
}

// A step from 1.0 m to `far` m at column 32, the object being the whole image.
cv::Mat step(float far, int column = 32) {
  cv::Mat d(kH, kW, CV_32FC1, cv::Scalar(1.0f));
  d.colRange(column, kW).setTo(far);
  return d;
}

TEST(BoundaryMetrics, PerfectEdgesScoreOneHundred) {
  const cv::Mat gt = step(1.5f);
  const auto s = boundary_scores(gt, gt, full(), full());
  ASSERT_TRUE(s.has_value());
  EXPECT_DOUBLE_EQ(s->precision, 100.0);
  EXPECT_DOUBLE_EQ(s->recall, 100.0);
  EXPECT_DOUBLE_EQ(s->f1, 100.0);
  EXPECT_EQ(s->gt_edges, static_cast<std::uint64_t>(kH));  // one edge per row, one direction
  EXPECT_EQ(s->thresholds_used, 5);
}

TEST(BoundaryMetrics, MissedOrMisplacedEdgesScoreZero) {
  const cv::Mat gt = step(1.5f);
  const auto flat =
      boundary_scores(cv::Mat(kH, kW, CV_32FC1, cv::Scalar(1.2f)), gt, full(), full());
  EXPECT_DOUBLE_EQ(flat->f1, 0.0);
  EXPECT_DOUBLE_EQ(flat->precision, 0.0);
  const auto moved = boundary_scores(step(1.5f, 33), gt, full(), full());
  EXPECT_DOUBLE_EQ(moved->recall, 0.0);
  // The reversed step (far on the left) occludes in the other direction: no match either.
  cv::Mat reversed(kH, kW, CV_32FC1, cv::Scalar(1.5f));
  reversed.colRange(32, kW).setTo(1.0f);
  EXPECT_DOUBLE_EQ(boundary_scores(reversed, gt, full(), full())->f1, 0.0);
}

TEST(BoundaryMetrics, AWeakEdgeOnlyPassesTheLowThresholds) {
  // Ratio 1.12 passes 1.05 and 1.10 only: the GT (1.5) has edges at all five, the prediction at
  // two, so precision is 100 at those two and recall 100, 100, 0, 0, 0: mean 40.
  const auto s = boundary_scores(step(1.12f), step(1.5f), full(), full());
  EXPECT_DOUBLE_EQ(s->recall, 40.0);
  EXPECT_DOUBLE_EQ(s->precision, 40.0);
  EXPECT_DOUBLE_EQ(s->f1, 40.0);
}

TEST(BoundaryMetrics, NoGtEdgeIsUndefinedAndPairsNeedTheObject) {
  const cv::Mat flat(kH, kW, CV_32FC1, cv::Scalar(1.0f));
  EXPECT_FALSE(boundary_scores(step(1.5f), flat, full(), full()));
  // Object far from the step: its pairs are not considered.
  cv::Mat mask = full(0);
  mask.colRange(0, 10).setTo(255);
  EXPECT_FALSE(boundary_scores(step(1.5f), step(1.5f), mask, full()));
  EXPECT_THROW(boundary_scores(flat, flat, full(), cv::Mat(2, 2, CV_8UC1)), MetricsError);
}

}  // namespace
}  // namespace hdc::metrics
