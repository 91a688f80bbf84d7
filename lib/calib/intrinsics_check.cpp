#include "calib/intrinsics_check.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "calib/error.h"
#include "calib/option_checks.h"

namespace hdc::calib {
namespace {

std::string describe(const io::Intrinsics& k) {
  std::ostringstream s;
  s << "fx " << k.fx << " fy " << k.fy << " cx " << k.cx << " cy " << k.cy << " at " << k.width
    << "x" << k.height;
  return s.str();
}

bool same(double a, double b, double tolerance) {
  return std::abs(a - b) <= tolerance * std::max({1.0, std::abs(a), std::abs(b)});
}

void check_options(const IntrinsicsCheckOptions& options) {
  if (const std::string reason = options.invalid_reason(); !reason.empty())
    throw CalibError("intrinsics check options: " + reason);
}

}  // namespace

std::string IntrinsicsCheckOptions::invalid_reason() const {
  return first_reason(
      {at_least("max_centre_offset", max_centre_offset, 0.0, "an offset is never negative"),
       at_least("max_aspect_deviation", max_aspect_deviation, 0.0, "a deviation is never negative"),
       positive("min_fov_deg", min_fov_deg),
       at_least("max_fov_deg", max_fov_deg, min_fov_deg, "min_fov_deg (no field of view passes)"),
       at_least("identical_tolerance", identical_tolerance, 0.0, "0 = exactly equal")});
}

std::vector<IntrinsicsFinding> check_frame_intrinsics(const std::string& frame_id,
                                                      const std::string& camera,
                                                      const io::Intrinsics& k, int width,
                                                      int height,
                                                      const IntrinsicsCheckOptions& options) {
  check_options(options);
  std::vector<IntrinsicsFinding> out;
  auto add = [&](const std::string& check, const std::string& message) {
    out.push_back({frame_id, camera, check, message});
  };
  if (!(std::isfinite(k.fx) && std::isfinite(k.fy) && std::isfinite(k.cx) && std::isfinite(k.cy) &&
        k.fx > 0.0 && k.fy > 0.0)) {
    add("finite", "focal lengths must be finite and positive (" + describe(k) + ")");
    return out;
  }
  if (k.width != width || k.height != height) {
    add("resolution", "intrinsics stated at " + std::to_string(k.width) + "x" +
                          std::to_string(k.height) + " but the images are " +
                          std::to_string(width) + "x" + std::to_string(height));
  }
  // Judge the rest at the image's resolution, where the numbers are used.
  const io::Intrinsics at = (k.width > 0 && k.height > 0) ? k.scaled_to(width, height) : k;
  if (at.cx < 0.0 || at.cy < 0.0 || at.cx >= width || at.cy >= height) {
    add("principal_point", "principal point (" + std::to_string(at.cx) + ", " +
                               std::to_string(at.cy) + ") lies outside the " +
                               std::to_string(width) + "x" + std::to_string(height) + " image");
  } else {
    const double ox = std::abs(at.cx - 0.5 * width) / width;
    const double oy = std::abs(at.cy - 0.5 * height) / height;
    if (ox > options.max_centre_offset || oy > options.max_centre_offset) {
      add("centre_offset", "principal point (" + std::to_string(at.cx) + ", " +
                               std::to_string(at.cy) + ") is " + std::to_string(100.0 * ox) +
                               "% / " + std::to_string(100.0 * oy) +
                               "% of the image size away from the centre");
    }
  }
  const double aspect = at.fx / at.fy;
  if (std::abs(aspect - 1.0) > options.max_aspect_deviation) {
    add("aspect", "fx/fy = " + std::to_string(aspect) + " (square pixels expected)");
  }
  const double fov = 2.0 * std::atan(0.5 * width / at.fx) * 180.0 / std::numbers::pi;
  if (fov < options.min_fov_deg || fov > options.max_fov_deg) {
    add("fov", "horizontal field of view " + std::to_string(fov) + " deg is implausible for fx " +
                   std::to_string(at.fx) + " at width " + std::to_string(width));
  }
  return out;
}

IntrinsicsConsistency::IntrinsicsConsistency(IntrinsicsCheckOptions options) : options_(options) {
  check_options(options_);
}

void IntrinsicsConsistency::add(const std::string& frame_id, const std::string& camera,
                                const io::Intrinsics& k) {
  auto& seen = variants_[camera];
  if (seen.empty()) {
    seen.push_back(k);
    reference_frame_[camera] = frame_id;
    return;
  }
  const io::Intrinsics ref = seen.front();  // a copy: push_back below may reallocate
  auto matches = [&](const io::Intrinsics& a) {
    const io::Intrinsics b = (k.width > 0 && k.height > 0 && a.width > 0 && a.height > 0)
                                 ? k.scaled_to(a.width, a.height)
                                 : k;
    const double t = options_.identical_tolerance;
    return same(a.fx, b.fx, t) && same(a.fy, b.fy, t) && same(a.cx, b.cx, t) && same(a.cy, b.cy, t);
  };
  if (matches(ref)) return;
  bool known = false;
  for (const auto& v : seen) known = known || matches(v);
  if (!known) seen.push_back(k);
  findings_.push_back({frame_id, camera, "consistency",
                       "intrinsics " + describe(k) + " differ from " + describe(ref) +
                           " of frame " + reference_frame_[camera] + " (same camera)"});
}

std::vector<IntrinsicsFinding> IntrinsicsConsistency::findings() const { return findings_; }

}  // namespace hdc::calib
