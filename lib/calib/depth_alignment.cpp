#include "calib/depth_alignment.h"

#include <ceres/ceres.h>
#include <ceres/cubic_interpolation.h>
#include <ceres/rotation.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <vector>

#include "calib/error.h"
#include "calib/local_planes.h"
#include "calib/solver_options.h"
#include "calib/surface_index.h"

namespace hdc::calib {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kParameters = 7;  // rotation (3), translation (3), scale (1)

using DepthGrid = ceres::Grid2D<float, 1>;
using DepthInterpolator = ceres::BiCubicInterpolator<DepthGrid>;
using Vector7 = Eigen::Matrix<double, kParameters, 1>;
using Matrix7 = Eigen::Matrix<double, kParameters, kParameters>;

bool has_depth(float d) { return std::isfinite(d) && d > 0.0f; }

// Depth with every "no depth" pixel as exactly 0, times `factor`.
cv::Mat clean_depth(const cv::Mat& depth, double factor) {
  cv::Mat out(depth.size(), CV_32FC1);
  for (int y = 0; y < depth.rows; ++y) {
    const float* in = depth.ptr<float>(y);
    float* o = out.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) {
      o[x] = has_depth(in[x]) ? static_cast<float>(in[x] * factor) : 0.0f;
    }
  }
  return out;
}

struct Camera {
  double fx, fy, cx, cy;
  int width, height;
};

Camera camera_for(const io::Intrinsics& k, const cv::Size& size) {
  if (!(k.fx > 0.0 && k.fy > 0.0 && std::isfinite(k.fx) && std::isfinite(k.fy) &&
        std::isfinite(k.cx) && std::isfinite(k.cy))) {
    throw CalibError("depth alignment: intrinsics have non-positive or non-finite focal length");
  }
  io::Intrinsics at = k;
  if (k.width > 0 && k.height > 0 && (k.width != size.width || k.height != size.height)) {
    at = k.scaled_to(size.width, size.height);
  }
  return {at.fx, at.fy, at.cx, at.cy, size.width, size.height};
}

// One pyramid level: depths at half the previous size (a 2x2 block keeps its mean only where all
// four pixels have depth and agree within 2 %, so no level invents surfaces across a jump).
struct Level {
  cv::Mat raw, gt;  // CV_32FC1, 0 = none
  cv::Mat usable;   // CV_8UC1, nonzero = outside the dilated mask
  Camera cam;
};

cv::Mat half_depth(const cv::Mat& d) {
  cv::Mat out(d.rows / 2, d.cols / 2, CV_32FC1);
  for (int y = 0; y < out.rows; ++y) {
    const float* a = d.ptr<float>(2 * y);
    const float* b = d.ptr<float>(2 * y + 1);
    float* o = out.ptr<float>(y);
    for (int x = 0; x < out.cols; ++x) {
      const float v[4] = {a[2 * x], a[2 * x + 1], b[2 * x], b[2 * x + 1]};
      const float lo = std::min({v[0], v[1], v[2], v[3]});
      const float hi = std::max({v[0], v[1], v[2], v[3]});
      o[x] = lo > 0.0f && hi - lo <= 0.02f * lo ? 0.25f * (v[0] + v[1] + v[2] + v[3]) : 0.0f;
    }
  }
  return out;
}

cv::Mat half_mask(const cv::Mat& m) {
  cv::Mat out(m.rows / 2, m.cols / 2, CV_8UC1);
  for (int y = 0; y < out.rows; ++y) {
    const unsigned char* a = m.ptr<unsigned char>(2 * y);
    const unsigned char* b = m.ptr<unsigned char>(2 * y + 1);
    unsigned char* o = out.ptr<unsigned char>(y);
    for (int x = 0; x < out.cols; ++x) {
      o[x] = a[2 * x] && a[2 * x + 1] && b[2 * x] && b[2 * x + 1] ? 255 : 0;
    }
  }
  return out;
}

Level half_level(const Level& l) {
  Level h;
  h.raw = half_depth(l.raw);
  h.gt = half_depth(l.gt);
  h.usable = half_mask(l.usable);
  h.cam = {l.cam.fx / 2, l.cam.fy / 2, (l.cam.cx + 0.5) / 2 - 0.5, (l.cam.cy + 0.5) / 2 - 0.5,
           h.raw.cols,   h.raw.rows};
  return h;
}

