// Ray-casting renderer of synthetic tabletop scenes (see io/synth.h).
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "io/synth.h"
#include "io/synth_random.h"

namespace hdc::io::synth {
namespace {

using Eigen::Vector3d;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = 1e-9;

struct Hit {
  double t = kInf;  // ray parameter; with direction (x, y, 1) in camera coordinates, t = Z
  Vector3d normal = Vector3d::Zero();
  int shape = -1;  // index into scene.shapes; -1 = table
  bool any() const { return t < kInf; }
};

Eigen::Matrix3d yaw_rotation(double yaw) {
  return Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
}

bool hit_sphere(const Shape& s, const Vector3d& o, const Vector3d& d, double& t, Vector3d& n) {
  const double r = s.half_extents.x();
  const Vector3d oc = o - s.center;
  const double a = d.squaredNorm(), b = oc.dot(d), c = oc.squaredNorm() - r * r;
  const double disc = b * b - a * c;
  if (disc < 0) return false;
  const double sq = std::sqrt(disc);
  double root = (-b - sq) / a;
  if (root <= kEps) root = (-b + sq) / a;
  if (root <= kEps) return false;
  t = root;
  n = (o + t * d - s.center) / r;
  return true;
}

bool hit_box(const Shape& s, const Vector3d& o, const Vector3d& d, double& t, Vector3d& n) {
  const Eigen::Matrix3d rot = yaw_rotation(s.yaw);
  const Vector3d lo = rot.transpose() * (o - s.center);
  const Vector3d ld = rot.transpose() * d;
  double t_near = -kInf, t_far = kInf;
  int axis = -1;
  double sign = 0;
  for (int i = 0; i < 3; ++i) {
    const double h = s.half_extents[i];
    if (std::abs(ld[i]) < 1e-15) {
      if (std::abs(lo[i]) > h) return false;
      continue;
    }
    double t1 = (-h - lo[i]) / ld[i], t2 = (h - lo[i]) / ld[i];
    double entering_sign = -1;
    if (t1 > t2) {
      std::swap(t1, t2);
      entering_sign = 1;
    }
    if (t1 > t_near) {
      t_near = t1;
      axis = i;
      sign = entering_sign;
    }
    t_far = std::min(t_far, t2);
    if (t_near > t_far) return false;
  }
  if (t_near <= kEps || axis < 0) return false;  // camera inside or behind: not rendered
  t = t_near;
  Vector3d local = Vector3d::Zero();
  local[axis] = sign;
  n = rot * local;
  return true;
}

bool hit_cylinder(const Shape& s, const Vector3d& o, const Vector3d& d, double& t, Vector3d& n) {
  const double r = s.half_extents.x(), h = s.half_extents.z();
  double best = kInf;
  Vector3d best_n = Vector3d::Zero();
  // Side: |(o + t d - c)_xy| = r.
  const double ox = o.x() - s.center.x(), oy = o.y() - s.center.y();
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a > 1e-15) {
    const double b = ox * d.x() + oy * d.y(), c = ox * ox + oy * oy - r * r;
    const double disc = b * b - a * c;
    if (disc >= 0) {
      const double sq = std::sqrt(disc);
      for (const double root : {(-b - sq) / a, (-b + sq) / a}) {
        if (root <= kEps || root >= best) continue;
        const double z = o.z() + root * d.z() - s.center.z();
        if (std::abs(z) <= h) {
          best = root;
          best_n = Vector3d(ox + root * d.x(), oy + root * d.y(), 0) / r;
          break;
        }
      }
    }
  }
  // Caps.
  if (std::abs(d.z()) > 1e-15) {
    for (const double cap : {-h, h}) {
      const double root = (s.center.z() + cap - o.z()) / d.z();
      if (root <= kEps || root >= best) continue;
      const double x = ox + root * d.x(), y = oy + root * d.y();
      if (x * x + y * y <= r * r) {
        best = root;
        best_n = Vector3d(0, 0, cap > 0 ? 1 : -1);
      }
    }
  }
  if (best == kInf) return false;
  t = best;
  n = best_n;
  return true;
}

// Nearest hit; shapes with `skip_see_through` transparent material are ignored (the sensor's
// view through a transparent object).
Hit cast(const Scene& scene, const Vector3d& o, const Vector3d& d, bool skip_transparent) {
  Hit hit;
  if (d.z() < 0) {
    const double t = -o.z() / d.z();
    const Vector3d p = o + t * d;
    if (t > kEps && std::abs(p.x()) <= scene.table_half_size.x() &&
        std::abs(p.y()) <= scene.table_half_size.y()) {
      hit.t = t;
      hit.normal = Vector3d::UnitZ();
      hit.shape = -1;
    }
  }
  for (std::size_t i = 0; i < scene.shapes.size(); ++i) {
    const Shape& s = scene.shapes[i];
    if (skip_transparent && s.material == Material::kTransparent) continue;
    double t = kInf;
    Vector3d n = Vector3d::Zero();
    if (intersect(s, o, d, &t, &n) && t < hit.t) {
      hit.t = t;
      hit.normal = n;
      hit.shape = static_cast<int>(i);
    }
  }
  return hit;
}

Vector3d surface_albedo(const Scene& scene, const Hit& hit, const Vector3d& p) {
  if (hit.shape >= 0) return scene.shapes[hit.shape].albedo;
  const auto i = static_cast<long long>(std::floor(p.x() / scene.table_tile));
  const auto j = static_cast<long long>(std::floor(p.y() / scene.table_tile));
  return ((i + j) & 1) ? scene.table_albedo_a : scene.table_albedo_b;
}

double lambert(const Vector3d& n, const Vector3d& light) {
  return 0.25 + 0.75 * std::max(0.0, n.dot(light));
}

double specular(const Vector3d& n, const Vector3d& light, const Vector3d& view_dir,
                double exponent) {
  const Vector3d half = (light - view_dir).normalized();
  return std::pow(std::max(0.0, n.dot(half)), exponent);
}

// Shading of a surface as if opaque (used directly, and behind transparent objects).
Vector3d shade_opaque(const Scene& scene, const Hit& hit, const Vector3d& p, const Vector3d& light,
                      const Vector3d& view_dir) {
  if (!hit.any()) return scene.background;
  const Vector3d albedo = surface_albedo(scene, hit, p);
  const double spec = hit.shape >= 0 ? 0.12 * specular(hit.normal, light, view_dir, 20) : 0.0;
  return albedo * lambert(hit.normal, light) + Vector3d::Constant(spec);
}

std::uint8_t to_srgb8(double linear, double dither) {
  const double c = std::pow(std::clamp(linear, 0.0, 1.0), 1.0 / 2.2) * 255.0 + dither;
  return static_cast<std::uint8_t>(std::clamp(std::lround(c), 0L, 255L));
}

}  // namespace

