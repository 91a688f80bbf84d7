#include "runs/summary.h"

#include <cmath>
#include <limits>
#include <optional>

#include "metrics/error.h"
#include "metrics/metric_keys.h"

namespace hdc::runs {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// JSON has no NaN or infinity: nlohmann writes them as null, read back as null (JSON values) or
// NaN (metric values). The in-memory summary says the same.
nlohmann::json finite_only(nlohmann::json j) {
  if (j.is_number_float() && !std::isfinite(j.get<double>())) return nullptr;
  if (j.is_structured())
    for (auto& v : j) v = finite_only(std::move(v));
  return j;
}

void finite_only(std::optional<MetricValues>& values) {
  if (values)
    for (const MetricKey& m : kMetricKeys)
      if (!std::isfinite((*values).*m.field)) (*values).*m.field = kNaN;
}

nlohmann::json values_json(const std::optional<MetricValues>& v) {
  if (!v) return nullptr;
  nlohmann::json j = nlohmann::json::object();
  for (const MetricKey& m : kMetricKeys) j[m.key] = (*v).*m.field;
  return j;
}

// --- reading: each problem names the field's path inside summary.json ---

[[noreturn]] void fail(const std::string& where, const std::string& field,
                       const std::string& problem) {
  throw MetricsError(where + ": " + field + " " + problem);
}

const nlohmann::json* member(const nlohmann::json& object, const char* key) {
  const auto it = object.find(key);
  return it == object.end() ? nullptr : &*it;
}

std::uint64_t count_field(const nlohmann::json& object, const char* key, const std::string& where,
                          const std::string& path, bool required, std::uint64_t fallback = 0) {
  const nlohmann::json* v = member(object, key);
  if (!v) {
    if (required) fail(where, path + "." + key, "is missing");
    return fallback;
  }
  if (!v->is_number_unsigned()) fail(where, path + "." + key, "is not an integer >= 0");
  return v->get<std::uint64_t>();
}

std::string text_field(const nlohmann::json& object, const char* key, const std::string& where,
                       const std::string& path) {
  const nlohmann::json* v = member(object, key);
  if (!v || v->is_null()) return {};
  if (!v->is_string()) fail(where, path + "." + key, "is not a string");
  return v->get<std::string>();
}

double number_or_nan(const nlohmann::json& object, const char* key, const std::string& where,
                     const std::string& path) {
  const nlohmann::json* v = member(object, key);
  if (!v || v->is_null()) return kNaN;
  if (!v->is_number()) fail(where, path + "." + key, "is not a number");
  return v->get<double>();
}

// A depth bin's six metric keys: nullopt when none has a value (an empty bin is written with
// null values), else each key's value (NaN where absent).
std::optional<MetricValues> bin_metrics(const nlohmann::json& object, const std::string& where,
                                        const std::string& path) {
  MetricValues values;
  bool any = false;
  for (const MetricKey& m : kMetricKeys) {
    values.*m.field = number_or_nan(object, m.key, where, path);
    any = any || !std::isnan(values.*m.field);
  }
  return any ? std::optional<MetricValues>(values) : std::nullopt;
}

// A metrics object ("metrics", "whole_image", "pooled"): null (no frame) or the six keys.
std::optional<MetricValues> metrics_object(const nlohmann::json* j, const std::string& where,
                                           const std::string& path) {
  if (!j || j->is_null()) return std::nullopt;
  if (!j->is_object()) fail(where, path, "is not an object");
  MetricValues values;
  for (const MetricKey& m : kMetricKeys) values.*m.field = number_or_nan(*j, m.key, where, path);
  return values;
}

SummaryMethod method_from_json(const nlohmann::json& j, const std::string& where,
                               const std::string& path) {
  if (!j.is_object()) fail(where, path, "is not an object");
  SummaryMethod m;
  m.kind = text_field(j, "kind", where, path);
  m.source = text_field(j, "source", where, path);
  DatasetSummary& s = m.summary;
  s.frames = count_field(j, "frames", where, path, true);
  m.skipped = count_field(j, "skipped", where, path, false);
  s.empty_mask = count_field(j, "empty_mask", where, path, false);
  s.pixels = count_field(j, "pixels", where, path, false);
  s.invalid_predictions = count_field(j, "invalid_predictions", where, path, false);
  const nlohmann::json* metrics = member(j, "metrics");
  if (!metrics) fail(where, path + ".metrics", "is missing");
  s.metrics = metrics_object(metrics, where, path + ".metrics");
  s.whole_image = metrics_object(member(j, "whole_image"), where, path + ".whole_image");
  s.whole_image_frames = count_field(j, "whole_image_frames", where, path, false);
  s.whole_image_empty = count_field(j, "whole_image_empty", where, path, false);
  s.pooled = metrics_object(member(j, "pooled"), where, path + ".pooled");
  if (const nlohmann::json* bins = member(j, "depth_bins")) {
    if (!bins->is_array()) fail(where, path + ".depth_bins", "is not an array");
    for (std::size_t b = 0; b < bins->size(); ++b) {
      const nlohmann::json& bin = (*bins)[b];
      const std::string bin_path = path + ".depth_bins[" + std::to_string(b) + "]";
      if (!bin.is_object()) fail(where, bin_path, "is not an object");
      DepthBinSummary d;
      d.lo = number_or_nan(bin, "lo", where, bin_path);
      d.hi = number_or_nan(bin, "hi", where, bin_path);
      if (!std::isfinite(d.lo) || !std::isfinite(d.hi))
        fail(where, bin_path, "needs numeric lo and hi");
      d.pixels = count_field(bin, "pixels", where, bin_path, false);
      d.metrics = bin_metrics(bin, where, bin_path);
      s.depth_bins.push_back(d);
    }
  }
  if (const nlohmann::json* skipped = member(j, "skipped_frames")) {
    if (!skipped->is_array()) fail(where, path + ".skipped_frames", "is not an array");
    for (std::size_t k = 0; k < skipped->size(); ++k) {
      const std::string item = path + ".skipped_frames[" + std::to_string(k) + "]";
      if (!(*skipped)[k].is_object()) fail(where, item, "is not an object");
      m.skipped_frames.push_back({text_field((*skipped)[k], "frame_id", where, item),
                                  text_field((*skipped)[k], "message", where, item)});
    }
  }
  if (const nlohmann::json* extra = member(j, "extra")) {
    if (!extra->is_object()) fail(where, path + ".extra", "is not an object");
    m.extra = *extra;
  }
  if (const nlohmann::json* units = member(j, "units_check")) {
    if (!units->is_object()) fail(where, path + ".units_check", "is not an object");
    count_field(*units, "frames", where, path + ".units_check", false);
    m.units_check = *units;
  }
  return m;
}

// {frames, findings {finding: frames}, first_frame, likely_cause} of the units sanity check;
// null where no frame had a finding (the key is then absent).
nlohmann::json units_check_json(const MethodResult& r) {
  if (r.units_findings.empty()) return nullptr;
  std::uint64_t frames = 0;
  std::string common;
  std::uint64_t most = 0;
  nlohmann::json findings = nlohmann::json::object();
  for (const auto& [finding, n] : r.units_findings) {
    frames += n;
    findings[finding] = n;
    if (n > most) most = n, common = finding;
  }
  return {{"frames", frames},
          {"findings", findings},
          {"first_frame", r.units_first_frame},
          {"likely_cause", units_finding_text(common)}};
}

}  // namespace

