// Ground-truth surface normals of the datasets that have them, in one representation.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>

#include "io/frame.h"

namespace hdc::io {

// Every reader returns CV_32FC3 unit normals in OpenCV camera axes (x right, y down, z forward,
// the axes back-projection uses), (0, 0, 0) where the file has no normal. Orientation is kept as
// stored; callers that need camera-facing normals flip them (metrics::orient_towards_camera).

// ClearGrasp `*-normals.exr` (real) and `camera-normals/*-cameraNormals.exr` (synthetic): float
// or half EXR with channels R, G, B holding x, y, z in OpenGL camera axes (x right, y up, z towards
// the viewer), so y and z are negated here. The axes were measured on the sample frames (normals
// from their GT depth agree within a median 8-20 degrees this way and 70-170 degrees for any other
// sign choice, tests/io/normals_reader_test.cpp). (-1, -1, -1) marks "no normal" (exactly the GT's
// NaN pixels in sample frame 000000080); so do non-finite vectors and vectors of length outside
// [0.5, 1.5] (the synthetic background). Anything but a 3+-channel float image is an IoError.
cv::Mat read_cleargrasp_normals(const std::filesystem::path& path);

// TransCG `depth{1,2}-gt-sn.png`: 8-bit, 3 channels, c = (n + 1) / 2 * 255 written by OpenCV, so
// the file's R, G, B channels hold nz, ny, nx. Normals were estimated from point clouds and are not
// consistently oriented. Pixels (0, 0, 0) and vectors of length outside [0.5, 1.5] are "no
// normal". A 16-bit, grey or float file is an IoError naming the file.
cv::Mat read_transcg_normals(const std::filesystem::path& path);

// The GT normals file of a frame, as its reader's registration derives it from the GT depth file
// name (io/dataset_registry.h, GtNormalsFiles): ClearGrasp real
// `N-opaque-depth-img.exr` -> `N-normals.exr`; synthetic
// `depth-imgs-rectified/N-depth-rectified.exr`
// -> `camera-normals/N-cameraNormals.exr`; TransCG `depthK-gt.png` -> `depthK-gt-sn.png`. Empty
// when the dataset defines none for this frame (*reason then says why).
std::filesystem::path gt_normals_path(const Frame& frame, std::string* reason = nullptr);

// Reads the frame's GT normals with its reader's normals format and checks that they have the
// frame's size. Returns an empty Mat with *reason set when the dataset has none for the frame or
// the file is not there (releases and `hdc-eval synth` TransCG folders without the -gt-sn.png
// files: the normal metrics are then absent, with that reason); a file that is there but
// malformed is an IoError naming the file and frame.
cv::Mat read_gt_normals(const Frame& frame, std::string* reason = nullptr);

}  // namespace hdc::io