// The GT surface around a projected point: valid when the whole 4x4 bicubic support has depth
// and no discontinuity (a jump would make the interpolated surface meaningless).
bool support_is_smooth(const cv::Mat& gt, double u, double v) {
  const int x0 = static_cast<int>(std::floor(u)) - 1;
  const int y0 = static_cast<int>(std::floor(v)) - 1;
  if (x0 < 0 || y0 < 0 || x0 + 3 >= gt.cols || y0 + 3 >= gt.rows) return false;
  float lo = 1e30f, hi = 0.0f;
  for (int y = y0; y < y0 + 4; ++y) {
    const float* row = gt.ptr<float>(y);
    for (int x = x0; x < x0 + 4; ++x) {
      if (row[x] <= 0.0f) return false;
      lo = std::min(lo, row[x]);
      hi = std::max(hi, row[x]);
    }
  }
  return hi - lo < 0.01f + 0.02f * lo;
}

// GT normal at a pixel from central differences of the GT point map, oriented towards the
// camera. False where a neighbour is missing or across a discontinuity. The step grows with the
// image (2 px up to 640 wide, 4 px at 1280): depth quantisation (half floats, millimetre PNGs)
// would otherwise dominate the normals of a finely sampled surface.
bool gt_normal(const cv::Mat& gt, const Camera& cam, int x, int y, Eigen::Vector3d* normal) {
  const int h = std::max(2, (cam.width + 160) / 320);
  if (x - h < 0 || y - h < 0 || x + h >= gt.cols || y + h >= gt.rows) return false;
  const float zc = gt.at<float>(y, x);
  if (zc <= 0.0f) return false;
  auto point = [&](int px, int py, Eigen::Vector3d* p) {
    const double z = gt.at<float>(py, px);
    if (z <= 0.0 || std::abs(z - zc) > 0.01 + 0.05 * zc) return false;
    *p = {(px - cam.cx) / cam.fx * z, (py - cam.cy) / cam.fy * z, z};
    return true;
  };
  Eigen::Vector3d xm, xp, ym, yp;
  if (!point(x - h, y, &xm) || !point(x + h, y, &xp) || !point(x, y - h, &ym) ||
      !point(x, y + h, &yp)) {
    return false;
  }
  Eigen::Vector3d n = (xp - xm).cross(yp - ym);
  const double len = n.norm();
  if (!(len > 0.0)) return false;
  n /= len;
  const Eigen::Vector3d centre((x - cam.cx) / cam.fx * zc, (y - cam.cy) / cam.fy * zc, zc);
  if (n.dot(centre) > 0.0) n = -n;
  *normal = n;
  return true;
}

// External parameters: Q = R(angle_axis) * (scale * P) + t.
struct Pose {
  Eigen::Vector3d angle_axis = Eigen::Vector3d::Zero();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double scale = 1.0;
};

