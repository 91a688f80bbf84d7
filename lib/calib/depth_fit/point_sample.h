// Which raw pixels a fit uses: normal-space sampling (Rusinkiewicz & Levoy 2001), and the GT
// surface indexed for the second fit's closest-point correspondences.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "calib/surface_index.h"
#include "depth_fit/depth_level.h"
#include "depth_fit/pose.h"

namespace hdc::calib::depth_fit {

// The normal-space bin of a unit normal: its (nx, ny) on a bins x bins grid.
int normal_bin(const Eigen::Vector3d& n, int bins);

// Normal-space sampling: valid pixels whose raw normal has a GT counterpart are binned by that
// normal's (nx, ny); bins are visited in turn, each giving its next pixel (in a fixed
// pseudo-random order), until `count` points. The counterpart is the GT normal at the same pixel
// (within 0.9 in cosine), or where the pixel lands under the pose `at`, or, with reach_px > 0, a
// GT normal of a neighbouring bin anywhere within reach_px (the second fit's samples, see
// align_depth_to_depth).
void sample_points(const Level& l, int count, int bins, double reach_px, const Pose* at,
                   std::vector<Eigen::Vector3d>* points, std::vector<Eigen::Vector3d>* normals);

// The GT surface outside the mask, every `stride`-th pixel with a normal, indexed for
// closest-point correspondences; a normal difference of 90 deg weighs as 14 cm.
std::unique_ptr<SurfaceIndex> gt_surface(const Level& l, int stride);

}  // namespace hdc::calib::depth_fit
