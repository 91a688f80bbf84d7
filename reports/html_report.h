// report.html: one self-contained page (inline CSS and JavaScript, images as data URIs) that
// opens from disk with no server.
#pragma once

#include <string>
#include <vector>

#include "reports/eval_run.h"
#include "reports/report_plots.h"
#include "reports/statistics.h"
#include "reports/table.h"

namespace hdc::reports {

// Everything the page shows, computed by write_report().
struct ReportData {
  std::vector<EvalRun> runs;
  std::vector<ComparisonTable> tables;  // main table, then the ablation table if any
  std::vector<std::vector<MethodIntervals>> intervals;   // per run
  std::vector<std::vector<PairedDifference>> paired;     // per run
  std::vector<std::vector<GroupMetrics>> by_camera;      // per run
  std::vector<std::vector<GroupMetrics>> by_scene_type;  // per run
  std::vector<std::vector<GroupMetrics>> by_object;      // per run (empty: no object lists)
  BootstrapOptions bootstrap;
  std::size_t max_gallery_images = 200;
  std::vector<Plot> plots;  // inline SVGs under "Plots" (reports/report_plots.h)
  std::string extra_html;   // accounting, extra / aligned metrics, known vs novel (extra_tables.h)
};

// The page's HTML. Every table of summary.csv appears verbatim in a
// <table class="summary-csv" data-run="<eval folder>">; the per-frame table
// (class "per-frame sortable") sorts by any column on a header click; a frame whose error-map
// panel is in the gallery links to it (figure id "panel-<run>-<file stem>"), and a click on its
// row shows that panel in the viewer above the table (div#panel-viewer).
std::string render_report_html(const ReportData& data);

}  // namespace hdc::reports
