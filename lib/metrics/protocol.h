// An evaluation protocol: every parameter that decides how a published number is computed.
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>
#include "io/dataset.h"

namespace hdc::metrics {

// A frame whose scored pixel set is empty:
//   kExclude: left out of the means and counted (the paper protocols; our default);
//   kZeroErrorFullDelta: counted with error 0 and every delta 100 % (the rule protocols.md
//     gives for the official TransCG code; `--compat`);
//   kZeroErrorZeroDelta: counted with error 0 and every delta 0 % (epsilon denominators,
//     sum / (0 + 1e-8), as in TDCNet's utils/metrics.py);
//   kNan: the frame's 0/0 is NaN and makes the dataset mean NaN (TransCG's utils/metrics.py,
//     ClearGrasp's compute_errors); hdc-eval reports that mean as null and counts the frames.
enum class EmptyMaskRule { kExclude, kZeroErrorFullDelta, kZeroErrorZeroDelta, kNan };

// Model RGB input: kU8Bilinear resizes the 8-bit image bilinearly (cv::INTER_LINEAR), then
// divides by 255; kF32Bilinear converts to float32 first, then resizes bilinearly, then divides
// (TDCNet's loaders); kF32Nearest converts to float32 and resizes with the nearest rule (TransCG's
// process_data). Bilinear on 8-bit data rounds every output to an integer; on float it does not.
enum class RgbInput { kU8Bilinear, kF32Bilinear, kF32Nearest };

// A frame a method could not predict (skipped with --on-error skip): kExclude leaves it out of
// that method's means (it is listed and counted as skipped); kCountAsZero counts it with error 0
// and deltas 0 %, as ClearGrasp's eval_depth_completion.py does (it skips a failed frame but
// divides its sums by the number of all frames).
enum class FailedFrameRule { kExclude, kCountAsZero };

// All fields are named and serialised into summary.json, so a table always says which protocol
// produced it. Where each value comes from upstream: metrics/protocol_rules.h (`hdc-eval
// protocols --show NAME`) and datasets.md.
struct Protocol {
  std::string name;         // "transcg" | "cleargrasp" | "cleargrasp-real-test" | ...
  std::string description;  // one line for humans

  // Loader resolution: where set (> 0), GT, mask, sensor depth and prediction are first
  // resized to it with resize_nearest() (TransCG-family loaders bring every frame to their
  // image_size before the metrics resize again), then to the scoring size. 0 = one step.
  int loader_width = 0;
  int loader_height = 0;
  // Scoring resolution: prediction, GT and mask are resized to it with resize_nearest().
  int score_width = 0;
  int score_height = 0;

  // GT preparation (after resizing): non-finite -> 0; then, where the bound is > 0, GT outside
  // [gt_min_depth, gt_max_depth] -> 0 (TransCG applies its depth range to the GT too).
  double gt_min_depth = 0.0;
  double gt_max_depth = 0.0;
  // The "zero mask": a pixel has valid GT when GT >= valid_gt_min (inclusive) or
  // GT > valid_gt_min (exclusive). TransCG: GT >= 0.01; ClearGrasp: GT > 0.
  double valid_gt_min = 0.0;
  bool valid_gt_min_inclusive = false;

  // Sensor-depth (model input) preparation: non-finite -> 0, below input_min_depth -> 0, above
  // input_max_depth -> 0 or clamped to input_max_depth ("zero" | "clamp"). Used by the built-in
  // `raw` and `inpaint` methods and by model inference.
  double input_min_depth = 0.0;
  double input_max_depth = 0.0;
  std::string input_above_max = "zero";
  // Resolution the TransCG-family networks take as input (their output is then scored as above).
  int model_input_width = 320;
  int model_input_height = 240;
  // How the 8-bit RGB becomes the model's [0, 1] input (rgb_input_names()).
  RgbInput rgb_input = RgbInput::kU8Bilinear;

