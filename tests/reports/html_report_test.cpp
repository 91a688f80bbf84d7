// report.html opened in real headless Chromium: the page renders (non-blank screenshot), its
// summary tables read back through the DOM equal summary.csv, text is escaped, the per-frame
// table sorts, and the error-map gallery is embedded.
#include <gtest/gtest.h>

#include "read_png_bgr.h"
#include "reports/csv.h"
#include "reports/error_map.h"
#include "reports/report.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace hdc::reports;

namespace {

constexpr const char* kChromium = "/usr/bin/chromium";

std::string chromium(const std::string& args, const fs::path& profile, std::string* out) {
  const std::string command =
      std::string("timeout 120 ") + kChromium +
      " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
      " --disable-background-networking --disable-component-update --disable-sync"
      " --user-data-dir=" +
      profile.string() + " " + args;
  const int status = hdc::test::run_command(command + " 2>/dev/null", out);
  return status == 0 ? "" : "chromium exited with " + std::to_string(status);
}

std::string unescape(std::string text) {
  static const std::vector<std::pair<std::string, std::string>> entities = {
      {"&lt;", "<"},  {"&gt;", ">"},   {"&quot;", "\""},
      {"&#39;", "'"}, {"&nbsp;", " "}, {"&amp;", "&"}};
  for (const auto& [from, to] : entities) {
    for (std::size_t at = text.find(from); at != std::string::npos;
         at = text.find(from, at + to.size()))
      text.replace(at, from.size(), to);
  }
  return text;
}

// Rows of cells (th and td, tags inside cells stripped) of the first table whose opening tag
// contains `marker`.
std::vector<std::vector<std::string>> dom_table(const std::string& dom, const std::string& marker) {
  const std::size_t start = dom.find(marker);
  if (start == std::string::npos) return {};
  const std::size_t end = dom.find("</table>", start);
  const std::string table = dom.substr(start, end - start);
  std::vector<std::vector<std::string>> rows;
  // Chromium serialises the DOM with lower-case tags and no stray '<' in text, so a plain scan
  // over <tr>, <th>/<td> suffices.
  auto strip_tags = [](const std::string& html) {
    std::string text;
    bool in_tag = false;
    for (char c : html) {
      if (c == '<')
        in_tag = true;
      else if (c == '>')
        in_tag = false;
      else if (!in_tag)
        text += c;
    }
    return text;
  };
  for (std::size_t tr = table.find("<tr"); tr != std::string::npos;
       tr = table.find("<tr", tr + 3)) {
    const std::size_t tr_end = table.find("</tr>", tr);
    const std::string row_html = table.substr(tr, tr_end - tr);
    std::vector<std::string> cells;
    for (std::size_t c = 0; c < row_html.size();) {
      const std::size_t th = row_html.find("<th", c), td = row_html.find("<td", c);
      const std::size_t open = std::min(th, td);
      if (open == std::string::npos) break;
      const std::size_t content = row_html.find('>', open) + 1;
      const std::size_t close = row_html.find(open == th ? "</th>" : "</td>", content);
      cells.push_back(unescape(strip_tags(row_html.substr(content, close - content))));
      c = close + 5;
    }
    rows.push_back(cells);
  }
  return rows;
}

class ReportsHtml : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kChromium))
      GTEST_SKIP() << kChromium << " is absent; install chromium to run this test";
    // A copy of the fixed eval folder with one rendered error map in it.
    eval_ = temp_ / "eval_a";
    fs::copy(hdc::test::source_dir() / "tests/reports/data/eval_a", eval_);
    hdc::io::Frame frame;
    frame.id = "scene1/0/d435";
    frame.rgb = cv::Mat(24, 32, CV_8UC3, cv::Scalar(10, 200, 30));
    frame.gt_depth = cv::Mat(24, 32, CV_32FC1, 0.7f);
    frame.raw_depth = cv::Mat(24, 32, CV_32FC1, 0.0f);
    frame.mask = cv::Mat::zeros(24, 32, CV_8UC1);
    frame.mask(cv::Rect(8, 6, 10, 10)).setTo(255);
    cv::Mat pred(24, 32, CV_32FC1, 0.75f);
    write_png(eval_ / "error_maps" / error_map_file_name("HDCNet", frame.id),
              render_error_panel(frame, pred, {}));
    ReportOptions options;
    options.reported = "transcg";
    options.ablation = true;
    options.bootstrap.resamples = 200;
    write_report({eval_}, options, temp_ / "report");
    html_ = temp_ / "report/report.html";
  }

  hdc::test::TempDir temp_;
  fs::path eval_;
  fs::path html_;
};

