// The main job end to end through the hdc-eval binary: model inference with the demo weights,
// the OUTDIR contract, re-scoring predictions.h5, resuming after SIGKILL, shards + merge,
// ablate and compare.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>

#include "io/prediction_store.h"
#include "model/precision.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;
using hdc::test::hdc_eval_exe;
using hdc::test::run_command;
using hdc::test::source_dir;
using hdc::test::TempDir;

using hdc::test::read_text;

nlohmann::json summary_without_provenance(const fs::path& out) {
  nlohmann::json j = nlohmann::json::parse(read_text(out / "summary.json"));
  j.erase("provenance");
  return j;
}

std::string weights(const std::string& variant) {
  return (source_dir() / "data/demo-weights" / variant).string();
}
const std::string kBoth = "hdcnet-demo-smfm1-btmfm1.h5";

std::size_t line_count(const fs::path& path) {
  std::ifstream in(path);
  std::size_t n = 0;
  std::string line;
  while (std::getline(in, line)) ++n;
  return n;
}

// Every prediction of every method in a multi-method store, for exact comparison.
void expect_same_predictions(const fs::path& a, const fs::path& b, const std::string& method,
                             const std::vector<std::string>& ids) {
  const auto sa = hdc::io::PredictionSource::open(a, method);
  const auto sb = hdc::io::PredictionSource::open(b, method);
  for (const auto& id : ids) {
    const cv::Mat pa = sa->read(id), pb = sb->read(id);
    ASSERT_EQ(pa.size(), pb.size()) << id;
    EXPECT_EQ(cv::norm(pa, pb, cv::NORM_INF), 0.0) << method << " " << id;
  }
}

std::vector<std::string> frame_ids(const fs::path& out) {
  std::vector<std::string> ids;
  std::ifstream in(out / "frames.csv");
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) ids.push_back(line.substr(0, line.find(',')));
  return ids;
}

class MainJobE2E : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    std::string log;
    // The bundled default (what scripts/demo.sh and the README run) and a smaller set.
    ASSERT_EQ(run_command(hdc_eval_exe() + " synth --layout transcg --seed 1 --out " +
                              (*dir_ / "bundled").string(),
                          &log),
              0)
        << log;
    ASSERT_EQ(run_command(hdc_eval_exe() +
                              " synth --layout transcg --scenes 2 --perspectives 2 --width 320 "
                              "--height 240 --seed 3 --out " +
                              (*dir_ / "small").string(),
                          &log),
              0)
        << log;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path data(const std::string& name) { return *dir_ / name; }
  fs::path scratch(const std::string& name) { return local_ / name; }

  // hdc-eval --dataset transcg --root DATA --split all ARGS --out OUT
  static std::string command(const std::string& data_name, const std::string& args,
                             const fs::path& out) {
    return hdc_eval_exe() + " --dataset transcg --root " + data(data_name).string() +
           " --split all " + args + " --out " + out.string();
  }

  static TempDir* dir_;
  TempDir local_;
};
TempDir* MainJobE2E::dir_ = nullptr;

