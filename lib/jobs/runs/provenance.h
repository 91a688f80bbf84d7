// Where a set of results came from: recorded in summary.json so every number can be traced.
#pragma once

#include <map>
#include <string>

#include <nlohmann/json.hpp>

namespace hdc::runs {

// The run engine works in lib/metrics' terms (protocols, per-frame metrics, accumulators).
using namespace hdc::metrics;

struct WeightsProvenance {
  std::string file;
  std::string sha256;
  std::string arch;
  bool smfm = false;
  bool btmfm = false;
  std::string precision = "fp32";  // the runner's precision for this model: fp32 | bf16
};

struct Provenance {
  std::string hdc_eval_version;
  std::string git_commit;
  std::string dataset_root;
  std::string date;                                  // ISO 8601 UTC, see utc_timestamp()
  std::string command;                               // the command line, shell-quoted
  std::map<std::string, WeightsProvenance> weights;  // by method name (model methods only)
};

// Now, as "YYYY-MM-DDTHH:MM:SSZ".
std::string utc_timestamp();
// argv joined with single-quote shell quoting where needed, so it can be pasted back.
std::string quoted_command_line(int argc, const char* const* argv);

nlohmann::json to_json(const Provenance& provenance);
nlohmann::json to_json(const WeightsProvenance& weights);
// Inverse of to_json(WeightsProvenance); throws nlohmann::json::exception on a missing field.
WeightsProvenance weights_provenance_from_json(const nlohmann::json& json);
// The weights provenance of each model method, by name (summary.json's provenance.weights and
// run.json's weights), and its inverse.
using MethodWeights = std::map<std::string, WeightsProvenance>;
nlohmann::json to_json(const MethodWeights& weights);
MethodWeights method_weights_from_json(const nlohmann::json& json);
// Inverse of to_json(Provenance): a missing text field is empty, each weights entry is read by
// weights_provenance_from_json. Throws nlohmann::json::exception on a field of the wrong type.
Provenance provenance_from_json(const nlohmann::json& json);

}  // namespace hdc::runs