std::string units_warning(const MethodResult& r) {
  const nlohmann::json j = units_check_json(r);
  if (j.is_null()) return "";
  std::size_t scored = 0;
  for (const FrameOutcome& f : r.frames) scored += f.scored ? 1 : 0;
  return "method " + r.name + ": the predictions of " +
         std::to_string(j["frames"].get<std::uint64_t>()) + " of " + std::to_string(scored) +
         " scored frame(s) look like the wrong depth unit (first " + r.units_first_frame + ": " +
         j["likely_cause"].get<std::string>() +
         "); the metrics are as scored, nothing was converted (summary.json: units_check)";
}

Summary make_summary(const EvaluationResult& result, const Provenance& provenance) {
  Summary s;
  s.dataset = result.dataset;
  s.protocol = finite_only(to_json(result.protocol));
  s.frames_total = result.frames.size();
  s.frames_selected = result.selected;
  s.shard_index = result.shard_index;
  s.shard_count = result.shard_count;
  s.excluded = result.excluded;
  s.unknown_excludes = result.unknown_excludes;
  for (const MethodResult& r : result.methods) {
    SummaryMethod& m = s.methods[r.name];
    m.kind = r.kind;
    m.source = r.source;
    m.summary = r.summary;
    for (std::optional<MetricValues>* v :
         {&m.summary.metrics, &m.summary.whole_image, &m.summary.pooled})
      finite_only(*v);
    for (DepthBinSummary& b : m.summary.depth_bins) finite_only(b.metrics);
    m.skipped = r.skipped_frames.size();
    m.skipped_frames = r.skipped_frames;
    // Only where the run computed them, so other outputs stay byte for byte.
    if (r.extra_frames > 0) m.extra = finite_only(r.extra.summary());
    m.units_check = units_check_json(r);
  }
  s.provenance = provenance;
  return s;
}

