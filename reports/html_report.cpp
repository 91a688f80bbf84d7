#include "reports/html_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include "reports/error.h"
#include "reports/error_map.h"
#include "reports/text_encoding.h"

namespace hdc::reports {
namespace {

namespace fs = std::filesystem;

constexpr const char* kStyle = R"css(
body { font-family: sans-serif; margin: 1.5em; color: #222; max-width: 1250px; }
h1 { font-size: 1.6em; } h2 { border-bottom: 1px solid #ccc; padding-bottom: 0.2em; margin-top: 1.6em; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.5em; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
td.source { font-size: 0.85em; color: #555; }
caption { font-weight: bold; text-align: left; padding: 0.3em 0; }
tr.block th { text-align: left; background: #eef; font-style: italic; }
tbody.reported tr.block th { background: #f4efe4; }
table.sortable th { cursor: pointer; background: #f4f4f4; }
p.note { font-size: 0.85em; color: #444; margin: 0.2em 0; }
figure { display: inline-block; margin: 0.5em; } figure img { max-width: 1200px; border: 1px solid #ccc; }
figcaption { font-size: 0.8em; }
figure.plot-figure svg { max-width: 100%; height: auto; border: 1px solid #ddd; }
table.per-frame tr[data-panel] { cursor: pointer; }
#panel-viewer { border: 2px solid #0072B2; padding: 0.4em; margin: 0.6em 0; }
figure:target { outline: 3px solid #D55E00; }
)css";

// Sorts a table.sortable by the clicked column: numeric where both cells are numbers, text
// otherwise, empty cells last; a second click reverses.
constexpr const char* kScript = R"js(
document.querySelectorAll('table.sortable').forEach(function (table) {
  table.querySelectorAll('thead th').forEach(function (th, column) {
    th.addEventListener('click', function () {
      var body = table.tBodies[0];
      var rows = Array.prototype.slice.call(body.rows);
      var ascending = th.getAttribute('data-order') !== 'asc';
      table.querySelectorAll('thead th').forEach(function (h) { h.removeAttribute('data-order'); });
      th.setAttribute('data-order', ascending ? 'asc' : 'desc');
      rows.sort(function (a, b) {
        var x = a.cells[column].textContent, y = b.cells[column].textContent;
        if (x === '' || y === '') { return (x === '') - (y === ''); }
        var nx = Number(x), ny = Number(y), r;
        r = (!isNaN(nx) && !isNaN(ny)) ? nx - ny : x.localeCompare(y);
        return ascending ? r : -r;
      });
      rows.forEach(function (row) { body.appendChild(row); });
    });
  });
});
// report.html#sort=N (or #sort=N-desc) opens with the per-frame tables sorted by column N.
(function () {
  var m = /^#sort=(\d+)(-desc)?$/.exec(location.hash);
  if (!m) { return; }
  document.querySelectorAll('table.sortable').forEach(function (table) {
    var th = table.querySelectorAll('thead th')[Number(m[1])];
    if (!th) { return; }
    th.click();
    if (m[2]) { th.click(); }
  });
})();
// A click on a per-frame row with an error-map panel shows that panel in #panel-viewer.
document.querySelectorAll('table.per-frame tr[data-panel]').forEach(function (row) {
  row.addEventListener('click', function () {
    var figure = document.getElementById(row.getAttribute('data-panel'));
    var viewer = document.getElementById('panel-viewer');
    if (!figure || !viewer) { return; }
    var copy = figure.cloneNode(true);
    copy.removeAttribute('id');
    viewer.innerHTML = '';
    viewer.appendChild(copy);
    viewer.setAttribute('data-shown', row.getAttribute('data-panel'));
    viewer.hidden = false;
  });
});
// report.html#frame=PANEL-ID opens with that frame's row clicked (its panel in the viewer).
(function () {
  var m = /^#frame=(.+)$/.exec(location.hash);
  if (!m) { return; }
  var id = decodeURIComponent(m[1]);
  document.querySelectorAll('table.per-frame tr[data-panel]').forEach(function (row) {
    if (row.getAttribute('data-panel') === id) { row.click(); }
  });
})();
)js";

std::string with_decimals(double value, int decimals) {
  if (!std::isfinite(value)) return "n/a";
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

std::string raw_number(double value) {
  if (!std::isfinite(value)) return "";
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  return buffer;
}

std::string interval_cell(const Interval& i, std::size_t metric) {
  const int d = metric_infos()[metric].decimals + 1;  // one digit more than the tables
  return with_decimals(i.estimate, d) + " [" + with_decimals(i.lo, d) + ", " +
         with_decimals(i.hi, d) + "]";
}

std::string metric_header_cells() {
  std::string out;
  for (const auto& info : metric_infos()) out += "<th>" + html_escape(info.markdown) + "</th>";
  return out;
}

std::string provenance_section(const EvalRun& run) {
  const runs::Provenance& p = run.summary.provenance;
  std::string out = "<h3>Run " + html_escape(run.name()) + "</h3>\n<table class=\"provenance\">\n";
  auto row = [&](const std::string& k, const std::string& v) {
    out += "<tr><th>" + html_escape(k) + "</th><td>" + html_escape(v) + "</td></tr>\n";
  };
  row("evaluation folder", run.dir.string());
  row("dataset", run.dataset());
  row("protocol", describe_protocol(run.protocol()));
  row("frames in dataset selection", std::to_string(run.summary.frames_total));
  row("hdc-eval version", p.hdc_eval_version);
  row("git commit", p.git_commit);
  row("dataset root", p.dataset_root);
  row("date", p.date);
  row("command", p.command);
  out +=
      "</table>\n<table class=\"weights\"><thead><tr><th>method</th><th>frames</th><th>skipped</th>"
      "<th>empty mask</th><th>weights file</th><th>sha256</th><th>arch</th><th>SMFM</th>"
      "<th>BTMFM</th></tr></thead><tbody>\n";
  auto flag = [](bool f) { return f ? "yes" : "no"; };
  for (const auto& m : run.methods) {
    out += "<tr><td>" + html_escape(m.name) + "</td><td class=\"num\">" + std::to_string(m.frames) +
           "</td><td class=\"num\">" + std::to_string(m.skipped) + "</td><td class=\"num\">" +
           std::to_string(m.empty_mask) + "</td>";
    if (m.weights)
      out += "<td>" + html_escape(m.weights->file) + "</td><td><code>" +
             html_escape(m.weights->sha256) + "</code></td><td>" + html_escape(m.weights->arch) +
             "</td><td>" + flag(m.weights->smfm) + "</td><td>" + flag(m.weights->btmfm) + "</td>";
    else
      out += "<td colspan=\"5\">no weights provenance recorded</td>";
    out += "</tr>\n";
  }
  return out + "</tbody></table>\n";
}

std::string summary_csv_section(const EvalRun& run) {
  if (run.summary_csv.header.empty())
    return "<p>" + html_escape(run.name()) + ": no summary.csv in the evaluation folder.</p>\n";
  std::string out = "<table class=\"summary-csv\" data-run=\"" + html_escape(run.name()) +
                    "\">\n<caption>" + html_escape(run.name()) +
                    "/summary.csv</caption>\n<thead><tr>";
  for (const auto& h : run.summary_csv.header) out += "<th>" + html_escape(h) + "</th>";
  out += "</tr></thead>\n<tbody>\n";
  for (const auto& cells : run.summary_csv.rows) {
    out += "<tr>";
    for (const auto& c : cells) out += "<td>" + html_escape(c) + "</td>";
    out += "</tr>\n";
  }
  return out + "</tbody></table>\n";
}

std::string intervals_section(const EvalRun& run, const std::vector<MethodIntervals>& intervals,
                              const BootstrapOptions& b) {
  std::string out = "<table class=\"intervals\"><caption>" + html_escape(run.name()) +
                    ": mean with " + with_decimals(100 * b.level, 0) +
                    "% bootstrap interval</caption><thead><tr><th>method</th><th>frames</th>" +
                    metric_header_cells() + "</tr></thead><tbody>\n";
  for (const auto& mi : intervals) {
    out += "<tr><td>" + html_escape(mi.method) + "</td><td class=\"num\">" +
           std::to_string(mi.frames) + "</td>";
    for (std::size_t m = 0; m < kMetricCount; ++m)
      out += "<td class=\"num\">" + html_escape(interval_cell(mi.metrics[m], m)) + "</td>";
    out += "</tr>\n";
  }
  return out + "</tbody></table>\n";
}

std::string paired_section(const EvalRun& run, const std::vector<PairedDifference>& paired) {
  if (paired.empty()) return "";
  std::string out = "<table class=\"paired\"><caption>" + html_escape(run.name()) +
                    ": paired difference A &minus; B on the frames both scored</caption><thead><tr>"
                    "<th>A</th><th>B</th><th>frames</th>" +
                    metric_header_cells() + "</tr></thead><tbody>\n";
  for (const auto& p : paired) {
    out += "<tr><td>" + html_escape(p.method_a) + "</td><td>" + html_escape(p.method_b) +
           "</td><td class=\"num\">" + std::to_string(p.frames) + "</td>";
    for (std::size_t m = 0; m < kMetricCount; ++m) {
      const auto& d = p.difference[m];
      const bool clear = std::isfinite(d.lo) && (d.lo > 0 || d.hi < 0);
      const std::string text = html_escape(interval_cell(d, m));
      out += "<td class=\"num\">" + (clear ? "<strong>" + text + "</strong>" : text) + "</td>";
    }
    out += "</tr>\n";
  }
  return out + "</tbody></table>\n<p class=\"note\">Bold: interval excludes 0.</p>\n";
}

std::string group_section(const EvalRun& run, const std::vector<GroupMetrics>& groups,
                          const std::string& what) {
  std::string out =
      "<table class=\"breakdown\"><caption>" + html_escape(run.name()) + ": by " +
      html_escape(what) + " (mean of per-frame values)</caption><thead><tr><th>method</th><th>" +
      html_escape(what) + "</th><th>frames</th>" + metric_header_cells() + "</tr></thead><tbody>\n";
  for (const auto& g : groups) {
    out += "<tr><td>" + html_escape(g.method) + "</td><td>" + html_escape(g.group) +
           "</td><td class=\"num\">" + std::to_string(g.frames) + "</td>";
    for (std::size_t m = 0; m < kMetricCount; ++m)
      out += "<td class=\"num\">" + html_escape(format_metric(g.values[m], m)) + "</td>";
    out += "</tr>\n";
  }
  return out + "</tbody></table>\n";
}

std::string depth_bin_section(const EvalRun& run) {
  bool any = false;
  for (const auto& m : run.methods) any = any || !m.depth_bins.empty();
  if (!any) return "";
  std::string out = "<table class=\"depth-bins\"><caption>" + html_escape(run.name()) +
                    ": by GT depth (pixel-pooled over the masked set)</caption><thead><tr>"
                    "<th>method</th><th>GT depth [m]</th><th>pixels</th>" +
                    metric_header_cells() + "</tr></thead><tbody>\n";
  for (const auto& m : run.methods)
    for (const auto& bin : m.depth_bins) {
      out += "<tr><td>" + html_escape(m.name) + "</td><td>" + with_decimals(bin.lo, 2) +
             " &ndash; " + with_decimals(bin.hi, 2) + "</td><td class=\"num\">" +
             std::to_string(bin.pixels) + "</td>";
      for (std::size_t k = 0; k < kMetricCount; ++k)
        out += "<td class=\"num\">" + html_escape(format_metric(bin.values[k], k)) + "</td>";
      out += "</tr>\n";
    }
  return out + "</tbody></table>\n";
}

// The gallery figure id of a panel (file stem without ".png") of a run.
std::string panel_id(const EvalRun& run, const std::string& stem) {
  return "panel-" + run.name() + "-" + stem;
}

// Ids of the panels gallery_section() shows (the same folders, order and limit).
std::set<std::string> shown_panel_ids(const std::vector<EvalRun>& runs, std::size_t limit) {
  std::set<std::string> ids;
  std::size_t shown = 0;
  for (const auto& run : runs) {
    std::error_code ec;
    const fs::path folder = run.dir / "error_maps";
    if (!fs::is_directory(folder, ec)) continue;
    std::vector<fs::path> images;
    for (const auto& entry : fs::directory_iterator(folder, ec))
      if (entry.is_regular_file() && entry.path().extension() == ".png")
        images.push_back(entry.path());
    std::sort(images.begin(), images.end());
    for (const auto& image : images) {
      if (shown++ >= limit) break;
      ids.insert(panel_id(run, image.stem().string()));
    }
  }
  return ids;
}

std::string gallery_section(const std::vector<EvalRun>& runs, std::size_t limit) {
  std::string out;
  std::size_t shown = 0, found = 0;
  for (const auto& run : runs) {
    const fs::path folder = run.dir / "error_maps";
    std::error_code ec;
    if (!fs::is_directory(folder, ec)) continue;
    std::vector<fs::path> images;
    for (const auto& entry : fs::directory_iterator(folder, ec))
      if (entry.is_regular_file() && entry.path().extension() == ".png")
        images.push_back(entry.path());
    std::sort(images.begin(), images.end());
    found += images.size();
    for (const auto& image : images) {
      if (shown >= limit) break;
      std::ifstream in(image, std::ios::binary);
      if (!in) throw ReportsError(image.string(), "cannot read error-map image");
      std::stringstream bytes;
      bytes << in.rdbuf();
      out += "<figure id=\"" + html_escape(panel_id(run, image.stem().string())) +
             "\"><img alt=\"" + html_escape(image.filename().string()) +
             "\" src=\"data:image/png;base64," + base64_encode(bytes.str()) + "\"><figcaption>" +
             html_escape(run.name() + "/error_maps/" + image.filename().string()) +
             "</figcaption></figure>\n";
      ++shown;
    }
  }
  if (found == 0)
    return "<p>No error-map images in the evaluation folders (error_maps/*.png).</p>\n";
  if (shown < found)
    out += "<p class=\"note\">" + std::to_string(shown) + " of " + std::to_string(found) +
           " images shown.</p>\n";
  return out;
}

std::string per_frame_section(const EvalRun& run, const std::set<std::string>& panels) {
  std::string out = "<table class=\"per-frame sortable\" data-run=\"" + html_escape(run.name()) +
                    "\"><caption>" + html_escape(run.name()) +
                    "/per_frame.csv (click a header to sort)</caption><thead><tr><th>method</th>"
                    "<th>frame_id</th><th>camera</th><th>scene_type</th><th>pixels</th>";
  for (const auto& info : metric_infos()) out += "<th>" + html_escape(info.key) + "</th>";
  out += "</tr></thead><tbody>\n";
  for (const auto& row : run.per_frame) {
    const auto info = run.frames.find(row.frame_id);
    const std::string stem = error_map_file_name(row.method, row.frame_id);
    const std::string id = panel_id(run, stem.substr(0, stem.size() - 4));  // without ".png"
    const bool linked = panels.count(id) > 0;
    out += std::string(linked ? "<tr data-panel=\"" + html_escape(id) + "\">" : "<tr>") + "<td>" +
           html_escape(row.method) + "</td><td>" +
           (linked ? "<a class=\"panel-link\" href=\"#" + html_escape(id) + "\">" +
                         html_escape(row.frame_id) + "</a>"
                   : html_escape(row.frame_id)) +
           "</td><td>" + (info != run.frames.end() ? html_escape(info->second.camera) : "") +
           "</td><td>" + (info != run.frames.end() ? html_escape(info->second.scene_type) : "") +
           "</td><td class=\"num\">" + std::to_string(row.pixels) + "</td>";
    for (double v : row.values) out += "<td class=\"num\">" + raw_number(v) + "</td>";
    out += "</tr>\n";
  }
  return out + "</tbody></table>\n";
}

}  // namespace

// The units sanity check's findings (summary.json units_check), before the tables they may make
// meaningless; nothing where no method has one.
std::string units_check_section(const std::vector<EvalRun>& runs) {
  std::string items;
  for (const auto& run : runs)
    for (const auto& [name, m] : run.summary.methods) {
      if (m.units_check.is_null()) continue;
      items += "<li><code>" + html_escape(run.name()) + "</code> / <code>" + html_escape(name) +
               "</code>: " + std::to_string(m.units_check.value("frames", 0)) +
               " frame(s) look like the wrong depth unit, e.g. <code>" +
               html_escape(m.units_check.value("first_frame", "")) +
               "</code>: " + html_escape(m.units_check.value("likely_cause", "")) + "</li>\n";
    }
  if (items.empty()) return "";
  return "<h2 id=\"units-check\">Units check</h2>\n<p class=\"note\">The metrics below are as "
         "scored; nothing was converted.</p>\n<ul class=\"units-check\">\n" +
         items + "</ul>\n";
}

std::string render_report_html(const ReportData& data) {
  std::string out =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<title>hdc-eval report</title>\n<style>";
  out += kStyle;
  out += "</style>\n</head>\n<body>\n<h1>hdc-eval report</h1>\n";
  out += "<p>Evaluation folders:";
  for (const auto& run : data.runs) out += " <code>" + html_escape(run.name()) + "</code>";
  out +=
      ". RMSE and MAE in metres, REL unitless, &delta; in percent; &darr; lower is better, "
      "&uarr; higher is better.</p>\n";

  out += units_check_section(data.runs);
  out += "<h2 id=\"tables\">Tables</h2>\n";
  for (const auto& table : data.tables) out += table_to_html(table);

  if (!data.plots.empty()) {
    out += "<h2 id=\"plots\">Plots</h2>\n";
    for (const auto& plot : data.plots)
      out += "<figure class=\"plot-figure\">" + plot.svg + "<figcaption>" +
             html_escape(plot.title) + " (also <code>" + html_escape(plot.file) +
             "</code>)</figcaption></figure>\n";
  }

  out += "<h2 id=\"protocol\">Protocol and provenance</h2>\n";
  for (const auto& run : data.runs) out += provenance_section(run);

  out += "<h2 id=\"summary\">summary.csv (full precision)</h2>\n";
  for (const auto& run : data.runs) out += summary_csv_section(run);

  out +=
      "<h2 id=\"intervals\">Bootstrap intervals</h2>\n<p class=\"note\">Percentile bootstrap "
      "over frames (frames resampled with replacement, " +
      std::to_string(data.bootstrap.resamples) + " resamples, std::mt19937_64 seed " +
      std::to_string(data.bootstrap.seed) +
      "); frames with an empty mask are excluded, as in the headline means.</p>\n";
  for (std::size_t r = 0; r < data.runs.size(); ++r) {
    out += intervals_section(data.runs[r], data.intervals[r], data.bootstrap);
    out += paired_section(data.runs[r], data.paired[r]);
  }

  out += "<h2 id=\"breakdowns\">Breakdowns</h2>\n";
  for (std::size_t r = 0; r < data.runs.size(); ++r) {
    out += group_section(data.runs[r], data.by_camera[r], "camera");
    out += group_section(data.runs[r], data.by_scene_type[r], "scene type");
    if (r < data.by_object.size() && !data.by_object[r].empty())
      out += group_section(data.runs[r], data.by_object[r], "object");
    out += depth_bin_section(data.runs[r]);
  }

  out += data.extra_html;

  out += "<h2 id=\"gallery\">Error maps</h2>\n";
  out += gallery_section(data.runs, data.max_gallery_images);

  out += "<h2 id=\"per-frame\">Per-frame metrics</h2>\n";
  out +=
      "<p class=\"note\">Click a row whose frame id is a link to show its error-map panel "
      "here.</p><div id=\"panel-viewer\" hidden></div>\n";
  const auto panels = shown_panel_ids(data.runs, data.max_gallery_images);
  for (const auto& run : data.runs) out += per_frame_section(run, panels);

  out += "<script>";
  out += kScript;
  out += "</script>\n</body>\n</html>\n";
  return out;
}

}  // namespace hdc::reports
