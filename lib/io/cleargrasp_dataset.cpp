// ClearGrasp reader: real captures (real-test/d415, real-test/d435, real-val/d435) and synthetic
// renders (synthetic-val/<object>-val, synthetic-test/<object>-test). Layout: datasets.md.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "io/atomic_file.h"
#include "io/dataset_registry.h"
#include "io/error.h"
#include "io/image.h"
#include "io/normals_reader.h"
#include "io/reader_support.h"

namespace hdc::io::detail {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr char kClearGraspName[] = "cleargrasp";

// The top-level folders, in the order a selection without --subset lists them.
const std::vector<std::string> kTopLevel = {"real-test", "real-val", "synthetic-val",
                                            "synthetic-test"};

bool is_real(const std::string& top) { return top.rfind("real-", 0) == 0; }

std::vector<fs::path> sorted_subfolders(const fs::path& dir) {
  std::vector<fs::path> result;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_directory()) result.push_back(e.path());
  if (ec) throw IoError(dir.string(), "cannot list folder: " + ec.message());
  std::sort(result.begin(), result.end());
  return result;
}

// Frame numbers NNNNNNNNN of the files in `dir` named NNNNNNNNN<suffix>, sorted.
std::vector<std::string> frame_numbers(const fs::path& dir, const std::string& suffix) {
  std::vector<std::string> numbers;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.size() <= suffix.size() ||
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
      continue;
    const std::string number = name.substr(0, name.size() - suffix.size());
    if (number.find_first_not_of("0123456789") == std::string::npos) numbers.push_back(number);
  }
  if (ec) throw IoError(dir.string(), "cannot list folder: " + ec.message());
  std::sort(numbers.begin(), numbers.end());
  return numbers;
}

// The frame numbers of any of these (folder, suffix) pairs, sorted and unique: a frame is listed
// when any of its files is there, so one whose RGB file is missing is an error at load (like a
// missing depth or mask), not a frame silently gone from the list. A folder that is not there
// lists nothing (its frames' files are then reported missing at load).
std::vector<std::string> frame_numbers_of_any(
    const std::vector<std::pair<fs::path, std::string>>& parts) {
  std::vector<std::string> all;
  std::error_code ec;
  for (const auto& [dir, suffix] : parts) {
    if (!fs::is_directory(dir, ec)) continue;
    const std::vector<std::string> numbers = frame_numbers(dir, suffix);
    all.insert(all.end(), numbers.begin(), numbers.end());
  }
  std::sort(all.begin(), all.end());
  all.erase(std::unique(all.begin(), all.end()), all.end());
  return all;
}

double yaml_number(const YAML::Node& root, const std::string& key, const std::string& file) {
  const YAML::Node node = root[key];
  if (!node) throw IoError(file, "missing key '" + key + "'", "", key);
  try {
    const double v = node.as<double>();
    if (!std::isfinite(v)) throw IoError(file, "'" + key + "' is not finite", "", key);
    return v;
  } catch (const YAML::Exception&) {
    throw IoError(file, "'" + key + "' is not a number", "", key);
  }
}

Intrinsics read_yaml_intrinsics(const fs::path& path) {
  const std::string file = path.string();
  YAML::Node root;
  try {
    root = YAML::Load(read_file(path));
  } catch (const YAML::Exception& e) {
    throw IoError(file, std::string("malformed YAML: ") + e.what());
  }
  if (!root.IsMap()) throw IoError(file, "expected a YAML mapping with xres, yres, fx, fy, cx, cy");
  // yaml-cpp keeps both entries of a repeated key and answers lookups with one of them: which
  // value was meant is unknowable.
  std::vector<std::string> keys;
  for (const auto& item : root) {
    const std::string key = item.first.IsScalar() ? item.first.Scalar() : std::string("?");
    if (std::find(keys.begin(), keys.end(), key) != keys.end())
      throw IoError(file, "key '" + key + "' appears twice", "", key);
    keys.push_back(key);
  }
  const double xres = yaml_number(root, "xres", file);
  const double yres = yaml_number(root, "yres", file);
  if (xres < 1 || yres < 1 || xres > 1e5 || yres > 1e5 || xres != std::floor(xres) ||
      yres != std::floor(yres))
    throw IoError(file, "xres/yres must be positive integers");
  Intrinsics k{yaml_number(root, "fx", file), yaml_number(root, "fy", file),
               yaml_number(root, "cx", file), yaml_number(root, "cy", file),
               static_cast<int>(xres),        static_cast<int>(yres)};
  check_intrinsics(k, file);
  return k;
}