nlohmann::json to_json(const Summary& s) {
  nlohmann::json methods = nlohmann::json::object();
  for (const auto& [name, m] : s.methods) {
    const DatasetSummary& d = m.summary;
    nlohmann::json bins = nlohmann::json::array();
    for (const DepthBinSummary& b : d.depth_bins) {
      nlohmann::json j = {{"lo", b.lo}, {"hi", b.hi}, {"pixels", b.pixels}};
      for (const MetricKey& k : kMetricKeys)
        j[k.key] = b.metrics ? nlohmann::json((*b.metrics).*k.field) : nlohmann::json(nullptr);
      bins.push_back(std::move(j));
    }
    nlohmann::json skipped = nlohmann::json::array();
    for (const SkippedFrame& f : m.skipped_frames)
      skipped.push_back({{"frame_id", f.frame_id}, {"message", f.message}});
    nlohmann::json& j = methods[name];
    j = {{"kind", m.kind},
         {"source", m.source},
         {"frames", d.frames},
         {"skipped", m.skipped},
         {"empty_mask", d.empty_mask},
         {"pixels", d.pixels},
         {"invalid_predictions", d.invalid_predictions},
         {"metrics", values_json(d.metrics)},
         {"whole_image", values_json(d.whole_image)},
         {"whole_image_frames", d.whole_image_frames},
         {"whole_image_empty", d.whole_image_empty},
         {"pooled", values_json(d.pooled)},
         {"depth_bins", std::move(bins)},
         {"skipped_frames", std::move(skipped)}};
    if (!m.extra.is_null()) j["extra"] = m.extra;
    if (!m.units_check.is_null()) j["units_check"] = m.units_check;
  }
  return {{"dataset", s.dataset},
          {"protocol", s.protocol},
          {"frames_total", s.frames_total},
          {"frames_selected", s.frames_selected},
          {"shard", {{"index", s.shard_index + 1}, {"count", s.shard_count}}},
          {"excluded", s.excluded},
          {"unknown_excludes", s.unknown_excludes},
          {"methods", std::move(methods)},
          {"provenance", to_json(s.provenance)}};
}

Summary summary_from_json(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw MetricsError(where + ": top level is not an object");
  Summary s;
  const nlohmann::json* dataset = member(j, "dataset");
  if (!dataset || !dataset->is_string()) fail(where, "dataset", "is missing or not a string");
  s.dataset = dataset->get<std::string>();
  const nlohmann::json* protocol = member(j, "protocol");
  if (!protocol || !protocol->is_object() || !protocol->contains("name"))
    fail(where, "protocol", "is missing or has no name");
  s.protocol = *protocol;
  s.frames_total = count_field(j, "frames_total", where, "summary", false);
  s.frames_selected = count_field(j, "frames_selected", where, "summary", false, s.frames_total);
  if (const nlohmann::json* shard = member(j, "shard")) {
    if (!shard->is_object()) fail(where, "shard", "is not an object");
    const std::uint64_t index = count_field(*shard, "index", where, "shard", true);
    s.shard_count = count_field(*shard, "count", where, "shard", true);
    if (index < 1 || index > s.shard_count)
      fail(where, "shard",
           std::to_string(index) + "/" + std::to_string(s.shard_count) +
               " is not K/N with 1 <= K <= N");
    s.shard_index = index - 1;
  }
  s.excluded = count_field(j, "excluded", where, "summary", false);
  s.unknown_excludes = count_field(j, "unknown_excludes", where, "summary", false);
  const nlohmann::json* methods = member(j, "methods");
  if (!methods || !methods->is_object() || methods->empty())
    fail(where, "methods", "is missing or empty");
  for (auto it = methods->begin(); it != methods->end(); ++it)
    s.methods[it.key()] = method_from_json(*it, where, "methods." + it.key());
  if (const nlohmann::json* p = member(j, "provenance"); p && p->is_object()) {
    try {
      s.provenance = provenance_from_json(*p);
    } catch (const nlohmann::json::exception& e) {
      fail(where, "provenance", std::string("is malformed (") + e.what() + ")");
    }
  }
  return s;
}

}  // namespace hdc::runs
