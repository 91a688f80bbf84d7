// TransCG reader (layout and units: datasets.md).
#include <algorithm>
#include <array>
#include <set>

#include "io/dataset_registry.h"
#include "io/error.h"
#include "io/image.h"
#include "io/normals_reader.h"
#include "io/npy.h"
#include "io/reader_support.h"

namespace hdc::io::detail {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr char kTransCgName[] = "transcg";

// The released intrinsics matrices are in pixels of the full 1280x720 images; frames of another
// size get them scaled (the rule of Intrinsics::scaled_to).
constexpr int kIntrinsicsWidth = 1280;
constexpr int kIntrinsicsHeight = 720;

struct Camera {
  std::string name;      // "d435" | "l515"
  int index;             // file suffix: rgb1.png / rgb2.png
  std::string list_key;  // key of the scene metadata listing valid perspectives
  std::string intrinsics_file;
  DepthUnits units;  // D435: millimetres, L515: quarter millimetres
};

const std::array<Camera, 2> kCameras = {{
    {"d435", 1, "D435_valid_perspective_list", "1-camIntrinsics-D435.npy", DepthUnits(1000.0)},
    {"l515", 2, "L515_valid_perspective_list", "2-camIntrinsics-L515.npy", DepthUnits(4000.0)},
}};

Intrinsics read_intrinsics_npy(const fs::path& path) {
  std::vector<std::int64_t> shape;
  const std::vector<double> k = read_npy_f64(path, &shape);
  if (shape != std::vector<std::int64_t>{3, 3}) {
    std::string dims;
    for (const auto d : shape) {
      if (!dims.empty()) dims += 'x';
      dims += std::to_string(d);
    }
    throw IoError(path.string(), "intrinsics must be a 3x3 matrix, got shape (" + dims + ")");
  }
  Intrinsics result{k[0], k[4], k[2], k[5], kIntrinsicsWidth, kIntrinsicsHeight};
  if (k[1] != 0.0 || k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0 || k[8] != 1.0)
    throw IoError(path.string(), "not a pinhole intrinsics matrix [[fx,0,cx],[0,fy,cy],[0,0,1]]");
  check_intrinsics(result, path.string());
  return result;
}

std::vector<int> scene_list(const json& metadata, const std::string& key, const std::string& file) {
  const json& list = require_key(metadata, key, file);
  if (!list.is_array()) throw IoError(file, "'" + key + "' is not a list of scene ids", "", key);
  std::vector<int> scenes;
  for (const json& v : list) {
    // Integers, or strings of digits (the official loader formats either into "scene{}").
    long long id = -1;
    if (v.is_number_integer()) {
      id = v.get<long long>();
    } else if (v.is_string()) {
      const std::string text = v.get<std::string>();
      if (!text.empty() && text.size() <= 7 &&
          text.find_first_not_of("0123456789") == std::string::npos)
        id = std::stoll(text);
    }
    if (id < 0 || id > 1000000)
      throw IoError(file, "'" + key + "' holds a non-integer or out-of-range scene id", "", key);
    if (std::find(scenes.begin(), scenes.end(), static_cast<int>(id)) != scenes.end())
      throw IoError(file, "'" + key + "' lists scene " + std::to_string(id) + " twice", "", key);
    scenes.push_back(static_cast<int>(id));
  }
  return scenes;
}

std::vector<std::string> perspective_list(const json& metadata, const std::string& key,
                                          const std::string& file) {
  const json& list = require_key(metadata, key, file);
  if (!list.is_array()) throw IoError(file, "'" + key + "' is not a list", "", key);
  std::vector<std::string> result;
  for (const json& v : list) {
    if (v.is_number_integer() && v.get<long long>() >= 0) {
      result.push_back(std::to_string(v.get<long long>()));
    } else if (v.is_string() && !v.get<std::string>().empty() &&
               v.get<std::string>().find_first_of("/\\.") == std::string::npos) {
      result.push_back(v.get<std::string>());
    } else {
      throw IoError(file, "'" + key + "' holds an invalid perspective id", "", key);
    }
    // 1 and "1" name the same folder.
    if (std::find(result.begin(), result.end() - 1, result.back()) != result.end() - 1)
      throw IoError(file, "'" + key + "' lists perspective " + result.back() + " twice", "", key);
  }
  return result;
}

// The scene's object ids (model_list: integers or strings; optional, since the per-object
// breakdown is the only reader). A duplicate is an error: it would count the frame twice.
std::vector<std::string> object_list(const json& metadata, const std::string& file) {
  std::vector<std::string> result;
  const auto it = metadata.find("model_list");
  if (it == metadata.end() || it->is_null()) return result;
  if (!it->is_array()) throw IoError(file, "'model_list' is not a list", "", "model_list");
  for (const json& v : *it) {
    if (v.is_number_integer() && v.get<long long>() >= 0) {
      result.push_back(std::to_string(v.get<long long>()));
    } else if (v.is_string() && !v.get<std::string>().empty() &&
               v.get<std::string>().find_first_of(" ,\t\n\r") == std::string::npos) {
      result.push_back(v.get<std::string>());
    } else {
      throw IoError(file,
                    "'model_list' holds an invalid object id (expected a non-negative integer or a "
                    "name without spaces or commas)",
                    "", "model_list");
    }
    if (std::find(result.begin(), result.end() - 1, result.back()) != result.end() - 1)
      throw IoError(file, "'model_list' lists object " + result.back() + " twice", "",
                    "model_list");
  }
  return result;
}

struct TransCgEntry {
  FrameRecord record;
  const Camera* camera;
  fs::path folder;
};

class TransCgDataset final : public Dataset {
 public:
  TransCgDataset(std::vector<TransCgEntry> entries, std::array<Intrinsics, 2> intrinsics)
      : entries_(std::move(entries)), intrinsics_(intrinsics) {}

