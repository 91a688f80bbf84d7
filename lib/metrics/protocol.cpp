#include "metrics/protocol.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <string>
#include <utility>

#include "io/dataset_registry.h"
#include "metrics/error.h"

namespace hdc::metrics {
namespace {

Protocol transcg() {
  Protocol p;
  p.name = "transcg";
  p.description =
      "TransCG Table I: 320x240 nearest, depth range 0.3..1.5 m on GT and input, M = mask AND "
      "GT >= 0.01 m";
  p.score_width = 320;
  p.score_height = 240;
  p.gt_min_depth = 0.3;
  p.gt_max_depth = 1.5;
  p.valid_gt_min = 0.01;
  p.valid_gt_min_inclusive = true;
  p.input_min_depth = 0.3;
  p.input_max_depth = 1.5;
  p.input_above_max = "zero";
  p.depth_bin_edges = {0.3, 0.5, 0.7, 0.9, 1.1, 1.3, 1.5};
  return p;
}

Protocol cleargrasp(std::string name, std::vector<std::string> frame_set, std::string which) {
  Protocol p;
  p.name = std::move(name);
  p.description = "ClearGrasp Table II: 256x144 nearest, NaN/Inf GT -> 0, M = GT > 0 AND mask; " +
                  std::move(which);
  p.score_width = 256;
  p.score_height = 144;
  p.valid_gt_min = 0.0;
  p.valid_gt_min_inclusive = false;
  p.input_min_depth = 0.1;
  p.input_max_depth = 1.5;
  p.input_above_max = "clamp";
  p.depth_bin_edges = {0.0, 0.3, 0.5, 0.7, 0.9, 1.1, 1.3, 1.5, 10.0};
  p.frame_set = std::move(frame_set);
  return p;
}

// TDCNet test.py with configs/inference.yaml (repository XianghuiFan/TDCNet): the loader brings
// every frame to 320x240, utils/metrics.py resizes again to 256x144; depth range 0..10 m;
// epsilon denominators. Source of each rule: protocol_rules.cpp and datasets.md.
Protocol tdcnet_code() {
  Protocol p;
  p.name = "tdcnet-code";
  p.description =
      "TDCNet code as shipped (test.py + configs/inference.yaml): nearest 320x240 then 256x144, "
      "depth 0..10 m, M = mask AND GT >= 0.01 m AND GT > 0, empty set = error 0 / delta 0 %";
  p.loader_width = 320;
  p.loader_height = 240;
  p.score_width = 256;
  p.score_height = 144;
  p.gt_min_depth = 0.0;
  p.gt_max_depth = 10.0;
  p.valid_gt_min = 0.01;
  p.valid_gt_min_inclusive = true;
  p.input_min_depth = 0.0;
  p.input_max_depth = 10.0;
  p.input_above_max = "zero";
  p.rgb_input = RgbInput::kF32Bilinear;
  p.empty_mask = EmptyMaskRule::kZeroErrorZeroDelta;
  p.depth_bin_edges = {0.0, 0.3, 0.5, 0.7, 0.9, 1.1, 1.3, 1.5, 10.0};
  return p;
}

// TransCG repository (Galaxies99/TransCG) as shipped for 320x240: datasets/transcg.py +
// utils/data_preparation.py process_data/process_depth with the test section of
// configs/320x240/train_transcg_val_transcg.yaml (depth 0..10 m, depth_norm 10), utils/metrics.py
// MetricsRecorder (no resize, no epsilon in the denominators).
Protocol transcg_code() {
  Protocol p;
  p.name = "transcg-code";
  p.description =
      "TransCG code as shipped (320x240 config): nearest 320x240, depth 0..10 m, M = mask AND "
      "GT/10 >= 0.01 (GT >= 0.1 m), RGB nearest, an empty set makes the mean NaN";
  p.score_width = 320;
  p.score_height = 240;
  p.gt_min_depth = 0.0;
  p.gt_max_depth = 10.0;
  p.valid_gt_min = 0.1;
  p.valid_gt_min_inclusive = true;
  p.input_min_depth = 0.0;
  p.input_max_depth = 10.0;
  p.input_above_max = "zero";
  p.rgb_input = RgbInput::kF32Nearest;
  p.empty_mask = EmptyMaskRule::kNan;
  p.depth_bin_edges = {0.0, 0.3, 0.5, 0.7, 0.9, 1.1, 1.3, 1.5, 10.0};
  return p;
}

// SwinDRNet (repository PKU-EPIC/DREDS) as inference.py runs it: datasets/datasets.py's test
// transform brings every map to 224x224 (nearest), trainer.py inference() scores with
// utils/metrics_depth_restoration.py get_metrics_depth_restoration_inference(gt, pred, 224, 126,
// mask), whose F.interpolate(size=[224, 126]) means 224 rows by 126 columns. Per-image means over
// the images with a valid pixel (num_valid), not the validation loop's per-sample accumulation.
Protocol dreds_code() {
  Protocol p;
  p.name = "dreds-code";
  p.description =
      "SwinDRNet inference.py's scoring: nearest 224x224 then 126 wide x 224 high, NaN/Inf GT "
      "-> 0, M = GT > 0 AND mask (transparent + specular; inference.py's default also counts "
      "diffuse objects), per-image means over the images with a valid pixel";
  p.loader_width = 224;
  p.loader_height = 224;
  p.score_width = 126;
  p.score_height = 224;
  p.valid_gt_min = 0.0;
  p.valid_gt_min_inclusive = false;
  p.model_input_width = 224;
  p.model_input_height = 224;
  p.rgb_input = RgbInput::kF32Nearest;
  p.empty_mask = EmptyMaskRule::kExclude;
  p.depth_bin_edges = {0.0, 0.3, 0.5, 0.7, 0.9, 1.1, 1.3, 1.5, 10.0};
  return p;
}

}  // namespace

std::vector<std::string> protocol_names() {
  return {"transcg",         "cleargrasp",         "cleargrasp-real-test", "cleargrasp-real-val",
          "cleargrasp-real", "tdcnet-code",        "transcg-code",         "cleargrasp-code",
          "dreds-code",      "cleargrasp-two-step"};
}

std::vector<std::string> empty_mask_rule_names() {
  return {"exclude", "zero-error-full-delta", "zero-error-zero-delta", "nan"};
}

std::string empty_mask_rule_name(EmptyMaskRule rule) {
  return empty_mask_rule_names().at(static_cast<std::size_t>(rule));
}

EmptyMaskRule parse_empty_mask_rule(const std::string& name) {
  const auto names = empty_mask_rule_names();
  for (std::size_t k = 0; k < names.size(); ++k)
    if (names[k] == name) return static_cast<EmptyMaskRule>(k);
  throw MetricsError("unknown empty-mask rule '" + name +
                     "' (known: exclude, zero-error-full-delta, zero-error-zero-delta, nan)");
}

std::vector<std::string> failed_frame_rule_names() { return {"exclude", "count-as-zero"}; }

std::string failed_frame_rule_name(FailedFrameRule rule) {
  return failed_frame_rule_names().at(static_cast<std::size_t>(rule));
}

FailedFrameRule parse_failed_frame_rule(const std::string& name) {
  const auto names = failed_frame_rule_names();
  for (std::size_t k = 0; k < names.size(); ++k)
    if (names[k] == name) return static_cast<FailedFrameRule>(k);
  throw MetricsError("unknown failed-frame rule '" + name + "' (known: exclude, count-as-zero)");
}

std::vector<std::string> rgb_input_names() {
  return {"u8-bilinear", "f32-bilinear", "f32-nearest"};
}

std::string rgb_input_name(RgbInput rule) {
  return rgb_input_names().at(static_cast<std::size_t>(rule));
}

RgbInput parse_rgb_input(const std::string& name) {
  const auto names = rgb_input_names();
  for (std::size_t k = 0; k < names.size(); ++k)
    if (names[k] == name) return static_cast<RgbInput>(k);
  throw MetricsError("unknown RGB input rule '" + name +
                     "' (known: u8-bilinear, f32-bilinear, f32-nearest)");
}

namespace {

// The named protocol with its published defaults (make_protocol applies the overrides).
Protocol preset(const std::string& name) {
  if (name == "transcg") return transcg();
  if (name == "cleargrasp") {
    return cleargrasp(name, {}, "frame set: the subsets selected with --subset (all if none)");
  }
  if (name == "cleargrasp-real-test") {
    return cleargrasp(name, {"real-test/d415", "real-test/d435"}, "frame set: real-test d415+d435");
  }
  if (name == "cleargrasp-real-val") {
    return cleargrasp(name, {"real-val/d435"}, "frame set: real-val d435");
  }
  if (name == "cleargrasp-real") {
    return cleargrasp(name, {"real-test/d415", "real-test/d435", "real-val/d435"},
                      "frame set: real-test d415+d435 and real-val d435");
  }
  if (name == "tdcnet-code") return tdcnet_code();
  if (name == "transcg-code") return transcg_code();
  if (name == "dreds-code") return dreds_code();
  if (name == "cleargrasp-code") {
    // ClearGrasp eval_depth_completion.py: the same one-step 256x144 scoring; an empty pixel set
    // gives torch's mean of nothing (NaN), which its dataset sum carries.
    Protocol p = cleargrasp(name, {}, "ClearGrasp's own eval_depth_completion.py rules");
    p.description =
        "ClearGrasp eval_depth_completion.py as shipped: 256x144 nearest from the stored size, "
        "NaN/Inf GT -> 0, M = GT > 0 AND mask, an empty set makes the mean NaN, a skipped frame "
        "counts as 0";
    p.empty_mask = EmptyMaskRule::kNan;
    p.failed_frame = FailedFrameRule::kCountAsZero;
    return p;
  }
  if (name == "cleargrasp-two-step") {
    // TransCG-family loaders (TDCNet datasets/cleargrasp.py) bring ClearGrasp frames to 320x240
    // first; their metrics then resize to 256x144.
    Protocol p =
        cleargrasp(name, {}, "two-step resize 320x240 -> 256x144 (TransCG-family loaders)");
    p.description =
        "ClearGrasp scoring after a TransCG-family loader: nearest 320x240 then 256x144, NaN/Inf "
        "GT -> 0, M = GT > 0 AND mask";
    p.loader_width = 320;
    p.loader_height = 240;
    return p;
  }
  std::string known;
  for (const auto& n : protocol_names()) known += (known.empty() ? "" : ", ") + n;
  throw MetricsError("unknown protocol '" + name + "' (known: " + known + ")");
}

}  // namespace

std::string ProtocolOverrides::invalid_reason() const {
  for (const auto& [field, value] : {std::pair{"min_depth", min_depth}, {"max_depth", max_depth}}) {
    if (!value) continue;
    if (std::isnan(*value)) return std::string(field) + ": not a number";
    if (*value < 0.0 || std::isinf(*value))
      return std::string(field) + ": " + std::to_string(*value) + " is not a depth >= 0 m";
  }
  if (min_depth && max_depth && *min_depth > *max_depth)
    return "min_depth " + std::to_string(*min_depth) + " is above max_depth " +
           std::to_string(*max_depth);
  return "";
}

Protocol make_protocol(const std::string& name, const ProtocolOverrides& overrides) {
  if (const std::string reason = overrides.invalid_reason(); !reason.empty())
    throw MetricsError("protocol " + name + ": " + reason);
  Protocol p = preset(name);
  const bool transcg_like = p.gt_max_depth > 0.0;
  if (overrides.min_depth) {
    p.input_min_depth = *overrides.min_depth;
    if (transcg_like) p.gt_min_depth = *overrides.min_depth;
  }
  if (overrides.max_depth) {
    p.input_max_depth = *overrides.max_depth;
    if (transcg_like) p.gt_max_depth = *overrides.max_depth;
  }
  if (overrides.compat) {
    if (!overrides.empty_mask.empty() && overrides.empty_mask != "zero-error-full-delta")
      throw MetricsError("--compat means --empty-mask zero-error-full-delta; --empty-mask " +
                         overrides.empty_mask + " contradicts it");
    p.empty_mask = EmptyMaskRule::kZeroErrorFullDelta;
  }
  if (!overrides.empty_mask.empty()) p.empty_mask = parse_empty_mask_rule(overrides.empty_mask);
  if (!overrides.failed_frame.empty())
    p.failed_frame = parse_failed_frame_rule(overrides.failed_frame);
  if (!overrides.rgb_input.empty()) p.rgb_input = parse_rgb_input(overrides.rgb_input);
  if (const std::string reason = p.invalid_reason(); !reason.empty())
    throw MetricsError("protocol '" + p.name + "': " + reason);
  return p;
}

void resolve_frame_set(Protocol& protocol, io::DatasetOptions& dataset) {
  // The frame set is in subsets: it means something only to a reader that takes them.
  const io::DatasetReaderInfo* reader = io::dataset_reader(dataset.dataset);
  const bool takes_subsets = reader && io::find_option(*reader, io::DatasetOption::kSubsets);
  if (!protocol.frame_set.empty()) {
    if (reader && !takes_subsets)
      throw MetricsError("protocol " + protocol.name +
                         " defines its frame set as --subset values; the " + reader->name +
                         " reader takes no --subset option");
    if (dataset.subsets.empty()) {
      dataset.subsets = protocol.frame_set;
    } else if (std::set<std::string>(dataset.subsets.begin(), dataset.subsets.end()) !=
               std::set<std::string>(protocol.frame_set.begin(), protocol.frame_set.end())) {
      throw MetricsError("protocol " + protocol.name +
                         " defines its frame set; --subset disagrees with it");
    }
  } else if (takes_subsets) {
    protocol.frame_set =
        dataset.subsets.empty() ? std::vector<std::string>{"all"} : dataset.subsets;
  }
}

std::string default_protocol_for(const std::string& dataset) {
  // Each reader's registration names its default protocol.
  if (const io::DatasetReaderInfo* reader = io::dataset_reader(dataset))
    return reader->default_protocol;
  throw MetricsError("no default protocol for dataset '" + dataset + "'");
}

namespace {

// "name = value" for a message, the value in its shortest form (1.05, not 1.050000).
template <class T>
std::string field(const char* name, T value) {
  std::ostringstream s;
  s << name << " = " << value;
  return s.str();
}

}  // namespace

std::string Protocol::invalid_reason() const {
  for (const auto& [name, value] : {std::pair{"score_width", score_width},
                                    {"score_height", score_height},
                                    {"model_input_width", model_input_width},
                                    {"model_input_height", model_input_height}})
    if (value <= 0) return field(name, value) + ": a size must be positive";
  if (loader_width < 0 || loader_height < 0 || (loader_width == 0) != (loader_height == 0))
    return field("loader_width", loader_width) + ", " + field("loader_height", loader_height) +
           ": the loader size must be both 0 (none) or both positive";
  // NaN would pass every comparison below and silently disable the bound.
  for (const auto& [name, value] : {std::pair{"gt_min_depth", gt_min_depth},
                                    {"gt_max_depth", gt_max_depth},
                                    {"valid_gt_min", valid_gt_min},
                                    {"input_min_depth", input_min_depth},
                                    {"input_max_depth", input_max_depth}})
    if (!(std::isfinite(value) && value >= 0.0))
      return field(name, value) + ": a depth must be a finite number >= 0";
  if (gt_max_depth > 0 && gt_min_depth > gt_max_depth)
    return field("gt_min_depth", gt_min_depth) + ": above " + field("gt_max_depth", gt_max_depth);
  if (input_max_depth > 0 && input_min_depth > input_max_depth)
    return field("input_min_depth", input_min_depth) + ": above " +
           field("input_max_depth", input_max_depth);
  if (input_above_max != "zero" && input_above_max != "clamp")
    return "input_above_max = '" + input_above_max + "': must be 'zero' or 'clamp'";
  if (thresholds.size() != 3)
    return field("thresholds", thresholds.size()) +
           " values: the metrics take exactly three delta thresholds";
  // The ratio max(d/g, g/d) is never below 1: a threshold <= 1 would count no pixel.
  for (const double t : thresholds)
    if (!(std::isfinite(t) && t > 1.0)) return field("thresholds", t) + ": must be above 1";
  if (depth_bin_edges.size() == 1) return "depth_bin_edges: one edge; the bins need >= 2";
  for (std::size_t i = 0; i < depth_bin_edges.size(); ++i)
    if (!std::isfinite(depth_bin_edges[i]) ||
        (i > 0 && !(depth_bin_edges[i] > depth_bin_edges[i - 1])))
      return field("depth_bin_edges", depth_bin_edges[i]) +
             ": the edges must be finite and strictly increasing";
  return "";
}

nlohmann::json to_json(const Protocol& p) {
  return {{"name", p.name},
          {"description", p.description},
          {"loader_width", p.loader_width},
          {"loader_height", p.loader_height},
          {"score_width", p.score_width},
          {"score_height", p.score_height},
          {"resize", "nearest (floor(x*W_src/W_dst))"},
          {"gt_min_depth", p.gt_min_depth},
          {"gt_max_depth", p.gt_max_depth},
          {"valid_gt_min", p.valid_gt_min},
          {"valid_gt_min_inclusive", p.valid_gt_min_inclusive},
          {"input_min_depth", p.input_min_depth},
          {"input_max_depth", p.input_max_depth},
          {"input_above_max", p.input_above_max},
          {"model_input_width", p.model_input_width},
          {"model_input_height", p.model_input_height},
          {"rgb_input", rgb_input_name(p.rgb_input)},
          {"empty_mask_rule", empty_mask_rule_name(p.empty_mask)},
          {"failed_frame_rule", failed_frame_rule_name(p.failed_frame)},
          {"thresholds", p.thresholds},
          {"depth_bin_edges", p.depth_bin_edges},
          {"frame_set", p.frame_set},
          {"invalid_prediction_rule",
           "non-finite or <= 0 prediction scored as depth 0: error = GT, outside every threshold"}};
}

Protocol protocol_from_json(const nlohmann::json& j) {
  try {
    Protocol p;
    p.name = j.at("name").get<std::string>();
    p.description = j.value("description", "");
    // Fields added after the first release default to their one-step / paper values, so older
    // summary.json and run.json files still read.
    p.loader_width = j.value("loader_width", 0);
    p.loader_height = j.value("loader_height", 0);
    p.score_width = j.at("score_width").get<int>();
    p.score_height = j.at("score_height").get<int>();
    p.gt_min_depth = j.at("gt_min_depth").get<double>();
    p.gt_max_depth = j.at("gt_max_depth").get<double>();
    p.valid_gt_min = j.at("valid_gt_min").get<double>();
    p.valid_gt_min_inclusive = j.at("valid_gt_min_inclusive").get<bool>();
    p.input_min_depth = j.at("input_min_depth").get<double>();
    p.input_max_depth = j.at("input_max_depth").get<double>();
    p.input_above_max = j.at("input_above_max").get<std::string>();
    p.model_input_width = j.at("model_input_width").get<int>();
    p.model_input_height = j.at("model_input_height").get<int>();
    if (j.contains("empty_mask_rule")) {
      p.empty_mask = parse_empty_mask_rule(j.at("empty_mask_rule").get<std::string>());
    } else if (j.contains("compat_empty_mask")) {  // before empty_mask_rule existed
      p.empty_mask = j.at("compat_empty_mask").get<bool>() ? EmptyMaskRule::kZeroErrorFullDelta
                                                           : EmptyMaskRule::kExclude;
    }
    p.failed_frame = parse_failed_frame_rule(j.value("failed_frame_rule", std::string("exclude")));
    p.rgb_input = parse_rgb_input(j.value("rgb_input", std::string("u8-bilinear")));
    p.thresholds = j.at("thresholds").get<std::vector<double>>();
    p.depth_bin_edges = j.at("depth_bin_edges").get<std::vector<double>>();
    p.frame_set = j.at("frame_set").get<std::vector<std::string>>();
    if (const std::string reason = p.invalid_reason(); !reason.empty())
      throw MetricsError("protocol '" + p.name + "': " + reason);
    return p;
  } catch (const nlohmann::json::exception& e) {
    throw MetricsError(std::string("protocol JSON: ") + e.what());
  }
}

}  // namespace hdc::metrics
