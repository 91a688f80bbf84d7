// `hdc-eval protocols --diff A B --dataset ...`: the measured effect of each rule where two
// protocols differ. The methods are scored under A, then A's rules are switched to B's one at a
// time (in rule order, the empty-mask rule last: under `nan` every later step would read NaN),
// so each step's change is that one rule's effect. Each weights file is loaded and hashed once;
// its model follows each step's input rules.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "io/dataset.h"
#include "jobs/evaluation_methods.h"
#include "metrics/frame_metrics.h"
#include "metrics/protocol.h"

namespace hdc::jobs {

struct ProtocolEffectsOptions {
  std::string from;  // protocol A (a name of metrics::protocol_names())
  std::string to;    // protocol B
  io::DatasetOptions dataset;
  MethodSpecs methods;

  // Empty when valid, else what is wrong (naming the command-line option).
  std::string invalid_reason() const;
};

// One method scored at one step.
struct ProtocolEffectRow {
  std::size_t step = 0;  // 0: under A as it is
  std::string rule;      // the rule key taken from B at this step; "(A)" at step 0
  std::string method;
  std::size_t frames = 0;  // scored frames
  std::size_t empty_mask = 0;
  std::optional<metrics::MetricValues> metrics;  // none: no scored pixel (NaN row)
  // Relative RMSE change from the step before (0.01 = +1 %); none at step 0, where either RMSE
  // is missing or the earlier one is 0.
  std::optional<double> rmse_change;
};

struct ProtocolEffects {
  std::string dataset;                  // the reader's name
  std::size_t frames = 0;               // frames in the selection
  std::vector<std::string> rules;       // the differing rule keys, in the order they are taken
  std::vector<ProtocolEffectRow> rows;  // step by step, methods in their order
};

// Throws JobError for invalid options and the libraries' errors for the dataset and methods.
ProtocolEffects measure_protocol_effects(const ProtocolEffectsOptions& options);

// The rule keys where a and b differ, in rule order (metrics/protocol_rules.h).
std::vector<std::string> differing_rules(const metrics::Protocol& a, const metrics::Protocol& b);

}  // namespace hdc::jobs
