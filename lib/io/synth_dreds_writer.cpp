// Writes a synthetic dataset in the DREDS or STD on-disk layout (see io/synth.h, datasets.md).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "io/atomic_file.h"
#include "io/image.h"
#include "io/synth.h"
#include "io/synth_random.h"
#include "io/synth_write_support.h"

namespace hdc::io::synth {
namespace {

namespace fs = std::filesystem;

// One split folder to fill: its --split value, its folder and the STD GT file name.
struct DredsSynthSplit {
  std::string split;
  std::string folder;
  std::string gt_suffix;
};

// The readers' intrinsics (dreds_dataset.cpp), at the size they are defined at.
const Intrinsics kDredsSynthK{446.31, 446.31, 319.5, 179.5, 640, 360};
const Intrinsics kStdSynthK{918.295227050781, 917.5439453125, 639.5, 359.5, 1280, 720};

// DREDS renders the background with (1, 1, 1) in its mask pass: id 255.
constexpr int kDredsBackgroundId = 255;

// meta.txt material codes (the DREDS renderer's material_name_label_pairs): opaque objects
// alternate between the two diffuse codes so that readers see both.
int dreds_material_code(const Shape& shape) {
  switch (shape.material) {
    case Material::kTransparent:
      return 2;
    case Material::kReflective:
      return 3;
    case Material::kOpaque:
      break;
  }
  return shape.id % 2;
}

InstanceMaterial dreds_instance_material(int code) {
  return code == 2   ? InstanceMaterial::kTransparent
         : code == 3 ? InstanceMaterial::kSpecular
                     : InstanceMaterial::kDiffuse;
}

std::string dreds_number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.9g", v);
  return buffer;
}

// meta.txt as the DREDS renderer writes it (each field followed by a space), or the short
// "index label material" form of STD.
std::string dreds_meta_text(const Scene& scene, const Camera& camera, bool short_form,
                            std::vector<Instance>& table) {
  std::string text;
  const Eigen::Isometry3d camera_from_world = camera.world_from_camera.inverse();
  for (const Shape& shape : scene.shapes) {
    Instance inst;
    inst.id = shape.id;
    inst.label = static_cast<int>(shape.type) + 1;
    const int code = dreds_material_code(shape);
    inst.material = dreds_instance_material(code);
    const std::string id = std::to_string(inst.id), label = std::to_string(inst.label);
    if (short_form) {
      text += id + " " + label + " " + std::to_string(code) + "\n";
    } else {
      static const char* const kTypeNames[] = {"box", "cylinder", "sphere"};
      inst.name = std::string(kTypeNames[static_cast<int>(shape.type)]) + "_" + id;
      const Eigen::Isometry3d object = camera_from_world * Eigen::Translation3d(shape.center) *
                                       Eigen::AngleAxisd(shape.yaw, Eigen::Vector3d::UnitZ());
      const Eigen::Quaterniond q(object.linear());
      const Eigen::Vector3d t = object.translation();
      text += id + " " + label + " " + kTypeNames[static_cast<int>(shape.type)] + " " + inst.name +
              " 1 " + std::to_string(code) + " ";
      for (const double v : {q.x(), q.y(), q.z(), q.w(), t.x(), t.y(), t.z()})
        text += dreds_number(v) + " ";
      text += "\n";
    }
    table.push_back(inst);
  }
  return text;
}

// Region = transparent and specular instances, as the reader derives it.
cv::Mat dreds_synth_region(const cv::Mat& ids, const std::vector<Instance>& table) {
  cv::Mat mask(ids.size(), CV_8UC1, cv::Scalar(0));
  for (const Instance& inst : table) {
    if (inst.material != InstanceMaterial::kTransparent &&
        inst.material != InstanceMaterial::kSpecular)
      continue;
    mask.setTo(255, ids == inst.id);
  }
  return mask;
}

// Pixels without depth become `value` in the stored file (NaN, +Inf); returns how many.
std::size_t dreds_fill_empty(cv::Mat& stored, float value) {
  std::size_t n = 0;
  for (int y = 0; y < stored.rows; ++y)
    for (int x = 0; x < stored.cols; ++x)
      if (stored.at<float>(y, x) <= 0.0f) {
        stored.at<float>(y, x) = value;
        ++n;
      }
  return n;
}

SynthSummary write_dreds_like(const fs::path& out, const SynthOptions& options,
                              const FrameCallback& on_frame, bool dreds) {
  detail::check_options(options, out);
  const std::vector<DredsSynthSplit> splits =
      dreds ? std::vector<DredsSynthSplit>{{"catknown-train", "DREDS-CatKnown/train", ""},
                                           {"catknown-val", "DREDS-CatKnown/val", ""},
                                           {"catknown-test", "DREDS-CatKnown/test", ""},
                                           {"catnovel", "DREDS-CatNovel", ""}}
            : std::vector<DredsSynthSplit>{{"catknown", "STD-CatKnown", "_gt_depth.exr"},
                                           {"catnovel", "STD-CatNovel", "_depth_0.exr"}};
  const Intrinsics k = (dreds ? kDredsSynthK : kStdSynthK).scaled_to(options.width, options.height);
  SynthSummary summary;
  int scene_number = 0;
  for (const DredsSynthSplit& split : splits) {
    std::vector<std::string> split_ids;
    for (int s = 0; s < options.scenes; ++s, ++scene_number) {
      char name[32];
      if (dreds)
        std::snprintf(name, sizeof name, "%05d", scene_number);
      else if (split.split == "catknown")
        std::snprintf(name, sizeof name, "test_%d", s);
      else
        std::snprintf(name, sizeof name, "test_novel_%d-1", s);
      const std::uint64_t scene_seed = detail::hash(options.seed, dreds ? 0xd4ed5 : 0x57d,
                                                    static_cast<std::uint64_t>(scene_number));
      const Scene scene = random_scene(scene_seed);
      const fs::path dir = out / split.folder / name;
      for (int p = 0; p < options.perspectives; ++p) {
        const Camera camera = orbit_camera(k, scene_seed, p, options.perspectives);
        const RenderedView view =
            render_view(scene, camera, {}, detail::hash(scene_seed, static_cast<std::uint64_t>(p)));
        char prefix_buffer[16];
        std::snprintf(prefix_buffer, sizeof prefix_buffer, "%04d", p);
        const std::string prefix = prefix_buffer;
        Frame frame = view.frame;
        frame.id = std::string(name) + "/" + prefix;
        frame.dataset = dreds ? "dreds" : "std";
        frame.camera = dreds ? "synthetic" : "d415";
        frame.scene_type = dreds ? "synthetic" : "real";
        frame.intrinsics = k;

        // Instance map: the renderer's object ids, the background as each dataset stores it.
        cv::Mat ids;
        view.object_ids.convertTo(ids, CV_32S);
        if (dreds) ids.setTo(kDredsBackgroundId, view.object_ids == 0);
        frame.instances = ids;
        const std::string meta =
            dreds_meta_text(scene, camera, /*short_form=*/!dreds, frame.instance_table);
        frame.mask = dreds_synth_region(frame.instances, frame.instance_table);

        // Float32 EXR keeps the rendered metres as they are; odd frames store the pixels
        // without depth as NaN (GT) and +Inf (input), which the reader turns back into 0.
        cv::Mat raw = view.frame.raw_depth.clone(), gt = view.frame.gt_depth.clone();
        frame.raw_depth = raw.clone();
        frame.gt_depth = gt.clone();
        frame.raw_non_finite = frame.gt_non_finite = 0;
        if (p % 2 == 1) {
          frame.raw_non_finite = dreds_fill_empty(raw, std::numeric_limits<float>::infinity());
          frame.gt_non_finite = dreds_fill_empty(gt, std::numeric_limits<float>::quiet_NaN());
        }

        const std::string stem = (dir / prefix).string();
        write_rgb(stem + "_color.png", frame.rgb);
        write_depth_exr(stem + (dreds ? "_simDepthImage.exr" : "_depth_415.exr"), raw);
        write_depth_exr(stem + (dreds ? "_depth_120.exr" : split.gt_suffix), gt);
        if (dreds) {
          // R = id / 255 as a float32 quotient, G = B = 0 (the renderer's mask materials).
          cv::Mat stored(ids.size(), CV_32FC3, cv::Scalar(0, 0, 0));
          for (int y = 0; y < ids.rows; ++y)
            for (int x = 0; x < ids.cols; ++x)
              stored.at<cv::Vec3f>(y, x)[0] =
                  static_cast<float>(ids.at<std::int32_t>(y, x)) / 255.0f;
          write_exr_rgb(stem + "_mask.exr", stored);
        } else {
          cv::Mat stored;
          ids.convertTo(stored, CV_8U);
          write_mask(stem + "_mask.png", stored);
        }
        write_file_atomically(stem + "_meta.txt", meta);
        split_ids.push_back(frame.id);
        if (on_frame) on_frame(frame);
      }
    }
    // The reader's order: its colour files' paths, sorted ("test_10" before "test_2").
    std::sort(split_ids.begin(), split_ids.end(), [](const std::string& a, const std::string& b) {
      return a + "_color.png" < b + "_color.png";
    });
    summary.frame_ids.insert(summary.frame_ids.end(), split_ids.begin(), split_ids.end());
  }
  return summary;
}

}  // namespace

SynthSummary write_dreds(const fs::path& out, const SynthOptions& options,
                         const FrameCallback& on_frame) {
  return write_dreds_like(out, options, on_frame, /*dreds=*/true);
}

SynthSummary write_std(const fs::path& out, const SynthOptions& options,
                       const FrameCallback& on_frame) {
  return write_dreds_like(out, options, on_frame, /*dreds=*/false);
}

}  // namespace hdc::io::synth
