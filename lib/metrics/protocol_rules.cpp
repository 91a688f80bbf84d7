#include "metrics/protocol_rules.h"

#include <cstdio>
#include <map>
#include <optional>

#include "metrics/error.h"

namespace hdc::metrics {
namespace {

std::string metres(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g m", v);
  return buffer;
}

std::string size(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

std::string rule_value(const Protocol& p, const std::string& key) {
  if (key == "resize") {
    const std::string score = size(p.score_width, p.score_height);
    return p.loader_width > 0
               ? "nearest to " + size(p.loader_width, p.loader_height) + ", then to " + score
               : "nearest to " + score + " in one step";
  }
  if (key == "gt_range") {
    std::string r = "NaN/Inf/negative -> 0";
    if (p.gt_min_depth > 0) r += "; GT < " + metres(p.gt_min_depth) + " -> 0";
    if (p.gt_max_depth > 0) r += "; GT > " + metres(p.gt_max_depth) + " -> 0";
    return r;
  }
  if (key == "valid_gt") {
    return std::string("valid = GT ") + (p.valid_gt_min_inclusive ? ">= " : "> ") +
           metres(p.valid_gt_min) + " (and GT > 0); M = object mask AND valid";
  }
  if (key == "empty_mask") {
    switch (p.empty_mask) {
      case EmptyMaskRule::kExclude:
        return "exclude: left out of the mean, counted";
      case EmptyMaskRule::kZeroErrorFullDelta:
        return "zero-error-full-delta: counts with error 0, deltas 100 %";
      case EmptyMaskRule::kZeroErrorZeroDelta:
        return "zero-error-zero-delta: counts with error 0, deltas 0 %";
      case EmptyMaskRule::kNan:
        return "nan: the dataset mean becomes NaN (reported as null)";
    }
  }
  if (key == "failed_frame") {
    return p.failed_frame == FailedFrameRule::kExclude
               ? "exclude: a frame skipped for a method (--on-error skip) is left out, counted"
               : "count-as-zero: a skipped frame counts with error 0 and deltas 0 %";
  }
  if (key == "input_depth") {
    std::string r = "NaN/Inf/negative -> 0";
    if (p.input_min_depth > 0) r += "; < " + metres(p.input_min_depth) + " -> 0";
    if (p.input_max_depth > 0) {
      r += "; > " + metres(p.input_max_depth) +
           (p.input_above_max == "clamp" ? " clamped to it" : std::string(" -> 0"));
    }
    return r;
  }
  if (key == "model_input_size") return size(p.model_input_width, p.model_input_height);
  if (key == "rgb_input") {
    switch (p.rgb_input) {
      case RgbInput::kU8Bilinear:
        return "u8-bilinear: 8-bit resized bilinearly, then / 255";
      case RgbInput::kF32Bilinear:
        return "f32-bilinear: float32 first, resized bilinearly, then / 255";
      case RgbInput::kF32Nearest:
        return "f32-nearest: float32, resized nearest, then / 255";
    }
  }
  if (key == "thresholds") {
    std::string r = "max(d/g, g/d) <";
    char buffer[32];
    for (double t : p.thresholds) {
      std::snprintf(buffer, sizeof buffer, " %g", t);
      r += buffer;
    }
    return r;
  }
  if (key == "frame_set") {
    if (p.frame_set.empty()) return "the dataset selection given (--split/--camera/--subset)";
    std::string r;
    for (const auto& f : p.frame_set) r += (r.empty() ? "" : " + ") + f;
    return r;
  }
  throw MetricsError("unknown protocol rule '" + key + "'");
}

using Sources = std::map<std::string, std::string>;

const char* const kPaperTransCG = "TransCG paper (Fang et al., RA-L 2022), Table I protocol";
const char* const kPaperClearGrasp =
    "ClearGrasp paper (Sajjan et al., ICRA 2020), Table II protocol";

Sources transcg_sources() {
  return {{"resize", std::string(kPaperTransCG) + ": every image to 320x240, nearest"},
          {"gt_range", std::string(kPaperTransCG) + ": 0.3..1.5 m (the paper's commit)"},
          {"valid_gt", std::string(kPaperTransCG) + ": zero_mask GT >= 0.01 m"},
          {"empty_mask", "hdc-eval's rule (spec/protocols.md): never count a 0/0 frame"},
          {"failed_frame", "hdc-eval's rule: a skipped frame is listed and counted, never scored"},
          {"input_depth", std::string(kPaperTransCG) + ": the same 0.3..1.5 m range"},
          {"model_input_size", "TransCG-family networks: 320x240"},
          {"rgb_input", "hdc-eval's default (spec/protocols.md, model input conventions)"},
          {"thresholds", std::string(kPaperTransCG) + ": delta 1.05 / 1.10 / 1.25"},
          {"frame_set", "TransCG metadata.json test split"}};
}

Sources cleargrasp_sources() {
  return {{"resize", std::string(kPaperClearGrasp) + ": score at 256x144, nearest"},
          {"gt_range", std::string(kPaperClearGrasp) + ": NaN/Inf GT -> 0"},
          {"valid_gt", std::string(kPaperClearGrasp) + ": M = GT > 0 AND mask"},
          {"empty_mask", "hdc-eval's rule (spec/protocols.md): never count a 0/0 frame"},
          {"failed_frame", "hdc-eval's rule: a skipped frame is listed and counted, never scored"},
          {"input_depth",
           "spec/protocols.md: ClearGrasp input preparation (< 0.1 m -> 0, > 1.5 m "
           "clamped)"},
          {"model_input_size", "TransCG-family networks: 320x240"},
          {"rgb_input", "hdc-eval's default (spec/protocols.md, model input conventions)"},
          {"thresholds", std::string(kPaperClearGrasp) + ": delta 1.05 / 1.10 / 1.25"},
          {"frame_set", "the ClearGrasp real subsets the protocol names"}};
}

// TDCNet: repository XianghuiFan/TDCNet (configs/inference.yaml, utils/metrics.py,
// datasets/cleargrasp.py; utils/data_preparation.py as in TransCG's data_dict version).
Sources tdcnet_code_sources() {
  return {
      {"resize",
       "TDCNet configs/inference.yaml dataset.test.image_size (320, 240): the loader "
       "(utils/data_preparation.py process_data, cv2.INTER_NEAREST); then utils/metrics.py "
       "MetricsRecorder.evaluate_batch: transforms.Resize([144, 256], NEAREST) on pred, depth_gt, "
       "zero_mask and depth_gt_mask"},
      {"gt_range",
       "TDCNet configs/inference.yaml depth_min 0.0, depth_max 10.0 -> "
       "utils/data_preparation.py process_depth (NaN -> 0, < min -> 0, > max -> 0)"},
      {"valid_gt",
       "utils/data_preparation.py process_data: zero_mask = depth_gt >= 0.01 (depth_norm 1.0); "
       "utils/metrics.py evaluate_batch: AND gt > 0 after the resize; Metrics.Masked*: "
       "gt_mask & zero_mask"},
      {"empty_mask",
       "TDCNet utils/metrics.py Metrics.Masked*: sum / (count + epsilon 1e-8); "
       "MetricsRecorder._update_recorder_dict averages per-frame values"},
      {"failed_frame",
       "none upstream: test.py has no skipping (an unreadable frame stops the run); hdc-eval's "
       "--on-error skip leaves it out"},
      {"input_depth", "utils/data_preparation.py process_depth on the raw depth, depth 0.0..10.0"},
      {"model_input_size", "TDCNet configs/inference.yaml image_size (320, 240)"},
      {"rgb_input",
       "TDCNet datasets/cleargrasp.py __getitem__: np.array(Image.open(..), dtype=np.float32), "
       "cv2.resize INTER_LINEAR, then process_data: / 255 (TDCNet's datasets/transcg.py was not "
       "readable; the same float-first order was measured on TransCG)"},
      {"thresholds",
       "TDCNet configs/inference.yaml MaskedThreshold@1.05/1.10/1.25; Metrics.MaskedThreshold: "
       "max(pred / (gt + eps), gt / pred) < delta"},
      {"frame_set",
       "the test split of the dataset config; test_batch_size 8 with shuffle and drop_last "
       "(configs/inference.yaml dataloader) drops N mod 8 random frames upstream: not "
       "reproduced, every frame is scored"}};
}

// TransCG: repository Galaxies99/TransCG (datasets/transcg.py, utils/data_preparation.py,
// utils/metrics.py, configs/320x240/train_transcg_val_transcg.yaml).
Sources transcg_code_sources() {
  return {{"resize",
           "TransCG datasets/transcg.py -> utils/data_preparation.py process_data: cv2.resize(.., "
           "image_size, INTER_NEAREST), image_size (320, 240) in configs/320x240/"
           "train_transcg_val_transcg.yaml; utils/metrics.py MetricsRecorder.evaluate_batch scores "
           "data_dict as it is"},
          {"gt_range",
           "utils/data_preparation.py process_depth: / 1000 (D435) or / 4000 (L515), NaN -> 0, "
           "< depth_min -> 0, > depth_max -> 0; config test section depth_min 0.0, depth_max 10.0"},
          {"valid_gt",
           "utils/data_preparation.py process_data: zero_mask = depth_gt / depth_norm >= 0.01 with "
           "depth_norm 10.0 (GT >= 0.1 m); utils/metrics.py Metrics.Masked*: depth_gt_mask & "
           "zero_mask"},
          {"empty_mask",
           "TransCG utils/metrics.py Metrics.Masked*: sum / count without epsilon: 0/0 = NaN, and "
           "MetricsRecorder's running sum with it"},
          {"failed_frame",
           "none upstream: test.py has no skipping (an unreadable frame stops the run); hdc-eval's "
           "--on-error skip leaves it out"},
          {"input_depth", "utils/data_preparation.py process_depth on the raw depth, 0.0..10.0 m"},
          {"model_input_size", "configs/320x240/*.yaml image_size (320, 240)"},
          {"rgb_input",
           "TransCG datasets/transcg.py __getitem__: np.array(Image.open(rgbN.png), "
           "dtype=np.float32); process_data: cv2.resize INTER_NEAREST, then / 255"},
          {"thresholds",
           "utils/metrics.py Metrics.MaskedThreshold: max(pred / (gt + eps), gt / pred) < delta; "
           "metrics depth_scale 10.0 undoes depth_norm"},
          {"frame_set",
           "datasets/transcg.py: metadata.json test split, D435 perspectives then L515 per scene; "
           "test_batch_size 1"}};
}

// ClearGrasp: repository Shreeyak/cleargrasp, eval_depth_completion/eval_depth_completion.py and
// api/depth_completion_api.py compute_errors.
Sources cleargrasp_code_sources() {
  Sources s = cleargrasp_sources();
  s["resize"] =
      "ClearGrasp eval_depth_completion.py: cv2.resize(depth_gt and seg_mask, (xres, yres), "
      "INTER_NEAREST) once from the stored size; xres 256, yres 144 in "
      "config/config.yaml.sample";
  s["gt_range"] = "eval_depth_completion.py: depth_gt[np.isnan] = 0, depth_gt[np.isinf] = 0";
  s["valid_gt"] = "eval_depth_completion.py: mask_valid_region = (depth_gt > 0) AND seg_mask";
  s["empty_mask"] =
      "api/depth_completion_api.py compute_errors: .mean() over an empty selection is NaN, "
      "which the script's running sums carry";
  s["failed_frame"] =
      "eval_depth_completion.py: a DepthCompletionError skips the frame (continue), but the "
      "means divide the sums by len(rgb_file_list), all frames";
  s["thresholds"] = "compute_errors: max(gt / pred, pred / gt) < 1.05 / 1.10 / 1.25";
  s["frame_set"] =
      "the folders in the config's files list (values are rounded, 5 decimals per frame and 3 / "
      "2 for the means: not reproduced)";
  return s;
}

Sources cleargrasp_two_step_sources() {
  Sources s = cleargrasp_sources();
  s["resize"] =
      "TDCNet datasets/cleargrasp.py ClearGraspRealWorld.__getitem__: cv2.resize to image_size "
      "(320, 240), INTER_NEAREST; then utils/metrics.py evaluate_batch: Resize([144, 256], "
      "NEAREST)";
  return s;
}

// SwinDRNet: repository PKU-EPIC/DREDS (SwinDRNet/inference.py, trainer.py, datasets/datasets.py,
// utils/metrics_depth_restoration.py).
Sources dreds_code_sources() {
  return {
      {"resize",
       "SwinDRNet datasets/datasets.py augs_test: iaa.Resize 224x224, interpolation 'nearest'; "
       "then utils/metrics_depth_restoration.py get_metrics_depth_restoration_inference(gt, pred, "
       "224, 126, mask): F.interpolate(size=[224, 126], mode='nearest') = 224 rows, 126 columns "
       "(trainer.py get_metrics_w 224, get_metrics_h 126)"},
      {"gt_range",
       "get_metrics_depth_restoration_inference: gt_depth[np.isnan] = 0, gt_depth[np.isinf] = 0"},
      {"valid_gt",
       "get_metrics_depth_restoration_inference: mask_valid_region = (gt_depth > 0) AND seg_mask; "
       "trainer.py inference(): seg_mask = ins_mask (instance) or 1 - ins_mask (background). "
       "datasets.py builds ins_mask from material_valid; inference.py's --mask_diffuse defaults "
       "to True, so its instance region also holds diffuse objects (hdc-eval's DREDS/STD mask: "
       "transparent and specular only)"},
      {"empty_mask",
       "get_metrics_depth_restoration_inference: an image with no valid pixel is skipped "
       "(num_valid); trainer.py inference() divides the per-image sums by the valid frame count "
       "(not the validation loop's division by the sample count)"},
      {"failed_frame",
       "none upstream: inference.py has no skipping (an unreadable frame stops the run); "
       "hdc-eval's --on-error skip leaves it out"},
      {"input_depth",
       "datasets.py __getitem__: simulated/raw depth <= 0 -> 0 after the resize (NaN is kept "
       "upstream; hdc-eval sets it to 0)"},
      {"model_input_size", "inference.py --img_size 224 (Swin input)"},
      {"rgb_input",
       "datasets.py __getitem__: PIL RGB, augs_test nearest 224x224, ToTensor (/ 255)"},
      {"thresholds",
       "get_metrics_depth_restoration_inference: max(gt / pred, pred / gt) < 1.05 / 1.10 / "
       "1.25; RMSE, AbsRel, MAE per image"},
      {"frame_set",
       "the test split folder given to inference.py (--val_data_path); trainer.py's val_loader "
       "(batch_size, shuffle, drop_last) drops N mod batch_size random frames upstream: not "
       "reproduced, every frame is scored"}};
}

Sources sources_of(const std::string& preset) {
  if (preset == "transcg") return transcg_sources();
  if (preset == "tdcnet-code") return tdcnet_code_sources();
  if (preset == "transcg-code") return transcg_code_sources();
  if (preset == "cleargrasp-code") return cleargrasp_code_sources();
  if (preset == "dreds-code") return dreds_code_sources();
  if (preset == "cleargrasp-two-step") return cleargrasp_two_step_sources();
  if (preset.rfind("cleargrasp", 0) == 0) return cleargrasp_sources();
  return {};
}

}  // namespace

std::vector<std::string> protocol_rule_keys() {
  return {"resize",      "gt_range",         "valid_gt",  "empty_mask", "failed_frame",
          "input_depth", "model_input_size", "rgb_input", "thresholds", "frame_set"};
}

std::vector<ProtocolRule> protocol_rules(const Protocol& p) {
  std::optional<Protocol> preset;
  try {
    preset = make_protocol(p.name);
  } catch (const MetricsError&) {
  }
  const Sources sources = sources_of(p.name);
  std::vector<ProtocolRule> rules;
  for (const std::string& key : protocol_rule_keys()) {
    ProtocolRule r{key, rule_value(p, key), ""};
    if (auto it = sources.find(key); it != sources.end()) r.source = it->second;
    if (preset && rule_value(*preset, key) != r.value) {
      r.source = "changed from the preset " + p.name + " (" + rule_value(*preset, key) + ")";
    }
    rules.push_back(std::move(r));
  }
  return rules;
}

void take_rule(Protocol& p, const Protocol& o, const std::string& key) {
  if (key == "resize") {
    p.loader_width = o.loader_width;
    p.loader_height = o.loader_height;
    p.score_width = o.score_width;
    p.score_height = o.score_height;
  } else if (key == "gt_range") {
    p.gt_min_depth = o.gt_min_depth;
    p.gt_max_depth = o.gt_max_depth;
  } else if (key == "valid_gt") {
    p.valid_gt_min = o.valid_gt_min;
    p.valid_gt_min_inclusive = o.valid_gt_min_inclusive;
  } else if (key == "empty_mask") {
    p.empty_mask = o.empty_mask;
  } else if (key == "failed_frame") {
    p.failed_frame = o.failed_frame;
  } else if (key == "input_depth") {
    p.input_min_depth = o.input_min_depth;
    p.input_max_depth = o.input_max_depth;
    p.input_above_max = o.input_above_max;
  } else if (key == "model_input_size") {
    p.model_input_width = o.model_input_width;
    p.model_input_height = o.model_input_height;
  } else if (key == "rgb_input") {
    p.rgb_input = o.rgb_input;
  } else if (key == "thresholds") {
    p.thresholds = o.thresholds;
  } else if (key == "frame_set") {
    p.frame_set = o.frame_set;
  } else {
    throw MetricsError("unknown protocol rule '" + key + "'");
  }
}

}  // namespace hdc::metrics
