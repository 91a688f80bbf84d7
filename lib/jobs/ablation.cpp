#include "jobs/ablation.h"

#include <map>

#include "jobs/error.h"
#include "model/weights_file.h"

namespace hdc::jobs {
namespace {

struct Flags {
  bool smfm, btmfm;
};

const std::map<std::string, Flags>& variant_labels() {
  static const std::map<std::string, Flags> labels = {{"none", {false, false}},
                                                      {"smfm", {true, false}},
                                                      {"btmfm", {false, true}},
                                                      {"both", {true, true}}};
  return labels;
}

std::string describe(const Flags& f) {
  return std::string("SMFM ") + (f.smfm ? "on" : "off") + ", BTMFM " + (f.btmfm ? "on" : "off");
}

std::string label_for(const Flags& f) {
  for (const auto& [label, flags] : variant_labels())
    if (flags.smfm == f.smfm && flags.btmfm == f.btmfm) return label;
  return "?";
}

// What is wrong with the labels (unknown, or given twice), or "": checked before any file is read.
std::string labels_reason(const std::vector<NamedPath>& variants) {
  std::map<std::string, int> seen;
  for (const auto& [label, file] : variants) {
    if (!variant_labels().contains(label))
      return "--variant '" + label + "=" + file.string() +
             "': the label must be none, smfm, btmfm or both";
    if (++seen[label] > 1)
      return "--variant '" + label + "=" + file.string() + "': label given twice";
  }
  return "";
}

NamedPath check_variant(const std::string& label, const std::filesystem::path& path) {
  const std::string file = path.string();
  const auto it = variant_labels().find(label);
  // The header alone: the tensors are loaded once, by the run's model method.
  const model::WeightsHeader m = model::read_weights_header(path);
  // HDCNet with both modules off is TDCNet (models.md), so `none` may be a tdcnet file.
  const bool arch_ok = m.arch == "hdcnet" || (m.arch == "tdcnet" && label == "none");
  if (!arch_ok)
    throw JobError("--variant " + label + " (" + file + "): the weights are " + m.arch +
                   ", the ablation is of hdcnet (tdcnet only as 'none')");
  const Flags recorded{m.config.value("smfm", false), m.config.value("btmfm", false)};
  if (recorded.smfm != it->second.smfm || recorded.btmfm != it->second.btmfm) {
    throw JobError("--variant " + label + " (" + file + ") is labelled " + describe(it->second) +
                   " but its weights record " + describe(recorded) +
                   " (config smfm=" + (recorded.smfm ? "true" : "false") +
                   ", btmfm=" + (recorded.btmfm ? "true" : "false") + "): label it '" +
                   label_for(recorded) + "'");
  }
  return {"hdcnet-" + label, path};
}

}  // namespace

std::string AblationOptions::invalid_reason() const {
  if (variants.empty()) return "ablate: give at least one --variant LABEL=WEIGHTS";
  if (std::string reason = labels_reason(variants); !reason.empty()) return reason;
  // The run as ablate makes it: the variants are its models.
  EvaluationRunOptions with_models = run;
  with_models.models.insert(with_models.models.begin(), variants.begin(), variants.end());
  return with_models.invalid_reason();
}

std::vector<NamedPath> ablation_models(const std::vector<NamedPath>& variants) {
  if (const std::string reason = labels_reason(variants); !reason.empty()) throw JobError(reason);
  std::vector<NamedPath> models;
  for (const auto& [label, file] : variants) models.push_back(check_variant(label, file));
  return models;
}

EvaluationRunResult run_ablation(const AblationOptions& options) {
  if (const std::string reason = options.invalid_reason(); !reason.empty()) throw JobError(reason);
  EvaluationRunOptions run = options.run;
  run.models = ablation_models(options.variants);
  run.report.ablation = true;
  return run_evaluation(run);
}

}  // namespace hdc::jobs
