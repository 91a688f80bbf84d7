// The synthetic renderer's geometry, and the layout writers read back through the real readers.
#include "io/synth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "io/dataset.h"
#include "io/error.h"
#include "io/npy.h"
#include "support/error_of.h"
#include "support/test_support.h"

namespace hdc::io {
namespace {

using hdc::test::TempDir;
using namespace hdc::io::synth;

const Intrinsics kSmall{200.0, 210.0, 79.5, 59.5, 160, 120};

TEST(SynthRenderer, SphereDepthMatchesGeometry) {
  Scene scene;
  Shape sphere;
  sphere.type = ShapeType::kSphere;
  sphere.material = Material::kOpaque;
  sphere.center = {0.1, -0.05, 0.04};
  sphere.half_extents = Eigen::Vector3d::Constant(0.04);
  scene.shapes.push_back(sphere);
  // Straight down from 0.5 m above the sphere centre.
  const Camera camera = Camera::look_at(kSmall, {0.1, -0.05, 0.54}, {0.1, -0.05, 0.0});
  SensorModel ideal;
  ideal.enabled = false;
  const RenderedView view = render_view(scene, camera, ideal, 7);
  const Frame& f = view.frame;
  ASSERT_EQ(f.gt_depth.size(), cv::Size(160, 120));
  // The sphere's nearest point is 0.46 m in front of the camera, on the principal ray.
  EXPECT_NEAR(f.gt_depth.at<float>(60, 80), 0.46, 2e-3);
  // At the principal point exactly: evaluate with sub-pixel-free geometry at (cx, cy) pixel
  // neighbours; the table around the sphere is at 0.54 m.
  EXPECT_NEAR(f.gt_depth.at<float>(2, 2), 0.54, 1e-6);
  // Silhouette radius: r_px = f * r / sqrt(d^2 - r^2) with d = 0.5 m.
  const double r_px = 200.0 * 0.04 / std::sqrt(0.5 * 0.5 - 0.04 * 0.04);
  const int edge = static_cast<int>(std::floor(79.5 + r_px));
  EXPECT_EQ(view.object_ids.at<std::uint16_t>(60, edge - 1), 1);
  EXPECT_EQ(view.object_ids.at<std::uint16_t>(60, edge + 2), 0);
  // Ideal sensor: raw = GT; an opaque object is not in the mask.
  EXPECT_EQ(cv::norm(f.raw_depth, f.gt_depth, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::countNonZero(f.mask), 0);
  // Normal at the top of the sphere points back at the camera (camera -z).
  const cv::Vec3f n = view.normals.at<cv::Vec3f>(60, 80);
  EXPECT_NEAR(n[2], -1.0, 1e-2);
  // The cheap depth renderer agrees.
  EXPECT_EQ(cv::norm(render_depth(scene, camera), f.gt_depth, cv::NORM_INF), 0.0);
}

TEST(SynthRenderer, ProjectsWorldPointsWithTheIntrinsics) {
  Scene scene;  // table only
  const Camera camera = orbit_camera(kSmall, 3, 0, 4);
  const cv::Mat depth = render_depth(scene, camera);
  // Back-project a pixel with its depth, move to world: the point lies on the table (z = 0).
  for (const cv::Point px : {cv::Point(10, 100), cv::Point(80, 60), cv::Point(150, 110)}) {
    const double z = depth.at<float>(px);
    ASSERT_GT(z, 0.0);
    const Eigen::Vector3d p_cam((px.x - kSmall.cx) / kSmall.fx * z,
                                (px.y - kSmall.cy) / kSmall.fy * z, z);
    const Eigen::Vector3d p_world = camera.world_from_camera * p_cam;
    EXPECT_NEAR(p_world.z(), 0.0, 1e-6);
  }
}

TEST(SynthRenderer, SensorModelBreaksTransparentAndReflectiveDepth) {
  const Scene scene = random_scene(11);
  ASSERT_GE(scene.shapes.size(), 3u);
  EXPECT_EQ(scene.shapes[0].material, Material::kTransparent);
  EXPECT_EQ(scene.shapes[1].material, Material::kReflective);
  const Camera camera = orbit_camera({400, 400, 159.5, 119.5, 320, 240}, 11, 0, 3);
  const RenderedView view = render_view(scene, camera, {}, 5);
  const Frame& f = view.frame;
  long long masked = 0, holes = 0, wrong = 0, opaque = 0, opaque_ok = 0;
  for (int y = 0; y < f.gt_depth.rows; ++y)
    for (int x = 0; x < f.gt_depth.cols; ++x) {
      const float gt = f.gt_depth.at<float>(y, x), raw = f.raw_depth.at<float>(y, x);
      if (f.mask.at<std::uint8_t>(y, x)) {
        ++masked;
        if (raw == 0)
          ++holes;
        else if (std::abs(raw - gt) > 0.01)
          ++wrong;
      } else if (gt > 0) {
        ++opaque;
        if (raw > 0 && std::abs(raw - gt) < 0.01) ++opaque_ok;
      }
    }
  ASSERT_GT(masked, 500);
  EXPECT_GT(holes, masked / 10);
  EXPECT_GT(wrong, masked / 20) << "see-through depth on transparent objects";
  EXPECT_GT(opaque_ok, opaque * 95 / 100);
  // The RGB differs between the transparent view and the opaque twin only on the objects.
  cv::Mat diff;
  cv::absdiff(f.rgb, view.opaque_rgb, diff);
  cv::Mat grey;
  cv::extractChannel(diff, grey, 0);
  cv::Mat outside = grey.clone();
  outside.setTo(0, f.mask);
  EXPECT_EQ(cv::countNonZero(outside), 0);
  EXPECT_GT(cv::countNonZero(grey), static_cast<int>(masked / 4));
}

TEST(SynthRenderer, DeterministicForASeed) {
  const Scene a = random_scene(5), b = random_scene(5), c = random_scene(6);
  const Camera cam = orbit_camera(kSmall, 5, 1, 3);
  const RenderedView va = render_view(a, cam, {}, 9), vb = render_view(b, cam, {}, 9);
  EXPECT_EQ(cv::norm(va.frame.rgb, vb.frame.rgb, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(va.frame.raw_depth, vb.frame.raw_depth, cv::NORM_INF), 0.0);
  const RenderedView vc = render_view(c, cam, {}, 9);
  EXPECT_GT(cv::norm(va.frame.gt_depth, vc.frame.gt_depth, cv::NORM_INF), 0.0);
}

void expect_same_frame(const Frame& written, const Frame& read, double depth_tol) {
  SCOPED_TRACE(written.id);
  EXPECT_EQ(read.id, written.id);
  EXPECT_EQ(read.camera, written.camera);
  EXPECT_EQ(read.scene_type, written.scene_type);
  EXPECT_EQ(read.dataset, written.dataset);
  ASSERT_EQ(read.rgb.size(), written.rgb.size());
  EXPECT_LE(cv::norm(read.raw_depth, written.raw_depth, cv::NORM_INF), depth_tol);
  EXPECT_LE(cv::norm(read.gt_depth, written.gt_depth, cv::NORM_INF), depth_tol);
  EXPECT_EQ(cv::norm(read.mask, written.mask, cv::NORM_INF), 0.0);
  EXPECT_EQ(read.gt_non_finite, written.gt_non_finite);
  EXPECT_DOUBLE_EQ(read.intrinsics.fx, written.intrinsics.fx);
  EXPECT_DOUBLE_EQ(read.intrinsics.fy, written.intrinsics.fy);
  EXPECT_DOUBLE_EQ(read.intrinsics.cx, written.intrinsics.cx);
  EXPECT_DOUBLE_EQ(read.intrinsics.cy, written.intrinsics.cy);
  EXPECT_EQ(read.intrinsics.width, read.width());
  EXPECT_EQ(read.intrinsics.height, read.height());
}

TEST(SynthDatasets, TransCgRoundTrip) {
  TempDir dir;
  SynthOptions options;
  options.scenes = 3;
  options.perspectives = 2;
  options.width = 320;
  options.height = 180;
  std::map<std::string, Frame> written;
  const SynthSummary summary =
      write_transcg(dir.path(), options, [&](const Frame& f) { written[f.id] = f; });
  // 3 scenes x 2 perspectives x 2 cameras, scene 2 lacking L515 perspective 0.
  ASSERT_EQ(summary.frame_ids.size(), 11u);
  ASSERT_EQ(written.size(), 11u);

  const auto all = open_dataset({"transcg", dir.path(), "all", "both", {}});
  ASSERT_EQ(all->size(), 11u);
  for (std::size_t i = 0; i < all->size(); ++i) EXPECT_EQ(all->record(i).id, summary.frame_ids[i]);
  // Per scene: D435 list first, then L515.
  EXPECT_EQ(all->record(0).id, "scene1/0/d435");
  EXPECT_EQ(all->record(1).id, "scene1/1/d435");
  EXPECT_EQ(all->record(2).id, "scene1/0/l515");
  EXPECT_EQ(all->record(6).id, "scene2/1/l515");
  EXPECT_FALSE(all->find("scene2/0/l515").has_value());

  const auto test = open_dataset({"transcg", dir.path(), "test", "both", {}});
  EXPECT_EQ(test->size(), 4u);
  EXPECT_EQ(test->record(0).id, "scene3/0/d435");
  EXPECT_EQ(test->record(0).split, "test");
  const auto train_l515 = open_dataset({"transcg", dir.path(), "train", "l515", {}});
  EXPECT_EQ(train_l515->size(), 3u);
  EXPECT_EQ(train_l515->record(0).split, "train");

  for (std::size_t i = 0; i < all->size(); ++i) {
    const Frame read = all->load(i);
    const Frame& w = written.at(read.id);
    // uint16 depth: the writer's decoded values are what the reader decodes, to float rounding.
    expect_same_frame(w, read, 1e-6);
    EXPECT_EQ(cv::norm(read.rgb, w.rgb, cv::NORM_INF), 0.0) << "PNG RGB is lossless";
  }
  // Units: D435 stores millimetres, L515 quarter millimetres.
  const Frame d435 = all->load("scene1/0/d435"), l515 = all->load("scene1/0/l515");
  double min_step_d435 = 1, min_step_l515 = 1;
  for (int x = 1; x < d435.gt_depth.cols; ++x) {
    const double a = d435.gt_depth.at<float>(90, x) - d435.gt_depth.at<float>(90, x - 1);
    const double b = l515.gt_depth.at<float>(90, x) - l515.gt_depth.at<float>(90, x - 1);
    if (std::abs(a) > 1e-7) min_step_d435 = std::min(min_step_d435, std::abs(a));
    if (std::abs(b) > 1e-7) min_step_l515 = std::min(min_step_l515, std::abs(b));
  }
  EXPECT_NEAR(min_step_d435, 0.001, 1e-6);
  EXPECT_NEAR(min_step_l515, 0.00025, 1e-6);
  // Intrinsics: the .npy holds full-resolution (1280x720) values; frames get them scaled.
  const std::vector<double> k = read_npy_f64(dir / "camera_intrinsics/1-camIntrinsics-D435.npy");
  EXPECT_DOUBLE_EQ(k[0], 927.17);
  EXPECT_DOUBLE_EQ(d435.intrinsics.fx, 927.17 * 320 / 1280);
  EXPECT_DOUBLE_EQ(d435.intrinsics.cy, 349.62 * 180 / 720);
  EXPECT_DOUBLE_EQ(l515.intrinsics.fx, 902.403 * 320 / 1280);
  EXPECT_EQ(d435.scene_type, all->record(0).scene_type);
}

TEST(SynthDatasets, ClearGraspRoundTrip) {
  TempDir dir;
  SynthOptions options;
  options.scenes = 1;
  options.perspectives = 2;
  options.width = 256;
  options.height = 144;
  std::map<std::string, Frame> written;
  const SynthSummary summary =
      write_cleargrasp(dir.path(), options, [&](const Frame& f) { written[f.id] = f; });
  ASSERT_EQ(summary.frame_ids.size(), 12u);
  const auto all = open_dataset({"cleargrasp", dir.path(), {}, {}, {}});
  ASSERT_EQ(all->size(), 12u);
  for (std::size_t i = 0; i < all->size(); ++i) EXPECT_EQ(all->record(i).id, summary.frame_ids[i]);
  EXPECT_TRUE(all->find("real-val/d435/000000001").has_value());
  EXPECT_TRUE(all->find("synthetic-val/square-plastic-bottle-val/000000000").has_value());
  EXPECT_EQ(open_dataset({"cleargrasp", dir.path(), {}, {}, {"real-test"}})->size(), 4u);
  EXPECT_EQ(open_dataset({"cleargrasp", dir.path(), {}, {}, {"synthetic-val"}})->size(), 4u);

  std::size_t nan_frames = 0;
  for (std::size_t i = 0; i < all->size(); ++i) {
    const Frame read = all->load(i);
    const Frame& w = written.at(read.id);
    expect_same_frame(w, read, 0.0);  // half floats are stored exactly as quantised
    // JPEG RGB is lossy.
    cv::Mat diff;
    cv::absdiff(read.rgb, w.rgb, diff);
    EXPECT_LT(cv::mean(diff)[0], 4.0) << read.id;
    if (read.gt_non_finite > 0) ++nan_frames;
    if (read.scene_type == "synthetic") {
      cv::Mat raw_in_mask = cv::Mat::zeros(read.raw_depth.size(), CV_32FC1);
      read.raw_depth.copyTo(raw_in_mask, read.mask);
      EXPECT_EQ(cv::countNonZero(raw_in_mask), 0) << "input = GT with the mask deleted";
    }
  }
  EXPECT_GE(nan_frames, 1u) << "odd real frames mark no-depth GT pixels with NaN";
  // Real intrinsics: YAML at 1280x720 scaled to 256x144.
  const Frame real = all->load("real-val/d435/000000000");
  EXPECT_DOUBLE_EQ(real.intrinsics.fx, 921.0 * 256 / 1280);
  EXPECT_DOUBLE_EQ(real.intrinsics.cx, 642.0 * 256 / 1280);
  EXPECT_DOUBLE_EQ(real.intrinsics.cy, 359.0 * 144 / 720);
  // Synthetic intrinsics: from the field of view.
  const Frame syn = all->load("synthetic-val/cup-with-waves-val/000000000");
  EXPECT_NEAR(syn.intrinsics.fx, 128.0 / std::tan(1.2112585306167603 / 2), 1e-9);
  EXPECT_DOUBLE_EQ(syn.intrinsics.cx, 128.0);
}

std::string file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(SynthDatasets, SameSeedSameBytes) {
  TempDir a, b, c;
  SynthOptions options;
  options.scenes = 1;
  options.perspectives = 1;
  options.width = 96;
  options.height = 54;
  write_transcg(a.path(), options);
  write_transcg(b.path(), options);
  options.seed = 2;
  write_transcg(c.path(), options);
  for (const char* f : {"metadata.json", "scene1/metadata.json", "scene1/0/rgb1.png",
                        "scene1/0/depth2.png", "scene1/0/depth1-gt-mask.png"}) {
    EXPECT_EQ(file_bytes(a / f), file_bytes(b / f)) << f;
  }
  EXPECT_NE(file_bytes(a / "scene1/0/depth1.png"), file_bytes(c / "scene1/0/depth1.png"));
}

// Each frame carries its scene's model_list (the per-object breakdown's groups); a malformed list
// is an error naming the scene's metadata.json and the field; a scene without one lists none.
TEST(SynthDatasets, TransCgFramesCarryTheirSceneObjects) {
  TempDir dir;
  SynthOptions options;
  options.scenes = 2;
  options.perspectives = 1;
  options.width = 96;
  options.height = 54;
  write_transcg(dir.path(), options);
  const auto read_meta = [&](int scene) {
    std::ifstream in(dir / ("scene" + std::to_string(scene) + "/metadata.json"));
    return nlohmann::json::parse(in);
  };
  const auto write_meta = [&](int scene, const nlohmann::json& j) {
    std::ofstream(dir / ("scene" + std::to_string(scene) + "/metadata.json")) << j.dump();
  };
  const auto ds = open_dataset({"transcg", dir.path(), "all", "both", {}});
  std::size_t with_objects = 0;
  for (std::size_t i = 0; i < ds->size(); ++i) {
    const int scene = std::stoi(ds->record(i).id.substr(5));
    std::vector<std::string> expected;
    const nlohmann::json scene_meta = read_meta(scene);  // alive for the loop below
    for (const auto& id : scene_meta["model_list"])
      expected.push_back(std::to_string(id.get<int>()));
    EXPECT_EQ(ds->record(i).objects, expected) << ds->record(i).id;
    EXPECT_EQ(ds->load(i, LoadParts{false}).objects, expected) << ds->record(i).id;
    with_objects += !expected.empty();
  }
  EXPECT_GT(with_objects, 0u);

  nlohmann::json meta = read_meta(1);
  meta["model_list"] = {"7", 3};  // strings and integers both name objects
  write_meta(1, meta);
  EXPECT_EQ(open_dataset({"transcg", dir.path(), "all", "both", {}})->record(0).objects,
            (std::vector<std::string>{"7", "3"}));
  meta.erase("model_list");
  write_meta(1, meta);
  EXPECT_TRUE(open_dataset({"transcg", dir.path(), "all", "both", {}})->record(0).objects.empty());
  for (const nlohmann::json& bad : {nlohmann::json("1 2"), nlohmann::json::array({1, 1}),
                                    nlohmann::json::array({"a b"}), nlohmann::json::array({-1})}) {
    meta["model_list"] = bad;
    write_meta(1, meta);
    const std::string message = hdc::test::error_of<IoError>([&] {
      open_dataset({"transcg", dir.path(), "all", "both", {}});
    });
    EXPECT_NE(message.find("scene1/metadata.json"), std::string::npos) << message;
    EXPECT_NE(message.find("model_list"), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace hdc::io
