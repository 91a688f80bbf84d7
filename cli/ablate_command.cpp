// `hdc-eval ablate`: the SMFM / BTMFM ablation (the paper's Table III). Each --variant LABEL=FILE
// names an HDCNet weights file; its label must match the fusion flags recorded in the weights
// (a mislabelled file would put a wrong row in the table). Runs the main job over all variants
// (plus any --pred / --method) and writes the report with the Table III layout.
#include <map>
#include <memory>
#include <stdexcept>

#include "cli/commands.h"
#include "cli/evaluation_run.h"
#include "model/model.h"

namespace hdc::cli {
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

// Checks one --variant and returns its model spec (method name hdcnet-LABEL).
ModelSpec check_variant(const std::string& spec) {
  const auto [label, file] = split_assignment(spec, "--variant");
  const auto it = variant_labels().find(label);
  if (it == variant_labels().end())
    throw std::runtime_error("--variant '" + spec +
                             "': the label must be none, smfm, btmfm or both");
  const model::Model m = model::Model::load(file);
  // HDCNet with both modules off is TDCNet (models.md), so `none` may be a tdcnet file.
  const bool arch_ok = m.arch() == "hdcnet" || (m.arch() == "tdcnet" && label == "none");
  if (!arch_ok)
    throw std::runtime_error("--variant " + label + " (" + file + "): the weights are " + m.arch() +
                             ", the ablation is of hdcnet (tdcnet only as 'none')");
  const Flags recorded{m.config().value("smfm", false), m.config().value("btmfm", false)};
  if (recorded.smfm != it->second.smfm || recorded.btmfm != it->second.btmfm) {
    throw std::runtime_error("--variant " + label + " (" + file + ") is labelled " +
                             describe(it->second) + " but its weights record " +
                             describe(recorded) +
                             " (config smfm=" + (recorded.smfm ? "true" : "false") +
                             ", btmfm=" + (recorded.btmfm ? "true" : "false") + "): label it '" +
                             label_for(recorded) + "'");
  }
  return {"hdcnet-" + label, file};
}

}  // namespace

void add_ablate_command(CLI::App& app) {
  auto args = std::make_shared<EvaluationArgs>();
  auto variants = std::make_shared<std::vector<std::string>>();
  CLI::App* cmd = app.add_subcommand(
      "ablate", "SMFM/BTMFM ablation (Table III): evaluate HDCNet variants, check their flags");
  cmd->add_option("--variant", *variants,
                  "LABEL=FILE.h5 with LABEL none, smfm, btmfm or both (the fusion modules on)")
      ->required();
  add_evaluation_options(*cmd, *args, "Evaluation", false);
  cmd->callback([args, variants] {
    std::vector<ModelSpec> models;
    std::map<std::string, std::string> seen;
    for (const std::string& v : *variants) {
      ModelSpec spec = check_variant(v);
      if (!seen.emplace(spec.first, v).second)
        throw std::runtime_error("--variant '" + v + "': label given twice");
      models.push_back(std::move(spec));
    }
    reports::ReportOptions report;
    report.ablation = true;
    run_evaluation(*args, models, report);
  });
}

}  // namespace hdc::cli
