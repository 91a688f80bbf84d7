#include "calib/alignment_json.h"

#include <cmath>
#include <limits>
#include <type_traits>

#include "calib/error.h"

namespace hdc::calib {
namespace {

using nlohmann::json;

// JSON has no NaN or infinity; nlohmann would write them as null and lose them.
json number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return v;
}

// Reads `j[key]` into `out` (CalibError naming where and the key).
class Reader {
 public:
  Reader(const json& j, std::string where) : j_(j), where_(std::move(where)) {
    if (!j_.is_object()) fail("", "expected a JSON object");
  }
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw CalibError(where_ + (key.empty() ? "" : ": field '" + key + "'") + ": " + what);
  }
  const json& at(const char* key) const {
    const auto it = j_.find(key);
    if (it == j_.end()) fail(key, "missing");
    return *it;
  }
  double real(const char* key) const {
    const json& v = at(key);
    if (v.is_number()) return v.get<double>();
    if (v == "nan") return std::numeric_limits<double>::quiet_NaN();
    if (v == "inf") return std::numeric_limits<double>::infinity();
    if (v == "-inf") return -std::numeric_limits<double>::infinity();
    fail(key, "expected a number");
  }
  int integer(const char* key) const {
    const json& v = at(key);
    if (!v.is_number_integer()) fail(key, "expected an integer");
    return v.get<int>();
  }
  bool boolean(const char* key) const {
    const json& v = at(key);
    if (!v.is_boolean()) fail(key, "expected true or false");
    return v.get<bool>();
  }
  std::string text(const char* key) const {
    const json& v = at(key);
    if (!v.is_string()) fail(key, "expected a string");
    return v.get<std::string>();
  }
  std::vector<std::string> texts(const char* key) const {
    const json& v = at(key);
    std::vector<std::string> out;
    if (!v.is_array()) fail(key, "expected an array of strings");
    for (const json& s : v) {
      if (!s.is_string()) fail(key, "expected an array of strings");
      out.push_back(s.get<std::string>());
    }
    return out;
  }
  CheckStatus status(const char* key) const {
    return check_status_from_string(text(key), where_ + ": field '" + key + "'");
  }
  Reader object(const char* key) const { return Reader(at(key), where_ + "." + key); }
  const std::string& where() const { return where_; }

 private:
  const json& j_;
  std::string where_;
};

json to_json(const DepthUnits& u) {
  return {{"status", to_string(u.status)},
          {"reason", u.reason},
          {"pixels", u.pixels},
          {"ratio", number(u.ratio)},
          {"spread", number(u.spread)},
          {"gt_median", number(u.gt_median)},
          {"factor", number(u.factor)},
          {"finding", u.finding},
          {"cause", u.cause},
          {"description", u.description}};
}

DepthUnits units_from(const Reader& r) {
  DepthUnits u;
  u.status = r.status("status");
  u.reason = r.text("reason");
  u.pixels = r.integer("pixels");
  u.ratio = r.real("ratio");
  u.spread = r.real("spread");
  u.gt_median = r.real("gt_median");
  u.factor = r.real("factor");
  u.finding = r.boolean("finding");
  u.cause = r.text("cause");
  u.description = r.text("description");
  return u;
}

json to_json(const DepthAlignment& d) {
  json angle = json::array(), translation = json::array();
  for (double v : d.angle_axis) angle.push_back(number(v));
  for (double v : d.translation_m) translation.push_back(number(v));
  return {{"status", to_string(d.status)},
          {"reason", d.reason},
          {"units", to_json(d.units)},
          {"valid_pixels", d.valid_pixels},
          {"points", d.points},
          {"angle_axis", angle},
          {"translation_m", translation},
          {"scale", number(d.scale)},
          {"fit_scale", number(d.fit_scale)},
          {"initial_scale", number(d.initial_scale)},
          {"rotation_deg", number(d.rotation_deg)},
          {"translation_mm", number(d.translation_mm)},
          {"rms_before_mm", number(d.rms_before_mm)},
          {"rms_after_mm", number(d.rms_after_mm)},
          {"inlier_share", number(d.inlier_share)},
          {"rounds", d.rounds},
          {"levels", d.levels},
          {"conditioning", number(d.conditioning)},
          {"observed_parameters", d.observed_parameters},
          {"unobserved", d.unobserved},
          {"gt_unit_m", number(d.gt_unit_m)},
          {"scale_separable", d.scale_separable},
          {"depth_change_mm", number(d.depth_change_mm)},
          {"second_fit", d.second_fit}};
}

