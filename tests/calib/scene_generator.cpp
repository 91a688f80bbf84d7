#include "scene_generator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "io/synth.h"
#include "io/synth_random.h"
#include "io/synth_write_support.h"

namespace hdc::calib::testing {
namespace {

namespace synth = io::synth;

io::Intrinsics layout_intrinsics(Layout layout, int width, int height) {
  const io::Intrinsics full = layout == Layout::kClearGraspReal
                                  ? io::Intrinsics{921.0, 921.0, 642.0, 359.0, 1280, 720}
                                  : io::Intrinsics{927.17, 927.37, 651.32, 349.62, 1280, 720};
  if (width == 1280 && height == 720) return full;
  // Another image size is another sensor mode: the 16:9 sensor binned and cropped, with square
  // pixels kept (a D435 at 640x480 has fx ~ 615 = 921 * 480 / 720), not the 1280x720 intrinsics
  // stretched to the new aspect (which the intrinsics check rightly flags).
  const double s = std::max(width / 1280.0, height / 720.0);
  return {full.fx * s,
          full.fy * s,
          (full.cx + 0.5) * s - 0.5 - 0.5 * (1280.0 * s - width),
          (full.cy + 0.5) * s - 0.5 - 0.5 * (720.0 * s - height),
          width,
          height};
}

// Table (large enough to fill the view), small opaque objects and transparent ones around the
// point the camera looks at, not overlapping.
synth::Scene make_scene(const SceneSpec& spec) {
  synth::detail::Sequence rng(synth::detail::hash(spec.seed, 0x7ab1e));
  synth::Scene scene;
  scene.table_half_size = {2.5, 2.5};
  scene.max_range = 4.0;
  const int total = std::clamp(spec.opaque_objects, 0, 3) + std::max(spec.transparent_objects, 0);
  int placed = 0;
  for (int attempt = 0; placed < total && attempt < 400; ++attempt) {
    synth::Shape s;
    const bool transparent = placed < spec.transparent_objects;
    s.material = transparent ? synth::Material::kTransparent : synth::Material::kOpaque;
    s.type = static_cast<synth::ShapeType>(rng.integer(0, 2));
    double footprint = 0.0;
    // Opaque objects are small (together ~2-4 % of the pixels); transparent ones bigger.
    const double lo = transparent ? 0.03 : 0.02, hi = transparent ? 0.05 : 0.035;
    switch (s.type) {
      case synth::ShapeType::kBox:
        s.half_extents = {rng.uniform(lo, hi), rng.uniform(lo, hi), rng.uniform(lo, hi + 0.02)};
        s.yaw = rng.uniform(0, std::numbers::pi);
        footprint = std::hypot(s.half_extents.x(), s.half_extents.y());
        break;
      case synth::ShapeType::kCylinder: {
        const double r = rng.uniform(lo, hi);
        s.half_extents = {r, r, rng.uniform(lo, hi + 0.03)};
        footprint = r;
        break;
      }
      case synth::ShapeType::kSphere: {
        const double r = rng.uniform(lo, hi);
        s.half_extents = Eigen::Vector3d::Constant(r);
        footprint = r;
        break;
      }
    }
    s.center = {rng.uniform(-0.2, 0.2), rng.uniform(-0.15, 0.15), s.half_extents.z()};
    bool overlaps = false;
    for (const synth::Shape& other : scene.shapes) {
      const double other_fp = other.type == synth::ShapeType::kBox
                                  ? std::hypot(other.half_extents.x(), other.half_extents.y())
                                  : other.half_extents.x();
      overlaps = overlaps ||
                 (s.center.head<2>() - other.center.head<2>()).norm() < footprint + other_fp + 0.02;
    }
    if (overlaps) continue;
    s.albedo = {rng.uniform(0.15, 0.9), rng.uniform(0.15, 0.9), rng.uniform(0.15, 0.9)};

    s.id = ++placed;
    scene.shapes.push_back(s);
  }
  return scene;
}

synth::Camera make_camera(const SceneSpec& spec) {
  synth::detail::Sequence rng(synth::detail::hash(spec.seed, 0xca3e));
  const double azimuth = rng.uniform(0, 2 * std::numbers::pi);
  const double elevation =
      rng.uniform(spec.min_elevation_deg, spec.max_elevation_deg) * std::numbers::pi / 180;
  const double distance = rng.uniform(spec.min_distance_m, spec.max_distance_m);
  const Eigen::Vector3d target(rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03), 0.02);
  const Eigen::Vector3d eye =
      target + distance * Eigen::Vector3d(std::cos(elevation) * std::cos(azimuth),
                                          std::cos(elevation) * std::sin(azimuth),
                                          std::sin(elevation));
  return synth::Camera::look_at(layout_intrinsics(spec.layout, spec.width, spec.height), eye,
                                target);
}

synth::SensorModel sensor(const SceneSpec& spec) {
  synth::SensorModel s;
  s.noise_sigma_at_1m = spec.noise_sigma_at_1m;
  s.transparent_hole_fraction = 0.5;  // the rest sees through: "behind" depth
  s.dropout_fraction = 0.02;
  return s;
}

// Depth as the layout's reader returns it, with `units` applied to what was stored.
cv::Mat stored_raw(const cv::Mat& metres, Layout layout, double units) {
  if (layout == Layout::kClearGraspReal) {
    return synth::detail::quantise_half(cv::Mat(metres * units));
  }
  return cv::Mat(synth::detail::quantise_units(metres, 1000.0) * units);
}

cv::Mat stored_gt(const cv::Mat& metres, Layout layout, std::uint64_t seed) {
  cv::Mat gt = layout == Layout::kClearGraspReal ? synth::detail::quantise_half(metres)
                                                 : synth::detail::quantise_units(metres, 1000.0);
  const float missing =
      layout == Layout::kClearGraspReal ? std::numeric_limits<float>::quiet_NaN() : 0.0f;
  for (int y = 0; y < gt.rows; ++y) {
    float* row = gt.ptr<float>(y);
    for (int x = 0; x < gt.cols; ++x) {
      const std::uint64_t h = synth::detail::hash(seed, 0x6a7, static_cast<std::uint64_t>(x),
                                                  static_cast<std::uint64_t>(y));
      if (row[x] == 0.0f || synth::detail::uniform(h) < 0.01) row[x] = missing;
    }
  }
  return gt;
}

}  // namespace