Eigen::Matrix3d rotation(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

Eigen::Vector3d transform(const Pose& p, const Eigen::Vector3d& raw_point) {
  return rotation(p.angle_axis) * (p.scale * raw_point) + p.t;
}

// The GT pixel that raw pixel (x, y) with depth d lands on under `p` (nearest); false where it
// leaves the image or comes to lie behind the camera.
bool lands_at(const Camera& cam, const Pose& p, int x, int y, double d, cv::Point* gt_pixel) {
  const Eigen::Vector3d q =
      transform(p, Eigen::Vector3d((x - cam.cx) / cam.fx * d, (y - cam.cy) / cam.fy * d, d));
  if (q.z() < 1e-3) return false;
  const long u = std::lround(cam.fx * q.x() / q.z() + cam.cx);
  const long v = std::lround(cam.fy * q.y() / q.z() + cam.cy);
  if (u < 0 || v < 0 || u >= cam.width || v >= cam.height) return false;
  *gt_pixel = {static_cast<int>(u), static_cast<int>(v)};
  return true;
}

// Internal, normalised coordinates in which the information is analysed and the solve runs:
// y = [w * rot_unit, tau, (s - 1) * scale_unit] with Q = R(w) (s P - c) + c + tau; c is the
// centroid of the points, rot_unit their RMS distance from it and scale_unit their mean depth, so
// a unit step in any coordinate moves the points by about a metre.
struct Gauge {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  double rot_unit = 1.0;
  double scale_unit = 1.0;
};

Vector7 to_internal(const Pose& p, const Gauge& g) {
  Vector7 y;
  y.head<3>() = p.angle_axis * g.rot_unit;
  y.segment<3>(3) = p.t - g.c + rotation(p.angle_axis) * g.c;
  y[6] = (p.scale - 1.0) * g.scale_unit;
  return y;
}

Pose to_pose(const Vector7& y, const Gauge& g) {
  Pose p;
  p.angle_axis = y.head<3>() / g.rot_unit;
  p.scale = 1.0 + y[6] / g.scale_unit;
  p.t = y.segment<3>(3) + g.c - rotation(p.angle_axis) * g.c;
  return p;
}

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

struct LevelData {
  Level level;
  std::unique_ptr<DepthGrid> grid;
  std::unique_ptr<DepthInterpolator> interp;
  std::vector<Eigen::Vector3d> points;   // normal-space sample, raw points in metres
  std::vector<Eigen::Vector3d> normals;  // their raw-depth normals (raw camera frame)
  // The GT surface for closest-point correspondences (the second fit); null: projective ones.
  std::unique_ptr<SurfaceIndex> surface;
};

// Residual of one raw point under `p` with a fresh correspondence; false where the projection
// leaves the image or lands on an unusable part of the GT.
bool evaluate_point(const LevelData& d, const Pose& p, const Eigen::Vector3d& raw_point,
                    Eigen::Vector3d* normal, double* residual,
                    Eigen::Vector3d* gt_point = nullptr) {
  const Camera& cam = d.level.cam;
  const Eigen::Vector3d q = transform(p, raw_point);
  if (q.z() < 1e-3) return false;
  const double u = cam.fx * q.x() / q.z() + cam.cx;
  const double v = cam.fy * q.y() / q.z() + cam.cy;
  if (!(u >= 2.0 && v >= 2.0 && u < cam.width - 3.0 && v < cam.height - 3.0)) return false;
  if (!support_is_smooth(d.level.gt, u, v)) return false;
  Eigen::Vector3d n;
  if (!gt_normal(d.level.gt, cam, static_cast<int>(std::lround(u)),
                 static_cast<int>(std::lround(v)), &n)) {
    return false;
  }
  double z;
  d.interp->Evaluate(v, u, &z);
  *residual = n.dot(q) * (1.0 - z / q.z());
  if (normal) *normal = n;
  if (gt_point) *gt_point = q * (z / q.z());
  return true;
}

// The normal-space bin of a unit normal: its (nx, ny) on a bins x bins grid.
int normal_bin(const Eigen::Vector3d& n, int bins) {
  const int bx = std::clamp(static_cast<int>((n.x() + 1.0) * 0.5 * bins), 0, bins - 1);
  const int by = std::clamp(static_cast<int>((n.y() + 1.0) * 0.5 * bins), 0, bins - 1);
  return by * bins + bx;
}

// Which normal bins the GT has within `reach_px` of each pixel, on a grid of kCell-pixel cells
// (a bitset of bins per cell, grown by the reach in x and then in y).
class NearbyGtNormals {
 public:
  static constexpr int kCell = 4;

  NearbyGtNormals(const Level& l, int bins, double reach_px)
      : bins_(bins),
        words_((bins * bins + 63) / 64),
        cols_((l.gt.cols + kCell - 1) / kCell),
        rows_((l.gt.rows + kCell - 1) / kCell),
        bits_(static_cast<std::size_t>(cols_) * rows_ * words_, 0) {
    for (int y = 0; y < l.gt.rows; ++y) {
      for (int x = 0; x < l.gt.cols; ++x) {
        Eigen::Vector3d n;
        if (!gt_normal(l.gt, l.cam, x, y, &n)) continue;
        const int k = bin_index(n);
        cell(bits_, x / kCell, y / kCell)[k / 64] |= std::uint64_t{1} << (k % 64);
      }
    }
    const int reach = static_cast<int>(std::ceil(std::max(reach_px, 0.0) / kCell));
    if (reach == 0) return;
    std::vector<std::uint64_t> grown(bits_.size(), 0);
    for (int pass = 0; pass < 2; ++pass) {
      for (int cy = 0; cy < rows_; ++cy) {
        for (int cx = 0; cx < cols_; ++cx) {
          std::uint64_t* out = cell(grown, cx, cy);
          const int lo = (pass == 0 ? cx : cy) - reach, hi = (pass == 0 ? cx : cy) + reach;
          for (int j = std::max(lo, 0); j <= std::min(hi, (pass == 0 ? cols_ : rows_) - 1); ++j) {
            const std::uint64_t* in = pass == 0 ? cell(bits_, j, cy) : cell(bits_, cx, j);
            for (int w = 0; w < words_; ++w) out[w] |= in[w];
          }
        }
      }
      bits_.swap(grown);
      std::fill(grown.begin(), grown.end(), 0);
    }
  }

  int bin_index(const Eigen::Vector3d& n) const { return normal_bin(n, bins_); }

  // Whether a GT normal in the bin of `n` or a neighbouring one lies within the reach of (x, y).
  bool near(int x, int y, const Eigen::Vector3d& n) const {
    const int k0 = bin_index(n), bx = k0 % bins_, by = k0 / bins_;
    const std::uint64_t* bits =
        bits_.data() + (static_cast<std::size_t>(y / kCell) * cols_ + x / kCell) * words_;
    for (int j = std::max(by - 1, 0); j <= std::min(by + 1, bins_ - 1); ++j) {
      for (int i = std::max(bx - 1, 0); i <= std::min(bx + 1, bins_ - 1); ++i) {
        const int k = j * bins_ + i;
        if (bits[k / 64] >> (k % 64) & 1) return true;
      }
    }
    return false;
  }

 private:
  std::uint64_t* cell(std::vector<std::uint64_t>& v, int cx, int cy) const {
    return v.data() + (static_cast<std::size_t>(cy) * cols_ + cx) * words_;
  }

  int bins_, words_, cols_, rows_;
  std::vector<std::uint64_t> bits_;
};

// Normal-space sampling: valid pixels whose raw normal has a GT counterpart are binned by that
// normal's (nx, ny); bins are visited in turn, each giving its next pixel (in a fixed
// pseudo-random order), until `count` points. The counterpart is the GT normal at the same pixel
// (within 0.9 in cosine), or where the pixel lands under the pose `at`, or, with reach_px > 0, a
// GT normal of a neighbouring bin anywhere within reach_px (the second fit's samples, see
// align_depth_to_depth).
void sample_points(const Level& l, int count, int bins, double reach_px, const Pose* at,
                   std::vector<Eigen::Vector3d>* points, std::vector<Eigen::Vector3d>* normals) {
  bins = std::max(bins, 1);
  std::unique_ptr<NearbyGtNormals> nearby;
  if (reach_px > 0.0) nearby = std::make_unique<NearbyGtNormals>(l, bins, reach_px);
  const Eigen::Matrix3d at_rotation = at ? rotation(at->angle_axis) : Eigen::Matrix3d::Identity();
  struct Candidate {
    std::uint64_t order;
    cv::Point px;
    Eigen::Vector3d raw_normal;
  };
  std::vector<std::vector<Candidate>> by_bin(static_cast<std::size_t>(bins * bins));
  for (int y = 0; y < l.raw.rows; ++y) {
    const float* r = l.raw.ptr<float>(y);
    const float* g = l.gt.ptr<float>(y);
    const unsigned char* u = l.usable.ptr<unsigned char>(y);
    for (int x = 0; x < l.raw.cols; ++x) {
      if (!(r[x] > 0.0f && g[x] > 0.0f && u[x])) continue;
      Eigen::Vector3d n, raw_n;
      if (!gt_normal(l.raw, l.cam, x, y, &raw_n)) continue;
      if (nearby) {
        if (!nearby->near(x, y, raw_n)) continue;
        n = raw_n;
      } else if (at) {
        // The same test where the pixel lands under the pose `at`.
        cv::Point g_px;
        if (!lands_at(l.cam, *at, x, y, r[x], &g_px)) continue;
        if (!(l.gt.at<float>(g_px) > 0.0f && l.usable.at<unsigned char>(g_px))) continue;
        if (!gt_normal(l.gt, l.cam, g_px.x, g_px.y, &n) || n.dot(at_rotation * raw_n) < 0.9) {
          continue;
        }
      } else {
        // Raw and GT must see the same kind of surface here: on real sensors the rare normal
        // directions are otherwise mostly noise and flying pixels, which normal-space sampling
        // would over-sample.
        if (!gt_normal(l.gt, l.cam, x, y, &n) || n.dot(raw_n) < 0.9) continue;
      }
      std::uint64_t h = (static_cast<std::uint64_t>(y) << 32) ^ static_cast<std::uint64_t>(x);
      h = (h ^ (h >> 33)) * 0xff51afd7ed558ccdULL;
      h = (h ^ (h >> 33)) * 0xc4ceb9fe1a85ec53ULL;
      by_bin[static_cast<std::size_t>(normal_bin(n, bins))].push_back(
          {h ^ (h >> 33), {x, y}, raw_n});
    }
  }
  for (auto& bin : by_bin) {
    std::sort(bin.begin(), bin.end(),
              [](const auto& a, const auto& b) { return a.order < b.order; });
  }
  points->clear();
  normals->clear();
  for (std::size_t k = 0; static_cast<int>(points->size()) < count; ++k) {
    bool any = false;
    for (const auto& bin : by_bin) {
      if (k >= bin.size()) continue;
      any = true;
      const cv::Point px = bin[k].px;
      const double d = l.raw.at<float>(px);
      points->emplace_back((px.x - l.cam.cx) / l.cam.fx * d, (px.y - l.cam.cy) / l.cam.fy * d, d);
      normals->push_back(bin[k].raw_normal);
      if (static_cast<int>(points->size()) == count) break;
    }
    if (!any) break;
  }
}

// A distance in metres as pixels at the level's median raw depth.
double pixels_at_median_depth(const Level& l, double metres) {
  std::vector<float> z;
  for (int y = 0; y < l.raw.rows; y += 4) {
    const float* r = l.raw.ptr<float>(y);
    const unsigned char* u = l.usable.ptr<unsigned char>(y);
    for (int x = 0; x < l.raw.cols; x += 4) {
      if (r[x] > 0.0f && u[x]) z.push_back(r[x]);
    }
  }
  if (z.empty()) return 0.0;
  const auto mid = z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2);
  std::nth_element(z.begin(), mid, z.end());
  return l.cam.fx * metres / *mid;
}