TEST_F(ReportsHtml, ScreenshotIsNotBlank) {
  std::string out;
  const fs::path shot = temp_ / "shot.png";
  ASSERT_EQ(chromium("--screenshot=" + shot.string() + " --window-size=1280,2000 file://" +
                         html_.string(),
                     temp_ / "profile-shot", &out),
            "")
      << out;
  const cv::Mat image = hdc::test::read_png_bgr(shot);
  ASSERT_FALSE(image.empty()) << "no screenshot decoded from " << shot;
  EXPECT_EQ(image.cols, 1280);
  cv::Scalar mean, stddev;
  cv::meanStdDev(image, mean, stddev);
  EXPECT_GT(stddev[0] + stddev[1] + stddev[2], 1.0) << "screenshot has no variance";
  cv::Mat not_white;
  cv::inRange(image, cv::Scalar(0, 0, 0), cv::Scalar(250, 250, 250), not_white);
  EXPECT_GT(cv::countNonZero(not_white), 1000) << "screenshot is (almost) all white";
}

TEST_F(ReportsHtml, DomTablesEqualSummaryCsv) {
  std::string dom;
  ASSERT_EQ(chromium("--dump-dom file://" + html_.string(), temp_ / "profile-dom", &dom), "")
      << dom;
  const CsvTable csv = read_csv(eval_ / "summary.csv");
  const auto rows = dom_table(dom, "class=\"summary-csv\"");
  ASSERT_EQ(rows.size(), csv.rows.size() + 1) << dom.substr(0, 2000);
  EXPECT_EQ(rows[0], csv.header);
  for (std::size_t r = 0; r < csv.rows.size(); ++r) EXPECT_EQ(rows[r + 1], csv.rows[r]);

  // The comparison table shows the same numbers at paper precision, bold where best.
  const auto results = dom_table(dom, "class=\"results\"");
  ASSERT_GT(results.size(), 5u);
  bool found = false;
  for (const auto& row : results)
    if (!row.empty() && row[0] == "HDCNet" && row.size() > 7 &&
        row[7].find("measured") != std::string::npos) {
      found = true;
      EXPECT_EQ(row[1], "0.012");
      EXPECT_EQ(row[4], "92.70");
    }
  EXPECT_TRUE(found);
  EXPECT_NE(dom.find("<strong>0.012</strong>"), std::string::npos);

  // Provenance text escaped, and read back unchanged.
  const auto provenance = dom_table(dom, "class=\"provenance\"");
  bool root = false;
  for (const auto& row : provenance)
    if (row.size() == 2 && row[0] == "dataset root") {
      root = true;
      EXPECT_EQ(row[1], "/data/TransCG <test> & \"co\"");
    }
  EXPECT_TRUE(root);
  EXPECT_EQ(dom.find("<test>"), std::string::npos) << "unescaped text in the page";
  EXPECT_NE(dom.find("data:image/png;base64,iVBORw0KGgo"), std::string::npos)
      << "gallery image missing";
  EXPECT_NE(dom.find("0123456789ab"), std::string::npos);  // git commit
  EXPECT_NE(dom.find("hdcnet_full.h5"), std::string::npos);
  std::string sha;
  for (int i = 0; i < 32; ++i) sha += "ab";
  EXPECT_NE(dom.find(sha), std::string::npos) << "weights sha256 missing";
}