std::array<double, 3> triple(const Reader& r, const char* key) {
  const json& v = r.at(key);
  if (!v.is_array() || v.size() != 3) r.fail(key, "expected an array of 3 numbers");
  std::array<double, 3> out{};
  for (std::size_t i = 0; i < 3; ++i) {
    const json wrapped = {{"v", v[i]}};
    out[i] = Reader(wrapped, r.where() + "." + key).real("v");
  }
  return out;
}

DepthAlignment depth_from(const Reader& r) {
  DepthAlignment d;
  d.status = r.status("status");
  d.reason = r.text("reason");
  d.units = units_from(r.object("units"));
  d.valid_pixels = r.integer("valid_pixels");
  d.points = r.integer("points");
  d.angle_axis = triple(r, "angle_axis");
  d.translation_m = triple(r, "translation_m");
  d.scale = r.real("scale");
  d.fit_scale = r.real("fit_scale");
  d.initial_scale = r.real("initial_scale");
  d.rotation_deg = r.real("rotation_deg");
  d.translation_mm = r.real("translation_mm");
  d.rms_before_mm = r.real("rms_before_mm");
  d.rms_after_mm = r.real("rms_after_mm");
  d.inlier_share = r.real("inlier_share");
  d.rounds = r.integer("rounds");
  d.levels = r.integer("levels");
  d.conditioning = r.real("conditioning");
  d.observed_parameters = r.integer("observed_parameters");
  d.unobserved = r.texts("unobserved");
  d.gt_unit_m = r.real("gt_unit_m");
  d.scale_separable = r.boolean("scale_separable");
  d.depth_change_mm = r.real("depth_change_mm");
  d.second_fit = r.text("second_fit");
  return d;
}

json to_json(const EdgeAlignment& e) {
  return {{"status", to_string(e.status)},
          {"reason", e.reason},
          {"reference_edges", e.reference_edges},
          {"moving_edges", e.moving_edges},
          {"points", e.points},
          {"dx_px", number(e.dx_px)},
          {"dy_px", number(e.dy_px)},
          {"scale", number(e.scale)},
          {"rms_before_px", number(e.rms_before_px)},
          {"rms_after_px", number(e.rms_after_px)},
          {"matched_share", number(e.matched_share)},
          {"ambiguity", number(e.ambiguity)},
          {"ambiguous", e.ambiguous},
          {"line_support", number(e.line_support)},
          {"offset_error_px", number(e.offset_error_px)}};
}

EdgeAlignment edges_from(const Reader& r) {
  EdgeAlignment e;
  e.status = r.status("status");
  e.reason = r.text("reason");
  e.reference_edges = r.integer("reference_edges");
  e.moving_edges = r.integer("moving_edges");
  e.points = r.integer("points");
  e.dx_px = r.real("dx_px");
  e.dy_px = r.real("dy_px");
  e.scale = r.real("scale");
  e.rms_before_px = r.real("rms_before_px");
  e.rms_after_px = r.real("rms_after_px");
  e.matched_share = r.real("matched_share");
  e.ambiguity = r.real("ambiguity");
  e.ambiguous = r.boolean("ambiguous");
  e.line_support = r.real("line_support");
  e.offset_error_px = r.real("offset_error_px");
  return e;
}

