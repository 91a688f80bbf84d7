// Depth-to-depth check: the rigid transform (and optional depth scale) that best maps the raw
// depth's 3-D points onto the ground truth's, solved with Ceres as a robust point-to-plane fit.
//
// Model: a raw pixel u with depth d becomes P = d * K^-1 [u, 1]; the corrected point is
// Q = R * (scale * P) + t, i.e. (R, t) is the raw camera's pose in the GT camera's frame and
// `scale` the factor the raw depth must be multiplied by (gt ~= scale * raw). Q is projected
// into the GT image and compared with the GT surface there along the GT normal.
//
// Steps: (1) the units check (calib/depth_units.h) on the whole frame; a units error is its
// own finding and the raw depth is multiplied by its factor before anything else. Where the GT
// is locally planar, both depths are replaced by local plane fits (calib/local_planes.h: the GT's
// quantisation and the raw noise in the points' lever arms would otherwise bias the fit by more
// than the tolerances). (2) Points are
// chosen by normal-space sampling (Rusinkiewicz & Levoy 2001: equal shares per bin of GT normal
// direction), so a few small objects on a large table carry as much weight as the table.
// (3) Coarse to fine over an image pyramid; the finest level has converged when a round's step
// moves the residuals by a negligible RMS without continuing the previous step (a drift), or, where
// the correspondence selection alternates between two sets, when the two-round step does (the
// cycle's centre is reported). (4) Each round measures which parameter directions the geometry
// observes (eigen-analysis of the normalised Gauss-Newton information); only those are solved, the
// rest stay at their start and are named (a bare plane observes its tilt and the offset along its
// normal, not in-plane translation, rotation about the normal, or a scale apart from that offset).
// Where the scale is not separable, the fit runs a second time with the scale solved instead of
// the offset along the normal, and the better of the two is kept (offset_as_scale_gain); where
// the scale had drifted in rounds that still observed it, the fit with it held at 1 throughout
// (from identity, and from the first fit's pose with the drifted scale traded for its offset) is
// taken instead where that fits at least as well.
// (5) Monotone acceptance: the solution is kept only if it does not raise the robust cost over the
// evaluation points (beyond the cost's own scatter, equal_cost_*); otherwise the start is
// reported with `not_converged`.
// (6) Where rigid directions stay unobserved, a second fit from the first one's pose: a sample
// and closest-point correspondences that reach the sides of small objects after a motion wider
// than they are (second_fit_reach_m; surface_index.h), the scale held at 1; then the first
// fit's sampling, local planes and projected correspondences applied where the raw pixels land
// under that pose, with the scale solved again. It is reported where it observes more and does
// not contradict the first fit: it may not both raise the robust cost over the first fit's
// points and move them by more than huber_m RMS within the directions they observe.
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "calib/check_status.h"
#include "calib/depth_units.h"
#include "io/intrinsics.h"

namespace hdc::calib {

struct DepthAlignmentOptions {
  bool estimate_scale = true;
  int max_points = 4000;     // points per pyramid level (normal-space sampling)
  int min_points = 200;      // fewer valid pixels or correspondences -> insufficient
  int mask_dilation_px = 7;  // the object mask is grown by this much and excluded
  // Local plane fits over (2 plane_radius_px + 1)^2 windows replace raw and GT depth wherever
  // the GT's own fit has an RMS of at most planar_rms_m (a plane within the quantisation of a
  // millimetre PNG, whose staircase is 0.29 mm RMS; curved outlines keep their pixels).
  // 0 = off.
  int plane_radius_px = 2;
  double planar_rms_m = 4e-4;
  int pyramid_levels = 3;      // coarse-to-fine levels at most (each half the size of the next)
  int min_level_width = 240;   // a coarser level is used only while at least this wide
  int outer_iterations = 8;    // correspondence re-selection rounds per level ...
  int fine_iterations = 40;    // ... and at most this many on the finest (used while drifting)
  int solver_iterations = 25;  // Ceres iterations per round
  int normal_bins = 12;        // per axis of the (nx, ny) grid of normal-space sampling
  double huber_m = 0.004;      // robust loss scale on the point-to-plane residual
  double gate_m = 0.05;        // correspondences further than this are dropped (finest level)
  double inlier_m = 0.01;      // |residual| below this after the solve counts as inlier
  // The finest level has converged when a round's step (or, where the correspondence selection
  // alternates between two sets, the two-round step) moves the residuals by less than this RMS
  // (sqrt(dy^T H dy), H the information): far below the noise of any depth sensor.
  double converged_motion_m = 5e-5;
  // ... unless the step continues the previous one: cos(step, previous step) in the information
  // metric above this is a drift along a weakly observed direction, not convergence.
  double drift_cosine = 0.5;
  // A direction of the normalised information with eigenvalue below this fraction of the
  // largest is unobserved by the geometry and left out of the solve.
  double unobserved_ratio = 1e-2;
  // The scale is solved only where its Schur complement given the observed rigid directions is
  // at least this fraction of the largest eigenvalue (else it is not separable from an offset
  // along a normal, and stays 1).
  double scale_separable_ratio = 1e-3;
  // Where it is not, the fit is solved twice: the scale held and the offset along the normal
  // solved, and the other way round; the second is reported where its robust RMS is lower by at
  // least this fraction (the two differ off the plane: the wrong one leaves a mismatch on the
  // objects that a weakly observed rotation absorbs).
  double offset_as_scale_gain = 0.02;
  // Monotone acceptance: a solution whose robust cost (mean rho over the points matched at both
  // poses) exceeds the start's by at most equal_cost_relative of it plus
  // equal_cost_absolute_m^2, or by at most equal_cost_standard_errors standard errors of the
  // mean per-point change, counts as equal to the start, and the start is reported (no
  // correction, rms_after = rms_before). A larger rise is `not_converged`. The solve minimises
  // over its own rounds' matches, not this comparison's points, so a fit that changed nothing
  // meaningful ends a little above the start: 0.4 % in cost (0.2 % in RMS) for 0.002 deg and
  // 0.07 mm on a camera looking straight down. 0.5 % in cost is 0.25 % in RMS, far below any
  // sensor's noise; a fit that made things worse (the 23.6 -> 24.3 mm) is well above.
  double equal_cost_relative = 5e-3;
  double equal_cost_absolute_m = 1e-5;
  double equal_cost_standard_errors = 2.0;
  // Where the fit leaves rigid directions unobserved, a second fit from its pose samples pixels
  // whose raw normal the GT has anywhere within this distance (as pixels at the median depth)
  // instead of at the same pixel, and matches them to the closest GT points facing their way
  // instead of by projection; a motion wider than a small object's sides otherwise leaves the
  // sides unmatched. It is reported where it observes more rigid directions, unless it both
  // raises the robust cost over the first fit's points (equal_cost_*) and moves them by more
  // than huber_m RMS within the directions they observe. 0 = off.
  double second_fit_reach_m = 0.05;
  DepthUnitsOptions units;  // its mask_dilation_px and min_pixels are taken from above