double huber(double r, double delta) {
  const double a = std::abs(r);
  return a <= delta ? a * a : 2.0 * delta * a - delta * delta;
}

// Residual of every evaluation point at a pose; NaN where it has no usable correspondence or
// lies beyond the gate.
std::vector<double> residuals_at(const LevelData& d, const Pose& p, double gate) {
  std::vector<double> out(d.points.size(), std::nan(""));
  for (std::size_t i = 0; i < d.points.size(); ++i) {
    double r;
    if (evaluate_point(d, p, d.points[i], nullptr, &r) && std::abs(r) <= gate) out[i] = r;
  }
  return out;
}

// The robust cost of two poses compared over the points matched at both (a point entering or
// leaving the matched set would otherwise move the figure more than the fit does).
struct Comparison {
  double before = 0.0;  // mean rho at the first pose
  double after = 0.0;   // mean rho at the second pose
  int common = 0;
  int matched_before = 0;
  int matched_after = 0;
  int inliers_after = 0;
  double change_se = 0.0;  // standard error of the mean per-point change of rho
};

Comparison compare(const std::vector<double>& a, const std::vector<double>& b, double huber_m,
                   double inlier_m) {
  Comparison c;
  double sum_a = 0.0, sum_b = 0.0, sum_change2 = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    c.matched_before += std::isfinite(a[i]);
    c.matched_after += std::isfinite(b[i]);
    c.inliers_after += std::isfinite(b[i]) && std::abs(b[i]) < inlier_m;
    if (!std::isfinite(a[i]) || !std::isfinite(b[i])) continue;
    ++c.common;
    const double rho_a = huber(a[i], huber_m), rho_b = huber(b[i], huber_m);
    sum_a += rho_a;
    sum_b += rho_b;
    sum_change2 += (rho_b - rho_a) * (rho_b - rho_a);
  }
  if (c.common > 0) {
    c.before = sum_a / c.common;
    c.after = sum_b / c.common;
    const double mean = c.after - c.before;
    const double variance = std::max(sum_change2 / c.common - mean * mean, 0.0);
    c.change_se = std::sqrt(variance / c.common);
  }
  return c;
}

