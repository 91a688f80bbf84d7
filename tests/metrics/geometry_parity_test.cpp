// The 3D, normal, boundary and aligned metrics against an independent numpy implementation
// (tests/metrics/geometry_reference.py: brute-force nearest neighbours, np.cross normals,
// np.linalg.lstsq alignment) on a synthetic frame with holes, invalid predictions, a curved object
// in front of a tilted table and sensor-like noise.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "io/npy.h"
#include "metrics/boundary_metrics.h"
#include "metrics/frame_metrics.h"
#include "metrics/object_geometry.h"
#include "metrics/scale_shift_alignment.h"
#include "metrics/scoring_reference.h"
#include "metrics/surface_normals.h"
#include "support/test_support.h"

namespace hdc {
namespace {

constexpr int kW = 80, kH = 60;

void save(const std::filesystem::path& path, const cv::Mat& m) {
  cv::Mat f;
  m.convertTo(f, CV_32F);
  io::write_npy(path, {f.rows, f.cols}, f.ptr<float>());
}

TEST(GeometryParity, AllNewMetricsMatchNumpy) {
  const io::Intrinsics k{70.0, 72.0, 39.2, 30.1, kW, kH};
  cv::Mat gt(kH, kW, CV_32FC1), mask(kH, kW, CV_8UC1, cv::Scalar(0));
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      float z = static_cast<float>(1.0 + 0.004 * v);  // table receding upwards
      const double du = (u - 38) / 14.0, dv = (v - 28) / 11.0;
      if (du * du + dv * dv < 1.0) {  // a dome 25 cm in front of the table
        z = static_cast<float>(0.75 - 0.05 * std::sqrt(1.0 - du * du - dv * dv));
        mask.at<uchar>(v, u) = 255;
      }
      gt.at<float>(v, u) = z;
    }
  gt(cv::Rect(5, 5, 6, 4)).setTo(0.0f);    // GT hole on the table
  gt(cv::Rect(36, 26, 2, 2)).setTo(0.0f);  // and on the object
  cv::Mat noise(kH, kW, CV_32FC1);
  cv::RNG rng(17);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 0.003);
  cv::Mat pred = gt * 1.03f + 0.01f + noise;
  pred.setTo(0.0f, gt == 0);
  pred.at<float>(30, 40) = 0.0f;
  pred.at<float>(20, 30) = std::numeric_limits<float>::quiet_NaN();
  cv::Mat valid = gt > 0;
  cv::Mat object = valid & mask;

  nlohmann::json out;
  out["intrinsics"] = {k.fx, k.fy, k.cx, k.cy};
  out["chamfer_cap"] = 500;
  const auto g = metrics::object_geometry(pred, gt, object, k, {500});
  ASSERT_TRUE(g.has_value());
  out["bias_mm"] = g->bias_mm;
  out["chamfer_mm"] = g->chamfer_mm;
  out["pred_to_gt_mm"] = g->pred_to_gt_mm;
  out["gt_to_pred_mm"] = g->gt_to_pred_mm;
  out["gt_points"] = g->gt_points;
  out["predicted_points"] = g->predicted_points;

  // GT normals: from the GT depth itself, as a dataset file would give them.
  const cv::Mat gt_normals = metrics::normals_from_depth(gt, k);
  const cv::Mat pred_normals = metrics::normals_from_depth(pred, k);
  const auto n = metrics::score_normals(pred_normals, gt_normals, object);
  ASSERT_TRUE(n.has_value());
  out["normals"] = {n->mean_deg,    n->median_deg, n->within_11_25,
                    n->within_22_5, n->within_30,  static_cast<double>(n->pixels)};

  const auto b = metrics::boundary_scores(pred, gt, mask, valid);
  ASSERT_TRUE(b.has_value());
  out["boundary"] = {b->precision, b->recall, b->f1};

  const auto fit = metrics::fit_scale_shift(pred, gt, valid);
  ASSERT_TRUE(fit.has_value());
  out["scale"] = fit->scale;
  out["shift"] = fit->shift;
  metrics::Protocol p = metrics::make_protocol("cleargrasp");
  p.score_width = kW;
  p.score_height = kH;
  io::Frame f;
  f.id = "parity";
  f.gt_depth = gt;
  f.mask = mask;
  f.raw_depth = gt.clone();
  const auto ref = metrics::prepare_reference(f, p);
  const auto aligned = metrics::metric_values(
      metrics::score_frame(metrics::apply_scale_shift(pred, *fit), ref, p).object);
  ASSERT_TRUE(aligned.has_value());
  out["aligned"] = {aligned->rmse, aligned->rel,  aligned->mae,
                    aligned->d105, aligned->d110, aligned->d125};

  test::TempDir dir;
  save(dir / "pred.npy", pred);
  save(dir / "gt.npy", gt);
  save(dir / "mask.npy", mask);
  std::ofstream(dir / "hdc.json") << out.dump(2);
  std::string log;
  const auto script = test::source_dir() / "tests/metrics/geometry_reference.py";
  const int rc = test::run_command(
      test::python3() + " '" + script.string() + "' '" + dir.path().string() + "'", &log);
  ASSERT_EQ(rc, 0) << log;
  EXPECT_NE(log.find("OK:"), std::string::npos) << log;
}

}  // namespace
}  // namespace hdc
