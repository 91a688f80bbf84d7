// The main job writes its own report (tables, error maps, report.html) into OUTDIR, built from
// the metrics files it has just written.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;
using hdc::test::hdc_eval_exe;
using hdc::test::run_command;
using hdc::test::TempDir;

using hdc::test::read_text;

class EvaluationReport : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string output;
    ASSERT_EQ(run_command(hdc_eval_exe() +
                              " synth --layout transcg --scenes 2 --perspectives 2 "
                              "--width 320 --height 240 --seed 3 --out " +
                              (dir_ / "data").string(),
                          &output),
              0)
        << output;
  }
  int evaluate(const fs::path& out, const std::string& extra, std::string* output) {
    return run_command(hdc_eval_exe() + " --dataset transcg --root " + (dir_ / "data").string() +
                           " --split all --method raw --method inpaint --out " + out.string() +
                           " " + extra,
                       output);
  }
  TempDir dir_;
};

TEST_F(EvaluationReport, MainJobWritesTablesErrorMapsAndHtml) {
  std::string output;
  const fs::path out = dir_ / "eval";
  ASSERT_EQ(evaluate(out, "", &output), 0) << output;
  for (const char* name : {"summary.json", "per_frame.csv", "summary.csv", "frames.csv",
                           "table_main.csv", "table_main.md", "table_main.tex", "report.html"}) {
    EXPECT_TRUE(fs::exists(out / name)) << name;
  }
  // Each method has its worst frames and the shared fixed frames rendered.
  int raw_maps = 0, inpaint_maps = 0;
  for (const auto& entry : fs::directory_iterator(out / "error_maps")) {
    const std::string name = entry.path().filename().string();
    EXPECT_EQ(entry.path().extension(), ".png") << name;
    if (name.rfind("raw__", 0) == 0) ++raw_maps;
    if (name.rfind("inpaint__", 0) == 0) ++inpaint_maps;
  }
  EXPECT_GT(raw_maps, 0);
  EXPECT_GT(inpaint_maps, 0);
  // The measured table has one row per method, and the page embeds the gallery.
  const std::string table = read_text(out / "table_main.csv");
  EXPECT_NE(table.find("raw"), std::string::npos);
  EXPECT_NE(table.find("inpaint"), std::string::npos);
  const std::string html = read_text(out / "report.html");
  EXPECT_NE(html.find("data:image/png;base64,"), std::string::npos);
  EXPECT_NE(html.find("transcg"), std::string::npos);
}

TEST_F(EvaluationReport, NoReportLeavesOnlyTheMetricsContract) {
  std::string output;
  const fs::path out = dir_ / "eval";
  ASSERT_EQ(evaluate(out, "--no-report", &output), 0) << output;
  EXPECT_TRUE(fs::exists(out / "summary.json"));
  EXPECT_FALSE(fs::exists(out / "report.html"));
  EXPECT_FALSE(fs::exists(out / "error_maps"));
}

}  // namespace
