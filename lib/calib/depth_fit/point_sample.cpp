#include "depth_fit/point_sample.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace hdc::calib::depth_fit {

int normal_bin(const Eigen::Vector3d& n, int bins) {
  const int bx = std::clamp(static_cast<int>((n.x() + 1.0) * 0.5 * bins), 0, bins - 1);
  const int by = std::clamp(static_cast<int>((n.y() + 1.0) * 0.5 * bins), 0, bins - 1);
  return by * bins + bx;
}

namespace {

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

}  // namespace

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

}  // namespace hdc::calib::depth_fit
