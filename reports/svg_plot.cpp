#include "reports/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "reports/text_encoding.h"

namespace hdc::reports {
namespace {

constexpr double kWidth = 760, kHeight = 380;
constexpr double kLeft = 78, kRight = 190, kTop = 44, kBottom = 64;
constexpr double kPlotW = kWidth - kLeft - kRight, kPlotH = kHeight - kTop - kBottom;

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}

// Tick label: as few digits as the step needs.
std::string tick_label(double v, double step) {
  int decimals = 0;
  while (decimals < 6 && std::fabs(step * std::pow(10.0, decimals) -
                                   std::round(step * std::pow(10.0, decimals))) > 1e-9)
    ++decimals;
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", decimals, std::fabs(v) < step * 1e-9 ? 0.0 : v);
  return b;
}

const char* colour(std::size_t i) { return okabe_ito_palette()[i % okabe_ito_palette().size()]; }
// After the palette is used up, series are told apart by dashes as well.
std::string dash(std::size_t i) {
  return i < okabe_ito_palette().size() ? "" : " stroke-dasharray=\"6 3\"";
}

std::string open_svg(const std::string& title, const std::string& kind) {
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"plot " + kind + "\" width=\"" +
         num(kWidth) + "\" height=\"" + num(kHeight) + "\" viewBox=\"0 0 " + num(kWidth) + " " +
         num(kHeight) + "\" role=\"img\" aria-label=\"" + html_escape(title) +
         "\" font-family=\"sans-serif\">" + "<title>" + html_escape(title) +
         "</title><rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>" + "<text x=\"" +
         num(kWidth / 2) +
         "\" y=\"22\" text-anchor=\"middle\" font-size=\"15\" "
         "font-weight=\"bold\">" +
         html_escape(title) + "</text>";
}

std::string close_svg(const std::string& note) {
  std::string out;
  if (!note.empty())
    out += "<text x=\"" + num(kLeft) + "\" y=\"" + num(kHeight - 8) +
           "\" font-size=\"11\" fill=\"#444\">" + html_escape(note) + "</text>";
  return out + "</svg>";
}

struct Axis {
  double lo, hi;
  std::vector<double> ticks;
  double y(double v) const { return kTop + kPlotH * (1.0 - (v - lo) / (hi - lo)); }
  double x(double v) const { return kLeft + kPlotW * (v - lo) / (hi - lo); }
};

Axis make_axis(double lo, double hi) {
  if (!(hi > lo)) hi = lo + 1.0;
  Axis a{lo, hi, nice_ticks(lo, hi)};
  // Extend to the outer ticks so that bars and lines never leave the frame.
  a.lo = std::min(a.lo, a.ticks.front());
  a.hi = std::max(a.hi, a.ticks.back());
  return a;
}

std::string y_axis(const Axis& a, const std::string& label) {
  std::string out;
  const double step = a.ticks.size() > 1 ? a.ticks[1] - a.ticks[0] : 1.0;
  for (double t : a.ticks) {
    const double y = a.y(t);
    out += "<line x1=\"" + num(kLeft) + "\" x2=\"" + num(kLeft + kPlotW) + "\" y1=\"" + num(y) +
           "\" y2=\"" + num(y) + "\" stroke=\"#e3e3e3\"/><text x=\"" + num(kLeft - 6) + "\" y=\"" +
           num(y + 4) + "\" text-anchor=\"end\" font-size=\"11\">" + tick_label(t, step) +
           "</text>";
  }
  out += "<line class=\"axis\" x1=\"" + num(kLeft) + "\" x2=\"" + num(kLeft) + "\" y1=\"" +
         num(kTop) + "\" y2=\"" + num(kTop + kPlotH) + "\" stroke=\"#000\"/>";
  out += "<text class=\"axis-label\" transform=\"translate(18," + num(kTop + kPlotH / 2) +
         ") rotate(-90)\" text-anchor=\"middle\" font-size=\"12\">" + html_escape(label) +
         "</text>";
  return out;
}

std::string x_label(const std::string& label) {
  return "<line class=\"axis\" x1=\"" + num(kLeft) + "\" x2=\"" + num(kLeft + kPlotW) + "\" y1=\"" +
         num(kTop + kPlotH) + "\" y2=\"" + num(kTop + kPlotH) + "\" stroke=\"#000\"/>" +
         "<text class=\"axis-label\" x=\"" + num(kLeft + kPlotW / 2) + "\" y=\"" +
         num(kHeight - 24) + "\" text-anchor=\"middle\" font-size=\"12\">" + html_escape(label) +
         "</text>";
}

std::string legend(const std::vector<std::string>& names, bool lines) {
  std::string out = "<g class=\"legend\">";
  for (std::size_t i = 0; i < names.size(); ++i) {
    const double y = kTop + 8 + 18.0 * static_cast<double>(i);
    const double x = kLeft + kPlotW + 14;
    if (lines)
      out += "<line x1=\"" + num(x) + "\" x2=\"" + num(x + 18) + "\" y1=\"" + num(y) + "\" y2=\"" +
             num(y) + "\" stroke=\"" + colour(i) + "\" stroke-width=\"2.5\"" + dash(i) + "/>";
    else
      out += "<rect x=\"" + num(x) + "\" y=\"" + num(y - 6) +
             "\" width=\"14\" height=\"12\" fill=\"" + colour(i) + "\"/>";
    out += "<text x=\"" + num(x + 24) + "\" y=\"" + num(y + 4) + "\" font-size=\"11\">" +
           html_escape(names[i]) + "</text>";
  }
  return out + "</g>";
}

}  // namespace

