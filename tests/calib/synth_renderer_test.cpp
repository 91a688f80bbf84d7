// Injected errors on frames from the project's renderer (io/synth.h): a random tabletop scene
// with transparent and reflective objects and the simulated sensor, the raw depth re-rendered
// from a displaced camera, the colour image from a camera with a moved principal point.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <numbers>

#include "calib/frame_alignment.h"
#include "io/synth.h"

namespace hdc::calib {
namespace {

struct SynthFrame {
  io::synth::Scene scene;
  io::synth::Camera camera;
  io::synth::RenderedView view;
};

// A scene with enough opaque relief outside the mask to observe all 7 depth parameters (random
// scenes can be a table with only transparent objects: a plane, which is `insufficient`).
io::synth::Scene relief_scene(std::uint64_t seed) {
  io::synth::Scene scene = io::synth::random_scene(seed);
  auto box = [](Eigen::Vector3d centre, Eigen::Vector3d half, double yaw, int id) {
    io::synth::Shape s;
    s.type = io::synth::ShapeType::kBox;
    s.material = io::synth::Material::kOpaque;
    s.center = centre;
    s.half_extents = half;
    s.yaw = yaw;
    s.albedo = Eigen::Vector3d(0.2 + 0.1 * id, 0.5, 0.8 - 0.1 * id);
    s.id = id;
    return s;
  };
  int id = 100;
  scene.shapes.push_back(box({-0.25, -0.18, 0.06}, {0.05, 0.04, 0.06}, 0.4, id++));
  scene.shapes.push_back(box({0.25, 0.18, 0.08}, {0.04, 0.05, 0.08}, -0.3, id++));
  scene.shapes.push_back(box({0.25, -0.18, 0.05}, {0.05, 0.05, 0.05}, 0.9, id++));
  scene.shapes.push_back(box({-0.25, 0.18, 0.07}, {0.06, 0.03, 0.07}, 0.2, id++));
  return scene;
}

SynthFrame render(std::uint64_t seed) {
  SynthFrame f;
  f.scene = relief_scene(seed);
  const io::Intrinsics k{615.0, 615.0, 319.6, 240.3, 640, 480};
  f.camera = io::synth::orbit_camera(k, seed, 0, 4);
  f.view = io::synth::render_view(f.scene, f.camera, {}, seed);
  return f;
}

TEST(CalibSynthFrames, RecoversRawCameraMotion) {
  SynthFrame f = render(7);
  // Raw camera = GT camera moved by (R, t) in its own frame.
  const Eigen::Vector3d axis = Eigen::Vector3d(0.2, 0.9, -0.4).normalized();
  const Eigen::Vector3d t(0.010, -0.005, 0.0045);
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.linear() = Eigen::AngleAxisd(1.5 * std::numbers::pi / 180.0, axis).toRotationMatrix();
  motion.translation() = t;
  io::synth::Camera raw_camera = f.camera;
  raw_camera.world_from_camera = f.camera.world_from_camera * motion;
  io::Frame frame = f.view.frame;
  frame.raw_depth = io::synth::render_depth(f.scene, raw_camera);
  const DepthAlignment a =
      align_depth_to_depth(frame.raw_depth, frame.gt_depth, frame.mask, frame.intrinsics);
  std::cout << "injected 1.5 deg, " << t.norm() * 1000 << " mm; recovered " << a.rotation_deg
            << " deg, " << a.translation_mm << " mm (" << a.translation_m[0] * 1000 << ", "
            << a.translation_m[1] * 1000 << ", " << a.translation_m[2] * 1000 << "), scale "
            << a.scale << ", conditioning " << a.conditioning << ", rms " << a.rms_before_mm
            << " -> " << a.rms_after_mm << " mm\n";
  ASSERT_EQ(a.status, CheckStatus::ok) << a.reason;
  EXPECT_NEAR(a.rotation_deg, 1.5, 0.1);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a.translation_m[i], t[i], 0.001) << i;
  EXPECT_NEAR(a.scale, 1.0, 0.002);
}

TEST(CalibSynthFrames, RecoversDepthScaleAndFlagsUnitErrors) {
  const SynthFrame f = render(11);
  for (const double scale : {1.02, 4.0, 0.25}) {
    io::Frame frame = f.view.frame;
    // A fresh buffer: assigning the expression would write into the one f.view shares.
    frame.raw_depth = cv::Mat(f.view.frame.raw_depth / scale);  // gt ~= scale * raw
    const FrameAlignment a = check_frame(frame);
    std::cout << "injected scale " << scale << ": recovered " << a.depth.scale << ", conditioning "
              << a.depth.conditioning << ", status " << to_string(a.status) << "\n";
    ASSERT_EQ(a.depth.status, CheckStatus::ok) << a.depth.reason;
    EXPECT_NEAR(a.depth.scale, scale, 0.002 * scale);
    EXPECT_EQ(a.status, CheckStatus::flagged);
  }
}

TEST(CalibSynthFrames, RecoversRgbShift) {
  SynthFrame f = render(5);
  io::synth::Camera shifted = f.camera;
  shifted.intrinsics.cx += 3.0;
  shifted.intrinsics.cy -= 2.0;
  io::Frame frame = f.view.frame;
  frame.rgb = io::synth::render_view(f.scene, shifted, {}, 5).frame.rgb;
  const FrameAlignment a = check_frame(frame);
  std::cout << "injected (3, -2); rgb-to-depth (" << a.rgb_to_depth.dx_px << ", "
            << a.rgb_to_depth.dy_px << ") " << to_string(a.rgb_to_depth.status) << ", rgb-to-mask ("
            << a.rgb_to_mask.dx_px << ", " << a.rgb_to_mask.dy_px << ") "
            << to_string(a.rgb_to_mask.status) << "\n";
  ASSERT_EQ(a.rgb_to_mask.status, CheckStatus::ok) << a.rgb_to_mask.reason;
  EXPECT_NEAR(a.rgb_to_mask.dx_px, 3.0, 0.3);
  EXPECT_NEAR(a.rgb_to_mask.dy_px, -2.0, 0.3);
  EXPECT_EQ(a.status, CheckStatus::flagged);
}

TEST(CalibSynthFrames, AlignedFrameIsOk) {
  const SynthFrame f = render(3);
  const FrameAlignment a = check_frame(f.view.frame);
  std::cout << to_string(a.status) << ": conditioning " << a.depth.conditioning << " rot "
            << a.depth.rotation_deg << " deg, trans " << a.depth.translation_mm << " mm, scale "
            << a.depth.scale << ", rgb (" << a.rgb_to_depth.dx_px << ", " << a.rgb_to_depth.dy_px
            << "), mask (" << a.rgb_to_mask.dx_px << ", " << a.rgb_to_mask.dy_px << ")\n";
  for (const auto& r : a.reasons) std::cout << "  " << r << "\n";
  ASSERT_EQ(a.depth.status, CheckStatus::ok) << a.depth.reason;
  EXPECT_LT(a.depth.rotation_deg, 0.1);
  EXPECT_LT(a.depth.translation_mm, 1.0);
  EXPECT_NEAR(a.depth.scale, 1.0, 0.002);
  EXPECT_EQ(a.status, CheckStatus::ok);
}

// lib/io's ray-shape intersection (the one the calib test renderer uses): a yawed box is hit on
// the face towards the ray, with the face's outward normal; a ray past it misses.
TEST(SynthIntersect, BoxFaceAndNormal) {
  io::synth::Shape box;
  box.type = io::synth::ShapeType::kBox;
  box.center = {0.0, 0.0, 0.1};
  box.half_extents = {0.05, 0.05, 0.1};
  box.yaw = std::numbers::pi / 2;  // a quarter turn: the same box
  double t = 0.0;
  Eigen::Vector3d n;
  ASSERT_TRUE(io::synth::intersect(box, {0.0, 0.0, 1.0}, {0.0, 0.0, -1.0}, &t, &n));
  EXPECT_NEAR(t, 0.8, 1e-12);
  EXPECT_NEAR((n - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
  ASSERT_TRUE(io::synth::intersect(box, {-1.0, 0.01, 0.1}, {1.0, 0.0, 0.0}, &t, &n));
  EXPECT_NEAR(t, 0.95, 1e-12);
  EXPECT_NEAR((n + Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-12);
  EXPECT_FALSE(io::synth::intersect(box, {-1.0, 0.2, 0.1}, {1.0, 0.0, 0.0}, &t, &n));
}

}  // namespace
}  // namespace hdc::calib
