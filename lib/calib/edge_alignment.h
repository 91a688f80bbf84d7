// Colour-to-depth check: the 2-D offset (and optional small scale about the image centre) between
// the RGB edges and another edge map of the same frame (raw-depth discontinuities, or the object
// mask boundary), solved with Ceres on a distance-field residual: the distance transform of the
// RGB edges is sampled bicubically at the other map's edge pixels, shifted.
//
// Convention: content at pixel q of the depth/mask appears at q + (dx, dy) in the RGB image, so a
// colour image shifted right by 3 px gives dx = +3.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "calib/check_status.h"
#include "calib/edge_maps.h"

namespace hdc::calib {

struct EdgeAlignmentOptions {
  bool estimate_scale = false;
  int search_radius_px = 10;  // integer grid search over [-r, r]^2 seeds the solve ...
  // ... re-centred on the best where that lies on the window's border, out to this offset; a
  // best still on the border there is `insufficient` (no minimum in range).
  int max_search_radius_px = 20;
  double truncation_px = 12.0;  // distances are capped here (an unmatched edge costs this much)
  int max_points = 5000;        // edge pixels of the moving map used (evenly spread)
  int min_points = 50;          // fewer edge pixels in either map -> insufficient
  double huber_px = 1.5;  // robust loss of the basin-wide solve (and of the rival basins') ...
  // ... whose solution is then polished under a redescending loss (Tukey's biweight): a moving
  // edge farther than this from any RGB edge exerts no pull there. Under the Huber loss alone
  // every such edge (a depth or mask boundary the colour image does not show, 4-12 px from the
  // nearest texture edge) pulls with constant force along the distance field's slope; where one
  // box fixes the offset across its sides only by its rim, that biased the offset by 0.5-0.8 px.
  double tukey_px = 3.0;
  int solver_iterations = 50;
  // At the solution, fewer moving edges than this share within 1.5 px of an RGB edge means the
  // colour image does not show this boundary (e.g. clear glass on a textured table): the offset
  // would be a match to unrelated texture, so the check is insufficient instead.
  double min_matched_share = 0.2;
  // The solution must fit clearly better than any other basin: the lowest grid offsets 2.5 px
  // or more from it are refined too, and cost(rival) / cost(solution) (sums of squared truncated
  // distances) must be at least this. Below it the edges leave the offset ambiguous (a long
  // straight edge slides along itself, or the colour image lacks the depth boundary and a texture
  // edge fits as well): `insufficient`.
  double min_cost_ratio = 1.25;
  // Every direction of the offset must be fixed by more than one straight line: for each straight
  // line through the matched edges, the matched edges off it must still hold at least this share
  // of the information (sum of n n^T over matched edges; its smallest eigenvalue against the
  // whole's largest) along every direction. Below it one line alone fixes the offset along its
  // normal; a straight edge fits any parallel texture edge (checker lines) as well as its own,
  // and where the colour image does not show the boundary it fits the texture: `insufficient`,
  // ambiguous, with the component the other edges fix in the reason.
  double min_line_support = 0.05;
  // Agreement between the edges: the offset is solved again without the matched points of each
  // straight line in turn (a jackknife over lines: one line's placement is one measurement,
  // however many points it has), and the offset's standard error estimated from those solutions
  // must not exceed this (the 0.5 px a colour offset is judged to). A colour edge can lie up to
  // a pixel off its depth edge (a box side seen at a grazing angle shows in the colour image,
  // not as a depth step); where the offset rests on such a rim, the other edges disagree with it
  // and the offset is not known to this precision: `insufficient`, ambiguous. (check_frame
  // applies it to rgb-to-depth only: a mask is drawn on the colour image, so its edges that
  // disagree are a distorted mask, a finding.)
  double max_offset_error_px = 0.5;

  // "" when the offset fit can run with these options, else the first field and the violated
  // constraint; align_edge_maps refuses invalid options (CalibError).
  std::string invalid_reason() const;
};

struct EdgeAlignment {
  CheckStatus status = CheckStatus::insufficient;  // ok | insufficient | not_converged
  std::string reason;
  int reference_edges = 0;  // RGB edge points
  int moving_edges = 0;     // depth / mask edge points (away from the border)
  int points = 0;           // moving edge pixels used in the solve
  double dx_px = 0.0;
  double dy_px = 0.0;
  double scale = 1.0;
  double rms_before_px = 0.0;  // RMS truncated edge distance at zero offset
  double rms_after_px = 0.0;   // at the solution
  double matched_share = 0.0;  // moving edges within 1.5 px of an RGB edge at the solution
  // cost(rival basin) / cost(solution) (EdgeAlignmentOptions::min_cost_ratio; 1e9 where no
  // rival basin was found); `ambiguous` where it was too low.
  double ambiguity = 0.0;
  bool ambiguous = false;
  // min over the straight lines through the matched edges of the information left off the line
  // (EdgeAlignmentOptions::min_line_support), at the solution; 1 where too few edges matched.
  double line_support = 1.0;
  // The offset's standard error from the jackknife over straight lines
  // (EdgeAlignmentOptions::max_offset_error_px); 0 where fewer than two lines hold enough of the
  // matched edges to be left out.
  double offset_error_px = 0.0;
};

// reference (RGB) and moving (depth or mask) edge maps of one size (calib/edge_maps.h). The
// distance field is built from the reference's sub-pixel edge points (distance to the short edge
// segment through the nearest one), and sampled at the moving map's sub-pixel edge points.
EdgeAlignment align_edge_maps(const EdgeMap& reference, const EdgeMap& moving,
                              const EdgeAlignmentOptions& options = {});

}  // namespace hdc::calib
