// One RGB-D frame of a depth-completion dataset, as every other module sees it.
#pragma once

#include <cstddef>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "io/intrinsics.h"

namespace hdc::io {

// Where each part of a frame was read from (empty where a part does not come from a file, e.g.
// the synthetic ClearGrasp input depth, which is derived from the GT).
struct FrameSources {
  std::string rgb;
  std::string raw_depth;
  std::string gt_depth;
  std::string mask;
  std::string intrinsics;
  std::string metadata;
};

// What an instance is made of, for datasets that say (DREDS/STD meta.txt: 0 and 1 diffuse,
// 2 transparent, 3 specular). kUnknown is only the default of a default-made Instance.
enum class InstanceMaterial { kUnknown, kDiffuse, kTransparent, kSpecular };

// One entry of a frame's instance table (DREDS/STD: one line of the frame's meta.txt).
struct Instance {
  int id = 0;        // the value its pixels hold in Frame::instances
  int label = 0;     // category label, as the dataset numbers its categories
  std::string name;  // the dataset's name for the object; empty where it gives none
  InstanceMaterial material = InstanceMaterial::kUnknown;
};

// Pixel data are always in these representations, whatever the dataset stores:
//   rgb        CV_8UC3, channel order R, G, B
//   raw_depth  CV_32FC1, metres; 0 or NaN means "no depth" (never a sentinel such as 65535)
//   gt_depth   CV_32FC1, metres; same convention
//   mask       CV_8UC1, 255 = object (transparent / reflective) pixel, 0 = background
//   instances  CV_32SC1 instance id per pixel, exactly as the dataset stores it (DREDS/STD; empty
//              for readers without instance maps). A pixel belongs to an instance only when
//              its value is the id of an entry of `instance_table`; any other value (DREDS: 255,
//              the background) is no instance. Where a reader has instances, `mask` is derived
//              from them and the table (datasets.md says which materials), never read apart.
// All of them have the same size, and `intrinsics` is expressed at that size. A frame loaded
// without RGB (io::LoadParts::rgb = false) has an empty `rgb`; its size is the depth maps'.
struct Frame {
  std::string id;          // e.g. "scene12/3/d435", "real-val/d435/000000080"
  std::string dataset;     // its reader's name (io/dataset_registry.h): "transcg", ...
  std::string camera;      // "d435" | "l515" | "d415" | "synthetic"
  std::string scene_type;  // TransCG: "cluttered" | "isolated"; ClearGrasp: "real" | "synthetic"
  // TransCG: the object ids of the frame's scene (its metadata.json model_list), in file order;
  // empty where the dataset lists none (ClearGrasp, or a scene file without model_list).
  std::vector<std::string> objects;
  cv::Mat rgb;
  cv::Mat raw_depth;
  cv::Mat gt_depth;
  cv::Mat mask;
  cv::Mat instances;
  std::vector<Instance> instance_table;  // in the dataset's file order; empty without instances
  Intrinsics intrinsics;
  FrameSources sources;
  // Pixels whose stored depth was NaN or +-Inf (now 0 = no depth in raw_depth / gt_depth).
  std::size_t raw_non_finite = 0;
  std::size_t gt_non_finite = 0;

  int width() const { return size().width; }
  int height() const { return size().height; }
  cv::Size size() const {
    if (!rgb.empty()) return rgb.size();
    return !gt_depth.empty() ? gt_depth.size() : raw_depth.size();
  }
};

}  // namespace hdc::io
