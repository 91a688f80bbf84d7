// Intrinsics plausibility: per frame (principal point inside the image and near its centre,
// fx/fy ratio, a sane field of view, values stated at the frame's own resolution) and across a
// dataset (one camera, one set of intrinsics).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "io/intrinsics.h"

namespace hdc::calib {

struct IntrinsicsCheckOptions {
  double max_centre_offset = 0.10;     // |c - image centre| as a fraction of width / height
  double max_aspect_deviation = 0.05;  // |fx/fy - 1|
  double min_fov_deg = 20.0;           // horizontal field of view
  double max_fov_deg = 150.0;
  double identical_tolerance = 1e-6;  // relative, for the across-dataset comparison

  // "" when valid, else the field and its bound (a NaN bound would pass every frame); the checks
  // below refuse invalid options (CalibError).
  std::string invalid_reason() const;
};

struct IntrinsicsFinding {
  std::string frame_id;
  std::string camera;
  std::string check;  // principal_point | centre_offset | aspect | fov | resolution | finite |
                      // consistency
  std::string message;
};

// Findings for one frame whose images are width x height. Empty = plausible.
std::vector<IntrinsicsFinding> check_frame_intrinsics(const std::string& frame_id,
                                                      const std::string& camera,
                                                      const io::Intrinsics& intrinsics, int width,
                                                      int height,
                                                      const IntrinsicsCheckOptions& options = {});

// Collects every frame's intrinsics and reports frames whose camera was seen with other values
// (compared at a common resolution). Not thread-safe: add from one thread.
class IntrinsicsConsistency {
 public:
  explicit IntrinsicsConsistency(IntrinsicsCheckOptions options = {});
  void add(const std::string& frame_id, const std::string& camera, const io::Intrinsics& k);
  // One finding per frame that differs from the first frame seen for its camera.
  std::vector<IntrinsicsFinding> findings() const;
  // Distinct intrinsics per camera (first seen first), for the summary.
  const std::map<std::string, std::vector<io::Intrinsics>>& variants() const { return variants_; }

 private:
  IntrinsicsCheckOptions options_;
  std::map<std::string, std::vector<io::Intrinsics>> variants_;
  std::map<std::string, std::string> reference_frame_;
  std::vector<IntrinsicsFinding> findings_;
};

}  // namespace hdc::calib
