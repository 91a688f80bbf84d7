#include "calib/alignment_report.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "calib/alignment_json.h"
#include "calib/error.h"
#include "core/csv.h"
#include "core/html_escape.h"
#include "io/atomic_file.h"
#include "io/png_libpng.h"

namespace hdc::calib {
namespace {

using core::csv_field;
using core::html_escape;

std::string number(double value, int precision) {
  if (!std::isfinite(value)) return "";
  std::ostringstream s;
  s.precision(precision);
  s << std::fixed << value;
  return s.str();
}

// Shortest exact-enough spelling of a factor that may be 0.001 or 1000.
std::string factor_text(double value) {
  if (!std::isfinite(value)) return "";
  std::ostringstream s;
  s.precision(6);
  s << value;
  return s.str();
}

bool solved(CheckStatus s) { return s == CheckStatus::ok || s == CheckStatus::not_converged; }

nlohmann::json finding_json(const IntrinsicsFinding& f) {
  return {
      {"frame_id", f.frame_id}, {"camera", f.camera}, {"check", f.check}, {"message", f.message}};
}

nlohmann::json intrinsics_json(const io::Intrinsics& k) {
  return {{"fx", k.fx}, {"fy", k.fy},       {"cx", k.cx},
          {"cy", k.cy}, {"width", k.width}, {"height", k.height}};
}

nlohmann::json stats_json(std::vector<double> v) {
  if (v.empty()) return nullptr;
  std::sort(v.begin(), v.end());
  double sum = 0.0;
  for (double x : v) sum += x;
  return {{"frames", v.size()},
          {"median", v[v.size() / 2]},
          {"mean", sum / v.size()},
          {"max", v.back()}};
}

std::string summary_json(const AlignmentReport& r) {
  using nlohmann::json;
  json counts = {{"ok", 0}, {"flagged", 0}, {"insufficient", 0}, {"not_converged", 0}};
  std::vector<double> rot, trans, scale, rms_after, rgb_px, mask_px;
  json frames = json::array();
  json units = json::array();
  for (const auto& f : r.frames) {
    if (f.depth.units.finding) {
      units.push_back({{"frame_id", f.frame_id},
                       {"factor", f.depth.units.factor},
                       {"measured_ratio", f.depth.units.ratio},
                       {"cause", f.depth.units.cause},
                       {"description", f.depth.units.description}});
    }
    counts[std::string(to_string(f.status))] =
        counts[std::string(to_string(f.status))].get<int>() + 1;
    if (f.depth.status == CheckStatus::ok) {
      rot.push_back(f.depth.rotation_deg);
      trans.push_back(f.depth.translation_mm);
      scale.push_back(std::abs(f.depth.scale - 1.0));
      rms_after.push_back(f.depth.rms_after_mm);
    }
    if (f.rgb_to_depth.status == CheckStatus::ok) {
      rgb_px.push_back(std::hypot(f.rgb_to_depth.dx_px, f.rgb_to_depth.dy_px));
    }
    if (f.rgb_to_mask.status == CheckStatus::ok) {
      mask_px.push_back(std::hypot(f.rgb_to_mask.dx_px, f.rgb_to_mask.dy_px));
    }
    if (f.status != CheckStatus::ok) {
      frames.push_back(
          {{"frame_id", f.frame_id}, {"status", to_string(f.status)}, {"reasons", f.reasons}});
    }
  }
  json cameras = json::object();
  for (const auto& [camera, variants] : r.intrinsics_by_camera) {
    json list = json::array();
    for (const auto& k : variants) list.push_back(intrinsics_json(k));
    cameras[camera] = list;
  }
  json per_frame = json::array();
  for (const auto& f : r.frames) {
    for (const auto& finding : f.intrinsics) per_frame.push_back(finding_json(finding));
  }
  json skipped = json::array();
  for (const auto& [id, message] : r.skipped)
    skipped.push_back({{"frame_id", id}, {"message", message}});
  json consistency = json::array();
  for (const auto& finding : r.consistency) consistency.push_back(finding_json(finding));

  json out = {
      {"dataset", r.dataset},
      {"root", r.root},
      {"frames_total", r.frames.size()},
      {"status_counts", counts},
      {"thresholds", alignment_options_json(r.options).at("thresholds")},
      {"options", alignment_options_json(r.options).at("options")},
      {"figures",
       {{"rot_deg", stats_json(rot)},
        {"trans_mm", stats_json(trans)},
        {"abs_scale_minus_1", stats_json(scale)},
        {"rms_after_mm", stats_json(rms_after)},
        {"rgb_offset_px", stats_json(rgb_px)},
        {"mask_offset_px", stats_json(mask_px)}}},
      {"intrinsics",
       {{"cameras", cameras},
        {"frame_findings", per_frame},
        {"consistency_findings", consistency}}},
      {"units_findings", units},
      {"frames_not_ok", frames},
      {"skipped", skipped},
  };
  return out.dump(2) + "\n";
}

std::string flagged_txt(const AlignmentReport& r) {
  std::string out = "# frames flagged by hdc-eval align (use as --exclude FILE)\n";
  for (const auto& f : r.frames) {
    if (f.status == CheckStatus::flagged) out += f.frame_id + "\n";
  }
  return out;
}

std::string html(const AlignmentReport& r) {
  std::ostringstream h;
  int flagged = 0;
  for (const auto& f : r.frames) flagged += f.status == CheckStatus::flagged;
  h << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>hdc-eval align: "
    << html_escape(r.dataset) << "</title>\n<style>body{font-family:sans-serif;margin:2em}"
    << "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px}"
    << "img{max-width:100%}</style></head><body>\n";
  h << "<h1>Camera / depth alignment: " << html_escape(r.dataset) << "</h1>\n<p>Root "
    << html_escape(r.root) << "; " << r.frames.size() << " frames, " << flagged
    << " flagged. Thresholds: rotation " << r.options.thresholds.rot_deg << " deg, translation "
    << r.options.thresholds.trans_mm << " mm, |scale-1| " << r.options.thresholds.scale
    << ", offset " << r.options.thresholds.px << " px.</p>\n";
  h << "<p>Overlay legend: green = RGB edges, red = raw-depth edges, blue = mask edges; left as "
       "captured, right moved by the measured offset. Bottom: |GT - raw| before and after the "
       "depth-to-depth correction (0..20 mm).</p>\n";
  int units = 0;
  for (const auto& f : r.frames) units += f.depth.units.finding;
  h << "<h2>Depth units</h2>\n";
  if (units == 0) {
    h << "<p>No units error found.</p>\n";
  } else {
    h << "<table><tr><th>frame</th><th>units factor</th><th>measured GT/raw</th><th>likely "
         "cause</th></tr>\n";
    for (const auto& f : r.frames) {
      if (!f.depth.units.finding) continue;
      h << "<tr><td>" << html_escape(f.frame_id) << "</td><td>" << factor_text(f.depth.units.factor)
        << "</td><td>" << factor_text(f.depth.units.ratio) << "</td><td>"
        << html_escape(f.depth.units.description) << "</td></tr>\n";
    }
    h << "</table>\n";
  }
  if (!r.consistency.empty()) {
    h << "<h2>Intrinsics consistency</h2><ul>\n";
    for (const auto& f : r.consistency) h << "<li>" << html_escape(f.message) << "</li>\n";
    h << "</ul>\n";
  }
  h << "<h2>Flagged frames</h2>\n";
  for (const auto& f : r.frames) {
    if (f.status != CheckStatus::flagged) continue;
    h << "<h3>" << html_escape(f.frame_id) << "</h3>\n<table><tr><th>rot deg</th><th>trans mm"
      << "</th><th>scale</th><th>rms before/after mm</th><th>rgb dx,dy px</th><th>mask dx,dy px"
      << "</th><th>units factor</th></tr><tr><td>" << number(f.depth.rotation_deg, 3) << "</td><td>"
      << number(f.depth.translation_mm, 2) << "</td><td>" << number(f.depth.scale, 4) << "</td><td>"
      << number(f.depth.rms_before_mm, 2) << " / " << number(f.depth.rms_after_mm, 2) << "</td><td>"
      << number(f.rgb_to_depth.dx_px, 2) << ", " << number(f.rgb_to_depth.dy_px, 2) << "</td><td>"
      << number(f.rgb_to_mask.dx_px, 2) << ", " << number(f.rgb_to_mask.dy_px, 2) << "</td><td>"
      << (f.depth.units.status == CheckStatus::ok ? factor_text(f.depth.units.factor) : "")
      << "</td></tr></table>\n<ul>\n";
    for (const auto& reason : f.reasons) h << "<li>" << html_escape(reason) << "</li>\n";
    h << "</ul>\n";
    const auto overlay = r.overlays.find(f.frame_id);
    if (overlay != r.overlays.end()) {
      h << "<img src=\"" << html_escape(overlay->second) << "\" alt=\"" << html_escape(f.frame_id)
        << "\">\n";
    }
  }
  if (flagged == 0) h << "<p>None.</p>\n";
  h << "</body></html>\n";
  return h.str();
}

}  // namespace

std::string alignment_csv(const std::vector<FrameAlignment>& frames) {
  std::ostringstream out;
  out << kAlignmentCsvHeader << "\n";
  for (const auto& f : frames) {
    const DepthAlignment& d = f.depth;
    const bool depth = solved(d.status);
    const bool rgb = solved(f.rgb_to_depth.status);
    const bool mask = solved(f.rgb_to_mask.status);
    auto cell = [](bool have, double v, int precision) { return have ? number(v, precision) : ""; };
    out << csv_field(f.frame_id) << ',' << d.valid_pixels << ',' << cell(depth, d.rotation_deg, 4)
        << ',' << cell(depth, d.translation_mm, 3) << ',' << cell(depth, d.scale, 5) << ','
        << cell(depth, d.rms_before_mm, 3) << ',' << cell(depth, d.rms_after_mm, 3) << ','
        << cell(depth, d.inlier_share, 4) << ',' << cell(rgb, f.rgb_to_depth.dx_px, 3) << ','
        << cell(rgb, f.rgb_to_depth.dy_px, 3) << ',' << cell(mask, f.rgb_to_mask.dx_px, 3) << ','
        << cell(mask, f.rgb_to_mask.dy_px, 3) << ',' << to_string(f.status) << ','
        << (d.units.status == CheckStatus::ok ? factor_text(d.units.factor) : "") << "\n";
  }
  return out.str();
}

std::string overlay_path(const std::string& frame_id) {
  std::string name = frame_id;
  for (std::size_t pos = 0; (pos = name.find('/', pos)) != std::string::npos; pos += 2) {
    name.replace(pos, 1, "__");
  }
  return "overlays/" + name + ".png";
}

std::string write_overlay_png(const std::filesystem::path& out_dir, const std::string& frame_id,
                              const cv::Mat& bgr) {
  const std::string relative = overlay_path(frame_id);
  io::write_png(out_dir / relative, bgr, io::PngOrder::bgr);
  return relative;
}

void write_alignment_report(const AlignmentReport& report, const std::filesystem::path& out_dir) {
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw CalibError(out_dir.string() + ": cannot create the output folder: " + ec.message());
  io::write_file_atomically(out_dir / "alignment.csv", alignment_csv(report.frames));
  io::write_file_atomically(out_dir / "alignment.json", summary_json(report));
  io::write_file_atomically(out_dir / "flagged.txt", flagged_txt(report));
  io::write_file_atomically(out_dir / "alignment.html", html(report));
}

}  // namespace hdc::calib
