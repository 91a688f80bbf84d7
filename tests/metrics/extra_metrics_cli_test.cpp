// The extra metrics through the main job: `--extra-metrics --aligned` adds summary.json
// `extra` and CSV columns after the existing ones while every existing key and column stays
// byte for byte; absent metrics carry their reason; the report shows accounting, the aligned
// variant labelled as such, and known vs novel objects for ClearGrasp.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli_fixture.h"

namespace hdc::test {
namespace {

nlohmann::json read_json(const std::filesystem::path& p) {
  return nlohmann::json::parse(read_text(p));
}

// summary.json without what differs between two runs of the same data anyway (command, date)
// and without the new key.
nlohmann::json comparable(nlohmann::json j) {
  for (auto& [name, m] : j["methods"].items()) m.erase("extra");
  j.erase("provenance");
  return j;
}

using ExtraMetricsCli = SynthTransCG;

TEST_F(ExtraMetricsCli, AddsKeysAndColumnsAfterTheExistingOnesWhichStayTheSame) {
  const auto plain = scratch("extra-plain"), extra = scratch("extra-on");
  std::string log;
  ASSERT_EQ(evaluate("--method raw --method inpaint --no-report", plain, &log), 0) << log;
  ASSERT_EQ(evaluate("--method raw --method inpaint --extra-metrics --aligned", extra, &log), 0)
      << log;
  const auto a = read_json(plain / "summary.json"), b = read_json(extra / "summary.json");
  EXPECT_EQ(comparable(a).dump(), comparable(b).dump());
  EXPECT_FALSE(a["methods"]["raw"].contains("extra"));

  const auto& x = b["methods"]["inpaint"]["extra"];
  // TransCG synth folders carry -gt-sn.png: every scored frame has its normal errors.
  EXPECT_EQ(x["normals"]["frames"], b["methods"]["inpaint"]["frames"]) << x["normals"].dump();
  EXPECT_TRUE(x["normals"]["absent"].empty());
  EXPECT_TRUE(x["normals"]["mean_deg"].is_number());
  EXPECT_TRUE(x["geometry"]["bias_mm"].is_number());
  EXPECT_GT(x["geometry"]["chamfer_mm"].get<double>(), 0.0);
  EXPECT_TRUE(x["boundary"]["f1"].is_number());
  // The fine curve passes through the tabled deltas.
  const auto& curve = x["delta_curve"];
  ASSERT_EQ(curve["thresholds"].size(), 26u);
  EXPECT_DOUBLE_EQ(curve["thresholds"][5].get<double>(), 1.05);
  const auto& metrics = b["methods"]["inpaint"]["metrics"];
  EXPECT_NEAR(curve["percent"][5].get<double>(), metrics["d105"].get<double>(), 1e-9);
  EXPECT_NEAR(curve["percent"][10].get<double>(), metrics["d110"].get<double>(), 1e-9);
  EXPECT_NEAR(curve["percent"][25].get<double>(), metrics["d125"].get<double>(), 1e-9);
  // Aligned: never worse in RMSE than the absolute (least squares on a superset of the pixels
  // is not guaranteed to lower the object RMSE, but on these frames it does by construction of
  // inpaint's smooth offset); present and labelled.
  EXPECT_TRUE(x["aligned"]["rmse"].is_number());
  EXPECT_NE(x["aligned"]["note"].get<std::string>().find("least squares"), std::string::npos);

  // CSVs: the old columns first, unchanged.
  const std::string old_rows = read_text(plain / "per_frame.csv");
  const std::string new_rows = read_text(extra / "per_frame.csv");
  std::istringstream o(old_rows), n(new_rows);
  for (std::string lo, ln; std::getline(o, lo);) {
    ASSERT_TRUE(std::getline(n, ln));
    EXPECT_EQ(ln.substr(0, lo.size()), lo);
    EXPECT_EQ(ln[lo.size()], ',');
  }
  EXPECT_NE(read_text(extra / "summary.csv").find(",bias_mm,chamfer_mm,"), std::string::npos);
  EXPECT_NE(read_text(extra / "summary.csv").find(",aligned_rmse,"), std::string::npos);

  // The report reads the wider CSVs and shows the new tables.
  const std::string html = read_text(extra / "report.html");
  EXPECT_NE(html.find("class=\"accounting\""), std::string::npos);
  EXPECT_NE(html.find("class=\"extra-metrics\""), std::string::npos);
  EXPECT_NE(html.find("scale/shift-aligned"), std::string::npos);
  EXPECT_NE(read_text(extra / "table_extra.csv").find("scale/shift-aligned"), std::string::npos);
  EXPECT_NE(html.find("plot_delta_curve_"), std::string::npos);
  // The delta plot uses the fine curve, not the straight lines between the tabled thresholds.
  EXPECT_NE(html.find("Mean over frames of the per-frame percentage"), std::string::npos);
  EXPECT_EQ(html.find("no delta_curve in summary.json"), std::string::npos);
}

TEST_F(ExtraMetricsCli, WithoutGtNormalsFilesTheNormalMetricsAreAbsentWithTheReason) {
  const auto copy = scratch("transcg-no-sn");
  std::filesystem::copy(root(), copy, std::filesystem::copy_options::recursive);
  for (const auto& e : std::filesystem::recursive_directory_iterator(copy))
    if (e.path().filename().string().ends_with("-gt-sn.png")) std::filesystem::remove(e.path());
  const auto out = scratch("extra-no-sn");
  std::string log;
  ASSERT_EQ(run_command(hdc_eval_exe() + " --dataset transcg --root " + quote(copy) +
                            " --split all --method inpaint --extra-metrics --out " + quote(out),
                        &log),
            0)
      << log;
  const auto j = read_json(out / "summary.json");
  const auto& n = j["methods"]["inpaint"]["extra"]["normals"];
  EXPECT_TRUE(n["mean_deg"].is_null()) << n.dump();
  EXPECT_EQ(n["frames"], 0);
  // One reason per file name (depth1-gt-sn.png, depth2-gt-sn.png), covering every frame.
  ASSERT_FALSE(n["absent"].empty()) << n.dump();
  long long frames = 0;
  for (const auto& [reason, count] : n["absent"].items()) {
    EXPECT_EQ(reason.rfind("no GT normals file (depth", 0), 0u) << reason;
    frames += count.get<long long>();
  }
  EXPECT_EQ(frames, j["methods"]["inpaint"]["frames"].get<long long>());
  // The other metrics are still there, and the report names the reason; CSV cells are empty.
  EXPECT_TRUE(j["methods"]["inpaint"]["extra"]["geometry"]["chamfer_mm"].is_number());
  EXPECT_NE(read_text(out / "report.html").find("no GT normals file"), std::string::npos);
  const std::string summary_csv = read_text(out / "summary.csv");
  EXPECT_NE(summary_csv.find(",,,,,"), std::string::npos) << summary_csv;
}

TEST(ExtraMetricsClearGrasp, NormalsScoredAndKnownNovelBrokenDown) {
  TempDir dir;
  std::string log;
  ASSERT_EQ(run_command(
                hdc_eval_exe() + " synth --layout cleargrasp --scenes 1 --out " + quote(dir / "cg"),
                &log),
            0)
      << log;
  const auto out = dir / "ev";
  ASSERT_EQ(run_command(hdc_eval_exe() + " --dataset cleargrasp --root " + quote(dir / "cg") +
                            " --method raw --method inpaint --extra-metrics --out " + quote(out),
                        &log),
            0)
      << log;
  const auto j = read_json(out / "summary.json");
  const auto& n = j["methods"]["inpaint"]["extra"]["normals"];
  EXPECT_EQ(n["frames"].get<int>(), j["methods"]["inpaint"]["frames"].get<int>()) << n.dump();
  EXPECT_TRUE(n["median_deg"].is_number());
  EXPECT_FALSE(j["methods"]["inpaint"]["extra"].contains("aligned"));
  const std::string known_novel = read_text(out / "breakdown_known_novel.csv");
  EXPECT_NE(known_novel.find(",inpaint,known,"), std::string::npos) << known_novel;
  EXPECT_NE(known_novel.find(",inpaint,novel,"), std::string::npos) << known_novel;

  // The GT depth's own normals against the written GT normals (renderer -> file axes -> reader):
  // the raw method's depth equals the GT off the objects, so nothing checks that here; instead
  // a malformed normals file is a named error.
  std::filesystem::path normals;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir / "cg"))
    if (e.path().filename().string().ends_with("-normals.exr")) {
      normals = e.path();
      break;
    }
  ASSERT_FALSE(normals.empty());
  { std::ofstream(normals, std::ios::trunc) << "broken"; }
  std::string err;
  EXPECT_NE(run_command(hdc_eval_exe() + " --dataset cleargrasp --root " + quote(dir / "cg") +
                            " --method raw --extra-metrics --out " + quote(dir / "ev2"),
                        &err),
            0);
  EXPECT_NE(err.find(normals.filename().string()), std::string::npos) << err;
}

}  // namespace
}  // namespace hdc::test
