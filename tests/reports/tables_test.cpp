// Tables in the paper's layouts: golden CSV / Markdown / LaTeX files for a small fixed input,
// the bolding rule (per block, on printed values, ties all bold), attribution of reported rows,
// the transcription of the paper's numbers, and clear errors for bad evaluation folders.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "reports/csv.h"
#include "reports/error.h"
#include "reports/eval_run.h"
#include "reports/paper_tables.h"
#include "reports/report.h"
#include "reports/table.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace hdc::reports;

namespace {

fs::path data_dir() { return hdc::test::source_dir() / "tests/reports/data"; }
fs::path golden_dir() { return hdc::test::source_dir() / "tests/reports/golden"; }

using hdc::test::read_text;

// Compares with a committed golden file; HDC_UPDATE_GOLDEN=1 rewrites it instead (then review
// the diff by hand before committing).
void expect_golden(const std::string& actual, const std::string& name) {
  const fs::path path = golden_dir() / name;
  if (std::getenv("HDC_UPDATE_GOLDEN")) {
    std::ofstream(path, std::ios::binary) << actual;
    GTEST_SKIP() << "golden file rewritten: " << path;
  }
  ASSERT_TRUE(fs::exists(path)) << "missing golden file " << path;
  EXPECT_EQ(actual, read_text(path)) << "differs from " << path;
}

std::vector<EvalRun> run_a() { return {load_eval_run(data_dir() / "eval_a")}; }

const TableSection& section(const ComparisonTable& t, RowOrigin origin) {
  for (const auto& s : t.sections)
    if (s.origin == origin) return s;
  throw std::runtime_error("no such section");
}

std::size_t row_index(const TableSection& s, const std::string& method) {
  for (std::size_t i = 0; i < s.rows.size(); ++i)
    if (s.rows[i].method == method) return i;
  throw std::runtime_error("no row " + method);
}

}  // namespace

TEST(ReportsTables, MainTableGoldenCsv) {
  expect_golden(table_to_csv(build_comparison_table(run_a(), "transcg")), "table_main.csv");
}
TEST(ReportsTables, MainTableGoldenMarkdown) {
  expect_golden(table_to_markdown(build_comparison_table(run_a(), "transcg")), "table_main.md");
}
TEST(ReportsTables, MainTableGoldenLatex) {
  expect_golden(table_to_latex(build_comparison_table(run_a(), "transcg")), "table_main.tex");
}
TEST(ReportsTables, AblationGoldenCsv) {
  expect_golden(table_to_csv(build_ablation_table(run_a(), true)), "table_ablation.csv");
}
TEST(ReportsTables, AblationGoldenMarkdown) {
  expect_golden(table_to_markdown(build_ablation_table(run_a(), true)), "table_ablation.md");
}
TEST(ReportsTables, AblationGoldenLatex) {
  expect_golden(table_to_latex(build_ablation_table(run_a(), true)), "table_ablation.tex");
}

TEST(ReportsTables, BoldIsPerBlockOnPrintedValuesWithTies) {
  const ComparisonTable t = build_comparison_table(run_a(), "transcg");
  const TableSection& measured = section(t, RowOrigin::Measured);
  const BoldCells mb = best_cells(measured);
  // RMSE: HDCNet 0.0121 and TDCNet 0.0124 both print 0.012 -> both bold, the others not.
  EXPECT_TRUE(mb[row_index(measured, "HDCNet")][0]);
  EXPECT_TRUE(mb[row_index(measured, "TDCNet")][0]);
  EXPECT_FALSE(mb[row_index(measured, "HDCNet-smfm")][0]);
  EXPECT_FALSE(mb[row_index(measured, "DFNet")][0]);
  // delta1.10 is higher-is-better: HDCNet-smfm (98.18) alone.
  EXPECT_TRUE(mb[row_index(measured, "HDCNet-smfm")][4]);
  EXPECT_FALSE(mb[row_index(measured, "HDCNet")][4]);
  // delta1.25: 99.886, 99.89, 99.891 all print 99.89 -> three bold.
  EXPECT_TRUE(mb[row_index(measured, "HDCNet")][5]);
  EXPECT_TRUE(mb[row_index(measured, "TDCNet")][5]);
  EXPECT_TRUE(mb[row_index(measured, "HDCNet-smfm")][5]);
  EXPECT_FALSE(mb[row_index(measured, "DFNet")][5]);

  // Reported block ranked on its own: RMSE 0.012 ties DualTransNet, TDCNet, HDCNet.
  const TableSection& reported = section(t, RowOrigin::Reported);
  const BoldCells rb = best_cells(reported);
  std::vector<std::string> bold_rmse;
  for (std::size_t r = 0; r < reported.rows.size(); ++r)
    if (rb[r][0]) bold_rmse.push_back(reported.rows[r].method);
  EXPECT_EQ(bold_rmse, (std::vector<std::string>{"DualTransNet", "TDCNet", "HDCNet"}));
  // MAE 0.008: TODE-Trans, DualTransNet, TDCNet, HDCNet.
  std::size_t bold_mae = 0;
  for (std::size_t r = 0; r < reported.rows.size(); ++r) bold_mae += rb[r][2];
  EXPECT_EQ(bold_mae, 4u);
  EXPECT_TRUE(rb[row_index(reported, "HDCNet")][3]);  // 92.70 best delta1.05
  EXPECT_FALSE(rb[row_index(reported, "DualTransNet")][3]);
}

