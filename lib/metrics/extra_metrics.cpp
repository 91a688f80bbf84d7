#include "metrics/extra_metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "io/normals_reader.h"
#include "metrics/error.h"
#include "metrics/frame_results.h"
#include "metrics/metric_keys.h"
#include "metrics/valid_depth.h"

namespace hdc::metrics {
namespace {

io::Intrinsics at_scoring_size(const io::Frame& frame, const cv::Size& size) {
  const io::Intrinsics& k = frame.intrinsics;
  if (!usable_intrinsics(k)) return {};
  return k.scaled_to(size.width, size.height);
}

std::vector<double> geometry_values(const ObjectGeometry& g) {
  return {g.bias_mm, g.chamfer_mm, g.pred_to_gt_mm, g.gt_to_pred_mm};
}
std::vector<double> normal_values(const NormalScores& n) {
  return {n.mean_deg, n.median_deg, n.within_11_25, n.within_22_5, n.within_30};
}
std::vector<double> boundary_values(const BoundaryScores& b) {
  return {b.precision, b.recall, b.f1};
}
const std::vector<std::string> kGeometryKeys = {"bias_mm", "chamfer_mm", "pred_to_gt_mm",
                                                "gt_to_pred_mm"};
const std::vector<std::string> kNormalKeys = {"mean_deg", "median_deg", "within_11_25",
                                              "within_22_5", "within_30"};
const std::vector<std::string> kBoundaryKeys = {"precision", "recall", "f1"};
// The aligned variant's keys are the headline metrics' (metrics/metric_keys.h).
const std::vector<std::string> kAlignedKeys = [] {
  std::vector<std::string> keys;
  for (const MetricKey& m : kMetricKeys) keys.push_back(m.key);
  return keys;
}();

std::vector<double> aligned_values(const PixelSums& s) {
  const auto v = metric_values(s);
  if (!v) return {};
  std::vector<double> values;
  for (const MetricKey& m : kMetricKeys) values.push_back((*v).*m.field);
  return values;
}

std::string number(double v) {
  if (!std::isfinite(v)) return "";
  char b[40];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

}  // namespace

// (100 + k) / 100: the correctly rounded 1.05, 1.10, 1.25 of the protocol, and short JSON.
double delta_curve_threshold(std::size_t k) { return (100.0 + static_cast<double>(k)) / 100.0; }

ScoringNormals prepare_scoring_normals(const io::Frame& frame, const Protocol& protocol) {
  ScoringNormals out;
  if (!usable_intrinsics(frame.intrinsics)) {
    out.absent = "no intrinsics";
    return out;
  }
  cv::Mat full = io::read_gt_normals(frame, &out.absent);
  if (full.empty()) return out;
  out.normals = resize_to_scoring_size(full, protocol).clone();
  orient_towards_camera(out.normals, at_scoring_size(frame, out.normals.size()));
  return out;
}

std::string ExtraOptions::invalid_reason() const {
  if (aligned && !enabled) return "aligned = true: needs enabled = true";
  return "";
}

ExtraFrameScore score_extras(const io::Frame& frame, const cv::Mat& prediction,
                             const ScoringReference& reference, const ScoringNormals& normals,
                             const Protocol& protocol, const ExtraOptions& options) {
  ExtraFrameScore s;
  const io::Intrinsics k = at_scoring_size(frame, prediction.size());
  s.geometry = object_geometry(prediction, reference.gt, reference.object, k, options.geometry,
                               &s.geometry_absent);

  if (normals.normals.empty()) {
    s.normals_absent = normals.absent.empty() ? "no GT normals" : normals.absent;
  } else if (!usable_intrinsics(k)) {
    s.normals_absent = "no intrinsics";
  } else {
    s.normals = score_normals(normals_from_depth(prediction, k), normals.normals, reference.object);
    if (!s.normals) s.normals_absent = "no object pixel with both a GT and a predicted normal";
  }

  s.boundary = boundary_scores(prediction, reference.gt, reference.mask, reference.valid);
  if (!s.boundary) s.boundary_absent = "no GT depth edge at the object";

  for (int v = 0; v < prediction.rows; ++v) {
    const auto* m = reference.object.ptr<std::uint8_t>(v);
    const auto* d = prediction.ptr<float>(v);
    const auto* g = reference.gt.ptr<float>(v);
    for (int u = 0; u < prediction.cols; ++u) {
      if (m[u] == 0) continue;
      ++s.curve_pixels;
      if (!valid_depth(d[u])) continue;
      const double ratio = std::max(double(d[u]) / g[u], double(g[u]) / d[u]);
      for (std::size_t t = 0; t < kDeltaCurvePoints; ++t)
        s.curve_within[t] += ratio < delta_curve_threshold(t);
    }
  }

  s.aligned_requested = options.aligned;
  if (options.aligned) {
    s.fit = fit_scale_shift(prediction, reference.gt, reference.valid);
    if (!s.fit) {
      s.aligned_absent =
          "cannot fit scale and shift (fewer than 2 valid pixels or a constant prediction)";
    } else {
      s.aligned_object =
          score_frame(apply_scale_shift(prediction, *s.fit), reference, protocol).object;
      if (s.aligned_object->pixels == 0) s.aligned_absent = "empty object set";
    }
  }
  return s;
}

nlohmann::json to_json(const ExtraFrameScore& s) {
  nlohmann::json j;
  auto group = [](const auto& value, const std::string& absent,
                  const std::vector<std::string>& keys, const std::vector<double>& values) {
    if (!value) return nlohmann::json{{"absent", absent}};
    nlohmann::json g;
    for (std::size_t i = 0; i < keys.size(); ++i) g[keys[i]] = values[i];
    return g;
  };
  j["geometry"] = group(s.geometry, s.geometry_absent, kGeometryKeys,
                        s.geometry ? geometry_values(*s.geometry) : std::vector<double>{});
  if (s.geometry) {
    j["geometry"]["bias_pixels"] = s.geometry->bias_pixels;
    j["geometry"]["predicted_points"] = s.geometry->predicted_points;
    j["geometry"]["gt_points"] = s.geometry->gt_points;
  }
  j["normals"] = group(s.normals, s.normals_absent, kNormalKeys,
                       s.normals ? normal_values(*s.normals) : std::vector<double>{});
  if (s.normals) {
    j["normals"]["pixels"] = s.normals->pixels;
    j["normals"]["undefined"] = s.normals->undefined;
  }
  j["boundary"] = group(s.boundary, s.boundary_absent, kBoundaryKeys,
                        s.boundary ? boundary_values(*s.boundary) : std::vector<double>{});
  if (s.boundary) {
    j["boundary"]["pairs"] = s.boundary->pairs;
    j["boundary"]["gt_edges"] = s.boundary->gt_edges;
    j["boundary"]["predicted_edges"] = s.boundary->predicted_edges;
    j["boundary"]["thresholds_used"] = s.boundary->thresholds_used;
  }
  j["curve"] = {{"pixels", s.curve_pixels}, {"within", s.curve_within}};
  if (s.aligned_requested) {
    nlohmann::json a;
    if (s.fit)
      a = {{"scale", s.fit->scale}, {"shift", s.fit->shift}, {"fit_pixels", s.fit->pixels}};
    if (s.aligned_object) a["object"] = to_json(*s.aligned_object);
    if (!s.aligned_absent.empty()) a["absent"] = s.aligned_absent;
    j["aligned"] = a;
  }
  return j;
}

ExtraFrameScore extra_frame_score_from_json(const nlohmann::json& j, const std::string& where) {
  ExtraFrameScore s;
  try {
    const auto& g = j.at("geometry");
    if (g.contains("absent")) {
      s.geometry_absent = g["absent"].get<std::string>();
    } else {
      ObjectGeometry o;
      o.bias_mm = g.at("bias_mm").get<double>();
      o.chamfer_mm = g.at("chamfer_mm").get<double>();
      o.pred_to_gt_mm = g.at("pred_to_gt_mm").get<double>();
      o.gt_to_pred_mm = g.at("gt_to_pred_mm").get<double>();
      o.bias_pixels = g.at("bias_pixels").get<std::uint64_t>();
      o.predicted_points = g.at("predicted_points").get<std::uint64_t>();
      o.gt_points = g.at("gt_points").get<std::uint64_t>();
      s.geometry = o;
    }
    const auto& n = j.at("normals");
    if (n.contains("absent")) {
      s.normals_absent = n["absent"].get<std::string>();
    } else {
      NormalScores o;
      o.mean_deg = n.at("mean_deg").get<double>();
      o.median_deg = n.at("median_deg").get<double>();
      o.within_11_25 = n.at("within_11_25").get<double>();
      o.within_22_5 = n.at("within_22_5").get<double>();
      o.within_30 = n.at("within_30").get<double>();
      o.pixels = n.at("pixels").get<std::uint64_t>();
      o.undefined = n.at("undefined").get<std::uint64_t>();
      s.normals = o;
    }
    const auto& b = j.at("boundary");
    if (b.contains("absent")) {
      s.boundary_absent = b["absent"].get<std::string>();
    } else {
      BoundaryScores o;
      o.precision = b.at("precision").get<double>();
      o.recall = b.at("recall").get<double>();
      o.f1 = b.at("f1").get<double>();
      o.pairs = b.at("pairs").get<std::uint64_t>();
      o.gt_edges = b.at("gt_edges").get<std::uint64_t>();
      o.predicted_edges = b.at("predicted_edges").get<std::uint64_t>();
      o.thresholds_used = b.at("thresholds_used").get<int>();
      s.boundary = o;
    }
    s.curve_pixels = j.at("curve").at("pixels").get<std::uint64_t>();
    s.curve_within = j.at("curve").at("within").get<std::array<std::uint64_t, kDeltaCurvePoints>>();
    if (j.contains("aligned")) {
      s.aligned_requested = true;
      const auto& a = j["aligned"];
      if (a.contains("scale"))
        s.fit = ScaleShift{a.at("scale").get<double>(), a.at("shift").get<double>(),
                           a.at("fit_pixels").get<std::uint64_t>()};
      if (a.contains("object"))
        s.aligned_object = pixel_sums_from_json(a["object"], where, "extra.aligned.object");
      if (a.contains("absent")) s.aligned_absent = a["absent"].get<std::string>();
    }
  } catch (const nlohmann::json::exception& e) {
    throw MetricsError(where + ": malformed extra metrics: " + e.what());
  }
  return s;
}

void ExtraAccumulator::add_values(Mean& mean, const std::vector<double>& values) {
  if (mean.sums.empty()) mean.sums.resize(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) mean.sums[i].add(values[i]);
  ++mean.frames;
}

void ExtraAccumulator::add(const ExtraFrameScore& s) {
  if (s.geometry)
    add_values(geometry_, geometry_values(*s.geometry));
  else
    ++geometry_.absent[s.geometry_absent];
  if (s.normals)
    add_values(normals_, normal_values(*s.normals));
  else
    ++normals_.absent[s.normals_absent];
  if (s.boundary)
    add_values(boundary_, boundary_values(*s.boundary));
  else
    ++boundary_.absent[s.boundary_absent];
  if (s.curve_pixels > 0) {
    std::vector<double> percent;
    for (auto w : s.curve_within)
      percent.push_back(100.0 * static_cast<double>(w) / static_cast<double>(s.curve_pixels));
    add_values(curve_, percent);
  } else {
    ++curve_.absent["empty object set"];
  }
  if (s.aligned_requested) {
    aligned_requested_ = true;
    const auto values =
        s.aligned_object ? aligned_values(*s.aligned_object) : std::vector<double>{};
    if (!values.empty())
      add_values(aligned_, values);
    else
      ++aligned_.absent[s.aligned_absent.empty() ? "empty object set" : s.aligned_absent];
  }
}

nlohmann::json ExtraAccumulator::summary() const {
  auto group = [](const Mean& m, const std::vector<std::string>& keys) {
    nlohmann::json j = {{"frames", m.frames}, {"absent", m.absent}};
    for (std::size_t i = 0; i < keys.size(); ++i)
      j[keys[i]] = m.frames ? nlohmann::json(m.sums[i].value() / static_cast<double>(m.frames))
                            : nlohmann::json(nullptr);
    return j;
  };
  nlohmann::json j;
  j["geometry"] = group(geometry_, kGeometryKeys);
  j["normals"] = group(normals_, kNormalKeys);
  j["boundary"] = group(boundary_, kBoundaryKeys);
  nlohmann::json thresholds = nlohmann::json::array(), percent = nlohmann::json::array();
  for (std::size_t t = 0; t < kDeltaCurvePoints; ++t) {
    thresholds.push_back(delta_curve_threshold(t));
    percent.push_back(
        curve_.frames ? nlohmann::json(curve_.sums[t].value() / static_cast<double>(curve_.frames))
                      : nlohmann::json(nullptr));
  }
  j["delta_curve"] = {{"frames", curve_.frames},
                      {"absent", curve_.absent},
                      {"thresholds", thresholds},
                      {"percent", percent}};
  if (aligned_requested_) {
    nlohmann::json a = group(aligned_, kAlignedKeys);
    a["note"] = "per frame, s * d + t fitted by least squares to the GT on the valid-GT set";
    j["aligned"] = a;
  }
  return j;
}

std::vector<std::string> extra_csv_header(bool aligned) {
  std::vector<std::string> h = {"bias_mm",           "chamfer_mm",          "normal_mean_deg",
                                "normal_median_deg", "normal_within_11_25", "normal_within_22_5",
                                "normal_within_30",  "boundary_precision",  "boundary_recall",
                                "boundary_f1"};
  if (aligned)
    for (const auto& k : kAlignedKeys) h.push_back("aligned_" + k);
  return h;
}

std::vector<std::string> extra_csv_cells(const ExtraFrameScore& s, bool aligned) {
  std::vector<std::string> c;
  c.push_back(s.geometry ? number(s.geometry->bias_mm) : "");
  c.push_back(s.geometry ? number(s.geometry->chamfer_mm) : "");
  for (double v : s.normals ? normal_values(*s.normals) : std::vector<double>(5, NAN))
    c.push_back(number(v));
  for (double v : s.boundary ? boundary_values(*s.boundary) : std::vector<double>(3, NAN))
    c.push_back(number(v));
  if (aligned) {
    auto v = s.aligned_object ? aligned_values(*s.aligned_object) : std::vector<double>{};
    if (v.empty()) v.assign(6, NAN);
    for (double x : v) c.push_back(number(x));
  }
  return c;
}

std::vector<std::string> extra_summary_csv_cells(const nlohmann::json& summary, bool aligned) {
  std::vector<std::pair<const char*, const char*>> cells = {
      {"geometry", "bias_mm"},   {"geometry", "chamfer_mm"},  {"normals", "mean_deg"},
      {"normals", "median_deg"}, {"normals", "within_11_25"}, {"normals", "within_22_5"},
      {"normals", "within_30"},  {"boundary", "precision"},   {"boundary", "recall"},
      {"boundary", "f1"}};
  if (aligned)
    for (const MetricKey& m : kMetricKeys) cells.push_back({"aligned", m.key});
  std::vector<std::string> out;
  for (const auto& [group, key] : cells) {
    const auto g = summary.find(group);
    const bool has = g != summary.end() && g->contains(key) && (*g)[key].is_number();
    out.push_back(has ? number((*g)[key].get<double>()) : "");
  }
  return out;
}

}  // namespace hdc::metrics