// Synthetic frames: pinhole intrinsics from the field of view in the frame's JSON file.
Intrinsics read_fov_intrinsics(const fs::path& path) {
  const std::string file = path.string();
  const json j = read_json(path);
  const json& camera = require_key(j, "camera", file);
  const json& fov = require_key(camera, "field_of_view", file);
  const json& image = require_key(j, "image", file);
  const json& fx_rad = require_key(fov, "x_axis_rads", file);
  const json& fy_rad = require_key(fov, "y_axis_rads", file);
  const json& w = require_key(image, "width_px", file);
  const json& h = require_key(image, "height_px", file);
  if (!fx_rad.is_number() || !fy_rad.is_number() || !w.is_number_integer() ||
      !h.is_number_integer())
    throw IoError(file, "field of view / image size are not numbers");
  const double ax = fx_rad.get<double>(), ay = fy_rad.get<double>();
  const long long width = w.get<long long>(), height = h.get<long long>();
  if (!(ax > 0 && ax < M_PI) || !(ay > 0 && ay < M_PI))
    throw IoError(file, "field of view must be in (0, pi) radians", "", "camera.field_of_view");
  if (width < 1 || height < 1 || width > 100000 || height > 100000)
    throw IoError(file, "image size is not positive", "", "image");
  Intrinsics k{(width / 2.0) / std::tan(ax / 2.0),
               (height / 2.0) / std::tan(ay / 2.0),
               width / 2.0,
               height / 2.0,
               static_cast<int>(width),
               static_cast<int>(height)};
  check_intrinsics(k, file);
  return k;
}

struct ClearGraspEntry {
  FrameRecord record;
  bool real;
  Intrinsics intrinsics;  // real folders: from the YAML (read at open); synthetic: per frame
};

class ClearGraspDataset final : public Dataset {
 public:
  explicit ClearGraspDataset(std::vector<ClearGraspEntry> entries) : entries_(std::move(entries)) {}

  std::string name() const override { return kClearGraspName; }
  std::size_t size() const override { return entries_.size(); }
  const FrameRecord& record(std::size_t index) const override { return entries_.at(index).record; }

  using Dataset::load;

 protected:
  void decode_pixels(std::size_t index, const LoadParts& parts, Frame& frame) const override {
    const ClearGraspEntry& entry = entries_.at(index);
    if (parts.rgb) frame.rgb = read_rgb(frame.sources.rgb);
    frame.gt_depth = read_depth(frame.sources.gt_depth, DepthUnits(1.0), &frame.gt_non_finite);
    frame.mask = read_mask(frame.sources.mask);
    if (entry.real) {
      frame.raw_depth = read_depth(frame.sources.raw_depth, DepthUnits(1.0), &frame.raw_non_finite);
      frame.intrinsics = entry.intrinsics;
    } else {
      // No sensor depth in the synthetic data: the protocol deletes the object pixels (after the
      // size check, in after_check).
      frame.raw_depth = frame.gt_depth.clone();
      frame.raw_non_finite = frame.gt_non_finite;
      frame.intrinsics = read_fov_intrinsics(frame.sources.intrinsics);
    }
  }

  void after_check(std::size_t index, Frame& frame) const override {
    if (!entries_.at(index).real) frame.raw_depth.setTo(0.0f, frame.mask);
  }

 private:
  std::vector<ClearGraspEntry> entries_;
};

void add_real_folder(const fs::path& root, const std::string& top, const fs::path& dir,
                     std::vector<ClearGraspEntry>& entries) {
  const std::string camera = dir.filename().string();
  const fs::path yaml = dir / "camera_intrinsics.yaml";
  const Intrinsics k = read_yaml_intrinsics(yaml);
  for (const std::string& n : frame_numbers_of_any({{dir, "-transparent-rgb-img.jpg"},
                                                    {dir, "-transparent-depth-img.exr"},
                                                    {dir, "-opaque-depth-img.exr"},
                                                    {dir, "-mask.png"}})) {
    ClearGraspEntry e;
    e.real = true;
    e.intrinsics = k;
    e.record.id = top + "/" + camera + "/" + n;
    e.record.camera = camera;
    e.record.scene_type = "real";
    e.record.split = top;
    FrameSources& s = e.record.sources;
    s.rgb = (dir / (n + "-transparent-rgb-img.jpg")).string();
    s.raw_depth = (dir / (n + "-transparent-depth-img.exr")).string();
    s.gt_depth = (dir / (n + "-opaque-depth-img.exr")).string();
    s.mask = (dir / (n + "-mask.png")).string();
    s.intrinsics = yaml.string();
    entries.push_back(std::move(e));
  }
  (void)root;
}

void add_synthetic_folder(const std::string& top, const fs::path& dir,
                          std::vector<ClearGraspEntry>& entries) {
  const std::string object = dir.filename().string();
  const fs::path rgb_dir = dir / "rgb-imgs";
  std::error_code ec;
  if (!fs::is_directory(rgb_dir, ec))
    throw IoError(rgb_dir.string(), "folder not found (not a ClearGrasp synthetic folder?)");
  for (const std::string& n :
       frame_numbers_of_any({{rgb_dir, "-rgb.jpg"},
                             {dir / "depth-imgs-rectified", "-depth-rectified.exr"},
                             {dir / "segmentation-masks", "-segmentation-mask.png"}})) {
    ClearGraspEntry e;
    e.real = false;
    e.record.id = top + "/" + object + "/" + n;
    e.record.camera = "synthetic";
    e.record.scene_type = "synthetic";
    e.record.split = top;
    FrameSources& s = e.record.sources;
    s.rgb = (rgb_dir / (n + "-rgb.jpg")).string();
    s.gt_depth = (dir / "depth-imgs-rectified" / (n + "-depth-rectified.exr")).string();
    s.mask = (dir / "segmentation-masks" / (n + "-segmentation-mask.png")).string();
    s.intrinsics = (dir / "json-files" / (n + "-masks.json")).string();
    s.metadata = s.intrinsics;
    entries.push_back(std::move(e));
  }
}

