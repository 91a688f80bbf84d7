// Generated tabletop frames of the kind the RGB-D transparent-object datasets are made of, with
// a known injected error: a tilted table plane filling most of the view, 0-3 small opaque
// objects, transparent objects (raw holes and "behind" depth), 2 % raw dropouts, 1 % missing GT,
// 1280x720, stored as a layout's reader gives them back (ClearGrasp real: half-float EXR metres,
// missing GT as NaN, fx = fy = 921; TransCG D435: millimetre PNGs, missing GT as 0). Rendered by
// lib/io's synthetic renderer (io/synth.h).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>

#include "io/frame.h"

namespace hdc::calib::testing {

enum class Layout { kClearGraspReal, kTransCG };

enum class ErrorKind { kAligned, kRotation, kTranslation, kScale, kUnits, kRgbShift, kMaskShift };

inline constexpr ErrorKind kErrorKinds[] = {
    ErrorKind::kAligned, ErrorKind::kRotation, ErrorKind::kTranslation, ErrorKind::kScale,
    ErrorKind::kUnits,   ErrorKind::kRgbShift, ErrorKind::kMaskShift};

std::string to_string(ErrorKind kind);
std::string to_string(Layout layout);

struct SceneSpec {
  std::uint64_t seed = 1;
  Layout layout = Layout::kClearGraspReal;
  int opaque_objects = 3;  // 0..3
  int transparent_objects = 2;
  int width = 1280;
  int height = 720;
  // Where the camera stands: distance to the point it looks at and elevation above the table,
  // drawn uniformly in these ranges (the defaults are a person holding a D435 over a table).
  double min_distance_m = 0.55, max_distance_m = 0.8;
  double min_elevation_deg = 40.0, max_elevation_deg = 65.0;
  double noise_sigma_at_1m = 0.0015;  // raw depth noise, grows with Z^2 (io::synth::SensorModel)
};

struct Injection {
  ErrorKind kind = ErrorKind::kAligned;
  // Pose of the raw-depth camera in the GT camera's frame (what depth-to-depth recovers).
  Eigen::Vector3d rotation_axis = Eigen::Vector3d::UnitZ();
  double rotation_deg = 0.0;
  Eigen::Vector3d translation_m = Eigen::Vector3d::Zero();
  double depth_scale = 1.0;  // raw stored divided by this: the recovered scale is it
  double units = 1.0;        // raw read back multiplied by this: the units factor is 1 / units
  double dx_px = 0.0;        // RGB (kRgbShift) or mask (kMaskShift) content moved by this
  double dy_px = 0.0;
};

// An injection of `kind` with magnitudes drawn from the ranges: rotation 0.5-3 deg,
// translation 5-30 mm, scale 0.97-1.03, units x1000 / x4 / x0.25 / x0.001, shifts 1-5 px.
Injection random_injection(ErrorKind kind, std::uint64_t seed);

struct GeneratedFrame {
  io::Frame frame;
  SceneSpec spec;
  Injection injected;
  // The table plane in GT camera coordinates: table_normal . X = table_offset_m.
  Eigen::Vector3d table_normal = Eigen::Vector3d::UnitZ();
  double table_offset_m = 0.0;
};

GeneratedFrame generate_frame(const SceneSpec& spec, const Injection& injection);

}  // namespace hdc::calib::testing