std::string to_string(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::kAligned:
      return "aligned";
    case ErrorKind::kRotation:
      return "rotation";
    case ErrorKind::kTranslation:
      return "translation";
    case ErrorKind::kScale:
      return "scale";
    case ErrorKind::kUnits:
      return "units";
    case ErrorKind::kRgbShift:
      return "rgb_shift";
    case ErrorKind::kMaskShift:
      return "mask_shift";
  }
  return "unknown";
}

std::string to_string(Layout layout) {
  return layout == Layout::kClearGraspReal ? "cleargrasp-real" : "transcg";
}

Injection random_injection(ErrorKind kind, std::uint64_t seed) {
  synth::detail::Sequence rng(synth::detail::hash(seed, 0x1e7));
  Injection e;
  e.kind = kind;
  auto unit_vector = [&] {
    Eigen::Vector3d v;
    do {
      v = {rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)};
    } while (v.norm() < 0.2 || v.norm() > 1.0);
    return Eigen::Vector3d(v.normalized());
  };
  auto shift = [&] {
    const double magnitude = rng.uniform(1.0, 5.0);
    const double angle = rng.uniform(0, 2 * std::numbers::pi);
    e.dx_px = magnitude * std::cos(angle);
    e.dy_px = magnitude * std::sin(angle);
  };
  switch (kind) {
    case ErrorKind::kAligned:
      break;
    case ErrorKind::kRotation:
      e.rotation_axis = unit_vector();
      e.rotation_deg = rng.uniform(0.5, 3.0);
      break;
    case ErrorKind::kTranslation:
      e.translation_m = unit_vector() * rng.uniform(0.005, 0.030);
      break;
    case ErrorKind::kScale: {
      const double magnitude = rng.uniform(0.005, 0.03);
      e.depth_scale = 1.0 + (rng.uniform01() < 0.5 ? -magnitude : magnitude);
      break;
    }
    case ErrorKind::kUnits: {
      constexpr double kUnits[] = {1000.0, 4.0, 0.25, 0.001};
      e.units = kUnits[rng.integer(0, 3)];
      break;
    }
    case ErrorKind::kRgbShift:
    case ErrorKind::kMaskShift:
      shift();
      break;
  }
  return e;
}