bool intersect(const Shape& shape, const Vector3d& origin, const Vector3d& direction, double* t,
               Vector3d* normal) {
  switch (shape.type) {
    case ShapeType::kSphere:
      return hit_sphere(shape, origin, direction, *t, *normal);
    case ShapeType::kBox:
      return hit_box(shape, origin, direction, *t, *normal);
    case ShapeType::kCylinder:
      return hit_cylinder(shape, origin, direction, *t, *normal);
  }
  return false;
}

Camera Camera::look_at(const Intrinsics& intrinsics, const Eigen::Vector3d& eye,
                       const Eigen::Vector3d& target) {
  const Vector3d z = (target - eye).normalized();
  Vector3d x = z.cross(Vector3d::UnitZ());
  if (x.norm() < 1e-9) x = Vector3d::UnitX();  // looking straight down
  x.normalize();
  const Vector3d y = z.cross(x);
  Camera camera;
  camera.intrinsics = intrinsics;
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = z;
  camera.world_from_camera = Eigen::Isometry3d::Identity();
  camera.world_from_camera.linear() = r;
  camera.world_from_camera.translation() = eye;
  return camera;
}

Scene random_scene(std::uint64_t seed, const SceneOptions& options) {
  detail::Sequence rng(detail::hash(seed, 0x5ce9e));
  Scene scene;
  const int lo = std::max(2, options.min_objects);
  const int count = rng.integer(lo, std::max(lo, options.max_objects));
  int placed = 0;
  for (int attempt = 0; placed < count && attempt < 500; ++attempt) {
    Shape s;
    s.type = static_cast<ShapeType>(rng.integer(0, 2));
    // The first object is transparent, the second reflective, then any material.
    s.material = placed == 0   ? Material::kTransparent
                 : placed == 1 ? Material::kReflective
                               : static_cast<Material>(rng.integer(0, 2));
    double footprint = 0;
    switch (s.type) {
      case ShapeType::kBox: {
        s.half_extents = {rng.uniform(0.02, 0.06), rng.uniform(0.02, 0.06),
                          rng.uniform(0.02, 0.07)};
        s.yaw = rng.uniform(0, M_PI);
        footprint = std::hypot(s.half_extents.x(), s.half_extents.y());
        break;
      }
      case ShapeType::kCylinder: {
        const double r = rng.uniform(0.02, 0.045);
        s.half_extents = {r, r, rng.uniform(0.03, 0.09)};
        footprint = r;
        break;
      }
      case ShapeType::kSphere: {
        const double r = rng.uniform(0.025, 0.05);
        s.half_extents = Vector3d::Constant(r);
        footprint = r;
        break;
      }
    }
    s.center = {rng.uniform(-0.28, 0.28), rng.uniform(-0.2, 0.2), s.half_extents.z()};
    bool overlaps = false;
    for (const Shape& other : scene.shapes) {
      const double other_fp = other.type == ShapeType::kBox
                                  ? std::hypot(other.half_extents.x(), other.half_extents.y())
                                  : other.half_extents.x();
      if ((s.center.head<2>() - other.center.head<2>()).norm() < footprint + other_fp + 0.01)
        overlaps = true;
    }
    if (overlaps) continue;
    s.albedo = {rng.uniform(0.15, 0.9), rng.uniform(0.15, 0.9), rng.uniform(0.15, 0.9)};
    if (s.material == Material::kReflective) s.albedo = Vector3d::Constant(rng.uniform(0.5, 0.8));
    s.id = placed + 1;
    scene.shapes.push_back(s);
    ++placed;
  }
  return scene;
}

