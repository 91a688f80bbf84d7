#include "tabletop_frames.h"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "io/synth.h"

namespace hdc::calib::testing {
namespace {

struct Hit {
  double t = std::numeric_limits<double>::infinity();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  int surface = -1;  // -1 none, 0 table, 1 wall, 2+ boxes
};

// Boxes as lib/io's renderer describes them, so its ray-shape intersection is the one used.
io::synth::Shape box(const Eigen::Vector3d& centre, const Eigen::Vector3d& half, double yaw,
                     const Eigen::Vector3d& colour, bool transparent) {
  io::synth::Shape s;
  s.type = io::synth::ShapeType::kBox;
  s.material = transparent ? io::synth::Material::kTransparent : io::synth::Material::kOpaque;
  s.center = centre;
  s.half_extents = half;
  s.yaw = yaw;
  s.albedo = colour;
  return s;
}

bool transparent(const io::synth::Shape& s) {
  return s.material == io::synth::Material::kTransparent;
}

const std::vector<io::synth::Shape>& boxes() {
  static const std::vector<io::synth::Shape> b = {
      box({-0.13, 0.06, 0.05}, {0.06, 0.04, 0.05}, 0.35, {0.8, 0.2, 0.15}, false),
      box({0.14, 0.13, 0.08}, {0.04, 0.04, 0.08}, -0.5, {0.15, 0.3, 0.8}, false),
      box({0.03, 0.25, 0.04}, {0.08, 0.03, 0.04}, 0.1, {0.2, 0.7, 0.25}, false),
      box({0.02, -0.07, 0.045}, {0.035, 0.025, 0.045}, 0.7, {0.92, 0.92, 0.95}, true),
  };
  return b;
}

void intersect_plane(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& n,
                     double offset, int surface, Hit* hit) {
  const double denom = n.dot(d);
  if (std::abs(denom) < 1e-12) return;
  const double t = (offset - n.dot(o)) / denom;
  if (t > 1e-6 && t < hit->t) {
    hit->t = t;
    hit->normal = denom < 0 ? n : -n;
    hit->surface = surface;
  }
}

void intersect_box(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const io::synth::Shape& box,
                   int surface, Hit* hit) {
  double t;
  Eigen::Vector3d n;
  if (!io::synth::intersect(box, o, d, &t, &n) || t <= 1e-6 || t >= hit->t) return;
  hit->t = t;
  hit->normal = n;
  hit->surface = surface;
}

struct View {
  Eigen::Matrix3d world_from_camera;
  Eigen::Vector3d eye;
  double fx, fy, cx, cy;
};

// First hit along the ray through pixel (u, v); `skip_transparent` lets rays pass through the
// transparent box (what the raw sensor does there is decided by the caller).
Hit cast(const View& view, double u, double v, bool with_transparent) {
  const Eigen::Vector3d dc((u - view.cx) / view.fx, (v - view.cy) / view.fy, 1.0);
  const Eigen::Vector3d d = view.world_from_camera * dc;
  Hit hit;
  intersect_plane(view.eye, d, Eigen::Vector3d::UnitZ(), 0.0, 0, &hit);
  intersect_plane(view.eye, d, -Eigen::Vector3d::UnitY(), -0.45, 1, &hit);
  for (std::size_t i = 0; i < boxes().size(); ++i) {
    if (!with_transparent && transparent(boxes()[i])) continue;
    intersect_box(view.eye, d, boxes()[i], static_cast<int>(i) + 2, &hit);
  }
  if (hit.surface >= 0) hit.point = view.eye + hit.t * d;
  return hit;  // t is the planar depth, since dc.z == 1
}

View gt_view(const io::Intrinsics& k) {
  const Eigen::Vector3d eye(0.05, -0.55, 0.5);
  const Eigen::Vector3d target(0.0, 0.08, 0.03);
  const Eigen::Vector3d f = (target - eye).normalized();
  const Eigen::Vector3d r = f.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d down = f.cross(r);
  View view;
  view.world_from_camera.col(0) = r;
  view.world_from_camera.col(1) = down;
  view.world_from_camera.col(2) = f;
  view.eye = eye;
  view.fx = k.fx;
  view.fy = k.fy;
  view.cx = k.cx;
  view.cy = k.cy;
  return view;
}

Eigen::Vector3d shade(const Hit& hit) {
  const Eigen::Vector3d light = Eigen::Vector3d(0.3, -0.5, 1.0).normalized();
  Eigen::Vector3d albedo;
  if (hit.surface == 0) {
    const int cx = static_cast<int>(std::floor(hit.point.x() / 0.08));
    const int cy = static_cast<int>(std::floor(hit.point.y() / 0.08));
    albedo = ((cx + cy) & 1) ? Eigen::Vector3d(0.62, 0.52, 0.4) : Eigen::Vector3d(0.5, 0.42, 0.32);
  } else if (hit.surface == 1) {
    albedo = {0.55, 0.6, 0.62};
  } else if (hit.surface >= 2) {
    albedo = boxes()[hit.surface - 2].albedo;
  } else {
    return {0.1, 0.1, 0.12};
  }
  return albedo * (0.35 + 0.65 * std::max(0.0, hit.normal.dot(light)));
}

}  // namespace

io::Frame make_tabletop_frame(const InjectedErrors& e, int width, int height) {
  io::Frame frame;
  frame.id = "synthetic/tabletop";
  frame.dataset = "synthetic";
  frame.camera = "synthetic";
  frame.scene_type = "synthetic";
  const double f = 0.95 * width;
  frame.intrinsics = {f, f, 0.5 * width - 0.3, 0.5 * height + 0.7, width, height};
  const View gt = gt_view(frame.intrinsics);

  View rgb_view = gt;
  rgb_view.cx += e.rgb_dx_px;
  rgb_view.cy += e.rgb_dy_px;

  Eigen::Vector3d axis(e.rotation_axis[0], e.rotation_axis[1], e.rotation_axis[2]);
  axis.normalize();
  const Eigen::Matrix3d motion_r =
      Eigen::AngleAxisd(e.rotation_deg * std::numbers::pi / 180.0, axis).matrix();
  const Eigen::Vector3d motion_t(e.translation_m[0], e.translation_m[1], e.translation_m[2]);
  View raw_view = gt;
  raw_view.world_from_camera = gt.world_from_camera * motion_r;
  raw_view.eye = gt.eye + gt.world_from_camera * motion_t;

  frame.rgb.create(height, width, CV_8UC3);
  frame.gt_depth.create(height, width, CV_32FC1);
  frame.raw_depth.create(height, width, CV_32FC1);
  frame.mask.create(height, width, CV_8UC1);
  std::mt19937 random(12345);
  std::normal_distribution<double> noise(0.0, e.noise_m > 0.0 ? e.noise_m : 1.0);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const Hit g = cast(gt, x, y, true);
      frame.gt_depth.at<float>(y, x) = g.surface >= 0 ? static_cast<float>(g.t) : 0.0f;
      frame.mask.at<unsigned char>(y, x) =
          g.surface >= 2 && transparent(boxes()[g.surface - 2]) ? 255 : 0;

      const Hit c = cast(rgb_view, x, y, true);
      const Eigen::Vector3d colour = shade(c);
      for (int ch = 0; ch < 3; ++ch) {
        frame.rgb.at<cv::Vec3b>(y, x)[ch] = cv::saturate_cast<unsigned char>(255.0 * colour[ch]);
      }

      const Hit r = cast(raw_view, x, y, true);
      float raw = 0.0f;
      const bool hole = r.surface >= 2 && transparent(boxes()[r.surface - 2]);
      if (r.surface >= 0 && !hole) {
        const double n = e.noise_m > 0.0 ? noise(random) : 0.0;
        raw = static_cast<float>((r.t + n) / e.depth_scale);
      }
      frame.raw_depth.at<float>(y, x) = raw;
    }
  }
  return frame;
}

}  // namespace hdc::calib::testing