GeneratedFrame generate_frame(const SceneSpec& spec, const Injection& e) {
  GeneratedFrame g;
  g.spec = spec;
  g.injected = e;
  const synth::Scene scene = make_scene(spec);
  const synth::Camera camera = make_camera(spec);
  const std::uint64_t noise = synth::detail::hash(spec.seed, 0x5e45);
  const synth::RenderedView view = render_view(scene, camera, sensor(spec), noise);

  io::Frame& f = g.frame;
  f = view.frame;
  f.id = to_string(spec.layout) + "/" + std::to_string(spec.seed) + "/" + to_string(e.kind);
  f.dataset = to_string(spec.layout);
  f.camera = "d435";
  f.scene_type = "synthetic";

  // Glass as a camera sees it: refraction and rims make the outline visible; the renderer's
  // see-through shading alone leaves it nearly invisible under this lighting (the mask check
  // would have nothing to match), so objects in the mask are darkened by a third.
  auto visible_glass = [](const io::Frame& view_frame) {
    cv::Mat rgb = view_frame.rgb.clone();
    cv::Mat darker;
    rgb.convertTo(darker, -1, 0.65);
    darker.copyTo(rgb, view_frame.mask);
    return rgb;
  };
  f.rgb = visible_glass(view.frame);
  cv::Mat raw = view.frame.raw_depth;
  if (e.rotation_deg != 0.0 || e.translation_m.norm() > 0.0) {
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    motion.linear() =
        Eigen::AngleAxisd(e.rotation_deg * std::numbers::pi / 180.0, e.rotation_axis.normalized())
            .matrix();
    motion.translation() = e.translation_m;
    synth::Camera raw_camera = camera;
    raw_camera.world_from_camera = camera.world_from_camera * motion;
    raw = render_view(scene, raw_camera, sensor(spec), noise).frame.raw_depth;
  }
  if (e.kind == ErrorKind::kRgbShift || e.kind == ErrorKind::kMaskShift) {
    synth::Camera shifted = camera;
    shifted.intrinsics.cx += e.dx_px;
    shifted.intrinsics.cy += e.dy_px;
    const synth::RenderedView moved = render_view(scene, shifted, sensor(spec), noise);
    if (e.kind == ErrorKind::kRgbShift) {
      f.rgb = visible_glass(moved.frame);
    } else {
      f.mask = moved.frame.mask;
    }
  }
  f.raw_depth = stored_raw(cv::Mat(raw / e.depth_scale), spec.layout, e.units);
  f.gt_depth = stored_gt(view.frame.gt_depth, spec.layout, noise);
  f.intrinsics = camera.intrinsics;

  // Table plane z = 0 in the world, in GT camera coordinates.
  const Eigen::Isometry3d camera_from_world = camera.world_from_camera.inverse();
  g.table_normal = camera_from_world.linear() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d on_table = camera_from_world * Eigen::Vector3d::Zero();
  g.table_offset_m = g.table_normal.dot(on_table);
  return g;
}

}  // namespace hdc::calib::testing