TEST_F(ReportsHtml, PerFrameTableSortsByAColumn) {
  std::string dom;
  // Column 5 is rmse; "-desc": largest first, empty cells (empty-mask frames) last.
  ASSERT_EQ(chromium("--dump-dom 'file://" + html_.string() + "#sort=5-desc'",
                     temp_ / "profile-sort", &dom),
            "")
      << dom;
  const auto rows = dom_table(dom, "per-frame sortable");
  ASSERT_EQ(rows.size(), 1 + 24u);
  EXPECT_EQ(rows[0][5], "rmse");
  double previous = 1e9;
  bool empty_seen = false;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    if (rows[r][5].empty()) {
      empty_seen = true;
      continue;
    }
    EXPECT_FALSE(empty_seen) << "a number after an empty cell at row " << r;
    const double v = std::stod(rows[r][5]);
    EXPECT_LE(v, previous) << "row " << r;
    previous = v;
  }
  EXPECT_TRUE(empty_seen);
  EXPECT_EQ(rows[1][0], "DFNet");  // DFNet's 1.2x frame has the largest RMSE
}

// The plots are inline SVG in the page (and standalone files beside it), and a frame
// row with an error-map panel shows that panel when clicked (#frame=ID clicks the row on load).
TEST_F(ReportsHtml, PlotsAreInlineSvgAndStandaloneFiles) {
  std::string dom;
  ASSERT_EQ(chromium("--dump-dom file://" + html_.string(), temp_ / "profile-plots", &dom), "")
      << dom;
  std::size_t svgs = 0;
  for (std::size_t at = dom.find("<svg"); at != std::string::npos; at = dom.find("<svg", at + 1))
    ++svgs;
  // depth bins, delta curve, RMSE distribution for eval_a, and six ablation metrics.
  EXPECT_EQ(svgs, 9u);
  EXPECT_NE(dom.find("class=\"plot bar-chart\""), std::string::npos);
  EXPECT_NE(dom.find("class=\"plot line-chart\""), std::string::npos);
  EXPECT_NE(dom.find("class=\"plot distribution-chart\""), std::string::npos);
  EXPECT_NE(dom.find("RMSE [mm]"), std::string::npos);
  EXPECT_NE(dom.find("masked pixels within t [%]"), std::string::npos);
  for (const char* file :
       {"plot_depth_bins_eval_a.svg", "plot_delta_curve_eval_a.svg",
        "plot_rmse_distribution_eval_a.svg", "plot_ablation_rmse.svg", "plot_ablation_d125.svg"})
    EXPECT_TRUE(fs::is_regular_file(temp_ / "report" / file)) << file;
  // The standalone files are well-formed XML (python's parser, where python3 exists).
  std::string log;
  const int rc = hdc::test::run_command(
      "command -v python3 >/dev/null || exit 0; python3 -c \"import sys, glob, "
      "xml.etree.ElementTree as E; [E.parse(f) for f in glob.glob(sys.argv[1] + "
      "'/plot_*.svg')]\" " +
          (temp_ / "report").string(),
      &log);
  EXPECT_EQ(rc, 0) << log;
}

TEST_F(ReportsHtml, ClickOnAFrameRowShowsItsPanel) {
  const std::string id = "panel-eval_a-" + [] {
    std::string f = error_map_file_name("HDCNet", "scene1/0/d435");
    return f.substr(0, f.size() - 4);
  }();
  std::string dom;
  ASSERT_EQ(chromium("--dump-dom 'file://" + html_.string() + "#frame=" + id + "'",
                     temp_ / "profile-click", &dom),
            "")
      << dom;
  // The row links to the gallery figure, and the click filled the viewer with a copy of it.
  EXPECT_NE(dom.find("<tr data-panel=\"" + id + "\">"), std::string::npos);
  EXPECT_NE(dom.find("href=\"#" + id + "\""), std::string::npos);
  EXPECT_NE(dom.find("<figure id=\"" + id + "\">"), std::string::npos);
  const std::size_t viewer = dom.find("id=\"panel-viewer\"");
  ASSERT_NE(viewer, std::string::npos);
  const std::string tag = dom.substr(dom.rfind("<div", viewer), 200);
  EXPECT_NE(tag.find("data-shown=\"" + id + "\""), std::string::npos) << tag;
  EXPECT_EQ(tag.find("hidden"), std::string::npos) << tag;
  const std::size_t end = dom.find("</div>", viewer);
  EXPECT_NE(dom.substr(viewer, end - viewer).find("data:image/png;base64,"), std::string::npos);
}

}  // namespace
