// DREDS (synthetic) and STD (real) readers: one implementation, two registrations. Layout, units
// and the rules taken from the upstream loader (PKU-EPIC/DREDS, SwinDRNet/datasets/datasets.py:
// SwinDRNetDataset, load_meta): datasets.md.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <system_error>
#include <utility>
#include <vector>

#include "io/atomic_file.h"
#include "io/dataset_registry.h"
#include "io/error.h"
#include "io/image.h"
#include "io/reader_support.h"

namespace hdc::io::detail {
namespace {

namespace fs = std::filesystem;

constexpr char kDredsName[] = "dreds";
constexpr char kStdName[] = "std";

// A --split value and the folder (below the root) whose scene folders it lists.
struct DredsSplit {
  std::string name;
  std::string folder;
};

// What differs between the two datasets; the rest is one reader.
struct DredsLayout {
  std::string name;
  std::string display_name;
  std::vector<DredsSplit> splits;
  std::string input_suffix;              // the sensor (simulated or real) depth
  std::vector<std::string> gt_suffixes;  // at most one per frame; none: the first is missing
  std::string mask_suffix;               // the instance map
  bool mask_is_exr;                      // id / 255 as float (DREDS), else integer PNG
  std::string camera;
  std::string scene_type;
  Intrinsics intrinsics;  // at the resolution they are defined at (Dataset::load scales them)
};

// SwinDRNet/trainer.py: fx_sim = fy_sim = 446.31 for the 640x360 simulated frames; the dataset
// class centres the principal point at w / 2 - 0.5, h / 2 - 0.5.
// Function-local statics: the registry may be built during another file's static initialisation.
const DredsLayout& dreds_layout() {
  static const DredsLayout layout{kDredsName,
                                  "DREDS",
                                  {{"catknown-train", "DREDS-CatKnown/train"},
                                   {"catknown-val", "DREDS-CatKnown/val"},
                                   {"catknown-test", "DREDS-CatKnown/test"},
                                   {"catnovel", "DREDS-CatNovel"}},
                                  "_simDepthImage.exr",
                                  {"_depth_120.exr"},
                                  "_mask.exr",
                                  true,
                                  "synthetic",
                                  "synthetic",
                                  {446.31, 446.31, 319.5, 179.5, 640, 360}};
  return layout;
}

// SwinDRNet/trainer.py: the RealSense D415's fx_real_input / fy_real_input, at its full 1280x720
// (depth_to_xyz scales them from 1280x720); the same centred principal point.
const DredsLayout& std_layout() {
  static const DredsLayout layout{kStdName,
                                  "STD",
                                  {{"catknown", "STD-CatKnown"}, {"catnovel", "STD-CatNovel"}},
                                  "_depth_415.exr",
                                  {"_gt_depth.exr", "_depth_0.exr"},
                                  "_mask.png",
                                  false,
                                  "d415",
                                  "real",
                                  {918.295227050781, 917.5439453125, 639.5, 359.5, 1280, 720}};
  return layout;
}

std::vector<std::string> dreds_split_names(const DredsLayout& layout) {
  std::vector<std::string> names;
  for (const DredsSplit& s : layout.splits) names.push_back(s.name);
  return names;
}

// glob's "*" skips names that start with a dot; so does the listing.
bool dreds_hidden(const std::string& name) { return !name.empty() && name[0] == '.'; }

// One listed frame: its scene folder, its file prefix and the colour file's path relative to the
// split folder, which orders the frames as the loader's sorted glob of SPLIT/*/*_color.png does.
struct DredsListed {
  std::string sort_key;
  std::string scene;
  std::string prefix;
};

// The frames of one scene folder: every prefix P with a file P<suffix> for any of the frame's
// suffixes, so that a frame missing one file (its colour image too) is an error at load rather
// than a frame gone from the list or, as with the loader's separately sorted lists, paired with
// its neighbour's files.
void dreds_list_scene(const fs::path& dir, const std::string& scene,
                      const std::vector<std::string>& suffixes, std::vector<DredsListed>& out) {
  std::vector<std::string> prefixes;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (dreds_hidden(name)) continue;
    for (const std::string& suffix : suffixes) {
      if (name.size() > suffix.size() && name.ends_with(suffix)) {
        prefixes.push_back(name.substr(0, name.size() - suffix.size()));
        break;
      }
    }
  }
  if (ec) throw IoError(dir.string(), "cannot list folder: " + ec.message());
  std::sort(prefixes.begin(), prefixes.end());
  prefixes.erase(std::unique(prefixes.begin(), prefixes.end()), prefixes.end());
  for (const std::string& p : prefixes) out.push_back({scene + "/" + p + "_color.png", scene, p});
}

// --- meta.txt -------------------------------------------------------------------------------

std::vector<std::string> dreds_meta_words(const std::string& line) {
  std::vector<std::string> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

int dreds_meta_int(const std::string& word, const std::string& file, int line, const char* field) {
  int value = 0;
  const char* end = word.data() + word.size();
  const auto [ptr, err] = std::from_chars(word.data(), end, value);
  if (err != std::errc() || ptr != end)
    throw IoError(
        file, "line " + std::to_string(line) + ": " + field + " '" + word + "' is not an integer",
        "", field);
  return value;
}

void dreds_meta_number(const std::string& word, const std::string& file, int line,
                       const char* field) {
  double value = 0;
  const char* end = word.data() + word.size();
  const auto [ptr, err] = std::from_chars(word.data(), end, value);
  if (err != std::errc() || ptr != end)
    throw IoError(file,
                  "line " + std::to_string(line) + ": " + field + " '" + word + "' is not a number",
                  "", field);
}

InstanceMaterial dreds_meta_material(int code, const std::string& file, int line) {
  switch (code) {
    case 0:
    case 1:
      return InstanceMaterial::kDiffuse;
    case 2:
      return InstanceMaterial::kTransparent;
    case 3:
      return InstanceMaterial::kSpecular;
    default:
      throw IoError(file,
                    "line " + std::to_string(line) + ": material " + std::to_string(code) +
                        " is not 0/1 (diffuse), 2 (transparent) or 3 (specular)",
                    "", "material");
  }
}

// load_meta: a line of more than 5 words is "index label instance_folder name scale material qx
// qy qz qw tx ty tz", a shorter one "index label material". Only those two shapes are taken (the
// loader would read 4 or 5 words as the short form and fail on 6 to 12); a blank line, a
// repeated index or an unknown material is an error too (the loader would fail on the first and
// let the last line of an index win).
std::vector<Instance> read_dreds_meta(const fs::path& path) {
  const std::string file = path.string();
  const std::string text = read_file(path);
  std::vector<Instance> table;
  std::size_t start = 0;
  int line_number = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(start, end - start);
    start = end + 1;
    ++line_number;
    const std::vector<std::string> w = dreds_meta_words(line);
    if (w.size() != 3 && w.size() != 13)
      throw IoError(file, "line " + std::to_string(line_number) + " has " +
                              std::to_string(w.size()) +
                              " fields; expected 13 (index label instance_folder name scale "
                              "material qx qy qz qw tx ty tz) or 3 (index label material)");
    Instance inst;
    inst.id = dreds_meta_int(w[0], file, line_number, "index");
    inst.label = dreds_meta_int(w[1], file, line_number, "label");
    if (w.size() == 3) {
      inst.material = dreds_meta_material(dreds_meta_int(w[2], file, line_number, "material"), file,
                                          line_number);
    } else {
      inst.name = w[3];
      dreds_meta_number(w[4], file, line_number, "scale");
      inst.material = dreds_meta_material(dreds_meta_int(w[5], file, line_number, "material"), file,
                                          line_number);
      static const char* const kPoseFields[] = {"qx", "qy", "qz", "qw", "tx", "ty", "tz"};
      for (int k = 0; k < 7; ++k) dreds_meta_number(w[6 + k], file, line_number, kPoseFields[k]);
    }
    for (const Instance& other : table)
      if (other.id == inst.id)
        throw IoError(file,
                      "line " + std::to_string(line_number) + ": index " + std::to_string(inst.id) +
                          " is listed twice",
                      "", "index");
    table.push_back(std::move(inst));
  }
  return table;
}

// --- instance maps ---------------------------------------------------------------------------

// DREDS mask.exr holds id / 255 in channel R. The loader computes np.array(mask * 255,
// dtype=np.int32): a float32 product, truncated toward zero (a stored 0.011764705 gives
// 2.9999998 and so id 2, not 3).
cv::Mat read_dreds_exr_ids(const fs::path& path) {
  const cv::Mat stored = read_float_channel_r(path);
  cv::Mat ids(stored.size(), CV_32SC1);
  for (int y = 0; y < stored.rows; ++y) {
    const float* src = stored.ptr<float>(y);
    std::int32_t* dst = ids.ptr<std::int32_t>(y);
    for (int x = 0; x < stored.cols; ++x) {
      const float product = src[x] * 255.0f;
      // Beyond int32 (or NaN) numpy's cast has no defined value.
      if (!(std::fabs(product) < 2147483648.0f))
        throw IoError(path.string(), "instance value " + std::to_string(src[x]) + " at (" +
                                         std::to_string(x) + ", " + std::to_string(y) +
                                         ") is not an id / 255");
      dst[x] = static_cast<std::int32_t>(product);
    }
  }
  return ids;
}

// The object region: pixels of a transparent or specular instance (the loader's default
// material_valid; diffuse instances and pixels of no listed instance are background).
cv::Mat dreds_region(const cv::Mat& ids, const std::vector<Instance>& table) {
  std::vector<int> object_ids;
  for (const Instance& inst : table)
    if (inst.material == InstanceMaterial::kTransparent ||
        inst.material == InstanceMaterial::kSpecular)
      object_ids.push_back(inst.id);
  cv::Mat mask(ids.size(), CV_8UC1);
  for (int y = 0; y < ids.rows; ++y) {
    const std::int32_t* src = ids.ptr<std::int32_t>(y);
    std::uint8_t* dst = mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < ids.cols; ++x)
      dst[x] =
          std::find(object_ids.begin(), object_ids.end(), src[x]) != object_ids.end() ? 255 : 0;
  }
  return mask;
}