json to_json(const IntrinsicsFinding& f) {
  return {
      {"frame_id", f.frame_id}, {"camera", f.camera}, {"check", f.check}, {"message", f.message}};
}

IntrinsicsFinding finding_from(const Reader& r) {
  return {r.text("frame_id"), r.text("camera"), r.text("check"), r.text("message")};
}

// Every option, by JSON group and key, handed to `visit(group, key, field)`: one list for both
// directions, so writing and reading cannot disagree.
template <class Options, class Visit>
void visit_options(Options& o, Visit&& visit) {
  auto& t = o.thresholds;
  visit("thresholds", "rot_deg", t.rot_deg);
  visit("thresholds", "trans_mm", t.trans_mm);
  visit("thresholds", "scale", t.scale);
  visit("thresholds", "px", t.px);
  auto& d = o.depth;
  visit("depth", "estimate_scale", d.estimate_scale);
  visit("depth", "max_points", d.max_points);
  visit("depth", "min_points", d.min_points);
  visit("depth", "mask_dilation_px", d.mask_dilation_px);
  visit("depth", "plane_radius_px", d.plane_radius_px);
  visit("depth", "planar_rms_m", d.planar_rms_m);
  visit("depth", "pyramid_levels", d.pyramid_levels);
  visit("depth", "min_level_width", d.min_level_width);
  visit("depth", "outer_iterations", d.outer_iterations);
  visit("depth", "fine_iterations", d.fine_iterations);
  visit("depth", "solver_iterations", d.solver_iterations);
  visit("depth", "normal_bins", d.normal_bins);
  visit("depth", "huber_m", d.huber_m);
  visit("depth", "gate_m", d.gate_m);
  visit("depth", "inlier_m", d.inlier_m);
  visit("depth", "converged_motion_m", d.converged_motion_m);
  visit("depth", "drift_cosine", d.drift_cosine);
  visit("depth", "unobserved_ratio", d.unobserved_ratio);
  visit("depth", "scale_separable_ratio", d.scale_separable_ratio);
  visit("depth", "offset_as_scale_gain", d.offset_as_scale_gain);
  visit("depth", "equal_cost_relative", d.equal_cost_relative);
  visit("depth", "equal_cost_absolute_m", d.equal_cost_absolute_m);
  visit("depth", "equal_cost_standard_errors", d.equal_cost_standard_errors);
  visit("depth", "second_fit_reach_m", d.second_fit_reach_m);
  visit("depth", "units_min_pixels", d.units.min_pixels);
  visit("depth", "units_ratio", d.units.units_ratio);
  visit("depth", "units_snap_ratio", d.units.snap_ratio);
  auto& m = o.edge_maps;
  visit("edge_maps", "rgb_low", m.rgb_low);
  visit("edge_maps", "rgb_high", m.rgb_high);
  visit("edge_maps", "rgb_blur_sigma", m.rgb_blur_sigma);
  visit("edge_maps", "depth_low_step", m.depth_low_step);
  visit("edge_maps", "depth_high_step", m.depth_high_step);
  auto& e = o.edges;
  visit("edges", "estimate_scale", e.estimate_scale);
  visit("edges", "search_radius_px", e.search_radius_px);
  visit("edges", "max_search_radius_px", e.max_search_radius_px);
  visit("edges", "truncation_px", e.truncation_px);
  visit("edges", "max_points", e.max_points);
  visit("edges", "min_points", e.min_points);
  visit("edges", "huber_px", e.huber_px);
  visit("edges", "tukey_px", e.tukey_px);
  visit("edges", "solver_iterations", e.solver_iterations);
  visit("edges", "min_matched_share", e.min_matched_share);
  visit("edges", "min_cost_ratio", e.min_cost_ratio);
  visit("edges", "min_line_support", e.min_line_support);
  visit("edges", "max_offset_error_px", e.max_offset_error_px);
  auto& k = o.intrinsics;
  visit("intrinsics", "max_centre_offset", k.max_centre_offset);
  visit("intrinsics", "max_aspect_deviation", k.max_aspect_deviation);
  visit("intrinsics", "min_fov_deg", k.min_fov_deg);
  visit("intrinsics", "max_fov_deg", k.max_fov_deg);
  visit("intrinsics", "identical_tolerance", k.identical_tolerance);
}

