#include "runs/provenance.h"

#include <ctime>

namespace hdc::runs {

std::string utc_timestamp() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}

std::string quoted_command_line(int argc, const char* const* argv) {
  std::string out;
  for (int i = 0; i < argc; ++i) {
    const std::string arg = argv[i];
    if (!out.empty()) out += ' ';
    const bool plain = !arg.empty() && arg.find_first_not_of(
                                           "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                           "0123456789-_./=:,+@%") == std::string::npos;
    if (plain) {
      out += arg;
      continue;
    }
    out += '\'';
    for (char c : arg) {
      if (c == '\'') {
        out += "'\\''";
      } else {
        out += c;
      }
    }
    out += '\'';
  }
  return out;
}

nlohmann::json to_json(const WeightsProvenance& w) {
  return {{"file", w.file}, {"sha256", w.sha256}, {"arch", w.arch},
          {"smfm", w.smfm}, {"btmfm", w.btmfm},   {"precision", w.precision}};
}

WeightsProvenance weights_provenance_from_json(const nlohmann::json& j) {
  WeightsProvenance w;
  w.file = j.at("file").get<std::string>();
  w.sha256 = j.at("sha256").get<std::string>();
  w.arch = j.at("arch").get<std::string>();
  w.smfm = j.at("smfm").get<bool>();
  w.btmfm = j.at("btmfm").get<bool>();
  w.precision = j.value("precision", "fp32");  // absent before the bf16 path existed
  return w;
}

Provenance provenance_from_json(const nlohmann::json& j) {
  Provenance p;
  p.hdc_eval_version = j.value("hdc_eval_version", "");
  p.git_commit = j.value("git_commit", "");
  p.dataset_root = j.value("dataset_root", "");
  p.date = j.value("date", "");
  p.command = j.value("command", "");
  p.weights = method_weights_from_json(j.value("weights", nlohmann::json::object()));
  return p;
}

nlohmann::json to_json(const MethodWeights& weights) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [name, w] : weights) j[name] = to_json(w);
  return j;
}

MethodWeights method_weights_from_json(const nlohmann::json& j) {
  MethodWeights weights;
  for (const auto& [name, w] : j.items()) weights[name] = weights_provenance_from_json(w);
  return weights;
}

nlohmann::json to_json(const Provenance& p) {
  return {{"hdc_eval_version", p.hdc_eval_version},
          {"git_commit", p.git_commit},
          {"dataset_root", p.dataset_root},
          {"date", p.date},
          {"command", p.command},
          {"weights", to_json(p.weights)}};
}

}  // namespace hdc::runs