TEST(ReportsTables, BoldHandlesNaNAndExactTies) {
  TableSection s;
  s.rows.push_back({"a", "", {}, {}, {0.0125, NAN, 0.01, 50.0, 60.0, 70.0}});
  s.rows.push_back({"b", "", {}, {}, {0.0125, NAN, 0.02, 50.0, 60.004, 69.996}});
  const BoldCells b = best_cells(s);
  EXPECT_TRUE(b[0][0] && b[1][0]);
  EXPECT_FALSE(b[0][1] || b[1][1]);  // no finite value: nothing bold
  EXPECT_TRUE(b[0][2] && !b[1][2]);  // lower is better
  EXPECT_TRUE(b[0][4] && b[1][4]);   // 60.00 == 60.00 printed
  EXPECT_TRUE(b[0][5] && b[1][5]);   // 70.00 == 70.00 printed
}

TEST(ReportsTables, ReportedRowsNameTheirSource) {
  const ComparisonTable t = build_comparison_table(run_a(), "transcg");
  const TableSection& reported = section(t, RowOrigin::Reported);
  ASSERT_EQ(reported.rows.size(), 10u);
  for (const auto& row : reported.rows)
    EXPECT_NE(row.source.find("HDCNet Table I"), std::string::npos) << row.method;
  EXPECT_EQ(reported.rows[row_index(reported, "DFNet")].source,
            "DFNet (Fang et al., TransCG, RA-L 2022), as reported in HDCNet Table I");
  const ComparisonTable cg = build_comparison_table(run_a(), "cleargrasp_real");
  for (const auto& row : section(cg, RowOrigin::Reported).rows)
    EXPECT_NE(row.source.find("HDCNet Table II"), std::string::npos) << row.method;
  EXPECT_THROW(build_comparison_table(run_a(), "nyu"), ReportsError);
}

TEST(ReportsTables, ReportedRowsFromAnotherProtocolAreSaidToBe) {
  auto has_note = [](const ComparisonTable& t) {
    for (const auto& n : t.notes)
      if (n.find("come from another protocol") != std::string::npos) return true;
    return false;
  };
  EXPECT_FALSE(has_note(build_comparison_table(run_a(), "transcg")));  // both transcg
  std::vector<EvalRun> runs = run_a();
  runs[0].summary.protocol["name"] = "tdcnet-code";
  const ComparisonTable t = build_comparison_table(runs, "transcg");
  ASSERT_TRUE(has_note(t));
  const std::string md = table_to_markdown(t);
  EXPECT_NE(md.find("measured under tdcnet-code, reported under the paper's transcg"),
            std::string::npos)
      << md;
  EXPECT_TRUE(has_note(build_comparison_table(run_a(), "cleargrasp_real")));
}

