// hdc::calib: camera/depth alignment checks for RGB-D dataset frames, each solved with Ceres.
//
//  - Depth units (calib/depth_units.h): the robust GT/raw ratio, run before any fit; a units
//    mix-up (x1000 mm vs m, x4 / x0.25 TransCG L515 vs D435, other) is its own finding.
//  - Depth-to-depth (calib/depth_alignment.h): rigid transform + depth scale mapping the raw depth
//    onto the GT (robust point-to-plane through bicubically interpolated GT depth). Camera motion
//    between captures, wrong depth units, bad GT renders.
//  - Colour-to-depth (calib/edge_alignment.h, calib/edge_maps.h): 2-D offset between RGB edges
//    and raw-depth discontinuities / the object mask boundary (distance-field residual).
//  - Intrinsics plausibility (calib/intrinsics_check.h): per frame and across a dataset.
//  - One frame, all checks, thresholds -> ok | flagged | insufficient | not_converged
//    (calib/frame_alignment.h); pictures (calib/alignment_overlay.h); the `hdc-eval align` output
//    folder (calib/alignment_report.h).
// Poor frames never throw: they report `insufficient`. CalibError (calib/error.h) is for inputs
// the checks cannot interpret at all.
#pragma once

#include "calib/alignment_overlay.h"
#include "calib/alignment_report.h"
#include "calib/check_status.h"
#include "calib/depth_alignment.h"
#include "calib/depth_units.h"
#include "calib/edge_alignment.h"
#include "calib/edge_maps.h"
#include "calib/error.h"
#include "calib/frame_alignment.h"
#include "calib/intrinsics_check.h"
