// Depth-edge precision / recall / F1 on object boundaries, in the manner of Depth Pro's boundary
// metrics (Bochkovskii et al., 2024): occluding edges are found from depth ratios between
// neighbouring pixels, in the prediction and in the GT, and compared pair by pair.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

namespace hdc::metrics {

// Ratio thresholds t: an edge "i occludes j" exists between 4-neighbours i, j when
// depth(j) / depth(i) > t (j is farther by more than the ratio).
inline const std::vector<double> kBoundaryRatios = {1.05, 1.10, 1.15, 1.20, 1.25};

struct BoundaryScores {
  std::uint64_t pairs = 0;  // ordered neighbour pairs considered
  // Means over the thresholds at which the GT has at least one edge (thresholds with none are
  // left out): precision_t = TP / predicted edges (0 when there are none), recall_t = TP / GT
  // edges, f1_t = 2 P R / (P + R) (0 when both are 0). Percentages 0..100.
  double precision = 0.0;
  double recall = 0.0;
  double f1 = 0.0;
  std::uint64_t gt_edges = 0;         // at the first threshold counted
  std::uint64_t predicted_edges = 0;  // likewise
  int thresholds_used = 0;
};

// Pairs considered: every ordered pair (i, j) of horizontal or vertical neighbours (both
// directions) where both have valid GT (`valid` != 0) and at least one is an object pixel
// (`mask` != 0): the object's boundary with its surroundings and its inner depth edges. A
// predicted depth that is non-finite or <= 0 makes no predicted edge on that pair. Inputs:
// prediction and gt CV_32FC1 metres, mask and valid CV_8UC1, one size. nullopt when the GT has
// no edge on the considered pairs at any threshold (the scores are undefined, never zero).
std::optional<BoundaryScores> boundary_scores(const cv::Mat& prediction, const cv::Mat& gt,
                                              const cv::Mat& mask, const cv::Mat& valid,
                                              const std::vector<double>& ratios = kBoundaryRatios);

}  // namespace hdc::metrics
