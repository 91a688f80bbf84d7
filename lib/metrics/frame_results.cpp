#include "metrics/frame_results.h"

#include "metrics/error.h"

namespace hdc::metrics {
namespace {

[[noreturn]] void bad(const std::string& where, const std::string& field, const std::string& what) {
  throw MetricsError(where + ": " + field + " " + what);
}

const nlohmann::json& member(const nlohmann::json& j, const char* key, const std::string& where,
                             const std::string& field) {
  if (!j.is_object()) bad(where, field, "is not an object");
  const auto it = j.find(key);
  if (it == j.end()) bad(where, field + "." + key, "is missing");
  return *it;
}

std::uint64_t count(const nlohmann::json& j, const std::string& where, const std::string& field) {
  if (!j.is_number_unsigned() && !(j.is_number_integer() && j.get<std::int64_t>() >= 0))
    bad(where, field, "is not a non-negative integer");
  return j.get<std::uint64_t>();
}

double number(const nlohmann::json& j, const std::string& where, const std::string& field) {
  if (!j.is_number()) bad(where, field, "is not a number");
  return j.get<double>();
}

std::string text(const nlohmann::json& j, const char* key, const std::string& where) {
  const nlohmann::json& v = member(j, key, where, "frame");
  if (!v.is_string()) bad(where, std::string("frame.") + key, "is not a string");
  return v.get<std::string>();
}

}  // namespace

nlohmann::json to_json(const PixelSums& s) {
  return {{"pixels", s.pixels},           {"sse", s.sum_squared_error},
          {"sae", s.sum_absolute_error},  {"sre", s.sum_relative_error},
          {"within", s.within_threshold}, {"invalid", s.invalid_predictions}};
}

PixelSums pixel_sums_from_json(const nlohmann::json& j, const std::string& where,
                               const std::string& field) {
  PixelSums s;
  s.pixels = count(member(j, "pixels", where, field), where, field + ".pixels");
  s.sum_squared_error = number(member(j, "sse", where, field), where, field + ".sse");
  s.sum_absolute_error = number(member(j, "sae", where, field), where, field + ".sae");
  s.sum_relative_error = number(member(j, "sre", where, field), where, field + ".sre");
  const nlohmann::json& within = member(j, "within", where, field);
  if (!within.is_array() || within.size() != s.within_threshold.size())
    bad(where, field + ".within", "is not an array of 3 counts");
  for (std::size_t k = 0; k < s.within_threshold.size(); ++k)
    s.within_threshold[k] = count(within[k], where, field + ".within");
  s.invalid_predictions = count(member(j, "invalid", where, field), where, field + ".invalid");
  return s;
}

nlohmann::json to_json(const FrameResults& frame) {
  nlohmann::json methods = nlohmann::json::array();
  for (const MethodFrameResult& m : frame.methods) {
    if (!m.score) {
      methods.push_back({{"error", m.error}});
      continue;
    }
    nlohmann::json bins = nlohmann::json::array();
    for (const PixelSums& b : m.score->bins) bins.push_back(to_json(b));
    methods.push_back({{"score",
                        {{"object", to_json(m.score->object)},
                         {"whole", to_json(m.score->whole)},
                         {"bins", std::move(bins)}}}});
    // Only where the units check found something: other frames' lines stay as they were.
    if (!m.score->units.empty()) methods.back()["score"]["units"] = m.score->units;
    if (m.extra) methods.back()["extra"] = to_json(*m.extra);
  }
  nlohmann::json out = {{"position", frame.position},
                        {"frame_id", frame.frame_id},
                        {"camera", frame.camera},
                        {"scene_type", frame.scene_type}};
  if (!frame.objects.empty()) out["objects"] = frame.objects;
  out["methods"] = std::move(methods);
  return out;
}

FrameResults frame_results_from_json(const nlohmann::json& json, std::size_t methods,
                                     std::size_t bins, const std::string& where) {
  FrameResults f;
  f.position = count(member(json, "position", where, "frame"), where, "frame.position");
  f.frame_id = text(json, "frame_id", where);
  f.camera = text(json, "camera", where);
  f.scene_type = text(json, "scene_type", where);
  if (const auto it = json.find("objects"); it != json.end()) {
    if (!it->is_array()) bad(where, "frame.objects", "is not a list");
    for (const auto& o : *it) {
      if (!o.is_string()) bad(where, "frame.objects", "holds a value that is not a string");
      f.objects.push_back(o.get<std::string>());
    }
  }
  const nlohmann::json& list = member(json, "methods", where, "frame");
  if (!list.is_array() || list.size() != methods)
    bad(where, "frame.methods", "must list " + std::to_string(methods) + " method(s)");
  for (std::size_t k = 0; k < methods; ++k) {
    const std::string field = "methods[" + std::to_string(k) + "]";
    const nlohmann::json& m = list[k];
    MethodFrameResult r;
    if (m.is_object() && m.contains("error")) {
      if (!m["error"].is_string()) bad(where, field + ".error", "is not a string");
      r.error = m["error"].get<std::string>();
    } else {
      const nlohmann::json& s = member(m, "score", where, field);
      FrameScore score;
      score.object =
          pixel_sums_from_json(member(s, "object", where, field), where, field + ".object");
      score.whole = pixel_sums_from_json(member(s, "whole", where, field), where, field + ".whole");
      const nlohmann::json& b = member(s, "bins", where, field);
      if (!b.is_array() || b.size() != bins)
        bad(where, field + ".bins", "must list " + std::to_string(bins) + " depth bin(s)");
      for (std::size_t i = 0; i < bins; ++i)
        score.bins.push_back(pixel_sums_from_json(b[i], where, field + ".bins"));
      if (const auto u = s.find("units"); u != s.end()) {
        if (!u->is_string()) bad(where, field + ".units", "is not a string");
        score.units = u->get<std::string>();
      }
      r.score = std::move(score);
      if (m.contains("extra"))
        r.extra = extra_frame_score_from_json(m["extra"], where + " " + field);
    }
    f.methods.push_back(std::move(r));
  }
  return f;
}

}  // namespace hdc::metrics
