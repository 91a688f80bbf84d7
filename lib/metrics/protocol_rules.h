// A protocol as a list of named rules, each with the upstream file and function it reproduces:
// what `hdc-eval protocols` lists and `hdc-eval protocols --diff A B` compares rule by rule.
#pragma once

#include <string>
#include <vector>

#include "metrics/protocol.h"

namespace hdc::metrics {

struct ProtocolRule {
  std::string key;     // stable identifier, e.g. "resize", "empty_mask"
  std::string value;   // the rule in words, e.g. "nearest to 320x240, then to 256x144"
  std::string source;  // upstream file and function (or paper) it comes from
};

// Every rule of `protocol` in a fixed order (the same keys for every protocol). Sources are
// those of the named preset (protocol.name); a rule changed from its preset's value (options on
// the command line) says so instead.
std::vector<ProtocolRule> protocol_rules(const Protocol& protocol);

// The keys of protocol_rules(), in order.
std::vector<std::string> protocol_rule_keys();

// `protocol` with the parameters behind rule `key` taken from `other` (to measure one rule's
// effect). Throws MetricsError for an unknown key.
void take_rule(Protocol& protocol, const Protocol& other, const std::string& key);

}  // namespace hdc::metrics
