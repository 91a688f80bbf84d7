// Synthetic tabletop scenes with known geometry, for tests, demos and error-injection studies.
//
// Two layers:
//  1. An in-memory ray-casting renderer: a Scene (a finite table plus boxes, cylinders and
//     spheres, each opaque, "transparent" or "reflective") seen by a pinhole Camera gives a
//     RenderedView: an io::Frame (shaded RGB with specular highlights, simulated sensor depth,
//     ideal GT depth, object mask, intrinsics) plus the normals, object ids and the exact camera.
//  2. Dataset writers that store such views in exactly the on-disk layouts of TransCG,
//     ClearGrasp, DREDS and STD (file names, bit depths, units, metadata, intrinsics files), so the
//     dataset readers can be tested end to end (`hdc-eval synth`).
// Everything is deterministic for a seed: randomness comes from hashing (seed, pixel, ...), not
// from a sequential generator, so parallel rendering gives identical bytes.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "io/frame.h"
#include "io/intrinsics.h"

namespace hdc::io::synth {

// World frame: metres, z up; the table top is the plane z = 0, centred on the origin.
enum class ShapeType { kBox, kCylinder, kSphere };

// Opaque: correct sensor depth. Transparent: the sensor mostly sees through (wrong, too far
// depth) or returns nothing. Reflective: partial depth, holes around specular directions.
// Transparent and reflective objects are in the mask.
enum class Material { kOpaque, kTransparent, kReflective };

struct Shape {
  ShapeType type = ShapeType::kBox;
  Material material = Material::kOpaque;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  // Box: half sizes along its own axes. Cylinder (upright, axis z): (radius, radius, half
  // height). Sphere: (radius, radius, radius).
  Eigen::Vector3d half_extents = Eigen::Vector3d::Constant(0.05);
  double yaw = 0.0;                                         // boxes: rotation about z, radians
  Eigen::Vector3d albedo = Eigen::Vector3d::Constant(0.5);  // linear RGB in [0, 1]
  int id = 1;                                               // >= 1; 0 is the table / nothing
};

struct Scene {
  std::vector<Shape> shapes;
  Eigen::Vector2d table_half_size{0.6, 0.45};  // |x| <= 0.6, |y| <= 0.45; beyond: nothing
  double table_tile = 0.06;                    // checkerboard tile size, metres
  Eigen::Vector3d table_albedo_a{0.55, 0.45, 0.35};
  Eigen::Vector3d table_albedo_b{0.75, 0.68, 0.55};
  Eigen::Vector3d background{0.12, 0.13, 0.16};      // colour where a ray hits nothing
  Eigen::Vector3d light_direction{0.3, -0.4, 0.87};  // towards the light (normalised on use)
  double max_range = 3.0;                            // metres; farther surfaces give no depth
};

// Pinhole camera in the OpenCV convention: camera x right, y down, z forward; a point (X, Y, Z)
// in camera coordinates projects to u = fx X / Z + cx, v = fy Y / Z + cy, with integer (u, v) at
// pixel centres. Depth images hold Z (planar depth), not the distance along the ray.
struct Camera {
  Intrinsics intrinsics;
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();