void add_folder(const fs::path& root, const std::string& top, const fs::path& dir,
                std::vector<ClearGraspEntry>& entries) {
  if (is_real(top))
    add_real_folder(root, top, dir, entries);
  else
    add_synthetic_folder(top, dir, entries);
}

// The options were checked against the registration (check_dataset_options): each subset is a
// top-level folder, alone or with one folder below it.
std::unique_ptr<Dataset> open_cleargrasp(const DatasetOptions& options) {
  const fs::path& root = options.root;
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw IoError(root.string(), "dataset root folder not found");

  std::vector<std::string> selection = options.subsets;
  if (selection.empty()) {
    for (const std::string& top : kTopLevel)
      if (fs::is_directory(root / top, ec)) selection.push_back(top);
    if (selection.empty())
      throw IoError(root.string(),
                    "no ClearGrasp subset folders (real-test, real-val, synthetic-val, "
                    "synthetic-test) found here");
  }

  std::vector<ClearGraspEntry> entries;
  std::vector<std::string> seen;
  for (std::string subset : selection) {
    while (!subset.empty() && subset.back() == '/') subset.pop_back();
    const auto slash = subset.find('/');
    const std::string top = subset.substr(0, slash);
    if (std::find(seen.begin(), seen.end(), subset) != seen.end()) continue;
    seen.push_back(subset);
    const fs::path dir = root / subset;
    if (!fs::is_directory(dir, ec)) throw IoError(dir.string(), "subset folder not found");
    if (slash == std::string::npos) {
      for (const fs::path& sub : sorted_subfolders(dir)) add_folder(root, top, sub, entries);
    } else {
      add_folder(root, top, dir, entries);
    }
  }
  // A subset given twice in different spellings ("real-val" and "real-val/d435") must not
  // list a frame twice.
  std::sort(entries.begin(), entries.end(), [](const ClearGraspEntry& a, const ClearGraspEntry& b) {
    return a.record.id < b.record.id;
  });
  entries.erase(std::unique(entries.begin(), entries.end(),
                            [](const ClearGraspEntry& a, const ClearGraspEntry& b) {
                              return a.record.id == b.record.id;
                            }),
                entries.end());
  if (entries.empty()) throw IoError(root.string(), "selection holds no frames");
  return std::make_unique<ClearGraspDataset>(std::move(entries));
}

// Real: N-opaque-depth-img.exr -> N-normals.exr beside it; synthetic:
// depth-imgs-rectified/N-depth-rectified.exr -> camera-normals/N-cameraNormals.exr.
fs::path cleargrasp_normals_path(const Frame& frame, std::string* reason) {
  const fs::path gt = frame.sources.gt_depth;
  const std::string name = gt.filename().string();
  const std::string real_suffix = "-opaque-depth-img.exr";
  const std::string synth_suffix = "-depth-rectified.exr";
  if (name.ends_with(real_suffix))
    return gt.parent_path() / (name.substr(0, name.size() - real_suffix.size()) + "-normals.exr");
  if (name.ends_with(synth_suffix))
    return gt.parent_path().parent_path() / "camera-normals" /
           (name.substr(0, name.size() - synth_suffix.size()) + "-cameraNormals.exr");
  if (reason) *reason = "ClearGrasp GT depth file " + name + " has no known normals file beside it";
  return {};
}

}  // namespace

const DatasetReaderInfo& cleargrasp_reader() {
  static const DatasetReaderInfo info{
      .name = kClearGraspName,
      .display_name = "ClearGrasp",
      .description =
          "ClearGrasp (Sajjan et al., ICRA 2020): real captures and synthetic renders "
          "of transparent objects, root = the folder holding real-test/, real-val/, "
          "synthetic-val/, synthetic-test/",
      .options = {{DatasetOption::kSubsets, "subset folders", kTopLevel, ""}},
      .default_protocol = "cleargrasp",
      .frames = {.rgb = true,
                 .raw_depth = false,
                 .gt_depth = true,
                 .mask = true,
                 .intrinsics = true,
                 .objects = false,
                 .note = "raw depth: real frames only; a synthetic frame's input is its GT with "
                         "the object pixels removed"},
      .gt_normals = {&cleargrasp_normals_path, &read_cleargrasp_normals},
      .open = &open_cleargrasp,
  };
  return info;
}

}  // namespace hdc::io::detail
