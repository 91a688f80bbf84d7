// The metrics beyond the paper tables, per frame and per dataset: 3D bias and
// Chamfer distance (object_geometry.h), surface-normal errors (surface_normals.h), depth-edge
// boundary F1 (boundary_metrics.h), the fine delta-threshold curve, and the scale/shift-aligned
// headline metrics (scale_shift_alignment.h). Each is either a value or absent with its reason,
// never a zero standing in for "not computable".
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "io/frame.h"
#include "metrics/boundary_metrics.h"
#include "metrics/compensated_sum.h"
#include "metrics/frame_metrics.h"
#include "metrics/object_geometry.h"
#include "metrics/protocol.h"
#include "metrics/scale_shift_alignment.h"
#include "metrics/scoring_reference.h"
#include "metrics/surface_normals.h"

namespace hdc::metrics {

struct ExtraOptions {
  bool enabled = false;  // 3D, normals, boundary and the delta curve
  bool aligned = false;  // also the scale/shift-aligned metrics
  GeometryOptions geometry;

  // "" when valid, else the field and its constraint: `aligned` without `enabled` would be
  // dropped unseen (the aligned metrics are among the extra ones).
  std::string invalid_reason() const;
};

// Thresholds of the delta curve: 1.00, 1.01, ..., 1.25.
inline constexpr std::size_t kDeltaCurvePoints = 26;
double delta_curve_threshold(std::size_t k);

// A frame's GT normals prepared for scoring: at the scoring size (the protocol's nearest rule),
// oriented towards the camera; or empty with the reason.
struct ScoringNormals {
  cv::Mat normals;  // CV_32FC3 or empty
  std::string absent;
};
// Reads the frame's GT normals (io::read_gt_normals; an io::IoError for a malformed file passes
// through) and prepares them. No usable intrinsics or no normals file in the dataset: absent.
ScoringNormals prepare_scoring_normals(const io::Frame& frame, const Protocol& protocol);

struct ExtraFrameScore {
  std::optional<ObjectGeometry> geometry;
  std::string geometry_absent;
  std::optional<NormalScores> normals;
  std::string normals_absent;
  std::optional<BoundaryScores> boundary;
  std::string boundary_absent;
  // Object-set pixels within each curve threshold (an invalid prediction is within none).
  std::uint64_t curve_pixels = 0;
  std::array<std::uint64_t, kDeltaCurvePoints> curve_within{};
  bool aligned_requested = false;
  std::optional<ScaleShift> fit;
  std::optional<PixelSums> aligned_object;  // object-set sums of s * d + t
  std::string aligned_absent;
};

// All extras of one method on one frame. `prediction` is at the scoring size.
ExtraFrameScore score_extras(const io::Frame& frame, const cv::Mat& prediction,
                             const ScoringReference& reference, const ScoringNormals& normals,
                             const Protocol& protocol, const ExtraOptions& options);

nlohmann::json to_json(const ExtraFrameScore& score);
ExtraFrameScore extra_frame_score_from_json(const nlohmann::json& json, const std::string& where);

// Dataset values: the mean over frames of each per-frame value (like the headline metrics),
// with the number of frames in each mean and, per metric group, how many frames had it absent
// and why.
class ExtraAccumulator {
 public:
  void add(const ExtraFrameScore& score);
  nlohmann::json summary() const;  // keys: geometry, normals, boundary, delta_curve[, aligned]

 private:
  struct Mean {
    std::uint64_t frames = 0;
    std::vector<CompensatedSum> sums;
    std::map<std::string, std::uint64_t> absent;
  };
  void add_values(Mean& mean, const std::vector<double>& values);
  Mean geometry_, normals_, boundary_, curve_, aligned_;
  bool aligned_requested_ = false;
};

// The per-frame CSV cells of the extras, in extra_csv_header() order; "" where absent.
std::vector<std::string> extra_csv_header(bool aligned);
std::vector<std::string> extra_csv_cells(const ExtraFrameScore& score, bool aligned);
// The same columns from ExtraAccumulator::summary() (the dataset means), for summary.csv.
std::vector<std::string> extra_summary_csv_cells(const nlohmann::json& summary, bool aligned);

}  // namespace hdc::metrics
