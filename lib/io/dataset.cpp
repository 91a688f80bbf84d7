#include "io/dataset.h"

#include <cmath>

#include "io/atomic_file.h"
#include "io/dataset_registry.h"
#include "io/error.h"
#include "io/path_checks.h"
#include "io/reader_support.h"

namespace hdc::io {

std::optional<std::size_t> Dataset::find(std::string_view id) const {
  std::call_once(ids_once_, [this] {
    ids_.reserve(size());
    for (std::size_t i = 0; i < size(); ++i) ids_.emplace(record(i).id, i);
  });
  const auto it = ids_.find(std::string(id));
  if (it == ids_.end()) return std::nullopt;
  return it->second;
}

Frame Dataset::load(std::size_t index, const LoadParts& parts) const {
  const FrameRecord& record = this->record(index);
  Frame frame;
  frame.id = record.id;
  frame.dataset = name();
  frame.camera = record.camera;
  frame.scene_type = record.scene_type;
  frame.objects = record.objects;
  frame.sources = record.sources;
  try {
    // The decoders check the files they read; an RGB file left undecoded must be there too, or
    // a frame without one would pass a scoring-only run and fail another.
    if (!parts.rgb && !frame.sources.rgb.empty()) require_regular_file(frame.sources.rgb);
    decode_pixels(index, parts, frame);
  } catch (const IoError& e) {
    throw IoError(e.file(), e.problem(), frame.id, e.field());
  }
  detail::check_frame_consistency(frame);
  after_check(index, frame);
  if (frame.intrinsics.width > 0 && frame.intrinsics.height > 0)
    frame.intrinsics = frame.intrinsics.scaled_to(frame.width(), frame.height());
  return frame;
}

void Dataset::after_check(std::size_t, Frame&) const {}

Frame Dataset::load(std::string_view id, const LoadParts& parts) const {
  const auto index = find(id);
  if (!index) throw IoError(name(), "no frame with this id in the dataset", std::string(id));
  return load(*index, parts);
}

std::unique_ptr<Dataset> open_dataset(const DatasetOptions& options) {
  require_utf8_path(options.root, "dataset root");
  const DatasetOptions resolved = resolve_dataset_options(options);
  return find_dataset_reader(resolved.dataset).open(resolved);
}

namespace detail {

nlohmann::json parse_json(const std::string& text, const std::string& name) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    std::string what = e.what();
    for (char& c : what)
      if (c == '\n') c = ' ';
    throw IoError(name, "malformed JSON: " + what);
  }
}

nlohmann::json read_json(const std::filesystem::path& path) {
  require_regular_file(path);
  return parse_json(read_file(path), path.string());
}

const nlohmann::json& require_key(const nlohmann::json& object, const std::string& key,
                                  const std::string& file) {
  if (!object.is_object()) throw IoError(file, "expected a JSON object", "", key);
  const auto it = object.find(key);
  if (it == object.end()) throw IoError(file, "missing key '" + key + "'", "", key);
  return *it;
}

void check_frame_consistency(const Frame& frame) {
  // Without RGB (LoadParts::rgb = false) the GT depth is the reference size.
  const bool have_rgb = !frame.rgb.empty();
  const cv::Size size = have_rgb ? frame.rgb.size() : frame.gt_depth.size();
  const std::string reference = have_rgb ? "the RGB image (" + frame.sources.rgb + ")"
                                         : "the GT depth (" + frame.sources.gt_depth + ")";
  auto check = [&](const cv::Mat& m, const std::string& file, const char* what) {
    if (m.size() != size)
      throw IoError(file,
                    std::string(what) + " is " + std::to_string(m.cols) + "x" +
                        std::to_string(m.rows) + " but " + reference + " is " +
                        std::to_string(size.width) + "x" + std::to_string(size.height),
                    frame.id);
  };
  check(frame.raw_depth,
        frame.sources.raw_depth.empty() ? frame.sources.gt_depth : frame.sources.raw_depth,
        "raw depth");
  check(frame.gt_depth, frame.sources.gt_depth, "GT depth");
  check(frame.mask, frame.sources.mask, "mask");
  // The instance map is optional (readers without instances leave it empty), never stale.
  if (!frame.instances.empty()) {
    check(frame.instances, frame.sources.mask, "instance map");
    if (frame.instances.type() != CV_32SC1)
      throw IoError(frame.sources.mask, "instance map is not CV_32SC1", frame.id);
  }
}

void check_intrinsics(const Intrinsics& k, const std::string& file) {
  const bool finite =
      std::isfinite(k.fx) && std::isfinite(k.fy) && std::isfinite(k.cx) && std::isfinite(k.cy);
  if (!finite || k.fx <= 0 || k.fy <= 0)
    throw IoError(file, "invalid intrinsics (need finite values, fx > 0, fy > 0)");
  if (k.width <= 0 || k.height <= 0) throw IoError(file, "intrinsics resolution is not positive");
}

}  // namespace detail
}  // namespace hdc::io
