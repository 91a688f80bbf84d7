// hdc-eval synth / info end to end, and the dataset options every command that reads a dataset
// shares, through the built binary.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "io/npy.h"
#include "support/test_support.h"

namespace {

using hdc::test::run_command;
using hdc::test::TempDir;
using nlohmann::json;

TEST(InfoCommand, ReportsGeneratedTransCg) {
  TempDir dir;
  const std::string root = (dir / "t").string();
  std::string out;
  ASSERT_EQ(run_command(hdc::test::hdc_eval_command() + " synth --layout transcg --out '" + root +
                            "' --seed 3 --scenes 3 --perspectives 2 --width 96 --height 54",
                        &out),
            0)
      << out;
  ASSERT_EQ(run_command(hdc::test::hdc_eval_command() + " info --dataset transcg --root '" + root +
                            "' --split all --format json 2>/dev/null",
                        &out),
            0)
      << out;
  const json report = json::parse(out);
  EXPECT_EQ(report["dataset"], "transcg");
  ASSERT_EQ(report["frames"].size(), 11u);
  EXPECT_EQ(report["summary"]["frames_indexed"], 11);
  EXPECT_EQ(report["summary"]["skipped"], 0);
  EXPECT_EQ(report["summary"]["by_camera"]["d435"], 6);
  EXPECT_EQ(report["summary"]["by_camera"]["l515"], 5);
  EXPECT_EQ(report["summary"]["by_split"]["train"], 7);
  EXPECT_EQ(report["summary"]["by_split"]["test"], 4);
  const json& f = report["frames"][0];
  EXPECT_EQ(f["id"], "scene1/0/d435");
  EXPECT_EQ(f["width"], 96);
  EXPECT_EQ(f["height"], 54);
  EXPECT_DOUBLE_EQ(f["fx"].get<double>(), 927.17 * 96 / 1280);
  EXPECT_GT(f["raw_valid"].get<int>(), 0);
  EXPECT_LE(f["raw_valid"].get<int>(), 96 * 54);
  EXPECT_GT(f["mask_pixels"].get<int>(), 0);
  EXPECT_GT(f["gt_min"].get<double>(), 0.2);
  EXPECT_LT(f["gt_max"].get<double>(), 3.0);

  ASSERT_EQ(run_command(hdc::test::hdc_eval_command() + " info --dataset transcg --root '" + root +
                            "' --split test --camera l515 --format json 2>/dev/null",
                        &out),
            0);
  EXPECT_EQ(json::parse(out)["frames"].size(), 2u);
  // Text output works too.
  ASSERT_EQ(run_command(hdc::test::hdc_eval_command() + " info --dataset transcg --root '" + root +
                            "' --format text",
                        &out),
            0);
  EXPECT_NE(out.find("scene3/0/d435"), std::string::npos);
}

TEST(InfoCommand, ReportsGeneratedDredsAndStd) {
  TempDir dir;
  for (const std::string layout : {"dreds", "std"}) {
    SCOPED_TRACE(layout);
    const std::string root = (dir / layout).string();
    std::string out;
    ASSERT_EQ(run_command(hdc::test::hdc_eval_command() + " synth --layout " + layout + " --out '" +
                              root + "' --seed 2 --perspectives 2 --width 80 --height 45",
                          &out),
              0)
        << out;
    ASSERT_EQ(run_command(hdc::test::hdc_eval_command() + " info --dataset " + layout +
                              " --root '" + root + "' --split catnovel --format json 2>/dev/null",
                          &out),
              0)
        << out;
    const json report = json::parse(out);
    EXPECT_EQ(report["dataset"], layout);
    ASSERT_EQ(report["frames"].size(), 2u);  // one scene per split folder by default
    EXPECT_EQ(report["summary"]["skipped"], 0);
    EXPECT_EQ(report["summary"]["by_split"]["catnovel"], 2);
    const json& f = report["frames"][1];
    EXPECT_EQ(f["width"], 80);
    EXPECT_GT(f["mask_pixels"].get<int>(), 0);
    EXPECT_GT(f["gt_nan"].get<int>(), 0);  // odd frames store NaN where there is no GT depth
    EXPECT_DOUBLE_EQ(f["fx"].get<double>(),
                     layout == "dreds" ? 446.31 * 80 / 640 : 918.295227050781 * 80 / 1280);
  }
}

TEST(InfoCommand, ClearGraspSampleFrame80) {
  const auto sample = hdc::test::shared_fixture("cleargrasp-sample");
  if (!sample) GTEST_SKIP() << "../shared/fixtures/cleargrasp-sample is not present";
  std::string out;
  ASSERT_EQ(run_command(hdc::test::hdc_eval_command() + " info --dataset cleargrasp --root '" +
                            sample->string() + "' --subset real-val/d435 --format json 2>/dev/null",
                        &out),
            0)
      << out;
  const json report = json::parse(out);
  ASSERT_EQ(report["frames"].size(), 4u);
  const json& f = report["frames"][0];
  EXPECT_EQ(f["id"], "real-val/d435/000000080");
  EXPECT_EQ(f["gt_nan"], 81078);
  EXPECT_EQ(f["gt_valid"], 840522);
  EXPECT_EQ(f["raw_valid"], 796325);
  EXPECT_EQ(f["mask_pixels"], 123112);
  EXPECT_DOUBLE_EQ(f["fx"].get<double>(), 921);
  EXPECT_DOUBLE_EQ(f["cy"].get<double>(), 359);
}

TEST(InfoCommand, BadInputFailsWithOneLineNamingTheFile) {
  TempDir dir;
  const std::string root = (dir / "c").string();
  std::string out;
  ASSERT_EQ(run_command(hdc::test::hdc_eval_command() + " synth --layout cleargrasp --out '" +
                            root + "' --scenes 1 --perspectives 1 --width 64 --height 48",
                        &out),
            0)
      << out;
  const std::string broken = root + "/real-val/d435/000000000-opaque-depth-img.exr";
  std::ofstream(broken, std::ios::trunc) << "not an exr";
  // Only stderr is captured: ( ... 2>&1 >/dev/null ) inside run_command's own 2>&1.
  std::string command(1, '(');
  command.append(hdc::test::hdc_eval_command())
      .append(" info --dataset cleargrasp --root '")
      .append(root);
  command.append("' --format json 2>&1 >/dev/null)");
  const int rc = run_command(command, &out);
  EXPECT_NE(rc, 0);
  ASSERT_FALSE(out.empty());
  EXPECT_EQ(out.find('\n'), out.size() - 1) << "exactly one line: " << out;
  EXPECT_EQ(out.rfind("hdc-eval: error: ", 0), 0u) << out;
  EXPECT_NE(out.find(broken), std::string::npos) << out;

  // --on-error skip: the frame is counted and reported, the others are read.
  ASSERT_EQ(run_command(hdc::test::hdc_eval_command() + " info --dataset cleargrasp --root '" +
                            root + "' --on-error skip --format json 2>/dev/null",
                        &out),
            0)
      << out;
  const json report = json::parse(out);
  EXPECT_EQ(report["summary"]["skipped"], 1);
  EXPECT_EQ(report["frames"].size(), 5u);
  ASSERT_EQ(report["skipped"].size(), 1u);
  EXPECT_EQ(report["skipped"][0]["id"], "real-val/d435/000000000");
  EXPECT_NE(report["skipped"][0]["error"].get<std::string>().find(broken), std::string::npos);

  // A missing root is one named line too.
  EXPECT_NE(run_command(hdc::test::hdc_eval_command() + " info --dataset transcg --root '" + root +
                            "/nowhere' 2>&1",
                        &out),
            0);
  EXPECT_NE(out.find(root + "/nowhere/metadata.json"), std::string::npos) << out;
}

// Huge values (a focal length of 1e15 px) widen their column instead of
// running into the next one; every line of the text table splits into the header's fields.
TEST(InfoCommand, TextColumnsStaySeparatedForHugeValues) {
  TempDir dir;
  const std::string root = (dir / "t").string();
  std::string out;
  ASSERT_EQ(run_command(hdc::test::hdc_eval_command() + " synth --layout transcg --out '" + root +
                            "' --seed 3 --scenes 1 --perspectives 1 --width 96 --height 54",
                        &out),
            0)
      << out;
  const double k[9] = {1e15, 0, 2e14, 0, 3e15, 4e14, 0, 0, 1};
  for (const char* file : {"1-camIntrinsics-D435.npy", "2-camIntrinsics-L515.npy"})
    hdc::io::write_npy_f64(dir / "t" / "camera_intrinsics" / file, {3, 3}, k);
  ASSERT_EQ(run_command(hdc::test::hdc_eval_command() + " info --dataset transcg --root '" + root +
                            "' --split all --format text 2>/dev/null",
                        &out),
            0)
      << out;
  std::istringstream lines(out);
  std::string line;
  std::getline(lines, line);  // "dataset transcg at ..."
  const auto fields = [](const std::string& text) {
    std::istringstream in(text);
    std::vector<std::string> words;
    for (std::string w; in >> w;) words.push_back(w);
    return words;
  };
  ASSERT_TRUE(std::getline(lines, line));
  const std::vector<std::string> header = fields(line);
  ASSERT_EQ(header.size(), 15u) << line;
  std::size_t rows = 0;
  while (std::getline(lines, line) && line.rfind("frames:", 0) != 0) {
    const std::vector<std::string> cells = fields(line);
    ASSERT_EQ(cells.size(), header.size()) << "columns run together: " << line;
    EXPECT_NEAR(std::stod(cells[3]), 1e15 * 96 / 1280, 1.0) << line;  // fx at the 96 px frame
    ++rows;
  }
  EXPECT_GT(rows, 0u) << out;
}

// Only stderr of `args` run through hdc-eval (run_command captures both; stdout is dropped).
int run_stderr(const std::string& args, std::string* err) {
  std::string command(1, '(');
  command.append(hdc::test::hdc_eval_command())
      .append(" ")
      .append(args)
      .append(" 2>&1 >/dev/null)");
  return run_command(command, err);
}

// An option of another reader is an error naming it in every command that reads a dataset,
// before anything is read or written.
TEST(DatasetOptions, AnotherReadersOptionIsRefusedByEveryCommand) {
  TempDir dir;
  const std::string t = "'" + (dir / "t").string() + "'", c = "'" + (dir / "c").string() + "'";
  std::string out;
  ASSERT_EQ(run_command(hdc::test::hdc_eval_command() + " synth --layout transcg --out " + t +
                            " --scenes 1 --perspectives 1 --width 64 --height 36",
                        &out),
            0)
      << out;
  ASSERT_EQ(run_command(hdc::test::hdc_eval_command() + " synth --layout cleargrasp --out " + c +
                            " --scenes 1 --perspectives 1 --width 64 --height 48",
                        &out),
            0)
      << out;
  const std::string out_dir = "'" + (dir / "out").string() + "'";
  const std::string camera =
      "--camera l515: the cleargrasp reader takes no --camera option (its options: --subset)";
  const std::string subset =
      "--subset real-val: the transcg reader takes no --subset option (its options: --split and "
      "--camera)";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"info --dataset cleargrasp --root " + c + " --camera l515", camera},
      {"--dataset cleargrasp --root " + c + " --camera l515 --method raw --out " + out_dir, camera},
      {"align --dataset cleargrasp --root " + c + " --camera l515 --out " + out_dir, camera},
      {"protocols --diff cleargrasp cleargrasp-code --dataset cleargrasp --root " + c +
           " --camera l515 --method raw",
       camera},
      {"info --dataset transcg --root " + t + " --subset real-val", subset},
      {"--dataset transcg --root " + t + " --split all --subset real-val --method raw --out " +
           out_dir,
       subset},
      {"align --dataset transcg --root " + t + " --subset real-val --out " + out_dir, subset},
      {"protocols --camera l515", "--camera selects frames of a dataset: give --dataset too"},
  };
  for (const auto& [args, expected] : cases) {
    EXPECT_NE(run_stderr(args, &out), 0) << args;
    EXPECT_EQ(out.rfind("hdc-eval: error: ", 0), 0u) << args << ": " << out;
    EXPECT_EQ(out.find('\n'), out.size() - 1) << "exactly one line: " << out;
    EXPECT_NE(out.find(expected), std::string::npos) << args << ": " << out;
    EXPECT_FALSE(std::filesystem::exists(dir / "out")) << args;
  }
  // Each reader's own options still work.
  EXPECT_EQ(run_command(hdc::test::hdc_eval_command() + " info --dataset cleargrasp --root " + c +
                        " --subset real-val --format json >/dev/null 2>&1"),
            0);
  EXPECT_EQ(run_command(hdc::test::hdc_eval_command() + " info --dataset transcg --root " + t +
                        " --split all --camera l515 --format json >/dev/null 2>&1"),
            0);
}

