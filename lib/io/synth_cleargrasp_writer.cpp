// Writes a synthetic dataset in the ClearGrasp on-disk layout (see io/synth.h, datasets.md).
#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "io/atomic_file.h"
#include "io/image.h"
#include "io/synth.h"
#include "io/synth_random.h"
#include "io/synth_write_support.h"

namespace hdc::io::synth {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct RealFolder {
  std::string subset;  // e.g. "real-val/d435"
  std::string camera;
  Intrinsics full;  // camera_intrinsics.yaml values (at 1280x720)
};

// D435 values are those of the released real-val/d435 YAML; the D415 values are plausible
// synthetic ones (the released D415 file was not available to check).
const RealFolder kRealFolders[] = {
    {"real-test/d415", "d415", {925.0, 925.0, 639.5, 356.0, 1280, 720}},
    {"real-test/d435", "d435", {921.0, 921.0, 642.0, 359.0, 1280, 720}},
    {"real-val/d435", "d435", {921.0, 921.0, 642.0, 359.0, 1280, 720}},
};

const char* const kSyntheticFolders[] = {"synthetic-test/star-bath-bomb-test",
                                         "synthetic-val/cup-with-waves-val",
                                         "synthetic-val/square-plastic-bottle-val"};

// Field of view of the released synthetic renders (1920x1080).
constexpr double kFovX = 1.2112585306167603;
constexpr double kFovY = 0.7428327202796936;

std::string yaml_text(const RealFolder& f) {
  char buffer[512];
  std::snprintf(buffer, sizeof buffer,
                "# Camera Intrinsic Parameters\n"
                "camera_name: '%s'\n"
                "xres: %d           # Image Width\n"
                "yres: %d           # Image Height\n"
                "fx: %.17g             # Focal length in pixels along width\n"
                "fy: %.17g             # Focal length in pixels along height\n"
                "cx: %.17g             # Center of image in pixels along width\n"
                "cy: %.17g              # Center of image in pixels along height\n",
                f.camera == "d415" ? "D415" : "D435", f.full.width, f.full.height, f.full.fx,
                f.full.fy, f.full.cx, f.full.cy);
  return buffer;
}

Frame base_frame(const RenderedView& view, const std::string& id, const std::string& camera,
                 const std::string& scene_type) {
  Frame frame = view.frame;
  frame.id = id;
  frame.dataset = "cleargrasp";
  frame.camera = camera;
  frame.scene_type = scene_type;
  return frame;
}

// NaN where there is no depth: counted and replaced by 0, as the reader reports it.
// The released normals files hold OpenGL camera axes (x right, y up, z towards the viewer;
// measured on the sample frames, io/normals_reader.h): the renderer's OpenCV-axes normals with y
// and z negated. Pixels without a normal stay (0, 0, 0), which the reader treats as none.
cv::Mat opengl_axes(const cv::Mat& normals) {
  cv::Mat out;
  cv::multiply(normals, cv::Scalar(1.0, -1.0, -1.0), out);
  return out;
}

void count_non_finite(cv::Mat& depth, std::size_t& count) {
  count = 0;
  for (int y = 0; y < depth.rows; ++y)
    for (int x = 0; x < depth.cols; ++x)
      if (!std::isfinite(depth.at<float>(y, x))) {
        ++count;
        depth.at<float>(y, x) = 0.0f;
      }
}

void write_real(const fs::path& out, const RealFolder& folder, int folder_index,
                const SynthOptions& o, const FrameCallback& on_frame, SynthSummary& summary) {
  const fs::path dir = out / folder.subset;
  write_file_atomically(dir / "camera_intrinsics.yaml", yaml_text(folder));
  const Intrinsics k = folder.full.scaled_to(o.width, o.height);
  for (int s = 0; s < o.scenes; ++s) {
    const std::uint64_t scene_seed = detail::hash(
        o.seed, 0xc1ea, static_cast<std::uint64_t>(folder_index), static_cast<std::uint64_t>(s));
    const Scene scene = random_scene(scene_seed);
    for (int p = 0; p < o.perspectives; ++p) {
      const int n = s * o.perspectives + p;
      const std::string number = detail::frame_number(n);
      const RenderedView view = render_view(scene, orbit_camera(k, scene_seed, p, o.perspectives),
                                            {}, detail::hash(scene_seed, 0x9e, p));
      Frame frame = base_frame(view, folder.subset + "/" + number, folder.camera, "real");
      frame.intrinsics = k;
      // GT pixels without depth: NaN in odd frames, 0 in even ones (as in the release).
      cv::Mat gt = view.frame.gt_depth.clone();
      if (n % 2 == 1) gt.setTo(std::numeric_limits<float>::quiet_NaN(), gt == 0);
      const cv::Mat raw = detail::quantise_half(view.frame.raw_depth);
      gt = detail::quantise_half(gt);
      write_rgb(dir / (number + "-transparent-rgb-img.jpg"), view.frame.rgb);
      write_rgb(dir / (number + "-opaque-rgb-img.jpg"), view.opaque_rgb);
      write_depth_exr(dir / (number + "-transparent-depth-img.exr"), raw, true);
      write_depth_exr(dir / (number + "-opaque-depth-img.exr"), gt, true);
      write_mask(dir / (number + "-mask.png"), view.frame.mask);
      write_exr_rgb(dir / (number + "-normals.exr"), opengl_axes(view.normals));
      frame.raw_depth = raw;
      frame.gt_depth = gt;
      count_non_finite(frame.gt_depth, frame.gt_non_finite);
      count_non_finite(frame.raw_depth, frame.raw_non_finite);
      summary.frame_ids.push_back(frame.id);
      if (on_frame) on_frame(frame);
    }
  }
}

void write_synthetic(const fs::path& out, const std::string& subset, int folder_index,
                     const SynthOptions& o, const FrameCallback& on_frame, SynthSummary& summary) {
  const fs::path dir = out / subset;
  const Intrinsics k{(o.width / 2.0) / std::tan(kFovX / 2.0),
                     (o.height / 2.0) / std::tan(kFovY / 2.0),
                     o.width / 2.0,
                     o.height / 2.0,
                     o.width,
                     o.height};
  for (int s = 0; s < o.scenes; ++s) {
    const std::uint64_t scene_seed = detail::hash(
        o.seed, 0x5e7, static_cast<std::uint64_t>(folder_index), static_cast<std::uint64_t>(s));
    const Scene scene = random_scene(scene_seed);
    for (int p = 0; p < o.perspectives; ++p) {
      const int n = s * o.perspectives + p;
      const std::string number = detail::frame_number(n);
      const Camera camera = orbit_camera(k, scene_seed, p, o.perspectives);
      const RenderedView view = render_view(scene, camera, {}, detail::hash(scene_seed, 0x9f, p));
      Frame frame = base_frame(view, subset + "/" + number, "synthetic", "synthetic");
      frame.intrinsics = k;
      frame.gt_depth = detail::quantise_half(view.frame.gt_depth);
      frame.raw_depth = frame.gt_depth.clone();
      frame.raw_depth.setTo(0.0f, frame.mask);

      write_rgb(dir / "rgb-imgs" / (number + "-rgb.jpg"), view.frame.rgb);
      write_depth_exr(dir / "depth-imgs-rectified" / (number + "-depth-rectified.exr"),
                      frame.gt_depth, true);
      write_mask(dir / "segmentation-masks" / (number + "-segmentation-mask.png"), frame.mask);
      write_exr_rgb(dir / "camera-normals" / (number + "-cameraNormals.exr"),
                    opengl_axes(view.normals), true);
      cv::Mat outline;
      cv::morphologyEx(frame.mask, outline, cv::MORPH_GRADIENT, cv::Mat::ones(3, 3, CV_8U));
      write_mask(dir / "outlines" / (number + "-outlineSegmentation.png"), outline);
      cv::Mat ids;
      view.object_ids.convertTo(ids, CV_32F);
      cv::Mat id_planes[] = {ids, ids, ids};
      cv::Mat ids3;
      cv::merge(id_planes, 3, ids3);
      write_exr_rgb(dir / "variant-masks" / (number + "-variantMasks.exr"), ids3, true);

      json pose = json::array();
      const Eigen::Matrix4d m = camera.world_from_camera.matrix();
      for (int r = 0; r < 4; ++r) pose.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
      json variants = json::object();
      for (const Shape& shape : scene.shapes)
        if (shape.material != Material::kOpaque)
          variants[std::to_string(100 + shape.id)] = {{"instance_number", shape.id}};
      const json meta = {
          {"camera",
           {{"field_of_view", {{"x_axis_rads", kFovX}, {"y_axis_rads", kFovY}}},
            {"world_pose", {{"matrix_4x4", pose}}},
            {"note", "synthetic (hdc-eval synth); world_pose is world_from_camera, OpenCV axes"}}},
          {"image", {{"width_px", o.width}, {"height_px", o.height}}},
          {"variants", {{"masks_and_poses_by_pixel_value", variants}}}};
      write_file_atomically(dir / "json-files" / (number + "-masks.json"), meta.dump() + "\n");
      summary.frame_ids.push_back(frame.id);
      if (on_frame) on_frame(frame);
    }
  }
}

}  // namespace

SynthSummary write_cleargrasp(const fs::path& out, const SynthOptions& options,
                              const FrameCallback& on_frame) {
  detail::check_options(options, out);
  SynthSummary summary;
  // Subsets in the order the reader lists frames (sorted ids).
  int index = 0;
  for (const RealFolder& folder : kRealFolders)
    write_real(out, folder, index++, options, on_frame, summary);
  for (const char* subset : kSyntheticFolders)
    write_synthetic(out, subset, index++, options, on_frame, summary);
  std::sort(summary.frame_ids.begin(), summary.frame_ids.end());
  return summary;
}

}  // namespace hdc::io::synth