class DredsDataset final : public Dataset {
 public:
  DredsDataset(const DredsLayout& layout, std::vector<FrameRecord> records)
      : layout_(layout), records_(std::move(records)) {}
  std::string name() const override { return layout_.name; }
  std::size_t size() const override { return records_.size(); }
  const FrameRecord& record(std::size_t index) const override { return records_.at(index); }
  using Dataset::load;

 protected:
  // Reads only what the record names: frames are decoded concurrently.
  void decode_pixels(std::size_t, const LoadParts& parts, Frame& frame) const override {
    if (parts.rgb) frame.rgb = read_rgb(frame.sources.rgb);
    // Float EXR in metres, no scale (DepthUnits do not apply to float files).
    frame.raw_depth = read_depth(frame.sources.raw_depth, DepthUnits(1.0), &frame.raw_non_finite);
    frame.gt_depth = read_depth(frame.sources.gt_depth, DepthUnits(1.0), &frame.gt_non_finite);
    frame.instances = layout_.mask_is_exr ? read_dreds_exr_ids(frame.sources.mask)
                                          : read_label_png(frame.sources.mask);
    frame.instance_table = read_dreds_meta(frame.sources.metadata);
    frame.mask = dreds_region(frame.instances, frame.instance_table);
    frame.intrinsics = layout_.intrinsics;
  }