TEST(ReportsTables, PaperNumbersMatchTheSpec) {
  const auto spec_path = hdc::test::source_dir() / "../shared/spec/paper-tables.json";
  if (!fs::exists(spec_path)) GTEST_SKIP() << "shared spec absent: " << spec_path;
  const auto spec = nlohmann::json::parse(read_text(spec_path));
  for (const std::string key : {"transcg", "cleargrasp_real"}) {
    const ReportedTable t = reported_table(key);
    ASSERT_EQ(t.rows.size(), spec[key].size()) << key;
    for (const auto& row : t.rows)
      for (std::size_t m = 0; m < kMetricCount; ++m)
        EXPECT_DOUBLE_EQ(row.values[m], spec[key][row.method][m].get<double>())
            << key << " " << row.method;
  }
  const ReportedTable ablation = reported_ablation();
  ASSERT_EQ(ablation.rows.size(), spec["ablation_transcg"].size());
  for (std::size_t r = 0; r < ablation.rows.size(); ++r) {
    EXPECT_EQ(*ablation.rows[r].smfm, spec["ablation_transcg"][r]["smfm"].get<bool>());
    EXPECT_EQ(*ablation.rows[r].btmfm, spec["ablation_transcg"][r]["btmfm"].get<bool>());
    for (std::size_t m = 0; m < kMetricCount; ++m)
      EXPECT_DOUBLE_EQ(ablation.rows[r].values[m],
                       spec["ablation_transcg"][r]["values"][m].get<double>());
  }
}

TEST(ReportsTables, AblationTakesOnlyFusionVariantsWithFlags) {
  const ComparisonTable t = build_ablation_table(run_a(), false);
  ASSERT_EQ(t.sections.size(), 1u);
  std::vector<std::string> methods;
  for (const auto& r : t.sections[0].rows) methods.push_back(r.method);
  // DFNet records flags too, but is not an HDCNet-family architecture.
  EXPECT_EQ(methods, (std::vector<std::string>{"HDCNet", "HDCNet-smfm", "TDCNet"}));
  EXPECT_TRUE(*t.sections[0].rows[1].smfm);
  EXPECT_FALSE(*t.sections[0].rows[1].btmfm);
}

// Rows over different frames are not ranked against each other: one block per frame count.
TEST(ReportsTables, RunsOverDifferentFramesFormSeparateBlocks) {
  EvalRun all = load_eval_run(data_dir() / "eval_a");
  EvalRun fewer = all;
  fewer.summary.frames_total = all.summary.frames_total - 1;
  fewer.summary.frames_selected = all.summary.frames_selected - 1;
  const ComparisonTable t = build_comparison_table({all, fewer}, "");
  ASSERT_EQ(t.sections.size(), 2u);
  EXPECT_NE(t.sections[0].title.find(std::to_string(all.summary.frames_total) + " frames"),
            std::string::npos)
      << t.sections[0].title;
  EXPECT_NE(t.sections[1].title.find(std::to_string(fewer.summary.frames_total) + " frames"),
            std::string::npos)
      << t.sections[1].title;
}

TEST(ReportsTables, RunsWithDifferentProtocolsFormSeparateBlocks) {
  const std::vector<EvalRun> runs = {load_eval_run(data_dir() / "eval_a"),
                                     load_eval_run(data_dir() / "eval_b")};
  const ComparisonTable t = build_comparison_table(runs, "");
  ASSERT_EQ(t.sections.size(), 2u);
  EXPECT_NE(t.sections[0].title.find("transcg"), std::string::npos);
  EXPECT_NE(t.sections[1].title.find("cleargrasp"), std::string::npos);
  const std::string md = table_to_markdown(t);
  EXPECT_NE(md.find("protocol cleargrasp (frame_set=real-val/d435, height=144"), std::string::npos)
      << md;
  // The same eval folder twice: names repeat inside one block and get the folder appended.
  const std::vector<EvalRun> twice = {runs[0], runs[0]};
  const ComparisonTable d = build_comparison_table(twice, "");
  ASSERT_EQ(d.sections.size(), 1u);
  EXPECT_EQ(d.sections[0].rows[0].method, "DFNet [eval_a]");
}