  std::string name() const override { return kTransCgName; }
  std::size_t size() const override { return entries_.size(); }
  const FrameRecord& record(std::size_t index) const override { return entries_.at(index).record; }

  using Dataset::load;

 protected:
  void decode_pixels(std::size_t index, const LoadParts& parts, Frame& frame) const override {
    const TransCgEntry& entry = entries_.at(index);
    if (parts.rgb) frame.rgb = read_rgb(frame.sources.rgb);
    frame.raw_depth =
        read_depth(frame.sources.raw_depth, entry.camera->units, &frame.raw_non_finite);
    frame.gt_depth = read_depth(frame.sources.gt_depth, entry.camera->units, &frame.gt_non_finite);
    frame.mask = read_mask(frame.sources.mask);
    frame.intrinsics = intrinsics_[entry.camera->index - 1];
  }

 private:
  std::vector<TransCgEntry> entries_;
  std::array<Intrinsics, 2> intrinsics_;
};

// The options were checked against the registration (check_dataset_options): split and camera
// are set, to one of its values.
std::unique_ptr<Dataset> open_transcg(const DatasetOptions& options) {
  const fs::path& root = options.root;
  const fs::path root_metadata_file = root / "metadata.json";
  const std::string root_file = root_metadata_file.string();
  const std::string& split = options.split.value();
  const std::string& camera_choice = options.camera.value();
  const json metadata = read_json(root_metadata_file);

  std::vector<int> scenes;
  std::set<int> train_scenes;
  if (split == "all") {
    std::set<int> all;
    for (const char* key : {"train", "test"})
      for (int s : scene_list(metadata, key, root_file)) all.insert(s);
    for (int s : scene_list(metadata, "train", root_file)) train_scenes.insert(s);
    scenes.assign(all.begin(), all.end());
  } else {
    scenes = scene_list(metadata, split, root_file);
    if (split == "train") train_scenes.insert(scenes.begin(), scenes.end());
  }
  if (scenes.empty()) throw IoError(root_file, "split '" + split + "' lists no scenes");

  std::vector<const Camera*> cameras;
  for (const Camera& c : kCameras)
    if (camera_choice == "both" || camera_choice == c.name) cameras.push_back(&c);

  std::array<Intrinsics, 2> intrinsics{};
  for (const Camera* c : cameras)
    intrinsics[c->index - 1] = read_intrinsics_npy(root / "camera_intrinsics" / c->intrinsics_file);

  std::vector<TransCgEntry> entries;
  for (const int scene : scenes) {
    const std::string scene_name = "scene" + std::to_string(scene);
    const fs::path scene_dir = root / scene_name;
    const fs::path scene_file = scene_dir / "metadata.json";
    const json scene_metadata = read_json(scene_file);
    const json& type = require_key(scene_metadata, "type", scene_file.string());
    if (!type.is_string() || (type != "cluttered" && type != "isolated"))
      throw IoError(scene_file.string(), "'type' must be \"cluttered\" or \"isolated\"", "",
                    "type");
    const std::vector<std::string> objects = object_list(scene_metadata, scene_file.string());
    for (const Camera* camera : cameras) {
      for (const std::string& perspective :
           perspective_list(scene_metadata, camera->list_key, scene_file.string())) {
        TransCgEntry entry;
        entry.camera = camera;
        entry.folder = scene_dir / perspective;
        FrameRecord& r = entry.record;
        r.id = scene_name + "/" + perspective + "/" + camera->name;
        r.camera = camera->name;
        r.scene_type = type.get<std::string>();
        r.objects = objects;
        r.split = train_scenes.count(scene) ? "train" : "test";
        const std::string n = std::to_string(camera->index);
        r.sources.rgb = (entry.folder / ("rgb" + n + ".png")).string();
        r.sources.raw_depth = (entry.folder / ("depth" + n + ".png")).string();
        r.sources.gt_depth = (entry.folder / ("depth" + n + "-gt.png")).string();
        r.sources.mask = (entry.folder / ("depth" + n + "-gt-mask.png")).string();
        r.sources.intrinsics = (root / "camera_intrinsics" / camera->intrinsics_file).string();
        r.sources.metadata = scene_file.string();
        entries.push_back(std::move(entry));
      }
    }
  }
  if (entries.empty())
    throw IoError(root_file, "selection is empty: split '" + split + "', camera '" + camera_choice +
                                 "' has no valid perspectives");
  return std::make_unique<TransCgDataset>(std::move(entries), intrinsics);
}

// depthK-gt.png -> depthK-gt-sn.png beside it.
fs::path transcg_normals_path(const Frame& frame, std::string* reason) {
  const fs::path gt = frame.sources.gt_depth;
  const std::string name = gt.filename().string();
  const std::string suffix = "-gt.png";
  if (name.ends_with(suffix))
    return gt.parent_path() / (name.substr(0, name.size() - suffix.size()) + "-gt-sn.png");
  if (reason) *reason = "TransCG GT depth file " + name + " has no known normals file beside it";
  return {};
}

}  // namespace

const DatasetReaderInfo& transcg_reader() {
  static const DatasetReaderInfo info{
      .name = kTransCgName,
      .display_name = "TransCG",
      .description =
          "TransCG (Fang et al., RA-L 2022): real D435 and L515 captures of "
          "transparent objects, root = the folder holding metadata.json",
      .options =
          {{DatasetOption::kSplit, "scene list of metadata.json", {"train", "test", "all"}, "test"},
           {DatasetOption::kCamera, "frames of the camera", {"d435", "l515", "both"}, "both"}},
      .default_protocol = "transcg",
      .frames = {.rgb = true,
                 .raw_depth = true,
                 .gt_depth = true,
                 .mask = true,
                 .intrinsics = true,
                 .objects = true,
                 .note = ""},
      .gt_normals = {&transcg_normals_path, &read_transcg_normals},
      .open = &open_transcg,
  };
  return info;
}

}  // namespace hdc::io::detail