  // "" when the fit can run with these options, else the first field and the constraint it
  // violates ("min_points: 3 is below 8, the fewest the fit solves with"). Nothing is clamped:
  // align_depth_to_depth refuses invalid options (CalibError).
  std::string invalid_reason() const;
};

struct DepthAlignment {
  CheckStatus status = CheckStatus::insufficient;  // ok | insufficient | not_converged
  std::string reason;    // why, where not ok; where ok but partial, the unobserved components
  DepthUnits units;      // the units check that ran first
  int valid_pixels = 0;  // valid in raw and GT, outside the dilated mask
  int points = 0;        // evaluation points that found a correspondence at the solution
  std::array<double, 3> angle_axis{0.0, 0.0, 0.0};  // radians
  std::array<double, 3> translation_m{0.0, 0.0, 0.0};
  double scale = 1.0;           // total: units.factor * fit_scale (gt ~= scale * raw)
  double fit_scale = 1.0;       // the geometric fit's own scale, on the units-corrected depth
  double initial_scale = 1.0;   // median GT/raw ratio (the units check's ratio)
  double rotation_deg = 0.0;    // |angle_axis| in degrees
  double translation_mm = 0.0;  // |t| in millimetres
  // Robust (Huber-equivalent) RMS of the point-to-plane residual: sqrt(mean rho(r)) with
  // rho(r) = r^2 below huber_m and 2 huber_m |r| - huber_m^2 above (the plain RMS where every
  // residual is below huber_m), over the evaluation points that have a GT correspondence within
  // the gate both at the start (identity, after the units correction) and at the solution, so the
  // two figures compare the same points. The acceptance test compares exactly these:
  // rms_after_mm <= rms_before_mm whenever a solution is reported.
  double rms_before_mm = 0.0;
  double rms_after_mm = 0.0;
  double inlier_share = 0.0;  // of the evaluation points, those within inlier_m at the solution
  int rounds = 0;             // correspondence rounds used, all levels
  int levels = 0;             // pyramid levels used
  // Smallest/largest eigenvalue of the normalised information at the solution (1 = every
  // parameter equally well observed, near 0 = some combination is not observed).
  double conditioning = 0.0;
  int observed_parameters = 0;          // of 7 (6 with a fixed scale)
  std::vector<std::string> unobserved;  // the components left out, in words
  double gt_unit_m = 1.0;               // metres per GT depth unit (0.001: GT in millimetres)
  // False where the scale is not separable from an offset along the surface normal (a near-planar
  // scene): the fit's split of the two into fit_scale and translation_mm is then arbitrary, and
  // only their joint effect is measured ...
  bool scale_separable = true;
  // ... the median change of depth along the view ray that the reported correction makes
  // (z(Q) - z(P), millimetres, over the evaluation points matched at the start): a 1.2 % scale
  // error at 1 m reads -12 mm whether the fit put it into the scale or the translation.
  double depth_change_mm = 0.0;
  // Where the fit left rigid directions unobserved, what became of the second fit
  // (second_fit_reach_m): "taken", or "not taken: " and why; "" where none ran.
  std::string second_fit;
};

// raw, gt: CV_32FC1 metres (0 or NaN = no depth); mask: CV_8UC1 (nonzero = object) or empty;
// intrinsics at the images' size. Throws CalibError for mismatched sizes or types.
DepthAlignment align_depth_to_depth(const cv::Mat& raw, const cv::Mat& gt, const cv::Mat& mask,
                                    const io::Intrinsics& intrinsics,
                                    const DepthAlignmentOptions& options = {});

// The raw depth re-rendered in the GT camera after applying `alignment` (nearest point per pixel;
// 0 where nothing lands), in the GT's units. Used to show a correction's effect.
cv::Mat apply_depth_alignment(const cv::Mat& raw, const io::Intrinsics& intrinsics,
                              const DepthAlignment& alignment);

}  // namespace hdc::calib
