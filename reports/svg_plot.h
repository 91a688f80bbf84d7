// Self-contained SVG charts (no script, no external font or file): grouped bars, lines and
// per-group distributions, with title, axis labels, legend and the Okabe-Ito colour-blind-safe
// palette. Each render_* returns one <svg> element, usable inline in HTML; svg_document() makes
// it a standalone .svg file.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace hdc::reports {

// Okabe & Ito (2008): distinguishable under the common colour-vision deficiencies. Series take
// them in order (the first is the orange, not the black, so that axes stay distinct), cycling
// with a dash pattern after eight.
const std::array<const char*, 8>& okabe_ito_palette();

struct BarSeries {
  std::string name;            // legend entry
  std::vector<double> values;  // one per category; NaN = no bar, marked "n/a"
};

struct BarChart {
  std::string title;
  std::string x_label;  // e.g. "GT depth bin [m]"
  std::string y_label;  // with units, e.g. "RMSE [mm]"
  std::vector<std::string> categories;
  std::vector<BarSeries> series;
  std::string note;  // one line under the chart (may be empty)
};

struct LineSeries {
  std::string name;
  std::vector<double> x, y;  // same length; non-finite points are skipped
};

struct LineChart {
  std::string title;
  std::string x_label, y_label;
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;  // axis ranges
  std::vector<LineSeries> series;
  std::string note;
};

struct Distribution {
  std::string name;
  std::vector<double> values;  // non-finite values are left out (and counted in the label)
};

// Box plots: box = quartiles (linear interpolation, numpy's default), line = median, whiskers =
// min and max, diamond = mean; n under each box.
struct DistributionChart {
  std::string title;
  std::string y_label;
  std::vector<Distribution> groups;
  std::string note;
};

std::string render_bar_chart(const BarChart& chart);
std::string render_line_chart(const LineChart& chart);
std::string render_distribution_chart(const DistributionChart& chart);

// An inline <svg> as a standalone file (XML declaration first).
std::string svg_document(const std::string& svg);

// "Nice" tick values covering [lo, hi]: steps of 1, 2 or 5 times a power of ten, about `target`
// of them. lo == hi gives one tick.
std::vector<double> nice_ticks(double lo, double hi, int target = 5);

// p-quantile (0..1) of sorted values with linear interpolation (numpy.quantile's default).
double quantile_sorted(const std::vector<double>& sorted, double p);

}  // namespace hdc::reports