  // A camera at `eye` looking at `target`, with the world z axis pointing up in the image.
  static Camera look_at(const Intrinsics& intrinsics, const Eigen::Vector3d& eye,
                        const Eigen::Vector3d& target);
};

// How the simulated depth sensor fails. All fractions in [0, 1].
struct SensorModel {
  bool enabled = true;                     // false: raw depth = GT depth (an ideal sensor)
  double transparent_hole_fraction = 0.5;  // of transparent pixels with no depth; the rest
                                           // see through to the surface behind (wrong depth)
  double reflective_hole_fraction = 0.3;   // of reflective pixels with no depth (blobs) ...
  double specular_hole_cosine = 0.97;      // ... plus where the surface faces the camera
  double dropout_fraction = 0.004;         // isolated missing pixels on every surface
  double noise_sigma_at_1m = 0.0015;       // Gaussian depth noise, metres, grows with Z^2
};

struct RenderedView {
  // id/dataset/camera/scene_type are left for the caller; rgb CV_8UC3 (R,G,B), raw_depth
  // (sensor model), gt_depth (ideal planar depth, 0 where nothing is within range), mask (255 on
  // transparent and reflective objects) and intrinsics are filled.
  Frame frame;
  cv::Mat normals;     // CV_32FC3 unit normals (x, y, z) in camera coordinates, facing the
                       // camera; 0 where no surface
  cv::Mat object_ids;  // CV_16UC1 Shape::id of the first surface hit, 0 = table or nothing
  cv::Mat opaque_rgb;  // the same view with every object opaque (ClearGrasp's "opaque" capture)
  Camera camera;       // exactly the camera used
};

struct SceneOptions {
  int min_objects = 3;
  int max_objects = 6;
};

// A random scene: objects resting on the table, not overlapping, at least one transparent and
// one reflective object, random shapes, sizes, colours. Deterministic for a seed.
Scene random_scene(std::uint64_t seed, const SceneOptions& options = {});

// Viewpoint `index` of `count` around the table (azimuth spread over the circle, elevation
// 40..65 degrees, distance 0.55..0.85 m, looking at the table centre). Deterministic.
Camera orbit_camera(const Intrinsics& intrinsics, std::uint64_t seed, int index, int count);

// Renders one view. `noise_seed` drives the sensor model and RGB noise.
RenderedView render_view(const Scene& scene, const Camera& camera, const SensorModel& sensor = {},
                         std::uint64_t noise_seed = 0);

// Only the ideal planar depth (CV_32FC1 metres, 0 = nothing within range): cheap, e.g. for
// rendering depth from a displaced camera when injecting misalignment.
cv::Mat render_depth(const Scene& scene, const Camera& camera);

// The renderer's ray-shape intersection: the nearest t > 0 with origin + t * direction on
// `shape`'s surface, and the outward normal there; false where the ray misses (or starts inside
// a box). For test renderers that build their own scenes from these shapes.
bool intersect(const Shape& shape, const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
               double* t, Eigen::Vector3d* normal);

// ---- Dataset writers ----------------------------------------------------------------------

struct SynthOptions {
  std::uint64_t seed = 1;
  int scenes = 3;        // TransCG: scenes; ClearGrasp, DREDS, STD: scenes per split folder
  int perspectives = 2;  // views per scene
  int width = 640;       // written image size; intrinsics are scaled to it
  int height = 360;
};

// Called with every frame exactly as stored (depth quantised to the file's units, the layout's
// GT conventions applied, intrinsics as a reader derives them), with id/camera/scene_type set.
using FrameCallback = std::function<void(const Frame&)>;

struct SynthSummary {
  std::vector<std::string> frame_ids;  // in the order the reader lists them
};

// TransCG layout under `out`: metadata.json (train = first ~2/3 of scenes, test = the rest),
// camera_intrinsics/{1-camIntrinsics-D435,2-camIntrinsics-L515}.npy (float64 3x3 at 1280x720),
// scene<N>/metadata.json, scene<N>/<p>/{rgb,depth,depth-gt,depth-gt-mask,depth-gt-sn}{1,2}.png
// (D435 depth in mm, L515 in quarter mm; L515 masks store 1 and D435 masks 255, both "nonzero").
// With two or more perspectives, scene 2 lacks L515 perspective 0 in its valid list (and has
// no files for it), as real scenes lack some.
SynthSummary write_transcg(const std::filesystem::path& out, const SynthOptions& options,
                           const FrameCallback& on_frame = {});

// ClearGrasp layout under `out`: real-test/d415, real-test/d435, real-val/d435 (JPEG RGB,
// half-float EXR raw and opaque depth, {0,255} mask PNG, normals EXR, camera_intrinsics.yaml at
// 1280x720) and synthetic-val/<object>-val, synthetic-test/<object>-test (rgb-imgs,
// depth-imgs-rectified, segmentation-masks, json-files with the field of view, camera-normals,
// outlines, variant-masks). Real GT pixels without depth are NaN in odd frames, 0 in even ones.
SynthSummary write_cleargrasp(const std::filesystem::path& out, const SynthOptions& options,
                              const FrameCallback& on_frame = {});

// DREDS layout under `out`: DREDS-CatKnown/{train,val,test}/<scene>/ and DREDS-CatNovel/<scene>/
// (`scenes` scene folders each, five-digit names numbered across the splits, `perspectives`
// frames NNNN per scene): NNNN_color.png, NNNN_simDepthImage.exr and NNNN_depth_120.exr (float32
// EXR, metres, R = G = B), NNNN_mask.exr (R = instance id / 255 as float32, G = B = 0; id 255 =
// background, as the DREDS renderer paints it) and NNNN_meta.txt (13-field lines, materials:
// transparent 2, reflective 3, opaque 0 or 1 by id parity). In odd frames GT pixels without depth
// are NaN and raw ones +Inf. frame_ids: the catknown-train, -val, -test, catnovel frames in turn.
SynthSummary write_dreds(const std::filesystem::path& out, const SynthOptions& options,
                         const FrameCallback& on_frame = {});

// STD layout under `out`: STD-CatKnown/test_<n>/ (GT in NNNN_gt_depth.exr) and
// STD-CatNovel/test_novel_<n>-1/ (GT in NNNN_depth_0.exr), with NNNN_color.png,
// NNNN_depth_415.exr, NNNN_mask.png (8-bit instance ids, 0 = background) and NNNN_meta.txt in
// the short form "index label material". frame_ids: catknown, then catnovel.
SynthSummary write_std(const std::filesystem::path& out, const SynthOptions& options,
                       const FrameCallback& on_frame = {});

}  // namespace hdc::io::synth
