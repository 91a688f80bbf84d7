// `hdc-eval align` end to end on a dataset written by `hdc-eval synth` (TransCG layout), with a
// unit error injected into one frame's raw depth file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "calib/alignment_report.h"
#include "io/image.h"
#include "support/test_support.h"

namespace hdc::calib {
namespace {

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  for (std::string line; std::getline(s, line);) out.push_back(line);
  return out;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  for (std::string cell; std::getline(s, cell, ',');) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

TEST(CalibAlignCommand, ReportsEveryFrameAndFlagsAUnitError) {
  hdc::test::TempDir tmp;
  const auto data = tmp / "transcg";
  std::string log;
  ASSERT_EQ(hdc::test::run_command(hdc::test::hdc_eval_exe() + " synth --layout transcg --out " +
                                       data.string() +
                                       " --scenes 2 --perspectives 2 --width 320 --height 180",
                                   &log),
            0)
      << log;
  // D435 raw depth is stored in millimetres; write quarter millimetres instead (the L515 unit):
  // read back as mm it is 4x too far, i.e. the GT/raw scale is 0.25.
  const auto depth = data / "scene1" / "0" / "depth1.png";
  ASSERT_TRUE(std::filesystem::exists(depth)) << depth;
  io::write_depth_png16(depth, io::read_depth(depth, io::kMillimetres), 4000.0);

  const auto out = tmp / "align";
  ASSERT_EQ(hdc::test::run_command(hdc::test::hdc_eval_exe() + " align --dataset transcg --root " +
                                       data.string() + " --split all --out " + out.string() +
                                       " --threads 2",
                                   &log),
            0)
      << log;
  std::cout << log;

  const std::vector<std::string> csv = lines(slurp(out / "alignment.csv"));
  ASSERT_FALSE(csv.empty());
  EXPECT_EQ(csv[0],
            "frame_id,valid_pixels,rot_deg,trans_mm,scale,rms_before_mm,rms_after_mm,inliers,"
            "rgb_dx_px,rgb_dy_px,mask_dx_px,mask_dy_px,status,units_factor");
  EXPECT_EQ(csv[0], kAlignmentCsvHeader);
  const std::set<std::string> statuses = {"ok", "flagged", "insufficient", "not_converged"};
  std::map<std::string, std::vector<std::string>> rows;
  for (std::size_t i = 1; i < csv.size(); ++i) {
    std::cout << csv[i] << "\n";
    const auto cells = split(csv[i]);
    ASSERT_EQ(cells.size(), 14u) << csv[i];
    EXPECT_TRUE(statuses.count(cells[12])) << csv[i];
    rows[cells[0]] = cells;
  }
  // 2 scenes x 2 perspectives x 2 cameras, less the L515 view scene 2 lacks.
  EXPECT_GE(rows.size(), 7u);
  ASSERT_TRUE(rows.count("scene1/0/d435"));
  const auto& bad = rows["scene1/0/d435"];
  EXPECT_EQ(bad[12], "flagged");
  EXPECT_NEAR(std::stod(bad[4]), 0.25, 0.005);
  EXPECT_EQ(bad[13], "0.25");  // the units check names the L515-vs-D435 scale
  int ok = 0;
  for (const auto& [id, cells] : rows) {
    if (id == "scene1/0/d435") continue;
    if (!cells[13].empty()) {
      EXPECT_EQ(cells[13], "1") << id;
    }
    if ((cells[12] == "ok" || cells[12] == "flagged") && !cells[5].empty() && !cells[6].empty()) {
      EXPECT_LE(std::stod(cells[6]), std::stod(cells[5])) << id << ": rms_after > rms_before";
    }
  }
  for (const auto& [id, cells] : rows) ok += cells[12] == "ok";
  EXPECT_GE(ok, 1) << "synthetic, correctly stored frames should pass";

  const std::vector<std::string> flagged = lines(slurp(out / "flagged.txt"));
  std::set<std::string> flagged_ids;
  for (const auto& l : flagged) {
    if (!l.empty() && l[0] != '#') flagged_ids.insert(l);
  }
  EXPECT_TRUE(flagged_ids.count("scene1/0/d435"));
  for (const auto& [id, cells] : rows)
    EXPECT_EQ(flagged_ids.count(id) == 1, cells[12] == "flagged") << id;

  const auto json = nlohmann::json::parse(slurp(out / "alignment.json"));
  EXPECT_EQ(json["dataset"], "transcg");
  EXPECT_EQ(json["frames_total"].get<std::size_t>(), rows.size());
  EXPECT_EQ(json["thresholds"]["scale"].get<double>(), 0.01);
  EXPECT_TRUE(json["intrinsics"].contains("consistency_findings"));
  // The options that decide verdicts are recorded with the run (reproducibility).
  const auto& options = json["options"];
  EXPECT_EQ(options["depth"]["equal_cost_relative"].get<double>(), 5e-3);
  EXPECT_EQ(options["depth"]["equal_cost_standard_errors"].get<double>(), 2.0);
  EXPECT_EQ(options["depth"]["second_fit_reach_m"].get<double>(), 0.05);
  EXPECT_EQ(options["depth"]["offset_as_scale_gain"].get<double>(), 0.02);
  EXPECT_EQ(options["depth"]["plane_radius_px"].get<int>(), 2);
  EXPECT_EQ(options["depth"]["planar_rms_m"].get<double>(), 4e-4);
  EXPECT_EQ(options["edges"]["tukey_px"].get<double>(), 3.0);
  EXPECT_EQ(options["edges"]["min_cost_ratio"].get<double>(), 1.25);
  EXPECT_EQ(options["edges"]["min_line_support"].get<double>(), 0.05);
  EXPECT_EQ(options["edges"]["max_offset_error_px"].get<double>(), 0.5);
  ASSERT_EQ(json["units_findings"].size(), 1u);
  EXPECT_EQ(json["units_findings"][0]["frame_id"], "scene1/0/d435");
  EXPECT_EQ(json["units_findings"][0]["cause"], "L515-vs-D435");
  const std::string html = slurp(out / "alignment.html");
  EXPECT_NE(html.find("scene1/0/d435"), std::string::npos);
  EXPECT_NE(html.find("quarter-millimetres"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(out / "overlays" / "scene1__0__d435.png"));
  // No temporary files left behind.
  for (const auto& entry : std::filesystem::directory_iterator(out)) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
  }
}

TEST(CalibAlignCommand, BadInputIsOneLineError) {
  hdc::test::TempDir tmp;
  std::string log;
  EXPECT_EQ(hdc::test::run_command(hdc::test::hdc_eval_exe() + " align --dataset transcg --root " +
                                       (tmp / "none").string() + " --out " + (tmp / "out").string(),
                                   &log),
            1);
  EXPECT_NE(log.find("hdc-eval: error:"), std::string::npos) << log;
}

}  // namespace
}  // namespace hdc::calib
