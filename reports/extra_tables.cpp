#include "reports/extra_tables.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>

#include "reports/accounting.h"
#include "reports/csv.h"
#include "reports/error.h"
#include "reports/text_encoding.h"

namespace hdc::reports {
namespace {

std::string num(const nlohmann::json& v, int decimals) {
  if (!v.is_number()) return "";
  const double x = v.get<double>();
  if (!std::isfinite(x)) return "";
  char b[40];
  std::snprintf(b, sizeof b, "%.*f", decimals, x);
  return b;
}

std::string full(const nlohmann::json& v) {
  if (!v.is_number()) return "";
  char b[40];
  std::snprintf(b, sizeof b, "%.9g", v.get<double>());
  return b;
}

long long count(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end()) return 0;
  if (it->is_array()) return static_cast<long long>(it->size());
  return it->is_number() ? it->get<long long>() : 0;
}

// "reason (N frames); ..." of an `absent` object.
std::string absent_text(const nlohmann::json& group) {
  std::string out;
  if (!group.contains("absent") || !group["absent"].is_object()) return out;
  for (const auto& [reason, n] : group["absent"].items())
    out += (out.empty() ? "" : "; ") + reason + " (" + std::to_string(n.get<long long>()) +
           (n.get<long long>() == 1 ? " frame)" : " frames)");
  return out;
}

}  // namespace

std::string object_novelty(const std::string& dataset, const std::string& frame_id) {
  if (dataset != "cleargrasp") return "";
  const auto subset = frame_id.substr(0, frame_id.find('/'));
  if (subset == "real-test" || subset == "synthetic-val") return "known";
  if (subset == "real-val" || subset == "synthetic-test") return "novel";
  return "";
}

