// Surface normals from a depth map and their angular error against GT normals, scored as the
// ClearGrasp evaluation does (mean and median angle, % of pixels within 11.25, 22.5, 30 degrees).
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>

#include "io/intrinsics.h"

namespace hdc::metrics {

// Normals of `depth` (CV_32FC1 metres) -> CV_32FC3 unit vectors in OpenCV camera axes.
// Operator: with P(u, v) the back-projected point (object_geometry.h), the normal at (u, v) is
// (P(u+1, v) - P(u-1, v)) x (P(u, v+1) - P(u, v-1)) (central differences, cross product),
// normalised and flipped where needed to face the camera (n . P < 0). (0, 0, 0) where it is
// undefined: on the image border, where the pixel or one of its four neighbours has no depth
// (<= 0 or non-finite), or where the cross product vanishes.
cv::Mat normals_from_depth(const cv::Mat& depth, const io::Intrinsics& intrinsics);

// Flips every normal whose dot product with the viewing ray ((u - cx) / fx, (v - cy) / fy, 1) is
// positive, so that all face the camera (TransCG's GT normals are not consistently oriented).
// Zero vectors stay zero.
void orient_towards_camera(cv::Mat& normals, const io::Intrinsics& intrinsics);

struct NormalScores {
  std::uint64_t pixels = 0;     // pixels scored: set AND both normals defined
  std::uint64_t undefined = 0;  // set pixels with a GT normal but no predicted one (not scored)
  double mean_deg = 0.0;
  double median_deg = 0.0;    // of an even count: the mean of the two middle angles
  double within_11_25 = 0.0;  // percentages (0..100) of pixels with angle < threshold
  double within_22_5 = 0.0;
  double within_30 = 0.0;
};

// Angle = acos(clamp(a . b, -1, 1)) in degrees between the normals of `predicted` and `gt`
// (CV_32FC3, unit or zero) on the pixels of `set` (CV_8UC1) where both are nonzero. nullopt when
// no pixel qualifies.
std::optional<NormalScores> score_normals(const cv::Mat& predicted, const cv::Mat& gt,
                                          const cv::Mat& set);

}  // namespace hdc::metrics
