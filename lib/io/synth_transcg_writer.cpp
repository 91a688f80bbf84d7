// Writes a synthetic dataset in the TransCG on-disk layout (see io/synth.h, datasets.md).
#include <algorithm>
#include <nlohmann/json.hpp>

#include "io/atomic_file.h"
#include "io/image.h"
#include "io/npy.h"
#include "io/synth.h"
#include "io/synth_random.h"
#include "io/synth_write_support.h"

namespace hdc::io::synth {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct CameraSpec {
  std::string name;
  int index;
  Intrinsics full;  // at 1280x720, as the released .npy files
  double units_per_metre;
  std::uint8_t mask_value;
  std::string intrinsics_file;
  std::string list_key;
};

const CameraSpec kD435{"d435",
                       1,
                       {927.17, 927.37, 651.32, 349.62, 1280, 720},
                       1000.0,
                       255,
                       "1-camIntrinsics-D435.npy",
                       "D435_valid_perspective_list"};
const CameraSpec kL515{"l515",
                       2,
                       {902.403, 902.803, 650.961, 365.441, 1280, 720},
                       4000.0,
                       1,
                       "2-camIntrinsics-L515.npy",
                       "L515_valid_perspective_list"};

void write_intrinsics(const fs::path& path, const Intrinsics& k) {
  const double m[9] = {k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1};
  write_npy_f64(path, {3, 3}, m);
}

}  // namespace

SynthSummary write_transcg(const fs::path& out, const SynthOptions& options,
                           const FrameCallback& on_frame) {
  detail::check_options(options, out);
  const int n = options.scenes, p_count = options.perspectives;
  const int n_test = std::max(1, n - static_cast<int>(std::lround(2.0 * n / 3.0)));
  const int n_train = n - n_test;

  write_intrinsics(out / "camera_intrinsics" / kD435.intrinsics_file, kD435.full);
  write_intrinsics(out / "camera_intrinsics" / kL515.intrinsics_file, kL515.full);

  SynthSummary summary;
  std::vector<std::string> train_ids, test_ids;
  json train = json::array(), test = json::array();
  int train_samples = 0, test_samples = 0;
  for (int s = 1; s <= n; ++s) {
    const bool is_train = s <= n_train;
    const std::uint64_t scene_seed =
        detail::hash(options.seed, 0x7c9, static_cast<std::uint64_t>(s));
    const Scene scene = random_scene(scene_seed);
    const std::string type = scene.shapes.size() >= 5 ? "cluttered" : "isolated";
    const std::string scene_name = "scene" + std::to_string(s);
    const fs::path scene_dir = out / scene_name;

    json lists = json::object();
    std::vector<std::string> ids;
    for (const CameraSpec* cam : {&kD435, &kL515}) {
      json valid = json::array();
      for (int p = 0; p < p_count; ++p)
        if (!(cam == &kL515 && s == 2 && p == 0 && p_count > 1)) valid.push_back(p);
      lists[cam->list_key] = valid;
    }
    for (const CameraSpec* cam : {&kD435, &kL515}) {
      const Intrinsics k = cam->full.scaled_to(options.width, options.height);
      for (const int p : lists[cam->list_key].get<std::vector<int>>()) {
        Camera camera = orbit_camera(k, scene_seed, p, p_count);
        if (cam == &kL515) {
          // The second camera sits 5 cm to the right of the first on the rig.
          camera.world_from_camera.translation() += camera.world_from_camera.linear().col(0) * 0.05;
        }
        const RenderedView view =
            render_view(scene, camera, {},
                        detail::hash(scene_seed, static_cast<std::uint64_t>(p),
                                     static_cast<std::uint64_t>(cam->index)));
        Frame frame = view.frame;
        frame.id = scene_name + "/" + std::to_string(p) + "/" + cam->name;
        frame.dataset = "transcg";
        frame.camera = cam->name;
        frame.scene_type = type;
        frame.intrinsics = k;
        frame.raw_depth = detail::quantise_units(view.frame.raw_depth, cam->units_per_metre);
        // GT: per-pixel minimum of the object render and the raw depth; the raw depth outside.
        cv::Mat gt = frame.raw_depth.clone();
        for (int y = 0; y < gt.rows; ++y)
          for (int x = 0; x < gt.cols; ++x) {
            if (!frame.mask.at<std::uint8_t>(y, x)) continue;
            const float ideal = view.frame.gt_depth.at<float>(y, x);
            const float raw = frame.raw_depth.at<float>(y, x);
            gt.at<float>(y, x) = raw > 0 ? std::min(ideal, raw) : ideal;
          }
        frame.gt_depth = detail::quantise_units(gt, cam->units_per_metre);

        const fs::path dir = scene_dir / std::to_string(p);
        const std::string c = std::to_string(cam->index);
        write_rgb(dir / ("rgb" + c + ".png"), frame.rgb);
        write_depth_png16(dir / ("depth" + c + ".png"), frame.raw_depth, cam->units_per_metre);
        write_depth_png16(dir / ("depth" + c + "-gt.png"), frame.gt_depth, cam->units_per_metre);
        cv::Mat stored_mask = (frame.mask / 255) * cam->mask_value;
        write_mask(dir / ("depth" + c + "-gt-mask.png"), stored_mask);
        // OpenCV reads this file back as nx, ny, nz in array order B, G, R.
        write_rgb(dir / ("depth" + c + "-gt-sn.png"), detail::normals_to_8bit(view.normals, true));
        ids.push_back(frame.id);
        if (on_frame) on_frame(frame);
      }
    }
    json meta = {{"type", type},
                 {"split", is_train ? "train" : "test"},
                 {"model_list", json::array()},
                 {kD435.list_key, lists[kD435.list_key]},
                 {kL515.list_key, lists[kL515.list_key]},
                 {"D435_valid_perspective_num", lists[kD435.list_key].size()},
                 {"L515_valid_perspective_num", lists[kL515.list_key].size()}};
    for (const Shape& shape : scene.shapes) meta["model_list"].push_back(shape.id);
    write_file_atomically(scene_dir / "metadata.json", meta.dump(2) + "\n");
    (is_train ? train : test).push_back(s);
    (is_train ? train_samples : test_samples) += static_cast<int>(ids.size());
    (is_train ? train_ids : test_ids)
        .insert((is_train ? train_ids : test_ids).end(), ids.begin(), ids.end());
  }
  const json root = {
      {"total_scenes", n}, {"perspective_num", p_count},     {"train", train},
      {"test", test},      {"train_samples", train_samples}, {"test_samples", test_samples}};
  write_file_atomically(out / "metadata.json", root.dump(2) + "\n");
  summary.frame_ids = train_ids;
  summary.frame_ids.insert(summary.frame_ids.end(), test_ids.begin(), test_ids.end());
  return summary;
}

}  // namespace hdc::io::synth
