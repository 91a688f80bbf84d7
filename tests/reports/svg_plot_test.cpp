// The SVG charts: ticks, quantiles (numpy's linear rule), structure (bars, lines, boxes,
// legend, axis labels), escaping, the Okabe-Ito palette, and nothing fetched or scripted.
#include "reports/svg_plot.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace hdc::reports;

namespace {

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

void expect_self_contained(const std::string& svg) {
  EXPECT_EQ(svg.find("<script"), std::string::npos);
  EXPECT_EQ(svg.find("href"), std::string::npos);
  // The only URL is the SVG namespace.
  EXPECT_EQ(count(svg, "http"), 1u);
  EXPECT_EQ(svg.rfind("<svg ", 0), 0u);
  EXPECT_EQ(svg.substr(svg.size() - 6), "</svg>");
}

TEST(SvgPlot, NiceTicksCoverTheRange) {
  EXPECT_EQ(nice_ticks(0, 100), (std::vector<double>{0, 20, 40, 60, 80, 100}));
  const auto fine = nice_ticks(1.0, 1.25);
  const std::vector<double> expected = {1.0, 1.05, 1.1, 1.15, 1.2, 1.25};
  ASSERT_EQ(fine.size(), expected.size());
  for (std::size_t i = 0; i < fine.size(); ++i) EXPECT_NEAR(fine[i], expected[i], 1e-12);
  const auto t = nice_ticks(0, 23.7);
  EXPECT_EQ(t.front(), 0);
  EXPECT_GE(t.back(), 23.7);
  EXPECT_EQ(nice_ticks(3, 3), (std::vector<double>{3}));
}

TEST(SvgPlot, QuantilesFollowNumpysLinearRule) {
  // numpy.quantile([1, 2, 3, 4], [0, .25, .5, .75, 1]) = 1, 1.75, 2.5, 3.25, 4.
  const std::vector<double> v = {1, 2, 3, 4};
  EXPECT_DOUBLE_EQ(quantile_sorted(v, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(quantile_sorted(v, 0.25), 1.75);
  EXPECT_DOUBLE_EQ(quantile_sorted(v, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(quantile_sorted(v, 0.75), 3.25);
  EXPECT_DOUBLE_EQ(quantile_sorted(v, 1.0), 4.0);
  EXPECT_TRUE(std::isnan(quantile_sorted({}, 0.5)));
}

TEST(SvgPlot, BarChartHasABarPerValueALegendAndUnits) {
  BarChart c;
  c.title = "RMSE <by> bin";
  c.x_label = "GT depth bin [m]";
  c.y_label = "RMSE [mm]";
  c.categories = {"0.3-0.8", "0.8-1.5"};
  c.series = {{"A & B", {12.0, 18.0}}, {"C", {10.0, NAN}}};
  const std::string svg = render_bar_chart(c);
  expect_self_contained(svg);
  EXPECT_EQ(count(svg, "class=\"bar\""), 3u);
  EXPECT_EQ(count(svg, ">n/a<"), 1u);
  EXPECT_NE(svg.find("RMSE [mm]"), std::string::npos);
  EXPECT_NE(svg.find("GT depth bin [m]"), std::string::npos);
  EXPECT_NE(svg.find("RMSE &lt;by&gt; bin"), std::string::npos);
  EXPECT_NE(svg.find("A &amp; B"), std::string::npos);
  EXPECT_NE(svg.find(okabe_ito_palette()[0]), std::string::npos);
  EXPECT_NE(svg.find(okabe_ito_palette()[1]), std::string::npos);
  EXPECT_NE(svg.find("class=\"legend\""), std::string::npos);
}

TEST(SvgPlot, LineChartPlotsEveryFinitePoint) {
  LineChart c;
  c.title = "delta";
  c.x_label = "threshold";
  c.y_label = "pixels within [%]";
  c.x_min = 1.0;
  c.x_max = 1.25;
  c.y_max = 100;
  c.series = {{"m1", {1.0, 1.05, 1.25}, {0, 50, 100}}, {"m2", {1.0, 1.1}, {0, NAN}}};
  const std::string svg = render_line_chart(c);
  expect_self_contained(svg);
  EXPECT_EQ(count(svg, "<polyline"), 2u);
  // x 1.0 -> left edge 78, y 0 -> bottom 316; x 1.25 -> 570, y 100 -> 44.
  EXPECT_NE(svg.find("points=\"78.00,316.00 176.40,180.00 570.00,44.00 \""), std::string::npos)
      << svg;
  EXPECT_NE(svg.find("points=\"78.00,316.00 \""), std::string::npos);
  EXPECT_NE(svg.find(">1.25<"), std::string::npos);
}

TEST(SvgPlot, DistributionChartDrawsQuartilesAndCountsNa) {
  DistributionChart c;
  c.title = "per-frame RMSE";
  c.y_label = "RMSE [mm]";
  c.groups = {{"m1", {1, 2, 3, 4}}, {"m2", {5, NAN}}};
  const std::string svg = render_distribution_chart(c);
  expect_self_contained(svg);
  EXPECT_EQ(count(svg, "class=\"box\""), 2u);
  EXPECT_NE(
      svg.find("m1: min 1.0000, q1 1.7500, median 2.5000, q3 3.2500, max 4.0000, mean 2.5000"),
      std::string::npos);
  EXPECT_NE(svg.find("n = 1 (+1 n/a)"), std::string::npos);
  EXPECT_EQ(svg_document(svg).rfind("<?xml", 0), 0u);
}

}  // namespace