// Whether the second pose of `c` really raises the robust cost, beyond the cost's own scatter
// (equal_cost_*), or keeps fewer than half the correspondences the first had.
bool raises_cost(const Comparison& c, const DepthAlignmentOptions& o) {
  const double tolerance =
      std::max(o.equal_cost_relative * c.before + o.equal_cost_absolute_m * o.equal_cost_absolute_m,
               o.equal_cost_standard_errors * c.change_se);
  return c.after > c.before + tolerance || c.matched_after < 0.5 * c.matched_before;
}

// J^T J / N of the robustified residuals in the internal coordinates, at z = 0.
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

// Which directions the geometry observes. Rigid directions come from the eigenvectors of the
// 6x6 rigid block; the scale is solved only where it is separable from them (its Schur
// complement given the observed rigid directions is not negligible), otherwise it stays fixed
// and an offset along a normal is reported as translation.
struct Observability {
  Matrix7 basis = Matrix7::Identity();  // observed columns first
  int observed = 0;
  bool scale_free = false;
  bool scale_inseparable = false;    // estimate_scale, but not separable here
  Eigen::MatrixXd unobserved_rigid;  // 6 x m, internal units
  double conditioning = 0.0;
};

// offset_as_scale: where the scale is not separable, solve it instead of the rigid direction it
// is confounded with (the offset along the normal), which is held then.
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

constexpr const char* kScaleNotSeparable =
    "scale (not separable from an offset along the surface normal: the two are judged together, "
    "as the depth change along the view ray)";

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

