#include "metrics/boundary_metrics.h"

#include <cmath>

#include "metrics/error.h"

namespace hdc::metrics {

std::optional<BoundaryScores> boundary_scores(const cv::Mat& prediction, const cv::Mat& gt,
                                              const cv::Mat& mask, const cv::Mat& valid,
                                              const std::vector<double>& ratios) {
  if (prediction.type() != CV_32FC1 || gt.type() != CV_32FC1 || mask.type() != CV_8UC1 ||
      valid.type() != CV_8UC1 || prediction.size() != gt.size() || gt.size() != mask.size() ||
      mask.size() != valid.size())
    throw MetricsError("boundary_scores: needs CV_32FC1 depths and CV_8UC1 masks of one size");
  const std::size_t nt = ratios.size();
  std::vector<std::uint64_t> tp(nt, 0), pred_edges(nt, 0), gt_edges(nt, 0);
  BoundaryScores s;
  const auto visit = [&](int ui, int vi, int uj, int vj) {
    if (valid.at<std::uint8_t>(vi, ui) == 0 || valid.at<std::uint8_t>(vj, uj) == 0) return;
    if (mask.at<std::uint8_t>(vi, ui) == 0 && mask.at<std::uint8_t>(vj, uj) == 0) return;
    ++s.pairs;
    const double gi = gt.at<float>(vi, ui), gj = gt.at<float>(vj, uj);
    const double di = prediction.at<float>(vi, ui), dj = prediction.at<float>(vj, uj);
    const bool pred_ok = std::isfinite(di) && std::isfinite(dj) && di > 0 && dj > 0;
    for (std::size_t k = 0; k < nt; ++k) {
      const bool g = gj / gi > ratios[k];
      const bool p = pred_ok && dj / di > ratios[k];
      gt_edges[k] += g;
      pred_edges[k] += p;
      tp[k] += g && p;
    }
  };
  for (int v = 0; v < gt.rows; ++v) {
    for (int u = 0; u < gt.cols; ++u) {
      if (u + 1 < gt.cols) {
        visit(u, v, u + 1, v);
        visit(u + 1, v, u, v);
      }
      if (v + 1 < gt.rows) {
        visit(u, v, u, v + 1);
        visit(u, v + 1, u, v);
      }
    }
  }
  double sp = 0, sr = 0, sf = 0;
  for (std::size_t k = 0; k < nt; ++k) {
    if (gt_edges[k] == 0) continue;
    if (s.thresholds_used == 0) {
      s.gt_edges = gt_edges[k];
      s.predicted_edges = pred_edges[k];
    }
    ++s.thresholds_used;
    const double precision =
        pred_edges[k] == 0 ? 0.0 : static_cast<double>(tp[k]) / static_cast<double>(pred_edges[k]);
    const double recall = static_cast<double>(tp[k]) / static_cast<double>(gt_edges[k]);
    sp += precision;
    sr += recall;
    sf += precision + recall > 0 ? 2 * precision * recall / (precision + recall) : 0.0;
  }
  if (s.thresholds_used == 0) return std::nullopt;
  s.precision = 100.0 * sp / s.thresholds_used;
  s.recall = 100.0 * sr / s.thresholds_used;
  s.f1 = 100.0 * sf / s.thresholds_used;
  return s;
}

}  // namespace hdc::metrics