 private:
  const DredsLayout& layout_;
  std::vector<FrameRecord> records_;
};

std::unique_ptr<Dataset> open_dreds_layout(const DredsLayout& layout,
                                           const DatasetOptions& options) {
  const fs::path& root = options.root;
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw IoError(root.string(), "dataset root folder not found");
  const std::string& split = options.split.value();
  const auto it = std::find_if(layout.splits.begin(), layout.splits.end(),
                               [&](const DredsSplit& s) { return s.name == split; });
  if (it == layout.splits.end())  // the registry checked the value; never reached
    throw IoError(root.string(), "unknown " + layout.display_name + " split '" + split + "'");
  const fs::path split_dir = root / it->folder;
  if (!fs::is_directory(split_dir, ec))
    throw IoError(split_dir.string(), "split folder not found (--split " + split + ")");

  std::vector<std::string> suffixes = {"_color.png", layout.input_suffix, layout.mask_suffix,
                                       "_meta.txt"};
  suffixes.insert(suffixes.end(), layout.gt_suffixes.begin(), layout.gt_suffixes.end());
  std::vector<DredsListed> listed;
  for (const auto& e : fs::directory_iterator(split_dir, ec)) {
    const std::string scene = e.path().filename().string();
    if (dreds_hidden(scene) || !e.is_directory()) continue;
    dreds_list_scene(e.path(), scene, suffixes, listed);
  }
  if (ec) throw IoError(split_dir.string(), "cannot list folder: " + ec.message());
  std::sort(listed.begin(), listed.end(),
            [](const DredsListed& a, const DredsListed& b) { return a.sort_key < b.sort_key; });

  std::vector<FrameRecord> records;
  records.reserve(listed.size());
  for (const DredsListed& f : listed) {
    const fs::path dir = split_dir / f.scene;
    FrameRecord r;
    r.id = f.scene + "/" + f.prefix;
    r.camera = layout.camera;
    r.scene_type = layout.scene_type;
    r.split = split;
    r.sources.rgb = (dir / (f.prefix + "_color.png")).string();
    r.sources.raw_depth = (dir / (f.prefix + layout.input_suffix)).string();
    r.sources.mask = (dir / (f.prefix + layout.mask_suffix)).string();
    r.sources.metadata = (dir / (f.prefix + "_meta.txt")).string();
    // STD: _gt_depth.exr or _depth_0.exr. Both there is ambiguous (the loader's count check
    // would fail, or pair files of different frames); neither: the first is reported missing.
    std::vector<std::string> present;
    for (const std::string& s : layout.gt_suffixes)
      if (fs::exists(dir / (f.prefix + s), ec)) present.push_back((dir / (f.prefix + s)).string());
    if (present.size() > 1)
      throw IoError(present[0],
                    "two GT depth files for one frame (also " + present[1] +
                        "): which is the GT is ambiguous",
                    r.id);
    r.sources.gt_depth =
        present.empty() ? (dir / (f.prefix + layout.gt_suffixes[0])).string() : present[0];
    records.push_back(std::move(r));
  }
  if (records.empty()) throw IoError(split_dir.string(), "selection holds no frames");
  return std::make_unique<DredsDataset>(layout, std::move(records));
}