TEST_F(MainJobE2E, DemoWeightsWriteTheContractBeatTheBaselinesAndRescoreIdentically) {
  std::string log;
  const fs::path out = scratch("demo");
  ASSERT_EQ(run_command(command("bundled",
                                "--weights hdcnet=" + weights(kBoth) +
                                    " --method raw --method inpaint --threads 2",
                                out),
                        &log),
            0)
      << log;
  for (const char* name :
       {"summary.json", "per_frame.csv", "summary.csv", "frames.csv", "predictions.h5",
        "frame_scores.jsonl", "run.json", "report.html", "table_main.csv"}) {
    EXPECT_TRUE(fs::exists(out / name)) << name;
  }
  EXPECT_FALSE(fs::exists(out / ".hdc-partial")) << "a finished run leaves no journal";
  EXPECT_TRUE(fs::exists(out / "error_maps")) << log;
  // Not a terminal: plain progress lines.
  EXPECT_NE(log.find("frames/s"), std::string::npos) << log;

  const nlohmann::json s = summary_without_provenance(out);
  const auto& m = s.at("methods");
  const auto& hdcnet = m.at("hdcnet");
  EXPECT_EQ(hdcnet.at("kind"), "model");
  EXPECT_EQ(hdcnet.at("frames"), s.at("frames_total"));
  const nlohmann::json prov = nlohmann::json::parse(read_text(out / "summary.json"))["provenance"];
  EXPECT_EQ(prov.at("weights").at("hdcnet").at("smfm"), true);
  EXPECT_EQ(prov.at("weights").at("hdcnet").at("btmfm"), true);
  EXPECT_EQ(prov.at("weights").at("hdcnet").at("sha256").get<std::string>().size(), 64u);

  // Item 5 of the issue: on the bundled data the demo model beats raw and inpaint on every
  // masked metric.
  for (const char* baseline : {"raw", "inpaint"}) {
    const auto& b = m.at(baseline).at("metrics");
    const auto& h = hdcnet.at("metrics");
    for (const char* lower : {"rmse", "rel", "mae"})
      EXPECT_LT(h.at(lower).get<double>(), b.at(lower).get<double>()) << baseline << " " << lower;
    for (const char* higher : {"d105", "d110", "d125"})
      EXPECT_GT(h.at(higher).get<double>(), b.at(higher).get<double>())
          << baseline << " " << higher;
  }

  // predictions.h5 scored as stored predictions gives exactly the model's numbers.
  const fs::path again = scratch("rescored");
  ASSERT_EQ(
      run_command(
          command("bundled", "--pred hdcnet=" + (out / "predictions.h5").string() + " --no-report",
                  again),
          &log),
      0)
      << log;
  const nlohmann::json r = summary_without_provenance(again);
  for (const char* key : {"metrics", "whole_image", "pooled", "depth_bins", "frames"})
    EXPECT_EQ(r.at("methods").at("hdcnet").at(key), hdcnet.at(key)) << key;
  std::string model_rows, stored_rows;
  std::istringstream a(read_text(out / "per_frame.csv")), b(read_text(again / "per_frame.csv"));
  for (std::string line; std::getline(a, line);)
    if (line.rfind("hdcnet,", 0) == 0) model_rows += line + "\n";
  for (std::string line; std::getline(b, line);)
    if (line.rfind("hdcnet,", 0) == 0) stored_rows += line + "\n";
  EXPECT_FALSE(model_rows.empty());
  EXPECT_EQ(model_rows, stored_rows);
}

TEST_F(MainJobE2E, KilledRunRestartedGivesIdenticalOutput) {
  const std::string args =
      "--weights hdcnet=" + weights(kBoth) + " --method raw --threads 1 --checkpoint-seconds 0";
  std::string log;
  const fs::path whole = scratch("uninterrupted");
  ASSERT_EQ(run_command(command("bundled", args + " --no-report", whole), &log), 0) << log;

  const fs::path out = scratch("interrupted");
  const std::string cmd = command("bundled", args + " --no-report", out) + " >/dev/null 2>&1";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + cmd).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Kill it once a few frames are durable, mid-run.
  const fs::path journal = out / ".hdc-partial" / "frame_scores.jsonl";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
  bool exited = false;
  int status = 0;
  while (line_count(journal) < 3 && std::chrono::steady_clock::now() < deadline) {
    if (waitpid(pid, &status, WNOHANG) == pid) {
      exited = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_FALSE(exited) << "the run finished before it could be killed";
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status));
  const std::size_t done = line_count(journal);
  ASSERT_GE(done, 3u);
  ASSERT_LT(done, frame_ids(whole).size()) << "killed too late to test resuming";

  // Another command into the unfinished OUTDIR is refused (it would mix two runs).
  EXPECT_EQ(run_command(command("bundled", "--method raw --threads 1 --no-report", out), &log), 1);
  EXPECT_NE(log.find("unfinished run of a different command"), std::string::npos) << log;
  EXPECT_NE(log.find("methods"), std::string::npos) << log;

  // The same command resumes and finishes.
  ASSERT_EQ(run_command(command("bundled", args + " --no-report", out), &log), 0) << log;
  EXPECT_NE(log.find("resuming"), std::string::npos) << log;
  for (const char* name : {"per_frame.csv", "summary.csv", "frames.csv", "frame_scores.jsonl"})
    EXPECT_EQ(read_text(out / name), read_text(whole / name)) << name;
  EXPECT_EQ(summary_without_provenance(out), summary_without_provenance(whole));
  expect_same_predictions(out / "predictions.h5", whole / "predictions.h5", "hdcnet",
                          frame_ids(whole));
  EXPECT_FALSE(fs::exists(out / ".hdc-partial"));
}

