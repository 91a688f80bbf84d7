#include "metrics/protocol.h"

#include <algorithm>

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

}  // namespace

std::vector<std::string> protocol_names() {
  return {"transcg", "cleargrasp", "cleargrasp-real-test", "cleargrasp-real-val",
          "cleargrasp-real"};
}

Protocol make_protocol(const std::string& name) {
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
  std::string known;
  for (const auto& n : protocol_names()) known += (known.empty() ? "" : ", ") + n;
  throw MetricsError("unknown protocol '" + name + "' (known: " + known + ")");
}

std::string default_protocol_for(const std::string& dataset) {
  if (dataset == "transcg") return "transcg";
  if (dataset == "cleargrasp") return "cleargrasp";
  throw MetricsError("no default protocol for dataset '" + dataset + "'");
}

void validate(const Protocol& p) {
  const std::string where = "protocol '" + p.name + "': ";
  if (p.score_width <= 0 || p.score_height <= 0) {
    throw MetricsError(where + "scoring size must be positive");
  }
  if (p.model_input_width <= 0 || p.model_input_height <= 0) {
    throw MetricsError(where + "model input size must be positive");
  }
  if (p.gt_min_depth < 0 || p.gt_max_depth < 0 || p.input_min_depth < 0 || p.input_max_depth < 0) {
    throw MetricsError(where + "depth bounds must be >= 0");
  }
  if (p.gt_max_depth > 0 && p.gt_min_depth > p.gt_max_depth) {
    throw MetricsError(where + "GT min depth exceeds max depth");
  }
  if (p.input_max_depth > 0 && p.input_min_depth > p.input_max_depth) {
    throw MetricsError(where + "input min depth exceeds max depth");
  }
  if (p.input_above_max != "zero" && p.input_above_max != "clamp") {
    throw MetricsError(where + "input_above_max must be 'zero' or 'clamp'");
  }
  if (p.thresholds.size() != 3) throw MetricsError(where + "exactly three delta thresholds");
  if (p.depth_bin_edges.size() == 1) throw MetricsError(where + "depth bins need >= 2 edges");
  if (!std::is_sorted(p.depth_bin_edges.begin(), p.depth_bin_edges.end()) ||
      std::adjacent_find(p.depth_bin_edges.begin(), p.depth_bin_edges.end()) !=
          p.depth_bin_edges.end()) {
    throw MetricsError(where + "depth bin edges must be strictly increasing");
  }
}

nlohmann::json to_json(const Protocol& p) {
  return {{"name", p.name},
          {"description", p.description},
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
          {"compat_empty_mask", p.compat_empty_mask},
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
    p.compat_empty_mask = j.at("compat_empty_mask").get<bool>();
    p.thresholds = j.at("thresholds").get<std::vector<double>>();
    p.depth_bin_edges = j.at("depth_bin_edges").get<std::vector<double>>();
    p.frame_set = j.at("frame_set").get<std::vector<std::string>>();
    validate(p);
    return p;
  } catch (const nlohmann::json::exception& e) {
    throw MetricsError(std::string("protocol JSON: ") + e.what());
  }
}

}  // namespace hdc::metrics
