// Local plane fits (calib/local_planes.h): exact on planes with holes, the staircase of a
// quantised plane and most of the noise gone, surfaces kept apart at a step, curved windows left
// as they are.
#include "calib/local_planes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "calib/error.h"

namespace hdc::calib {
namespace {

constexpr int kW = 160, kH = 120;

// A plane tilted like a table seen at 45 deg: about 0.7 mm of depth per pixel row.
double plane_at(int x, int y) { return 0.7 + 0.0007 * y + 0.0002 * x; }

double rms_error(const cv::Mat& depth, int margin, double (*truth)(int, int)) {
  double sum = 0.0;
  int n = 0;
  for (int y = margin; y < depth.rows - margin; ++y) {
    for (int x = margin; x < depth.cols - margin; ++x) {
      const float d = depth.at<float>(y, x);
      if (!(d > 0.0f)) continue;
      sum += std::pow(d - truth(x, y), 2);
      ++n;
    }
  }
  return n > 0 ? std::sqrt(sum / n) : 0.0;
}

TEST(CalibLocalPlanes, ExactOnAPlaneWithMissingPixels) {
  cv::Mat depth(kH, kW, CV_32FC1);
  std::mt19937 rng(3);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      depth.at<float>(y, x) = rng() % 10 < 3 ? 0.0f : static_cast<float>(plane_at(x, y));
    }
  }
  const LocalPlanes p = fit_local_planes(depth, 2);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      if (depth.at<float>(y, x) == 0.0f) {
        EXPECT_EQ(p.value.at<float>(y, x), 0.0f);  // no depth: no plane
        continue;
      }
      if (p.value.at<float>(y, x) == 0.0f) continue;  // too few neighbours
      EXPECT_NEAR(p.value.at<float>(y, x), plane_at(x, y), 2e-6) << x << "," << y;
      EXPECT_LT(p.rms.at<float>(y, x), 2e-6f);
    }
  }
}

TEST(CalibLocalPlanes, QuantisationStaircaseAndNoiseAreRemoved) {
  cv::Mat truth(kH, kW, CV_32FC1), gt(kH, kW, CV_32FC1), raw(kH, kW, CV_32FC1);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.0007);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      const double z = plane_at(x, y);
      truth.at<float>(y, x) = static_cast<float>(z);
      gt.at<float>(y, x) = static_cast<float>(std::round(z * 1000.0) / 1000.0);  // mm PNG
      raw.at<float>(y, x) = static_cast<float>(std::round((z + noise(rng)) * 1000.0) / 1000.0);
    }
  }
  const LocalPlanes g = fit_local_planes(gt, 2);
  const LocalPlanes r = fit_local_planes(raw, 2);
  const cv::Mat gt_smooth = replace_by_planes_where_planar(gt, g, g, 4e-4);
  const cv::Mat raw_smooth = replace_by_planes_where_planar(raw, r, g, 4e-4);
  const double gt_before = rms_error(gt, 3, plane_at), gt_after = rms_error(gt_smooth, 3, plane_at);
  const double raw_before = rms_error(raw, 3, plane_at);
  const double raw_after = rms_error(raw_smooth, 3, plane_at);
  std::cout << "GT " << gt_before * 1e3 << " -> " << gt_after * 1e3 << " mm, raw "
            << raw_before * 1e3 << " -> " << raw_after * 1e3 << " mm\n";
  EXPECT_GT(gt_before, 2.5e-4);  // 1 mm steps: 0.29 mm RMS
  EXPECT_LT(gt_after, 0.25 * gt_before);
  EXPECT_GT(raw_before, 6e-4);
  EXPECT_LT(raw_after, 0.45 * raw_before);
}

TEST(CalibLocalPlanes, SurfacesAcrossAStepStayApart) {
  // A 5 cm box top next to the table: no window mixes the two.
  cv::Mat depth(kH, kW, CV_32FC1);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      depth.at<float>(y, x) = static_cast<float>(plane_at(x, y) - (x >= kW / 2 ? 0.05 : 0.0));
    }
  }
  const LocalPlanes p = fit_local_planes(depth, 2);
  const cv::Mat out = replace_by_planes_where_planar(depth, p, p, 4e-4);
  for (int y = 3; y < kH - 3; ++y) {
    for (int x = kW / 2 - 3; x < kW / 2 + 3; ++x) {
      EXPECT_NEAR(out.at<float>(y, x), depth.at<float>(y, x), 2e-6) << x << "," << y;
    }
  }
}

TEST(CalibLocalPlanes, CurvedWindowsKeepTheirPixels) {
  // A cylinder of radius 3 cm seen side-on, its axis vertical: depth rises steeply towards the
  // outline, where a plane's value at the window's centre would be biased.
  const double r = 0.03, cx = kW / 2.0, px = 0.0008;  // metres per pixel
  cv::Mat depth = cv::Mat::zeros(kH, kW, CV_32FC1);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      const double u = (x - cx) * px;
      if (std::abs(u) < r)
        depth.at<float>(y, x) = static_cast<float>(0.7 - std::sqrt(r * r - u * u));
    }
  }
  const LocalPlanes p = fit_local_planes(depth, 2);
  const cv::Mat out = replace_by_planes_where_planar(depth, p, p, 4e-4);
  int kept = 0, replaced = 0;
  for (int x = 0; x < kW; ++x) {
    const float d = depth.at<float>(kH / 2, x);
    if (!(d > 0.0f)) continue;
    const float o = out.at<float>(kH / 2, x);
    if (p.rms.at<float>(kH / 2, x) > 4e-4f) {
      EXPECT_EQ(o, d) << x;  // curved: kept
      ++kept;
    } else {
      EXPECT_NEAR(o, d, 4e-4) << x;  // near the axis the cylinder is close to a plane
      ++replaced;
    }
  }
  EXPECT_GT(kept, 2);       // the outline's steep pixels
  EXPECT_GT(replaced, 10);  // the middle
}

TEST(CalibLocalPlanes, RefusesWrongInput) {
  EXPECT_THROW(fit_local_planes(cv::Mat(4, 4, CV_8UC1), 2), CalibError);
  EXPECT_THROW(fit_local_planes(cv::Mat::zeros(4, 4, CV_32FC1), 0), CalibError);
  const cv::Mat d = cv::Mat::zeros(8, 8, CV_32FC1);
  const LocalPlanes p = fit_local_planes(d, 1);
  EXPECT_THROW(replace_by_planes_where_planar(cv::Mat::zeros(9, 8, CV_32FC1), p, p, 1e-3),
               CalibError);
}

}  // namespace
}  // namespace hdc::calib