// The group's object: thresholds at the top, the others under "options".
json& group_of(json& j, const std::string& group) {
  return group == "thresholds" ? j["thresholds"] : j["options"][group];
}

}  // namespace

json alignment_options_json(const AlignmentOptions& options) {
  json j = json::object();
  AlignmentOptions copy = options;
  visit_options(copy, [&j](const std::string& group, const char* key, auto& field) {
    using T = std::decay_t<decltype(field)>;
    if constexpr (std::is_same_v<T, double>)
      group_of(j, group)[key] = number(field);
    else
      group_of(j, group)[key] = field;
  });
  return j;
}

AlignmentOptions alignment_options_from_json(const json& j, const std::string& where) {
  AlignmentOptions options;
  const Reader top(j, where);
  visit_options(options, [&](const std::string& group, const char* key, auto& field) {
    const Reader r = group == "thresholds" ? top.object("thresholds")
                                           : Reader(top.object("options").at(group.c_str()),
                                                    where + ".options." + group);
    using T = std::decay_t<decltype(field)>;
    if constexpr (std::is_same_v<T, double>)
      field = r.real(key);
    else if constexpr (std::is_same_v<T, bool>)
      field = r.boolean(key);
    else
      field = r.integer(key);
  });
  return options;
}

CheckStatus check_status_from_string(const std::string& text, const std::string& where) {
  for (CheckStatus s : {CheckStatus::ok, CheckStatus::flagged, CheckStatus::insufficient,
                        CheckStatus::not_converged})
    if (text == to_string(s)) return s;
  throw CalibError(where + ": '" + text +
                   "' is not a check status (ok, flagged, insufficient, not_converged)");
}

json to_json(const FrameAlignment& a) {
  json findings = json::array();
  for (const IntrinsicsFinding& f : a.intrinsics) findings.push_back(to_json(f));
  return {{"frame_id", a.frame_id},
          {"camera", a.camera},
          {"status", to_string(a.status)},
          {"reasons", a.reasons},
          {"depth", to_json(a.depth)},
          {"rgb_to_depth", to_json(a.rgb_to_depth)},
          {"rgb_to_mask", to_json(a.rgb_to_mask)},
          {"intrinsics", findings}};
}

FrameAlignment frame_alignment_from_json(const json& j, const std::string& where) {
  const Reader r(j, where);
  FrameAlignment a;
  a.frame_id = r.text("frame_id");
  a.camera = r.text("camera");
  a.status = r.status("status");
  a.reasons = r.texts("reasons");
  a.depth = depth_from(r.object("depth"));
  a.rgb_to_depth = edges_from(r.object("rgb_to_depth"));
  a.rgb_to_mask = edges_from(r.object("rgb_to_mask"));
  const json& findings = r.at("intrinsics");
  if (!findings.is_array()) r.fail("intrinsics", "expected an array");
  for (const json& f : findings)
    a.intrinsics.push_back(finding_from(Reader(f, where + ".intrinsics")));
  return a;
}

json to_json(const io::Intrinsics& k) {
  return {{"fx", number(k.fx)}, {"fy", number(k.fy)}, {"cx", number(k.cx)},
          {"cy", number(k.cy)}, {"width", k.width},   {"height", k.height}};
}

io::Intrinsics intrinsics_from_json(const json& j, const std::string& where) {
  const Reader r(j, where);
  io::Intrinsics k;
  k.fx = r.real("fx");
  k.fy = r.real("fy");
  k.cx = r.real("cx");
  k.cy = r.real("cy");
  k.width = r.integer("width");
  k.height = r.integer("height");
  return k;
}

}  // namespace hdc::calib