// The unobserved rigid directions in words, from the rotation and translation parts of the
// unobserved subspace (camera coordinates).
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

void check_inputs(const cv::Mat& raw, const cv::Mat& gt, const cv::Mat& mask) {
  if (raw.empty() || gt.empty()) throw CalibError("depth alignment: raw or GT depth is empty");
  if (raw.type() != CV_32FC1 || gt.type() != CV_32FC1) {
    throw CalibError("depth alignment: depth images must be CV_32FC1 metres");
  }
  if (raw.size() != gt.size()) {
    throw CalibError("depth alignment: raw depth " + std::to_string(raw.cols) + "x" +
                     std::to_string(raw.rows) + " and GT depth " + std::to_string(gt.cols) + "x" +
                     std::to_string(gt.rows) + " differ in size");
  }
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != raw.size())) {
    throw CalibError("depth alignment: mask must be CV_8UC1 at the depth's size");
  }
}

std::string mm(double metres) {
  std::ostringstream s;
  s.precision(2);
  s << std::fixed << metres * 1000.0 << " mm";
  return s.str();
}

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

// closest_points: correspondences from d.surface (the second fit) instead of by projection.
Round solve_round(const LevelData& d, Pose& pose, const Gauge& gauge, double gate,
                  const DepthAlignmentOptions& o, bool offset_as_scale, bool closest_points) {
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
  if (round.matches < std::max(o.min_points, 8)) return round;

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
  if (round.observability.observed == 0) return round;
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

namespace {

// What both fits of a frame share (steps 1 and 2): the units check, the pyramid with its
// plane-fitted depths and sampled points, the gauge and the residuals at the start. `ready` is
// false where the frame ends before any fit (units not ok, too few points); `result` says why.
struct PreparedFrame {
  DepthAlignment result;
  std::vector<LevelData> levels;
  Gauge gauge;
  std::vector<double> at_start;  // finest level, identity pose
  bool ready = false;
};

// The GT's planes as a guide for the raw depth's where each raw pixel lands under `pose` (at
// the same pixel, after a motion, the GT says whether a different surface is planar).
LocalPlanes guide_where_raw_lands(const LocalPlanes& gt, const cv::Mat& raw, const Camera& cam,
                                  const Pose& pose) {
  LocalPlanes guide{cv::Mat::zeros(raw.size(), CV_32FC1), cv::Mat::zeros(raw.size(), CV_32FC1)};
  for (int y = 0; y < raw.rows; ++y) {
    const float* r = raw.ptr<float>(y);
    for (int x = 0; x < raw.cols; ++x) {
      cv::Point g_px;
      if (!(r[x] > 0.0f) || !lands_at(cam, pose, x, y, r[x], &g_px)) continue;
      guide.value.at<float>(y, x) = gt.value.at<float>(g_px);
      guide.rms.at<float>(y, x) = gt.rms.at<float>(g_px);
    }
  }
  return guide;
}

// The GT surface outside the mask, every `stride`-th pixel with a normal, indexed for
// closest-point correspondences; a normal difference of 90 deg weighs as 14 cm.
std::unique_ptr<SurfaceIndex> gt_surface(const Level& l, int stride) {
  std::vector<Eigen::Vector3d> points, normals;
  for (int y = 0; y < l.gt.rows; y += stride) {
    const float* g = l.gt.ptr<float>(y);
    const unsigned char* u = l.usable.ptr<unsigned char>(y);
    for (int x = 0; x < l.gt.cols; x += stride) {
      Eigen::Vector3d n;
      if (!(g[x] > 0.0f && u[x]) || !gt_normal(l.gt, l.cam, x, y, &n)) continue;
      const double d = g[x];
      points.emplace_back((x - l.cam.cx) / l.cam.fx * d, (y - l.cam.cy) / l.cam.fy * d, d);
      normals.push_back(n);
    }
  }
  return std::make_unique<SurfaceIndex>(points, normals, 0.1);
}

// reach_m > 0: the points are sampled with that reach (see sample_points), and the GT surface
// is indexed for closest-point correspondences.
PreparedFrame prepare_frame(const cv::Mat& raw_in, const cv::Mat& gt_in, const cv::Mat& mask,
                            const io::Intrinsics& intrinsics, const DepthAlignmentOptions& options,
                            double reach_m = 0.0, const Pose* sample_pose = nullptr) {
  check_inputs(raw_in, gt_in, mask);
  const Camera cam = camera_for(intrinsics, raw_in.size());
  PreparedFrame frame;
  DepthAlignment& result = frame.result;

  // (1) Units, before any geometry.
  DepthUnitsOptions units_options = options.units;
  units_options.mask_dilation_px = options.mask_dilation_px;
  units_options.min_pixels = std::max(options.min_points, 8);
  result.units = check_depth_units(raw_in, gt_in, mask, units_options);
  result.valid_pixels = result.units.pixels;
  result.initial_scale = result.units.ratio;
  if (result.units.status != CheckStatus::ok) {
    result.reason = result.units.reason;
    return frame;
  }
  // The fit works in metres: a GT whose median depth is beyond any depth camera's range in
  // metres is taken to be in millimetres.
  result.gt_unit_m = result.units.gt_median > 20.0 ? 0.001 : 1.0;

  // (2) Pyramid of the units-corrected depths.
  std::vector<LevelData>& levels = frame.levels;
  levels.resize(1);
  levels[0].level.raw = clean_depth(raw_in, result.units.factor * result.gt_unit_m);
  levels[0].level.gt = clean_depth(gt_in, result.gt_unit_m);
  if (options.plane_radius_px > 0) {
    // The GT without its quantisation, the raw depth without most of its noise, both where the
    // GT says the surface is locally planar (calib/local_planes.h).
    const LocalPlanes gt_planes = fit_local_planes(levels[0].level.gt, options.plane_radius_px);
    const LocalPlanes raw_planes = fit_local_planes(levels[0].level.raw, options.plane_radius_px);
    levels[0].level.raw = replace_by_planes_where_planar(
        levels[0].level.raw, raw_planes,
        sample_pose ? guide_where_raw_lands(gt_planes, levels[0].level.raw, cam, *sample_pose)
                    : gt_planes,
        options.planar_rms_m);
    levels[0].level.gt = replace_by_planes_where_planar(levels[0].level.gt, gt_planes, gt_planes,
                                                        options.planar_rms_m);
  }
  levels[0].level.usable = usable_depth_region(mask, raw_in.size(), options.mask_dilation_px);
  levels[0].level.cam = cam;
  while (static_cast<int>(levels.size()) < std::max(options.pyramid_levels, 1) &&
         levels.back().level.cam.width / 2 >= options.min_level_width) {
    LevelData next;
    next.level = half_level(levels.back().level);
    levels.push_back(std::move(next));
  }
  for (auto& d : levels) {
    d.grid = std::make_unique<DepthGrid>(d.level.gt.ptr<float>(0), 0, d.level.gt.rows, 0,
                                         d.level.gt.cols);
    d.interp = std::make_unique<DepthInterpolator>(*d.grid);
    const double reach_px = reach_m > 0.0 ? pixels_at_median_depth(d.level, reach_m) : 0.0;
    sample_points(d.level, std::max(options.max_points, 1), options.normal_bins, reach_px,
                  sample_pose, &d.points, &d.normals);
    if (reach_m > 0.0) d.surface = gt_surface(d.level, &d == &levels.front() ? 2 : 1);
  }
  const LevelData& finest = levels[0];
  if (static_cast<int>(finest.points.size()) < std::max(options.min_points, 8)) {
    result.reason = "only " + std::to_string(finest.points.size()) +
                    " pixels with a GT normal have depth in both raw and GT outside the mask";
    return frame;
  }

  Gauge& gauge = frame.gauge;
  for (const auto& p : finest.points) gauge.c += p;
  gauge.c /= static_cast<double>(finest.points.size());
  double spread = 0.0;
  for (const auto& p : finest.points) spread += (p - gauge.c).squaredNorm();
  gauge.rot_unit = std::max(std::sqrt(spread / finest.points.size()), 1e-3);
  gauge.scale_unit = std::max(gauge.c.norm(), 1e-3);
  frame.at_start = residuals_at(finest, Pose{}, options.gate_m);
  frame.ready = true;
  return frame;
}

// Where only part of the motion was solved: which part, in words ("" where all was).
std::string partial_solve_reason(const DepthAlignment& a, int parameters) {
  if (a.unobserved.empty()) return "";
  std::string list;
  for (const auto& u : a.unobserved) list += (list.empty() ? "" : "; ") + u;
  return "solved the observed part only (" + std::to_string(a.observed_parameters) + " of " +
         std::to_string(parameters) + " parameters); unobserved: " + list;
}

// Steps 3 to 5 on a prepared frame, with the scale held and the offset along the normal solved
// where the two are not separable, or (offset_as_scale) the other way round.
DepthAlignment fit_prepared(const PreparedFrame& frame, const DepthAlignmentOptions& options,
                            bool offset_as_scale, const Pose& start = Pose{},
                            Pose* solved = nullptr, bool closest_points = false) {
  DepthAlignment result = frame.result;
  const std::vector<LevelData>& levels = frame.levels;
  const LevelData& finest = levels[0];
  const Gauge& gauge = frame.gauge;
  const std::vector<double>& at_start = frame.at_start;
  const int min_points = std::max(options.min_points, 8);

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
    const int budget = fine ? std::max(options.fine_iterations, options.outer_iterations)
                            : options.outer_iterations;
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
  result.rotation_deg = pose.angle_axis.norm() * 180.0 / kPi;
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
                    std::to_string(last_change[0] * 180.0 / kPi) + " deg, " +
                    std::to_string(last_change[1] * 1000.0) + " mm, scale " +
                    std::to_string(last_change[2]) + ")";
    return result;
  }
  result.status = CheckStatus::ok;
  result.reason = partial_solve_reason(result, options.estimate_scale ? 7 : 6);
  return result;
}

// The fit of a prepared frame, with its scale/offset variants (see the header's step 3); the
// reported pose in `solved`.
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

// Observed parameters less a solved scale (where the scale stood in for the offset along the
// normal, it counts for that offset).
int rigid_parameters_observed(const DepthAlignment& a, bool scale_estimated) {
  return a.observed_parameters - (scale_estimated && a.scale_separable ? 1 : 0);
}

}  // namespace