  // Headline metrics use M = object mask AND valid GT; whole-image metrics use M = valid GT.
  // What a frame whose M is empty contributes to the means (empty_mask_rule_names()).
  EmptyMaskRule empty_mask = EmptyMaskRule::kExclude;
  // What a frame skipped for a method contributes to its means (failed_frame_rule_names()).
  FailedFrameRule failed_frame = FailedFrameRule::kExclude;

  // delta thresholds (fixed by the papers) and GT-depth bins [lo, hi) of the per-bin breakdown
  // (pixel-pooled over the object set; the last bin includes its upper edge).
  std::vector<double> thresholds = {1.05, 1.10, 1.25};
  std::vector<double> depth_bin_edges;

  // Which frames the protocol is defined on (ClearGrasp: which real subsets); empty = the
  // dataset selection given on the command line, recorded as such.
  std::vector<std::string> frame_set;

  // "" when the parameters are consistent, else the first field at fault and the constraint it
  // violates ("score_width = 0: the scoring size must be positive"). make_protocol,
  // protocol_from_json and the evaluation refuse such a protocol (MetricsError).
  std::string invalid_reason() const;
};

// Names accepted by make_protocol(), in a stable order: the paper protocols first, then the
// presets that reproduce each upstream repository's code as shipped (`*-code`, ...).
std::vector<std::string> protocol_names();

// Names of the enum values as written in JSON and accepted on the command line.
std::vector<std::string> empty_mask_rule_names();
std::string empty_mask_rule_name(EmptyMaskRule rule);
EmptyMaskRule parse_empty_mask_rule(const std::string& name);  // MetricsError if unknown
std::vector<std::string> failed_frame_rule_names();
std::string failed_frame_rule_name(FailedFrameRule rule);
FailedFrameRule parse_failed_frame_rule(const std::string& name);  // MetricsError if unknown
std::vector<std::string> rgb_input_names();
std::string rgb_input_name(RgbInput rule);
RgbInput parse_rgb_input(const std::string& name);  // MetricsError if unknown

// The main job's protocol options on top of a named protocol: a depth range (unset: the
// protocol's default; TransCG-like protocols, which range-limit the GT, apply it to GT and
// input, the others to the input only) and the official rules by name.
struct ProtocolOverrides {
  std::optional<double> min_depth;  // metres, >= 0
  std::optional<double> max_depth;
  bool compat = false;     // = empty_mask "zero-error-full-delta" (an error if empty_mask differs)
  std::string empty_mask;  // EmptyMaskRule name; empty: the preset's
  std::string failed_frame;  // FailedFrameRule name; empty: the preset's
  std::string rgb_input;     // RgbInput name; empty: the preset's

  // "" when the overrides can be applied, else the field and the violated constraint
  // ("min_depth: not a number", "max_depth: -1 is below 0").
  std::string invalid_reason() const;
};

// The named protocol with its published defaults and `overrides` applied, checked. The one way
// to make a protocol (the CLI, the jobs and the Python module). Throws MetricsError for an
// unknown name or invalid overrides.
Protocol make_protocol(const std::string& name, const ProtocolOverrides& overrides = {});

// A protocol that names its frame set (the ClearGrasp real protocols) selects it as the
// dataset's subsets; subsets given explicitly must agree, and a reader that takes no subsets
// cannot run it (MetricsError otherwise). Another protocol on a reader that takes subsets
// (cleargrasp) records them (or "all") in protocol.frame_set.
void resolve_frame_set(Protocol& protocol, io::DatasetOptions& dataset);
// The protocol a dataset uses when none is named: its reader's default_protocol
// (io/dataset_registry.h). Throws MetricsError for an unknown dataset.
std::string default_protocol_for(const std::string& dataset);

nlohmann::json to_json(const Protocol& protocol);
Protocol protocol_from_json(const nlohmann::json& json);

}  // namespace hdc::metrics