const std::array<const char*, 8>& okabe_ito_palette() {
  static const std::array<const char*, 8> palette = {"#E69F00", "#56B4E9", "#009E73", "#0072B2",
                                                     "#D55E00", "#CC79A7", "#F0E442", "#000000"};
  return palette;
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {0.0};
  if (hi < lo) std::swap(lo, hi);
  if (hi == lo) return {lo};
  const double raw = (hi - lo) / std::max(1, target);
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  double step = power;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * power >= raw) {
      step = m * power;
      break;
    }
  std::vector<double> ticks;
  const double first = std::floor(lo / step + 1e-9) * step;
  for (double t = first; t <= hi + step * (1 - 1e-9) && ticks.size() < 50; t += step) {
    ticks.push_back(std::round(t / step) * step);
    if (ticks.back() >= hi - 1e-12 * step) break;
  }
  return ticks;
}

double quantile_sorted(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double pos = p * static_cast<double>(sorted.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(pos));
  if (i + 1 >= sorted.size()) return sorted.back();
  return sorted[i] + (pos - static_cast<double>(i)) * (sorted[i + 1] - sorted[i]);
}

std::string render_bar_chart(const BarChart& chart) {
  double lo = 0, hi = 0;
  for (const auto& s : chart.series)
    for (double v : s.values)
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
  const Axis a = make_axis(lo, hi);
  std::string out = open_svg(chart.title, "bar-chart") + y_axis(a, chart.y_label);
  const std::size_t nc = std::max<std::size_t>(1, chart.categories.size());
  const std::size_t ns = std::max<std::size_t>(1, chart.series.size());
  const double group = kPlotW / static_cast<double>(nc);
  const double bar = group * 0.8 / static_cast<double>(ns);
  for (std::size_t c = 0; c < chart.categories.size(); ++c) {
    const double gx = kLeft + group * static_cast<double>(c) + group * 0.1;
    for (std::size_t s = 0; s < chart.series.size(); ++s) {
      const double v = c < chart.series[s].values.size() ? chart.series[s].values[c] : NAN;
      const double x = gx + bar * static_cast<double>(s);
      if (!std::isfinite(v)) {
        out += "<text x=\"" + num(x + bar / 2) + "\" y=\"" + num(a.y(0) - 4) +
               "\" text-anchor=\"middle\" font-size=\"9\" fill=\"#666\">n/a</text>";
        continue;
      }
      const double y0 = a.y(0), y1 = a.y(v);
      out += "<rect class=\"bar\" x=\"" + num(x) + "\" y=\"" + num(std::min(y0, y1)) +
             "\" width=\"" + num(bar * 0.92) + "\" height=\"" + num(std::fabs(y1 - y0)) +
             "\" fill=\"" + colour(s) + "\"><title>" +
             html_escape(chart.series[s].name + ", " + chart.categories[c] + ": ") +
             tick_label(v, 1e-4) + "</title></rect>";
    }
    out += "<text x=\"" + num(gx + group * 0.4) + "\" y=\"" + num(kTop + kPlotH + 16) +
           "\" text-anchor=\"middle\" font-size=\"11\">" + html_escape(chart.categories[c]) +
           "</text>";
  }
  std::vector<std::string> names;
  for (const auto& s : chart.series) names.push_back(s.name);
  return out + x_label(chart.x_label) + legend(names, false) + close_svg(chart.note);
}

