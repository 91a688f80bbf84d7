// The main job's command line: help, coexistence with subcommands, error messages, --on-error,
// --exclude, stored predictions (folder and HDF5), thread-count determinism.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "cli_fixture.h"
#include "io/npy.h"
#include "io/prediction_store.h"

namespace hdc::test {
namespace {

using MainJob = SynthTransCG;

nlohmann::json summary_of(const std::filesystem::path& out) {
  return nlohmann::json::parse(read_text(out / "summary.json"));
}

std::vector<std::string> frame_ids(const std::filesystem::path& out) {
  std::istringstream in(read_text(out / "frames.csv"));
  std::string line;
  std::vector<std::string> ids;
  std::getline(in, line);
  while (std::getline(in, line)) ids.push_back(line.substr(0, line.find(',')));
  return ids;
}

TEST(MainJobCli, NoArgumentsPrintsHelp) {
  std::string out;
  EXPECT_EQ(run_command(hdc_eval_exe(), &out), 0);
  EXPECT_NE(out.find("--dataset"), std::string::npos) << out;
  EXPECT_NE(out.find("synth"), std::string::npos) << out;
}

TEST(MainJobCli, RequiresOutAndAMethod) {
  std::string out;
  EXPECT_EQ(run_command(hdc_eval_exe() + " --dataset transcg --root /nonexistent", &out), 1);
  EXPECT_NE(out.find("hdc-eval: error: --out"), std::string::npos) << out;
}

TEST(ProtocolsCli, ListsPresetsShowsSourcesAndDiffsRuleByRule) {
  std::string out;
  ASSERT_EQ(run_command(hdc_eval_exe() + " protocols", &out), 0) << out;
  for (const char* name : {"transcg", "cleargrasp", "tdcnet-code", "transcg-code",
                           "cleargrasp-code", "dreds-code", "cleargrasp-two-step"})
    EXPECT_NE(out.find(name), std::string::npos) << name << "\n" << out;
  ASSERT_EQ(run_command(hdc_eval_exe() + " protocols --show tdcnet-code", &out), 0) << out;
  EXPECT_NE(out.find("utils/metrics.py"), std::string::npos) << out;
  EXPECT_NE(out.find("configs/inference.yaml"), std::string::npos) << out;
  ASSERT_EQ(run_command(hdc_eval_exe() + " protocols --show dreds-code", &out), 0) << out;
  EXPECT_NE(out.find("nearest to 224x224, then to 126x224"), std::string::npos) << out;
  EXPECT_NE(out.find("get_metrics_depth_restoration_inference"), std::string::npos) << out;
  EXPECT_NE(out.find("inference.py"), std::string::npos) << out;
  EXPECT_NE(out.find("model_input_size: 224x224"), std::string::npos) << out;
  ASSERT_EQ(run_command(hdc_eval_exe() + " protocols --diff transcg tdcnet-code", &out), 0) << out;
  EXPECT_NE(out.find("nearest to 320x240, then to 256x144"), std::string::npos) << out;
  EXPECT_NE(out.find("zero-error-zero-delta"), std::string::npos) << out;
  EXPECT_EQ(out.find("valid_gt"), std::string::npos) << out;  // the same rule in both
  ASSERT_EQ(run_command(hdc_eval_exe() + " protocols --diff cleargrasp cleargrasp", &out), 0);
  EXPECT_NE(out.find("(none"), std::string::npos) << out;
  EXPECT_NE(run_command(hdc_eval_exe() + " protocols --diff transcg nyu", &out), 0);
}

TEST_F(MainJob, DiffMeasuresEachRulesEffect) {
  std::string out;
  ASSERT_EQ(run_command(hdc_eval_exe() +
                            " protocols --diff transcg tdcnet-code --format markdown "
                            "--dataset transcg --split all --method raw --root " +
                            quote(root()),
                        &out),
            0)
      << out;
  for (const char* step :
       {"| 0 | (transcg) | raw |", "| 1 | `resize` | raw |", "| 5 | `empty_mask` | raw |"})
    EXPECT_NE(out.find(step), std::string::npos) << step << "\n" << out;
}

TEST_F(MainJob, EmptyMaskRuleIsAProtocolParameterAndCompatItsAlias) {
  std::string log;
  ASSERT_EQ(evaluate("--method raw --compat", scratch("compat"), &log), 0) << log;
  EXPECT_EQ(summary_of(scratch("compat")).at("protocol").at("empty_mask_rule"),
            "zero-error-full-delta");
  ASSERT_EQ(evaluate("--method raw --protocol tdcnet-code --empty-mask nan", scratch("nan"), &log),
            0)
      << log;
  const auto s = summary_of(scratch("nan"));
  EXPECT_EQ(s.at("protocol").at("name"), "tdcnet-code");
  EXPECT_EQ(s.at("protocol").at("empty_mask_rule"), "nan");
  EXPECT_NE(log.find("empty-mask rule nan"), std::string::npos) << log;
  EXPECT_EQ(evaluate("--method raw --compat --empty-mask nan", scratch("both"), &log), 1);
  EXPECT_NE(log.find("--compat means --empty-mask zero-error-full-delta"), std::string::npos)
      << log;
  EXPECT_NE(evaluate("--method raw --empty-mask sometimes", scratch("bad"), &log), 0);
}

TEST_F(MainJob, SubcommandsStillWork) {
  std::string out;
  EXPECT_EQ(
      run_command(hdc_eval_exe() + " info --dataset transcg --split all --root " + quote(root()),
                  &out),
      0)
      << out;
}

TEST_F(MainJob, ThreadCountDoesNotChangeResults) {
  std::string log;
  ASSERT_EQ(evaluate("--method raw --method inpaint --threads 1", scratch("t1"), &log), 0) << log;
  ASSERT_EQ(evaluate("--method raw --method inpaint --threads 2", scratch("t2"), &log), 0) << log;
  EXPECT_EQ(read_text(scratch("t1") / "per_frame.csv"), read_text(scratch("t2") / "per_frame.csv"));
  auto a = summary_of(scratch("t1"));
  auto b = summary_of(scratch("t2"));
  EXPECT_EQ(
      a.at("provenance").at("command").get<std::string>().find("--threads 1") != std::string::npos,
      true);
  a.erase("provenance");
  b.erase("provenance");
  EXPECT_EQ(a, b);
  EXPECT_GT(a.at("methods").at("raw").at("frames").get<int>(), 0);
}

TEST_F(MainJob, StoredPredictionsAreScoredAndMissingOnesNamed) {
  // Save raw's predictions to HDF5, then score them as a stored method: identical numbers.
  std::string log;
  const auto base = scratch("store-base");
  ASSERT_EQ(evaluate("--method raw --save-predictions", base, &log), 0) << log;
  const auto h5 = base / "predictions.h5";
  const auto again = scratch("store-h5");
  ASSERT_EQ(evaluate("--pred again=" + quote(h5), again, &log), 0) << log;
  EXPECT_EQ(summary_of(again).at("methods").at("again").at("metrics"),
            summary_of(base).at("methods").at("raw").at("metrics"));

  // The same predictions as a folder of .npy files, one frame missing.
  const auto ids = frame_ids(base);
  ASSERT_GE(ids.size(), 3u);
  const auto source = io::PredictionSource::open(h5, "raw");
  const auto folder = scratch("npy-preds");
  for (std::size_t i = 1; i < ids.size(); ++i) {
    const cv::Mat m = source->read(ids[i]);
    io::write_npy(folder / (ids[i] + ".npy"), {m.rows, m.cols}, m.ptr<float>());
  }
  const int rc = evaluate("--pred npy=" + quote(folder), scratch("store-missing"), &log);
  EXPECT_EQ(rc, 1) << log;
  EXPECT_NE(log.find("hdc-eval: error: "), std::string::npos) << log;
  EXPECT_NE(log.find(ids[0]), std::string::npos) << log;
  EXPECT_NE(log.find((folder / ids[0]).string()), std::string::npos) << log;

  const auto skipped = scratch("store-skip");
  ASSERT_EQ(
      evaluate("--pred npy=" + quote(folder) + " --method raw --on-error skip", skipped, &log), 0)
      << log;
  const auto s = summary_of(skipped);
  EXPECT_EQ(s.at("methods").at("npy").at("skipped"), 1);
  EXPECT_EQ(s.at("methods").at("npy").at("skipped_frames")[0].at("frame_id"), ids[0]);
  EXPECT_EQ(s.at("methods").at("raw").at("skipped"), 0);
}

TEST_F(MainJob, ExcludeFileLeavesFramesOut) {
  std::string log;
  const auto all = scratch("ex-all");
  ASSERT_EQ(evaluate("--method raw", all, &log), 0) << log;
  const auto ids = frame_ids(all);
  std::ofstream(scratch("flagged.txt")) << "# flagged by align\n"
                                        << ids[0] << "\n\n"
                                        << ids[2] << "  # bad depth\n";
  const auto some = scratch("ex-some");
  ASSERT_EQ(evaluate("--method raw --exclude " + quote(scratch("flagged.txt")), some, &log), 0)
      << log;
  const auto s = summary_of(some);
  EXPECT_EQ(s.at("excluded"), 2);
  EXPECT_EQ(s.at("frames_total").get<std::size_t>(), ids.size() - 2);
  EXPECT_EQ(read_text(some / "frames.csv").find(ids[0] + ","), std::string::npos);
}

TEST_F(MainJob, BadPredSpecAndUnknownProtocolAreErrors) {
  std::string log;
  EXPECT_EQ(evaluate("--pred nothing", scratch("bad1"), &log), 1);
  EXPECT_NE(log.find("NAME=PATH"), std::string::npos) << log;
  EXPECT_NE(evaluate("--method raw --protocol nyu", scratch("bad2"), &log), 0);
  EXPECT_EQ(evaluate("--pred x=" + quote(scratch("no-such-dir")), scratch("bad3"), &log), 1);
  EXPECT_NE(log.find("no-such-dir"), std::string::npos) << log;
}

}  // namespace
}  // namespace hdc::test