Camera orbit_camera(const Intrinsics& intrinsics, std::uint64_t seed, int index, int count) {
  detail::Sequence rng(detail::hash(seed, 0xca3e7a, static_cast<std::uint64_t>(index)));
  const double azimuth = 2 * M_PI * (index + rng.uniform(-0.2, 0.2)) / std::max(1, count) +
                         detail::uniform(detail::hash(seed, 0xa21)) * 2 * M_PI;
  const double elevation = rng.uniform(40, 65) * M_PI / 180;
  const double distance = rng.uniform(0.55, 0.85);
  const Vector3d target(rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03), 0.03);
  const Vector3d eye =
      target + distance * Vector3d(std::cos(elevation) * std::cos(azimuth),
                                   std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
  return Camera::look_at(intrinsics, eye, target);
}

RenderedView render_view(const Scene& scene, const Camera& camera, const SensorModel& sensor,
                         std::uint64_t noise_seed) {
  const Intrinsics& k = camera.intrinsics;
  const int w = k.width, h = k.height;
  RenderedView view;
  view.camera = camera;
  Frame& f = view.frame;
  f.intrinsics = k;
  f.rgb.create(h, w, CV_8UC3);
  f.raw_depth.create(h, w, CV_32FC1);
  f.gt_depth.create(h, w, CV_32FC1);
  f.mask.create(h, w, CV_8UC1);
  view.normals.create(h, w, CV_32FC3);
  view.object_ids.create(h, w, CV_16UC1);
  view.opaque_rgb.create(h, w, CV_8UC3);

  const Eigen::Matrix3d rot = camera.world_from_camera.linear();
  const Vector3d origin = camera.world_from_camera.translation();
  const Vector3d light = scene.light_direction.normalized();

  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v < rows.end(); ++v) {
      auto* rgb = f.rgb.ptr<cv::Vec3b>(v);
      auto* opaque = view.opaque_rgb.ptr<cv::Vec3b>(v);
      auto* raw = f.raw_depth.ptr<float>(v);
      auto* gt = f.gt_depth.ptr<float>(v);
      auto* mask = f.mask.ptr<std::uint8_t>(v);
      auto* normal = view.normals.ptr<cv::Vec3f>(v);
      auto* ids = view.object_ids.ptr<std::uint16_t>(v);
      for (int u = 0; u < w; ++u) {
        const Vector3d d_cam((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
        const Vector3d d = rot * d_cam;
        const Vector3d view_dir = d.normalized();
        Hit hit = cast(scene, origin, d, false);
        if (hit.any() && hit.t > scene.max_range) hit = Hit{};
        const std::uint64_t px =
            detail::hash(noise_seed, static_cast<std::uint64_t>(u), static_cast<std::uint64_t>(v));
        const double dither = detail::uniform(px) * 3.0 - 1.5;

        if (!hit.any()) {
          gt[u] = raw[u] = 0.0f;
          mask[u] = 0;
          normal[u] = cv::Vec3f(0, 0, 0);
          ids[u] = 0;
          for (int c = 0; c < 3; ++c)
            rgb[u][c] = opaque[u][c] = to_srgb8(scene.background[c], dither);
          continue;
        }
        if (hit.normal.dot(d) > 0) hit.normal = -hit.normal;
        const Vector3d p = origin + hit.t * d;
        const Shape* shape = hit.shape >= 0 ? &scene.shapes[hit.shape] : nullptr;
        const Material material = shape ? shape->material : Material::kOpaque;
        gt[u] = static_cast<float>(hit.t);
        mask[u] = material == Material::kOpaque ? 0 : 255;
        ids[u] = shape ? static_cast<std::uint16_t>(shape->id) : 0;
        const Vector3d n_cam = rot.transpose() * hit.normal;
        normal[u] = cv::Vec3f(static_cast<float>(n_cam.x()), static_cast<float>(n_cam.y()),
                              static_cast<float>(n_cam.z()));

        // Colour.
        const Vector3d opaque_colour = shade_opaque(scene, hit, p, light, view_dir);
        Vector3d colour = opaque_colour;
        Hit behind;
        if (material == Material::kTransparent) {
          behind = cast(scene, origin, d, true);
          if (behind.any() && behind.t > scene.max_range) behind = Hit{};
          if (behind.any() && behind.normal.dot(d) > 0) behind.normal = -behind.normal;
          const Vector3d back = shade_opaque(scene, behind, origin + behind.t * d, light, view_dir);
          const double fresnel = 0.1 + 0.5 * std::pow(1.0 + hit.normal.dot(view_dir), 4);
          colour =
              back.cwiseProduct(Vector3d::Constant(0.75) + 0.25 * shape->albedo) * (1 - fresnel) +
              Vector3d::Constant(0.9 * fresnel) +
              Vector3d::Constant(1.2 * specular(hit.normal, light, view_dir, 80));
        } else if (material == Material::kReflective) {
          const Vector3d reflected = view_dir - 2 * view_dir.dot(hit.normal) * hit.normal;
          const double sky = 0.5 + 0.5 * reflected.z();
          colour = 0.35 * shape->albedo * lambert(hit.normal, light) +
                   Vector3d(0.35, 0.38, 0.45) * sky +
                   Vector3d::Constant(1.5 * specular(hit.normal, light, view_dir, 40));
        }
        for (int c = 0; c < 3; ++c) {
          rgb[u][c] = to_srgb8(colour[c], dither);
          opaque[u][c] = to_srgb8(opaque_colour[c], dither);
        }

        // Sensor.
        double measured = hit.t;
        if (sensor.enabled) {
          const std::uint64_t id_seed = detail::hash(noise_seed, 0xb10b, ids[u]);
          const double blob = detail::value_noise(id_seed, u, v, std::max(4.0, w / 60.0));
          if (material == Material::kTransparent) {
            measured = blob < sensor.transparent_hole_fraction || !behind.any() ? 0.0 : behind.t;
          } else if (material == Material::kReflective) {
            const double facing = -hit.normal.dot(view_dir);
            if (blob < sensor.reflective_hole_fraction || facing > sensor.specular_hole_cosine)
              measured = 0.0;
          }
          if (measured > 0) {
            if (detail::uniform(detail::hash(px, 0xd10)) < sensor.dropout_fraction) {
              measured = 0.0;
            } else {
              measured += sensor.noise_sigma_at_1m * measured * measured *
                          detail::gaussian(detail::hash(px, 0x9a55));
            }
          }
          if (measured > scene.max_range) measured = 0.0;
        }
        raw[u] = static_cast<float>(std::max(0.0, measured));
      }
    }
  });
  return view;
}

cv::Mat render_depth(const Scene& scene, const Camera& camera) {
  const Intrinsics& k = camera.intrinsics;
  cv::Mat depth(k.height, k.width, CV_32FC1);
  const Eigen::Matrix3d rot = camera.world_from_camera.linear();
  const Vector3d origin = camera.world_from_camera.translation();
  tbb::parallel_for(tbb::blocked_range<int>(0, k.height), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v < rows.end(); ++v) {
      auto* out = depth.ptr<float>(v);
      for (int u = 0; u < k.width; ++u) {
        const Hit hit =
            cast(scene, origin, rot * Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1), false);
        out[u] = hit.any() && hit.t <= scene.max_range ? static_cast<float>(hit.t) : 0.0f;
      }
    }
  });
  return depth;
}

}  // namespace hdc::io::synth
