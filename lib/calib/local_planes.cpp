#include "calib/local_planes.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/core/utility.hpp>

#include "calib/error.h"

namespace hdc::calib {

LocalPlanes fit_local_planes(const cv::Mat& depth, int radius) {
  if (depth.empty() || depth.type() != CV_32FC1) {
    throw CalibError("fit_local_planes: depth must be CV_32FC1");
  }
  if (radius < 1) throw CalibError("fit_local_planes: radius must be at least 1");
  LocalPlanes f{cv::Mat::zeros(depth.size(), CV_32FC1), cv::Mat::zeros(depth.size(), CV_32FC1)};
  cv::parallel_for_(cv::Range(0, depth.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      float* value = f.value.ptr<float>(y);
      float* rms = f.rms.ptr<float>(y);
      const int y0 = std::max(y - radius, 0), y1 = std::min(y + radius, depth.rows - 1);
      for (int x = 0; x < depth.cols; ++x) {
        const float zc = depth.at<float>(y, x);
        if (!(zc > 0.0f)) continue;
        const float near = 0.01f + 0.02f * zc;
        const int x0 = std::max(x - radius, 0), x1 = std::min(x + radius, depth.cols - 1);
        // Normal equations of dz = a + b dx + c dy (depth relative to the centre's, so the sums
        // keep their precision).
        double n = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0, sz = 0, sxz = 0, syz = 0, szz = 0;
        for (int yy = y0; yy <= y1; ++yy) {
          const float* row = depth.ptr<float>(yy);
          const double dy = yy - y;
          for (int xx = x0; xx <= x1; ++xx) {
            const float z = row[xx];
            if (!(z > 0.0f) || std::abs(z - zc) > near) continue;
            const double dx = xx - x, dz = z - zc;
            n += 1;
            sx += dx;
            sy += dy;
            sxx += dx * dx;
            syy += dy * dy;
            sxy += dx * dy;
            sz += dz;
            sxz += dx * dz;
            syz += dy * dz;
            szz += dz * dz;
          }
        }
        if (n < 6) continue;
        // The symmetric 3x3 system solved by its adjugate: per pixel, a factorisation costs more
        // than the sums (and far more in the sanitizer build), and the determinant is needed
        // for the collinearity guard anyway.
        const double c00 = sxx * syy - sxy * sxy, c01 = sy * sxy - sx * syy,
                     c02 = sx * sxy - sy * sxx, c11 = n * syy - sy * sy, c12 = sx * sy - n * sxy,
                     c22 = n * sxx - sx * sx;
        const double det = n * c00 + sx * c01 + sy * c02;
        if (std::abs(det) < 1e-6 * n * n * n) continue;  // collinear neighbours
        const Eigen::Vector3d b(sz, sxz, syz);
        const Eigen::Vector3d plane =
            Eigen::Vector3d(c00 * sz + c01 * sxz + c02 * syz, c01 * sz + c11 * sxz + c12 * syz,
                            c02 * sz + c12 * sxz + c22 * syz) /
            det;
        // The least-squares fit's residual sum of squares: sum dz^2 - plane . b.
        const double rss = std::max(szz - plane.dot(b), 0.0);
        value[x] = static_cast<float>(zc + plane[0]);
        rms[x] = static_cast<float>(std::sqrt(rss / n));
      }
    }
  });
  return f;
}

cv::Mat replace_by_planes_where_planar(const cv::Mat& depth, const LocalPlanes& planes,
                                       const LocalPlanes& guide, double max_rms) {
  if (planes.value.size() != depth.size() || guide.value.size() != depth.size()) {
    throw CalibError("replace_by_planes_where_planar: planes and depth differ in size");
  }
  cv::Mat out = depth.clone();
  for (int y = 0; y < depth.rows; ++y) {
    const float* v = planes.value.ptr<float>(y);
    const float* g = guide.value.ptr<float>(y);
    const float* r = guide.rms.ptr<float>(y);
    float* o = out.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) {
      if (o[x] > 0.0f && v[x] > 0.0f && g[x] > 0.0f && r[x] <= max_rms) o[x] = v[x];
    }
  }
  return out;
}

}  // namespace hdc::calib