std::unique_ptr<Dataset> open_dreds(const DatasetOptions& options) {
  return open_dreds_layout(dreds_layout(), options);
}

std::unique_ptr<Dataset> open_std(const DatasetOptions& options) {
  return open_dreds_layout(std_layout(), options);
}

FrameContents dreds_frame_contents() {
  return {.rgb = true,
          .raw_depth = true,
          .gt_depth = true,
          .mask = true,
          .intrinsics = false,
          .objects = false,
          .note =
              "instance map and meta.txt table per frame; mask = its transparent and specular "
              "instances; intrinsics are the loader's constants"};
}

}  // namespace

const DatasetReaderInfo& dreds_reader() {
  static const DatasetReaderInfo info{
      .name = kDredsName,
      .display_name = dreds_layout().display_name,
      .description =
          "DREDS (Dai et al., ECCV 2022): simulated RGB-D of specular and transparent objects, "
          "root = the folder holding DREDS-CatKnown/ and DREDS-CatNovel/",
      .options = {{DatasetOption::kSplit, "split folder", dreds_split_names(dreds_layout()),
                   "catknown-test"}},
      // SwinDRNet's inference.py rules (metrics/protocol.cpp).
      .default_protocol = "dreds-code",
      .frames = dreds_frame_contents(),
      .gt_normals = {},
      .open = &open_dreds,
  };
  return info;
}

const DatasetReaderInfo& std_reader() {
  static const DatasetReaderInfo info{
      .name = kStdName,
      .display_name = std_layout().display_name,
      .description =
          "STD (Dai et al., ECCV 2022): real D415 RGB-D of specular and transparent "
          "objects, root = the folder holding STD-CatKnown/ and STD-CatNovel/",
      .options = {{DatasetOption::kSplit, "split folder", dreds_split_names(std_layout()),
                   "catknown"}},
      .default_protocol = "dreds-code",
      .frames = dreds_frame_contents(),
      .gt_normals = {},
      .open = &open_std,
  };
  return info;
}

}  // namespace hdc::io::detail