TEST_F(MainJobE2E, ThreeShardsMergeToTheSingleRun) {
  const std::string args = "--weights hdcnet=" + weights(kBoth) +
                           " --method raw --method inpaint --threads 2 --no-report";
  std::string log;
  const fs::path whole = scratch("whole");
  ASSERT_EQ(run_command(command("small", args, whole), &log), 0) << log;
  std::string shards;
  for (int k = 1; k <= 3; ++k) {
    const fs::path out = scratch("shard" + std::to_string(k));
    ASSERT_EQ(
        run_command(command("small", args + " --shard " + std::to_string(k) + "/3", out), &log), 0)
        << log;
    EXPECT_EQ(summary_without_provenance(out).at("shard").at("index"), k);
    shards += " " + out.string();
  }
  // A shard missing, or given twice, is refused.
  EXPECT_EQ(run_command(hdc_eval_exe() + " merge " + scratch("shard1").string() + " " +
                            scratch("shard2").string() + " --out " + scratch("bad").string(),
                        &log),
            1);
  EXPECT_NE(log.find("shard 3/3 is missing"), std::string::npos) << log;
  EXPECT_EQ(run_command(hdc_eval_exe() + " merge" + shards + " " + scratch("shard2").string() +
                            " --out " + scratch("bad").string(),
                        &log),
            1);
  EXPECT_NE(log.find("given twice"), std::string::npos) << log;

  const fs::path merged = scratch("merged");
  ASSERT_EQ(run_command(hdc_eval_exe() + " merge" + shards + " --out " + merged.string(), &log), 0)
      << log;
  EXPECT_TRUE(fs::exists(merged / "report.html"));
  // Same sums aggregated in the same order: equal, not merely within 1e-12.
  const nlohmann::json a = summary_without_provenance(whole),
                       b = summary_without_provenance(merged);
  EXPECT_EQ(a, b);
  for (const auto& [name, m] : a.at("methods").items()) {
    for (const char* key : {"rmse", "rel", "mae", "d105", "d110", "d125"}) {
      EXPECT_NEAR(m.at("metrics").at(key).get<double>(),
                  b.at("methods").at(name).at("metrics").at(key).get<double>(), 1e-12);
    }
  }
  for (const char* name : {"per_frame.csv", "summary.csv", "frames.csv", "frame_scores.jsonl"})
    EXPECT_EQ(read_text(merged / name), read_text(whole / name)) << name;
  expect_same_predictions(merged / "predictions.h5", whole / "predictions.h5", "hdcnet",
                          frame_ids(whole));
}