ExtraTables build_extra_tables(const std::vector<EvalRun>& runs) {
  ExtraTables t;
  t.accounting_csv = csv_row({"run", "method", "frames_selected", "scored", "empty_mask", "skipped",
                              "skipped_reasons", "invalid_prediction_pixels"});
  std::vector<std::string> extra_head = {"run",
                                         "method",
                                         "variant",
                                         "frames",
                                         "bias_mm",
                                         "chamfer_mm",
                                         "normal_mean_deg",
                                         "normal_median_deg",
                                         "normal_within_11_25",
                                         "normal_within_22_5",
                                         "normal_within_30",
                                         "boundary_precision",
                                         "boundary_recall",
                                         "boundary_f1"};
  std::vector<std::string> known_novel_head = {"run", "method", "objects", "frames"};
  for (const auto& info : metric_infos()) {
    extra_head.push_back(info.key);
    known_novel_head.push_back(info.key);
  }
  extra_head.push_back("absent");
  t.extra_csv = csv_row(extra_head);
  t.known_novel_csv = csv_row(known_novel_head);
  std::string& h = t.html;
  h += "<h2 id=\"accounting\">Frame accounting</h2>\n";
  for (const auto& run : runs) {
    h += "<table class=\"accounting\"><caption>" + html_escape(run.name()) +
         ": every frame of the selection accounted for</caption><thead><tr><th>method</th>"
         "<th>frames in the selection</th><th>scored</th><th>empty mask</th><th>skipped</th>"
         "<th>skip reasons</th><th>invalid prediction pixels</th></tr></thead><tbody>\n";
    for (const auto& m : run.methods) {
      const auto a = accounting(run.summary, run.summary.methods.at(m.name));
      h += "<tr><td>" + html_escape(m.name) + "</td><td class=\"num\">" +
           std::to_string(a.selected) + "</td><td class=\"num\">" + std::to_string(a.scored) +
           "</td><td class=\"num\">" + std::to_string(a.empty) + "</td><td class=\"num\">" +
           std::to_string(a.skipped) + "</td><td>" + html_escape(a.skipped_reasons) +
           "</td><td class=\"num\">" + std::to_string(a.invalid) + "</td></tr>\n";
      t.accounting_csv +=
          csv_row({run.name(), m.name, std::to_string(a.selected), std::to_string(a.scored),
                   std::to_string(a.empty), std::to_string(a.skipped), a.skipped_reasons,
                   std::to_string(a.invalid)});
    }
    h += "</tbody></table>\n";
  }

  h += "<h2 id=\"extra\">3D, surface-normal and boundary metrics</h2>\n";
  bool any_extra = false;
  for (const auto& run : runs) {
    bool run_extra = false;
    for (const auto& [name, m] : run.summary.methods) run_extra = run_extra || !m.extra.is_null();
    if (!run_extra) continue;
    any_extra = true;
    h += "<table class=\"extra-metrics\"><caption>" + html_escape(run.name()) +
         ": object pixels; bias = mean (d - g), negative = towards the camera; Chamfer = "
         "symmetric mean nearest-neighbour distance of the back-projected object points; "
         "normals from the predicted depth vs the GT normals; boundary = depth-edge "
         "precision/recall/F1 (ratios 1.05-1.25)</caption><thead><tr><th>method</th>"
         "<th>bias [mm]</th><th>Chamfer [mm]</th><th>normal mean [deg] &darr;</th>"
         "<th>normal median [deg] &darr;</th><th>&lt;11.25&deg; [%] &uarr;</th>"
         "<th>&lt;22.5&deg; [%] &uarr;</th><th>&lt;30&deg; [%] &uarr;</th>"
         "<th>edge P [%]</th><th>edge R [%]</th><th>edge F1 [%] &uarr;</th><th>absent</th>"
         "</tr></thead><tbody>\n";
    std::string aligned_rows;
    std::string notes;
    for (const auto& m : run.methods) {
      const runs::SummaryMethod& method = run.summary.methods.at(m.name);
      if (method.extra.is_null()) continue;
      const nlohmann::json& x = method.extra;
      const auto g = x.value("geometry", nlohmann::json::object());
      const auto n = x.value("normals", nlohmann::json::object());
      const auto b = x.value("boundary", nlohmann::json::object());
      std::string absent;
      for (const auto& [name, group] :
           {std::pair<const char*, nlohmann::json>{"3D", g}, {"normals", n}, {"boundary", b}}) {
        const std::string a = absent_text(group);
        if (!a.empty()) absent += (absent.empty() ? "" : " | ") + std::string(name) + ": " + a;
      }
      auto cell = [](const std::string& v) {
        return "<td class=\"num\">" + (v.empty() ? std::string("absent") : html_escape(v)) +
               "</td>";
      };
      h += "<tr><td>" + html_escape(m.name) + "</td>" +
           cell(num(g.value("bias_mm", nlohmann::json()), 2)) +
           cell(num(g.value("chamfer_mm", nlohmann::json()), 2)) +
           cell(num(n.value("mean_deg", nlohmann::json()), 2)) +
           cell(num(n.value("median_deg", nlohmann::json()), 2)) +
           cell(num(n.value("within_11_25", nlohmann::json()), 2)) +
           cell(num(n.value("within_22_5", nlohmann::json()), 2)) +
           cell(num(n.value("within_30", nlohmann::json()), 2)) +
           cell(num(b.value("precision", nlohmann::json()), 2)) +
           cell(num(b.value("recall", nlohmann::json()), 2)) +
           cell(num(b.value("f1", nlohmann::json()), 2)) + "<td>" + html_escape(absent) +
           "</td></tr>\n";
      const auto a = accounting(run.summary, method);
      notes += "<p class=\"note\">" + html_escape(m.name) + ": " + html_escape(accounting_note(a)) +
               ".</p>\n";
      t.extra_csv += csv_row({run.name(),
                              m.name,
                              "absolute",
                              std::to_string(a.scored),
                              full(g.value("bias_mm", nlohmann::json())),
                              full(g.value("chamfer_mm", nlohmann::json())),
                              full(n.value("mean_deg", nlohmann::json())),
                              full(n.value("median_deg", nlohmann::json())),
                              full(n.value("within_11_25", nlohmann::json())),
                              full(n.value("within_22_5", nlohmann::json())),
                              full(n.value("within_30", nlohmann::json())),
                              full(b.value("precision", nlohmann::json())),
                              full(b.value("recall", nlohmann::json())),
                              full(b.value("f1", nlohmann::json())),
                              full(m.metrics[0]),
                              full(m.metrics[1]),
                              full(m.metrics[2]),
                              full(m.metrics[3]),
                              full(m.metrics[4]),
                              full(m.metrics[5]),
                              absent});
      if (x.contains("aligned")) {
        const auto& al = x.at("aligned");
        std::string row = "<tr><td>" + html_escape(m.name) + "</td><td>absolute</td>";
        for (std::size_t k = 0; k < kMetricCount; ++k)
          row += "<td class=\"num\">" + html_escape(format_metric(m.metrics[k], k)) + "</td>";
        aligned_rows += row + "<td></td></tr>\n";
        row = "<tr class=\"aligned\"><td>" + html_escape(m.name) +
              "</td><td>scale/shift-aligned</td>";
        std::vector<std::string> cells = {run.name(), m.name, "scale/shift-aligned",
                                          std::to_string(count(al, "frames"))};
        for (int k = 0; k < 10; ++k) cells.push_back("");
        for (std::size_t k = 0; k < kMetricCount; ++k) {
          const auto v = al.value(metric_infos()[k].key, nlohmann::json());
          row += "<td class=\"num\">" +
                 html_escape(v.is_number() ? format_metric(v.get<double>(), k)
                                           : std::string("absent")) +
                 "</td>";
          cells.push_back(full(v));
        }
        cells.push_back(absent_text(al));
        aligned_rows += row + "<td>" + html_escape(absent_text(al)) + "</td></tr>\n";
        t.extra_csv += csv_row(cells);
      }
    }
    h += "</tbody></table>\n" + notes;
    if (!aligned_rows.empty()) {
      h += "<table class=\"aligned-metrics\"><caption>" + html_escape(run.name()) +
           ": absolute and scale/shift-ALIGNED metrics (aligned = per frame, s&middot;d + t "
           "fitted by least squares to the GT on the valid-GT pixels, then the usual metrics "
           "on the object pixels; shape only, not comparable with the papers' absolute "
           "numbers)</caption><thead><tr><th>method</th><th>variant</th>";
      for (const auto& info : metric_infos()) h += "<th>" + html_escape(info.markdown) + "</th>";
      h += "<th>absent</th></tr></thead><tbody>\n" + aligned_rows + "</tbody></table>\n";
    }
  }
  if (!any_extra)
    h += "<p>Not computed in these runs (run the evaluation with <code>--extra-metrics</code> "
         "or <code>--aligned</code>).</p>\n";

  h += "<h2 id=\"known-novel\">Known vs novel objects</h2>\n";
  bool any_novelty = false;
  for (const auto& run : runs) {
    std::map<std::pair<std::string, std::string>, std::pair<long long, MetricValues>> groups;
    for (const auto& row : run.per_frame) {
      const std::string novelty = object_novelty(run.dataset(), row.frame_id);
      if (novelty.empty() || row.pixels <= 0) continue;
      auto& [n, sums] = groups[{row.method, novelty}];
      if (n == 0) sums.fill(0.0);
      ++n;
      for (std::size_t k = 0; k < kMetricCount; ++k) sums[k] += row.values[k];
    }
    if (groups.empty()) continue;
    any_novelty = true;
    h += "<table class=\"known-novel\"><caption>" + html_escape(run.name()) +
         ": mean per-frame metrics by object set (ClearGrasp: real-test and synthetic-val = "
         "known, real-val and synthetic-test = novel; frames with an empty mask left "
         "out)</caption><thead><tr><th>method</th><th>objects</th><th>frames</th>";
    for (const auto& info : metric_infos()) h += "<th>" + html_escape(info.markdown) + "</th>";
    h += "</tr></thead><tbody>\n";
    for (const auto& [key, value] : groups) {
      const auto& [n, sums] = value;
      h += "<tr><td>" + html_escape(key.first) + "</td><td>" + html_escape(key.second) +
           "</td><td class=\"num\">" + std::to_string(n) + "</td>";
      std::vector<std::string> cells = {run.name(), key.first, key.second, std::to_string(n)};
      for (std::size_t k = 0; k < kMetricCount; ++k) {
        const double mean = sums[k] / static_cast<double>(n);
        h += "<td class=\"num\">" + html_escape(format_metric(mean, k)) + "</td>";
        cells.push_back(full(nlohmann::json(mean)));
      }
      h += "</tr>\n";
      t.known_novel_csv += csv_row(cells);
    }
    h += "</tbody></table>\n";
  }
  if (!any_novelty)
    h += "<p>No run has a dataset that defines known and novel objects by frame (ClearGrasp "
         "does; TransCG's per-object ids are not read yet).</p>\n";
  return t;
}

}  // namespace hdc::reports
