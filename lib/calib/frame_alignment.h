// All alignment checks on one frame, and the verdict against thresholds.
#pragma once

#include <string>
#include <vector>

#include "calib/check_status.h"
#include "calib/depth_alignment.h"
#include "calib/edge_alignment.h"
#include "calib/edge_maps.h"
#include "calib/intrinsics_check.h"
#include "io/frame.h"

namespace hdc::calib {

// A frame is flagged when the depth units check finds a units error (whatever the fit says) or
// any solved figure exceeds its threshold (the depth scale after the units correction); where
// the scale is not separable from an offset along the normal, their joint effect (the median
// depth change, DepthAlignment::depth_change_mm) is held to trans_mm.
struct AlignmentThresholds {
  double rot_deg = 0.5;
  double trans_mm = 5.0;
  double scale = 0.01;  // |scale - 1|
  double px = 2.0;      // |dx| or |dy| of either colour check
};

struct AlignmentOptions {
  DepthAlignmentOptions depth;
  EdgeMapOptions edge_maps;
  EdgeAlignmentOptions edges;
  IntrinsicsCheckOptions intrinsics;
  AlignmentThresholds thresholds;

  // "" when the checks can run with these options, else the first field and the constraint it
  // violates (as Ceres' Options::IsValid), e.g. "depth.min_points: 3 is below 8, the fewest
  // the fit solves with". Nothing is clamped: check_frame refuses invalid options.
  std::string invalid_reason() const;
};

struct FrameAlignment {
  std::string frame_id;
  std::string camera;
  // ok | flagged | insufficient (no depth figures, or no colour figure at all) | not_converged
  CheckStatus status = CheckStatus::insufficient;
  // Every finding (a units error, each threshold exceeded), each check that could not run, and
  // the components a partial depth solve left unobserved.
  std::vector<std::string> reasons;
  DepthAlignment depth;
  EdgeAlignment rgb_to_depth;                 // RGB edges vs raw-depth discontinuities
  EdgeAlignment rgb_to_mask;                  // RGB edges vs object-mask boundary
  std::vector<IntrinsicsFinding> intrinsics;  // per-frame plausibility findings (flag the frame)
};

// Runs every check on the frame. Never throws for poor data (that is `insufficient`); throws
// CalibError only for frames whose images disagree in size or type.
FrameAlignment check_frame(const io::Frame& frame, const AlignmentOptions& options = {});

// The verdict from the individual results (exposed so thresholds can be re-applied).
void apply_thresholds(FrameAlignment& alignment, const AlignmentThresholds& thresholds);

}  // namespace hdc::calib