DepthAlignment align_depth_to_depth(const cv::Mat& raw_in, const cv::Mat& gt_in,
                                    const cv::Mat& mask, const io::Intrinsics& intrinsics,
                                    const DepthAlignmentOptions& options) {
  const PreparedFrame frame = prepare_frame(raw_in, gt_in, mask, intrinsics, options);
  if (!frame.ready) return frame.result;
  Pose pose;
  DepthAlignment first = fit_frame(frame, options, &pose);
  const int rigid = rigid_parameters_observed(first, options.estimate_scale);
  if (first.status != CheckStatus::ok || rigid >= 6 || !(options.second_fit_reach_m > 0.0)) {
    return first;
  }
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
  // Taken only where it also fits the first sample as well as the first fit does (within the
  // cost's scatter, as in the monotone acceptance): the wider sample admits more mismatched
  // points, and a fit they pulled elsewhere shows on the points the first fit trusted.
  const LevelData& finest = frame.levels[0];
  const Comparison k =
      compare(residuals_at(finest, pose, options.gate_m),
              residuals_at(finest, second_pose, options.gate_m), options.huber_m, options.inlier_m);
  if (raises_cost(k, options)) {
    first.second_fit = "not taken: raises the robust RMS over the first fit's points from " +
                       mm(std::sqrt(k.before)) + " to " + mm(std::sqrt(k.after)) + " (" +
                       std::to_string(k.matched_before) + " -> " +
                       std::to_string(k.matched_after) + " matched)";
    return first;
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

cv::Mat apply_depth_alignment(const cv::Mat& raw, const io::Intrinsics& intrinsics,
                              const DepthAlignment& alignment) {
  if (raw.type() != CV_32FC1) throw CalibError("apply_depth_alignment: raw must be CV_32FC1");
  const Camera cam = camera_for(intrinsics, raw.size());
  Pose p;
  for (int i = 0; i < 3; ++i) {
    p.angle_axis[i] = alignment.angle_axis[i];
    p.t[i] = alignment.translation_m[i] / alignment.gt_unit_m;  // into the GT's units
  }
  p.scale = alignment.scale;
  const Eigen::Matrix3d r = rotation(p.angle_axis);
  cv::Mat out = cv::Mat::zeros(raw.size(), CV_32FC1);
  for (int y = 0; y < raw.rows; ++y) {
    const float* row = raw.ptr<float>(y);
    for (int x = 0; x < raw.cols; ++x) {
      if (!has_depth(row[x])) continue;
      const double d = row[x];
      const Eigen::Vector3d q =
          r * (p.scale * Eigen::Vector3d((x - cam.cx) / cam.fx * d, (y - cam.cy) / cam.fy * d, d)) +
          p.t;
      if (q.z() <= 0.0) continue;
      const long u = std::lround(cam.fx * q.x() / q.z() + cam.cx);
      const long v = std::lround(cam.fy * q.y() / q.z() + cam.cy);
      if (u < 0 || v < 0 || u >= raw.cols || v >= raw.rows) continue;
      float& cell = out.at<float>(static_cast<int>(v), static_cast<int>(u));
      if (cell == 0.0f || q.z() < cell) cell = static_cast<float>(q.z());
    }
  }
  return out;
}

}  // namespace hdc::calib