TEST_F(MainJobE2E, Bf16PrecisionIsRecordedAndStaysCloseToFp32) {
  if (!hdc::model::bf16_supported()) GTEST_SKIP() << "this CPU has no native bf16 arithmetic";
  const std::string args = "--weights hdcnet=" + weights(kBoth) + " --threads 2 --no-report";
  const fs::path fp32 = scratch("fp32"), bf16 = scratch("bf16");
  std::string log;
  ASSERT_EQ(run_command(command("small", args, fp32), &log), 0) << log;
  ASSERT_EQ(run_command(command("small", args + " --precision bf16", bf16), &log), 0) << log;
  const nlohmann::json prov = nlohmann::json::parse(read_text(bf16 / "summary.json"))["provenance"];
  EXPECT_EQ(prov.at("weights").at("hdcnet").at("precision"), "bf16");
  const nlohmann::json prov32 =
      nlohmann::json::parse(read_text(fp32 / "summary.json"))["provenance"];
  EXPECT_EQ(prov32.at("weights").at("hdcnet").at("precision"), "fp32");
  const auto a = hdc::io::PredictionSource::open(fp32 / "predictions.h5", "hdcnet");
  const auto b = hdc::io::PredictionSource::open(bf16 / "predictions.h5", "hdcnet");
  double worst = 0.0;
  for (const auto& id : frame_ids(fp32))
    worst = std::max(worst, cv::norm(a->read(id), b->read(id), cv::NORM_INF));
  EXPECT_GT(worst, 0.0) << "bf16 gave the fp32 predictions bit for bit: it did not run";
  EXPECT_LT(worst, 0.02);
  const double rmse32 = summary_without_provenance(fp32)["methods"]["hdcnet"]["metrics"]["rmse"],
               rmse16 = summary_without_provenance(bf16)["methods"]["hdcnet"]["metrics"]["rmse"];
  EXPECT_NEAR(rmse16, rmse32, 2e-3);
  // The run's fingerprint has it: a partial run is resumed only at the same precision.
  const nlohmann::json run = nlohmann::json::parse(read_text(bf16 / "run.json"));
  EXPECT_NE(run.dump().find("\"precision\":\"bf16\""), std::string::npos) << run.dump();
}