TEST(InfoCommand, WithoutADatasetListsTheReaders) {
  std::string out;
  ASSERT_EQ(run_command(hdc::test::hdc_eval_command() + " info --format json 2>/dev/null", &out), 0)
      << out;
  const json readers = json::parse(out);
  ASSERT_GE(readers.size(), 2u);  // transcg and cleargrasp first
  EXPECT_EQ(readers[0]["name"], "transcg");
  EXPECT_EQ(readers[0]["default_protocol"], "transcg");
  ASSERT_EQ(readers[0]["options"].size(), 2u);
  EXPECT_EQ(readers[0]["options"][0]["flag"], "--split");
  EXPECT_EQ(readers[0]["options"][0]["default"], "test");
  EXPECT_EQ(readers[0]["options"][1]["values"], json({"d435", "l515", "both"}));
  EXPECT_EQ(readers[1]["name"], "cleargrasp");
  ASSERT_EQ(readers[1]["options"].size(), 1u);
  EXPECT_EQ(readers[1]["options"][0]["flag"], "--subset");
  EXPECT_TRUE(readers[1]["frames"]["gt_normals"].get<bool>());
  ASSERT_EQ(run_command(hdc::test::hdc_eval_command() + " info", &out), 0) << out;
  for (const char* part : {"transcg: ", "cleargrasp: ", "--split", "--camera", "--subset",
                           "default protocol: cleargrasp", "frames carry: "})
    EXPECT_NE(out.find(part), std::string::npos) << part << " in " << out;
}

TEST(SynthCommand, RefusesANonEmptyFolder) {
  TempDir dir;
  std::ofstream(dir / "keep.txt") << "x";
  std::string out;
  EXPECT_NE(run_command(hdc::test::hdc_eval_command() + " synth --layout transcg --out '" +
                            dir.path().string() + "'",
                        &out),
            0);
  EXPECT_NE(out.find("not empty"), std::string::npos) << out;
}

}  // namespace
