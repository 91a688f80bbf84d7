// The fit of a prepared frame (steps 3 to 5 of align_depth_to_depth, calib/depth_alignment.h):
// coarse to fine from a start pose, the scale/offset variants, monotone acceptance.
#pragma once

#include <string>

#include "calib/depth_alignment.h"
#include "depth_fit/pose.h"
#include "depth_fit/prepared_frame.h"

namespace hdc::calib::depth_fit {

// Where only part of the motion was solved: which part, in words ("" where all was).
std::string partial_solve_reason(const DepthAlignment& a, int parameters);

// Steps 3 to 5 on a prepared frame, with the scale held and the offset along the normal solved
// where the two are not separable, or (offset_as_scale) the other way round.
// start: the pose the rounds begin from; solved: the reported pose; closest_points: the rounds'
// correspondences from the level's indexed GT surface instead of by projection.
DepthAlignment fit_prepared(const PreparedFrame& frame, const DepthAlignmentOptions& options,
                            bool offset_as_scale, const Pose& start = Pose{},
                            Pose* solved = nullptr, bool closest_points = false);

// The fit of a prepared frame, with its scale/offset variants (calib/depth_alignment.h, step 3);
// the reported pose in `solved`.
DepthAlignment fit_frame(const PreparedFrame& frame, const DepthAlignmentOptions& options,
                         Pose* solved);

// Observed parameters less a solved scale (where the scale stood in for the offset along the
// normal, it counts for that offset).
int rigid_parameters_observed(const DepthAlignment& a, bool scale_estimated);

}  // namespace hdc::calib::depth_fit