TEST_F(MainJobE2E, AblateChecksFlagsAndWritesTableThree) {
  std::string log;
  const fs::path out = scratch("ablate");
  const std::string variants = " --variant none=" + weights("tdcnet-demo-smfm0-btmfm0.h5") +
                               " --variant smfm=" + weights("hdcnet-demo-smfm1-btmfm0.h5") +
                               " --variant btmfm=" + weights("hdcnet-demo-smfm0-btmfm1.h5") +
                               " --variant both=" + weights(kBoth);
  ASSERT_EQ(
      run_command(hdc_eval_exe() + " ablate --dataset transcg --root " + data("small").string() +
                      " --split all" + variants + " --threads 2 --out " + out.string(),
                  &log),
      0)
      << log;
  const std::string table = read_text(out / "table_ablation.csv");
  // One measured row per variant with its flags, and the paper's four rows.
  for (const char* row : {"hdcnet-none", "hdcnet-smfm", "hdcnet-btmfm", "hdcnet-both", "w/o SMFM",
                          "w/o BTMFM", "HDCNet (SMFM + BTMFM)"}) {
    EXPECT_NE(table.find(row), std::string::npos) << row << "\n" << table;
  }
  const nlohmann::json prov = nlohmann::json::parse(read_text(out / "summary.json"))["provenance"];
  EXPECT_EQ(prov["weights"]["hdcnet-smfm"]["smfm"], true);
  EXPECT_EQ(prov["weights"]["hdcnet-smfm"]["btmfm"], false);
  EXPECT_EQ(prov["weights"]["hdcnet-btmfm"]["smfm"], false);
  EXPECT_EQ(prov["weights"]["hdcnet-btmfm"]["btmfm"], true);

  // A variant whose weights disagree with its label is refused, naming file and flags.
  const std::string wrong = weights("hdcnet-demo-smfm0-btmfm1.h5");
  EXPECT_EQ(run_command(hdc_eval_exe() + " ablate --dataset transcg --root " +
                            data("small").string() + " --split all --variant smfm=" + wrong +
                            " --out " + scratch("refused").string(),
                        &log),
            1);
  EXPECT_NE(log.find("hdc-eval: error: --variant smfm"), std::string::npos) << log;
  EXPECT_NE(log.find(wrong), std::string::npos) << log;
  EXPECT_NE(log.find("SMFM off, BTMFM on"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(scratch("refused") / "summary.json"));
}

TEST_F(MainJobE2E, CompareWritesMeasuredAndReportedRows) {
  std::string log;
  const fs::path out = scratch("compare");
  ASSERT_EQ(run_command(hdc_eval_exe() + " compare --dataset transcg --root " +
                            data("small").string() + " --split all --weights hdcnet=" +
                            weights(kBoth) + " --method raw --threads 2 --out " + out.string(),
                        &log),
            0)
      << log;
  const std::string table = read_text(out / "table_main.md");
  for (const char* row : {"Measured (hdc-eval)", "| hdcnet |", "| raw |",
                          "Reported in the literature", "| DFNet |", "| TDCNet |", "| HDCNet |"}) {
    EXPECT_NE(table.find(row), std::string::npos) << row << "\n" << table;
  }
}

// Starts `cmd`, waits until it writes its outputs into `out` (.hdc-writing.json appears: the
// report, tables and error maps follow), lets it run `delay_ms` more and kills it with SIGKILL.
// Returns false where it ended before that.
bool kill_while_writing(const std::string& cmd, const fs::path& out, int delay_ms) {
  const pid_t pid = fork();
  if (pid < 0) return false;
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + cmd + " >/dev/null 2>&1").c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
  while (!fs::exists(out / ".hdc-writing.json") && std::chrono::steady_clock::now() < deadline) {
    if (waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return WIFSIGNALED(status);
}

// A folder that has complete.json must have every file it lists, at its size.
void expect_complete_or_not_marked(const fs::path& out) {
  if (!fs::exists(out / "complete.json")) return;
  const auto marker = nlohmann::json::parse(read_text(out / "complete.json"));
  for (const auto& f : marker.at("files")) {
    const fs::path file = out / f.at("path").get<std::string>();
    ASSERT_TRUE(fs::exists(file)) << file;
    EXPECT_EQ(fs::file_size(file), f.at("bytes").get<std::uintmax_t>()) << file;
  }
}

// Killed at points spread over the writing of the report (main job) and of a merge: the folder
// never looks complete unless it is, and the same command finishes it to the uninterrupted
// run's files.
TEST_F(MainJobE2E, KillsWhileWritingTheReportNeverLeaveACompleteLookingFolder) {
  const std::string args = "--method raw --method inpaint --threads 2";
  std::string log;
  const fs::path clean = scratch("clean") / "out";
  ASSERT_EQ(run_command(command("small", args, clean), &log), 0) << log;
  const auto same_as_clean = [&](const fs::path& out) {
    for (const char* f : {"per_frame.csv", "summary.csv", "frame_scores.jsonl", "table_main.csv",
                          "intervals.csv", "depth_bins.csv"})
      EXPECT_EQ(read_text(out / f), read_text(clean / f)) << out << " " << f;
    EXPECT_TRUE(fs::exists(out / "complete.json")) << out;
  };
  int killed = 0;
  for (int delay : {0, 2, 10, 40, 120}) {
    const fs::path out = scratch("k" + std::to_string(delay)) / "out";
    killed += kill_while_writing(command("small", args, out), out, delay);
    expect_complete_or_not_marked(out);
    if (!fs::exists(out / "complete.json")) {
      // Not complete: report --from refuses it and says how to finish it.
      EXPECT_EQ(run_command(hdc_eval_exe() + " report --from " + out.string() + " --out " +
                                (scratch("r") / std::to_string(delay)).string(),
                            &log),
                1);
      EXPECT_NE(log.find("not a complete output folder"), std::string::npos) << log;
    }
    ASSERT_EQ(run_command(command("small", args, out), &log), 0) << log;
    same_as_clean(out);
  }
  EXPECT_GE(killed, 3) << "the runs ended before they could be killed while writing";

  // The same for merge (of two shards into one folder).
  std::string shards;
  for (int k = 1; k <= 2; ++k) {
    const fs::path s = scratch("shard" + std::to_string(k));
    ASSERT_EQ(run_command(command("small", args + " --shard " + std::to_string(k) + "/2", s), &log),
              0)
        << log;
    shards += " " + s.string();
  }
  for (int delay : {0, 10, 60}) {
    const fs::path out = scratch("m" + std::to_string(delay)) / "out";
    const std::string merge = hdc_eval_exe() + " merge" + shards + " --out " + out.string();
    kill_while_writing(merge, out, delay);
    expect_complete_or_not_marked(out);
    ASSERT_EQ(run_command(merge, &log), 0) << log;
    same_as_clean(out);
  }
}

}  // namespace
