#include "jobs/protocol_effects.h"

#include <algorithm>
#include <memory>
#include <utility>

#include "io/dataset_registry.h"
#include "jobs/error.h"
#include "metrics/protocol_rules.h"
#include "runs/evaluation.h"

namespace hdc::jobs {

std::string ProtocolEffectsOptions::invalid_reason() const {
  const std::vector<std::string> names = metrics::protocol_names();
  for (const std::string* p : {&from, &to})
    if (std::find(names.begin(), names.end(), *p) == names.end())
      return "--diff: unknown protocol '" + *p + "'";
  if (dataset.dataset.empty()) return "--dataset is required to measure the rules' effects";
  if (dataset.root.empty()) return "--dataset needs --root";
  if (const std::string why = methods.invalid_reason(); !why.empty()) {
    if (methods.models.empty() && methods.predictions.empty() && methods.builtins.empty())
      return "--diff with --dataset needs --weights, --pred or --method";
    return why;
  }
  return {};
}

std::vector<std::string> differing_rules(const metrics::Protocol& a, const metrics::Protocol& b) {
  const auto ra = metrics::protocol_rules(a), rb = metrics::protocol_rules(b);
  std::vector<std::string> keys;
  for (std::size_t k = 0; k < ra.size(); ++k)
    if (ra[k].value != rb[k].value) keys.push_back(ra[k].key);
  return keys;
}

ProtocolEffects measure_protocol_effects(const ProtocolEffectsOptions& options) {
  if (const std::string why = options.invalid_reason(); !why.empty()) throw JobError(why);
  const metrics::Protocol a = metrics::make_protocol(options.from);
  const metrics::Protocol b = metrics::make_protocol(options.to);
  const std::unique_ptr<io::Dataset> dataset =
      io::open_dataset(io::resolve_dataset_options(options.dataset));

  ProtocolEffects effects;
  effects.dataset = dataset->name();
  effects.frames = dataset->size();
  effects.rules = differing_rules(a, b);
  std::stable_partition(effects.rules.begin(), effects.rules.end(),
                        [](const std::string& k) { return k != "empty_mask"; });
  std::vector<std::pair<std::string, metrics::Protocol>> steps = {{"(" + a.name + ")", a}};
  for (const std::string& key : effects.rules) {
    metrics::Protocol next = steps.back().second;
    metrics::take_rule(next, b, key);
    steps.push_back({key, std::move(next)});
  }

  EvaluationMethods methods(options.methods, a);
  runs::EvaluationOptions evaluation;
  evaluation.threads = options.methods.threads;
  std::vector<std::optional<metrics::MetricValues>> previous(methods.predictors().size());
  for (std::size_t s = 0; s < steps.size(); ++s) {
    evaluation.protocol = steps[s].second;
    if (s > 0) methods.set_protocol(evaluation.protocol);
    const runs::EvaluationResult r = runs::evaluate(*dataset, methods.predictors(), evaluation);
    for (std::size_t m = 0; m < r.methods.size(); ++m) {
      const auto& summary = r.methods[m].summary;
      ProtocolEffectRow row;
      row.step = s;
      row.rule = steps[s].first;
      row.method = r.methods[m].name;
      row.frames = summary.frames;
      row.empty_mask = summary.empty_mask;
      row.metrics = summary.metrics;
      if (s > 0 && row.metrics && previous[m] && previous[m]->rmse != 0.0)
        row.rmse_change = row.metrics->rmse / previous[m]->rmse - 1.0;
      previous[m] = row.metrics;
      effects.rows.push_back(std::move(row));
    }
  }
  return effects;
}

}  // namespace hdc::jobs