TEST(ReportsTables, BadEvalFoldersGiveOneLineErrorsNamingTheFile) {
  hdc::test::TempDir temp;
  auto expect_error = [](const fs::path& dir, const std::string& needle) {
    try {
      load_eval_run(dir);
      ADD_FAILURE() << "no error for " << dir;
    } catch (const ReportsError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error(temp / "missing", "missing");
  const fs::path dir = temp / "run";
  fs::create_directories(dir);
  expect_error(dir, "summary.json");
  for (const char* f : {"summary.json", "per_frame.csv", "summary.csv", "frames.csv"})
    fs::copy_file(data_dir() / "eval_a" / f, dir / f);
  EXPECT_NO_THROW(load_eval_run(dir));

  std::ofstream(dir / "per_frame.csv") << "method,frame,pixels\nHDCNet,a,1\n";
  expect_error(dir, "per_frame.csv: unexpected header");
  std::ofstream(dir / "per_frame.csv")
      << "method,frame_id,pixels,rmse,rel,mae,d105,d110,d125\nHDCNet,a,10,0.1,x,0.1,1,2,3\n";
  expect_error(dir, "per_frame.csv: line 2: column rel is not a number");
  std::ofstream(dir / "per_frame.csv")
      << "method,frame_id,pixels,rmse,rel,mae,d105,d110,d125\nNope,a,10,0.1,0.1,0.1,1,2,3\n";
  expect_error(dir, "method 'Nope' is not in summary.json");
  std::ofstream(dir / "per_frame.csv")
      << "method,frame_id,pixels,rmse,rel,mae,d105,d110,d125\nHDCNet,a\n";
  expect_error(dir, "line 2 has 2 cells");
  std::ofstream(dir / "summary.json") << "{\"dataset\": \"transcg\", ";
  expect_error(dir, "summary.json: invalid JSON");
  std::ofstream(dir / "summary.json") << R"({"dataset": "transcg", "protocol": {"name": "transcg"},
      "methods": {"A": {"frames": 1, "metrics": {"rmse": "high"}}}})";
  expect_error(dir, "methods.A.metrics.rmse is not a number");
}

TEST(ReportsTables, CsvRoundTripsQuotedFields) {
  hdc::test::TempDir temp;
  const std::string text = csv_row({"a", "b,c", "say \"hi\""}) + csv_row({"1", "", "line\nbreak"});
  std::ofstream(temp / "t.csv", std::ios::binary) << text;
  const CsvTable t = read_csv(temp / "t.csv");
  EXPECT_EQ(t.header, (std::vector<std::string>{"a", "b,c", "say \"hi\""}));
  ASSERT_EQ(t.rows.size(), 1u);
  EXPECT_EQ(t.rows[0], (std::vector<std::string>{"1", "", "line\nbreak"}));
}

TEST(ReportsTables, WriteReportWritesEveryFormat) {
  hdc::test::TempDir temp;
  ReportOptions options;
  options.reported = "transcg";
  options.ablation = true;
  options.bootstrap.resamples = 200;
  write_report({data_dir() / "eval_a"}, options, temp.path());
  for (const char* f :
       {"table_main.csv", "table_main.md", "table_main.tex", "table_main.html",
        "table_ablation.csv", "table_ablation.md", "table_ablation.tex", "table_ablation.html",
        "intervals.csv", "paired_differences.csv", "breakdown_camera.csv",
        "breakdown_scene_type.csv", "depth_bins.csv", "report.html"})
    EXPECT_TRUE(fs::exists(temp / f)) << f;
  EXPECT_EQ(read_text(temp / "table_main.csv"), read_text(golden_dir() / "table_main.csv"));
  for (const auto& entry : fs::directory_iterator(temp.path()))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos)
        << "temporary file left behind: " << entry.path();
}

TEST(ReportsTables, ReportCommandLine) {
  hdc::test::TempDir temp;
  std::string output;
  const std::string base = hdc::test::hdc_eval_exe() + " report --from " +
                           (data_dir() / "eval_a").string() + " --from " +
                           (data_dir() / "eval_b").string();
  ASSERT_EQ(
      hdc::test::run_command(
          base + " --reported transcg --ablation --bootstrap 100 --pair HDCNet,TDCNet --out " +
              (temp / "r").string(),
          &output),
      0)
      << output;
  EXPECT_TRUE(fs::exists(temp / "r/report.html"));
  const CsvTable paired = read_csv(temp / "r/paired_differences.csv");
  ASSERT_EQ(paired.rows.size(), 12u);  // both runs hold HDCNet and TDCNet: 2 runs x 6 metrics
  EXPECT_NE(
      hdc::test::run_command(base + " --reported nyu --out " + (temp / "x").string(), &output), 0);
  EXPECT_NE(output.find("nyu"), std::string::npos) << output;
  EXPECT_EQ(
      hdc::test::run_command(base + " --pair HDCNet,Nope --out " + (temp / "y").string(), &output),
      1);
  EXPECT_NE(output.find("hdc-eval: error: report: no evaluation folder holds both methods of the "
                        "pair HDCNet,Nope"),
            std::string::npos)
      << output;
  EXPECT_FALSE(fs::exists(temp / "y/report.html"));
}