std::string render_line_chart(const LineChart& chart) {
  const Axis ay = make_axis(chart.y_min, chart.y_max);
  Axis ax = make_axis(chart.x_min, chart.x_max);
  std::string out = open_svg(chart.title, "line-chart") + y_axis(ay, chart.y_label);
  const double step = ax.ticks.size() > 1 ? ax.ticks[1] - ax.ticks[0] : 1.0;
  for (double t : ax.ticks)
    out += "<text x=\"" + num(ax.x(t)) + "\" y=\"" + num(kTop + kPlotH + 16) +
           "\" text-anchor=\"middle\" font-size=\"11\">" + tick_label(t, step) + "</text>";
  for (std::size_t s = 0; s < chart.series.size(); ++s) {
    const auto& line = chart.series[s];
    std::string points;
    for (std::size_t i = 0; i < line.x.size() && i < line.y.size(); ++i)
      if (std::isfinite(line.x[i]) && std::isfinite(line.y[i]))
        points += num(ax.x(line.x[i])) + "," + num(ay.y(line.y[i])) + " ";
    out += "<polyline class=\"series\" fill=\"none\" stroke=\"" + std::string(colour(s)) +
           "\" stroke-width=\"2.5\"" + dash(s) + " points=\"" + points + "\"><title>" +
           html_escape(line.name) + "</title></polyline>";
  }
  std::vector<std::string> names;
  for (const auto& s : chart.series) names.push_back(s.name);
  return out + x_label(chart.x_label) + legend(names, true) + close_svg(chart.note);
}

std::string render_distribution_chart(const DistributionChart& chart) {
  std::vector<std::vector<double>> sorted;
  double lo = 0, hi = 0;
  for (const auto& g : chart.groups) {
    std::vector<double> v;
    for (double x : g.values)
      if (std::isfinite(x)) v.push_back(x);
    std::sort(v.begin(), v.end());
    if (!v.empty()) {
      lo = std::min(lo, v.front());
      hi = std::max(hi, v.back());
    }
    sorted.push_back(std::move(v));
  }
  const Axis a = make_axis(lo, hi);
  std::string out = open_svg(chart.title, "distribution-chart") + y_axis(a, chart.y_label);
  const double slot = kPlotW / static_cast<double>(std::max<std::size_t>(1, chart.groups.size()));
  for (std::size_t g = 0; g < chart.groups.size(); ++g) {
    const auto& v = sorted[g];
    const double cx = kLeft + slot * (static_cast<double>(g) + 0.5);
    const double w = std::min(60.0, slot * 0.5);
    const std::size_t dropped = chart.groups[g].values.size() - v.size();
    out += "<text x=\"" + num(cx) + "\" y=\"" + num(kTop + kPlotH + 16) +
           "\" text-anchor=\"middle\" font-size=\"11\">n = " + std::to_string(v.size()) +
           (dropped ? " (+" + std::to_string(dropped) + " n/a)" : "") + "</text>";
    if (v.empty()) continue;
    const double q1 = quantile_sorted(v, 0.25), q2 = quantile_sorted(v, 0.5),
                 q3 = quantile_sorted(v, 0.75);
    double mean = 0;
    for (double x : v) mean += x;
    mean /= static_cast<double>(v.size());
    const std::string c = colour(g);
    out += "<g class=\"box\"><title>" + html_escape(chart.groups[g].name) + ": min " +
           tick_label(v.front(), 1e-4) + ", q1 " + tick_label(q1, 1e-4) + ", median " +
           tick_label(q2, 1e-4) + ", q3 " + tick_label(q3, 1e-4) + ", max " +
           tick_label(v.back(), 1e-4) + ", mean " + tick_label(mean, 1e-4) + "</title>";
    out += "<line x1=\"" + num(cx) + "\" x2=\"" + num(cx) + "\" y1=\"" + num(a.y(v.front())) +
           "\" y2=\"" + num(a.y(v.back())) + "\" stroke=\"#333\"/>";
    for (double end : {v.front(), v.back()})
      out += "<line x1=\"" + num(cx - w / 4) + "\" x2=\"" + num(cx + w / 4) + "\" y1=\"" +
             num(a.y(end)) + "\" y2=\"" + num(a.y(end)) + "\" stroke=\"#333\"/>";
    out += "<rect x=\"" + num(cx - w / 2) + "\" y=\"" + num(a.y(q3)) + "\" width=\"" + num(w) +
           "\" height=\"" + num(std::max(0.5, a.y(q1) - a.y(q3))) + "\" fill=\"" + c +
           "\" fill-opacity=\"0.75\" stroke=\"#333\"/>";
    out += "<line x1=\"" + num(cx - w / 2) + "\" x2=\"" + num(cx + w / 2) + "\" y1=\"" +
           num(a.y(q2)) + "\" y2=\"" + num(a.y(q2)) + "\" stroke=\"#000\" stroke-width=\"2\"/>";
    const double my = a.y(mean);
    out += "<path d=\"M" + num(cx) + " " + num(my - 5) + " L" + num(cx + 5) + " " + num(my) + " L" +
           num(cx) + " " + num(my + 5) + " L" + num(cx - 5) + " " + num(my) +
           " Z\" fill=\"#fff\" stroke=\"#000\"/></g>";
  }
  std::vector<std::string> names;
  for (const auto& g : chart.groups) names.push_back(g.name);
  return out + x_label("method (box: quartiles, line: median, whiskers: min/max, diamond: mean)") +
         legend(names, false) + close_svg(chart.note);
}

std::string svg_document(const std::string& svg) {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n" + svg + "\n";
}

}  // namespace hdc::reports
