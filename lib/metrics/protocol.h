// An evaluation protocol: every parameter that decides how a published number is computed.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace hdc::metrics {

// All fields are named and serialised into summary.json, so a table always says which protocol
// produced it. See /work/shared/spec/protocols.md for where each value comes from.
struct Protocol {
  std::string name;         // "transcg" | "cleargrasp" | "cleargrasp-real-test" | ...
  std::string description;  // one line for humans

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

  // Headline metrics use M = object mask AND valid GT; whole-image metrics use M = valid GT.
  // A frame whose M is empty is excluded from the means and counted, unless compat_empty_mask
  // reproduces the official code: the frame then counts with error 0 and thresholds 100%.
  bool compat_empty_mask = false;

  // delta thresholds (fixed by the papers) and GT-depth bins [lo, hi) of the per-bin breakdown
  // (pixel-pooled over the object set; the last bin includes its upper edge).
  std::vector<double> thresholds = {1.05, 1.10, 1.25};
  std::vector<double> depth_bin_edges;

  // Which frames the protocol is defined on (ClearGrasp: which real subsets); empty = the
  // dataset selection given on the command line, recorded as such.
  std::vector<std::string> frame_set;
};

// Names accepted by make_protocol(), in a stable order.
std::vector<std::string> protocol_names();

// The named protocol with its published defaults. Throws MetricsError for an unknown name.
Protocol make_protocol(const std::string& name);
// The protocol a dataset uses when none is named ("transcg" or "cleargrasp").
std::string default_protocol_for(const std::string& dataset);

// Throws MetricsError when parameters are inconsistent (non-positive size, min > max, ...).
void validate(const Protocol& protocol);

nlohmann::json to_json(const Protocol& protocol);
Protocol protocol_from_json(const nlohmann::json& json);

}  // namespace hdc::metrics
