// One output folder life cycle for every job (jobs/output_folder.h): the completion marker is
// written last and means "complete"; a folder whose writes were cut short is never taken for a
// complete one and is finished by running the same command again; report --out, merge and the
// empty shard follow the same rules.
#include "jobs/output_folder.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "job_fixture.h"
#include "jobs/error.h"
#include "jobs/evaluation_run.h"
#include "jobs/merge.h"
#include "jobs/report_run.h"
#include "io/npy.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;
using hdc::jobs::JobError;
using hdc::jobs::OutputFolder;
using hdc::test::read_text;
using hdc::test::TempDir;

// The message of the JobError `f` throws ("" when it throws none).
template <class F>
std::string job_error(F&& f) {
  try {
    f();
  } catch (const JobError& e) {
    return e.what();
  }
  return "";
}

hdc::jobs::EvaluationRunOptions baselines(const fs::path& out, bool report = false) {
  hdc::jobs::EvaluationRunOptions o;
  o.dataset = hdc::test::small_transcg();
  o.methods = {"raw", "inpaint"};
  o.out = out;
  o.write_report = report;
  o.command = "test";
  return o;
}

void write(const fs::path& file, const std::string& text) {
  std::ofstream(file, std::ios::binary) << text;
}

TEST(OutputFolder, TheMarkerListsEveryOutputAndACutShortFolderIsNotComplete) {
  TempDir dir;
  {
    OutputFolder folder(dir / "out");
    folder.claim("evaluation", {{"a", 1}}, {});
    folder.begin_outputs();
    EXPECT_TRUE(fs::exists(dir / "out" / ".hdc-writing.json"));
    write(dir / "out" / "summary.json", "{}\n");
    write(dir / "out" / "mine.txt", "the user's");
    const auto marker = folder.mark_complete();
    ASSERT_EQ(marker.files.size(), 1u);  // the user's file is not a run output
    EXPECT_EQ(marker.files[0].path, "summary.json");
    EXPECT_FALSE(fs::exists(dir / "out" / ".hdc-writing.json"));
  }
  std::string why;
  ASSERT_TRUE(hdc::jobs::read_completion(dir / "out", &why)) << why;
  // A listed output truncated (a disk filled up, a copy cut short): not complete.
  write(dir / "out" / "summary.json", "{");
  EXPECT_FALSE(hdc::jobs::read_completion(dir / "out", &why));
  EXPECT_NE(why.find("summary.json"), std::string::npos) << why;
  const std::string refused = job_error([&] { hdc::jobs::require_complete(dir / "out", "use"); });
  EXPECT_NE(refused.find("not a complete output folder"), std::string::npos) << refused;
}

TEST(OutputFolder, AnotherKindOrFingerprintIsRefusedAndRestartStartsOver) {
  TempDir dir;
  {
    OutputFolder folder(dir / "out");
    folder.claim("evaluation", {{"methods", "raw"}, {"shard", 1}}, {});
    folder.begin_outputs();
    write(dir / "out" / "summary.json", "{}\n");
    folder.mark_complete();
  }
  OutputFolder folder(dir / "out");
  std::string e = job_error([&] { folder.claim("report", {{"from", "x"}}, {}); });
  EXPECT_NE(e.find("another job (evaluation, this is report)"), std::string::npos) << e;
  e = job_error([&] { folder.claim("evaluation", {{"methods", "inpaint"}, {"shard", 1}}, {}); });
  EXPECT_NE(e.find("it differs in: methods"), std::string::npos) << e;
  EXPECT_NE(e.find("--restart"), std::string::npos) << e;
  // Writers whose fingerprint does not cover their inputs never replace a result silently.
  e = job_error([&] {
    folder.claim("evaluation", {{"methods", "raw"}, {"shard", 1}},
                 {.same_may_replace = false, .restart_hint = "restart=True"});
  });
  EXPECT_NE(e.find("restart=True"), std::string::npos) << e;
  EXPECT_EQ(job_error([&] { folder.claim("report", {{"from", "x"}}, {.restart = true}); }), "");
  EXPECT_FALSE(fs::exists(dir / "out" / "summary.json"));
  EXPECT_FALSE(fs::exists(dir / "out" / hdc::jobs::kCompletionMarker));
  // While one object holds the folder, no other writer gets it.
  e = job_error([&] { OutputFolder second(dir / "out", "--out"); });
  EXPECT_NE(e.find("in use"), std::string::npos) << e;
}

TEST(OutputFolder, OutputsThatNoMarkerExplainsAreRefused) {
  TempDir dir;
  fs::create_directories(dir / "out");
  write(dir / "out" / "summary.json", "{}\n");  // an older version's folder, or a foreign one
  const std::string e = job_error([&] { hdc::jobs::run_evaluation(baselines(dir / "out")); });
  EXPECT_NE(e.find("no complete.json"), std::string::npos) << e;
  auto o = baselines(dir / "out");
  o.restart = true;
  EXPECT_NO_THROW(hdc::jobs::run_evaluation(o));
  EXPECT_TRUE(hdc::jobs::read_completion(dir / "out"));
}

// The report is written after summary.json; a run stopped there (here: the error maps cannot be
// written) leaves a folder that is not complete, which report --from and merge refuse, and the
// same command finishes it to exactly what an uninterrupted run writes.
TEST(OutputFolder, ARunStoppedWhileWritingItsReportIsNotCompleteAndRerunFinishesIt) {
  TempDir dir;
  // Both folders named "out": the report names the run after its folder.
  const fs::path clean = dir / "clean" / "out", out = dir / "stopped" / "out";
  hdc::jobs::run_evaluation(baselines(clean, true));
  fs::create_directories(out);
  write(out / "error_maps", "not a folder");  // the gallery cannot be written
  EXPECT_ANY_THROW(hdc::jobs::run_evaluation(baselines(out, true)));
  EXPECT_TRUE(fs::exists(out / "summary.json"));
  EXPECT_FALSE(hdc::jobs::read_completion(out));
  std::string e = job_error([&] { hdc::jobs::run_report({{out}, {}, dir / "report", false}); });
  EXPECT_NE(e.find("not a complete output folder"), std::string::npos) << e;
  EXPECT_NE(e.find("run its command again"), std::string::npos) << e;
  e = job_error([&] { hdc::jobs::run_merge({{out}, dir / "merged", false, "merge"}); });
  EXPECT_NE(e.find("not a complete output folder"), std::string::npos) << e;

  fs::remove(out / "error_maps");
  const auto again = hdc::jobs::run_evaluation(baselines(out, true));
  EXPECT_FALSE(again.already_finished);
  ASSERT_TRUE(hdc::jobs::read_completion(out));
  for (const char* f : {"per_frame.csv", "summary.csv", "frames.csv", "frame_scores.jsonl",
                        "table_main.csv", "intervals.csv"})
    EXPECT_EQ(read_text(out / f), read_text(clean / f)) << f;
  std::set<std::string> clean_maps, maps;
  for (const auto& m : fs::directory_iterator(clean / "error_maps"))
    clean_maps.insert(m.path().filename().string());
  for (const auto& m : fs::directory_iterator(out / "error_maps"))
    maps.insert(m.path().filename().string());
  EXPECT_EQ(maps, clean_maps);
  // And now the same command has nothing to do.
  EXPECT_TRUE(hdc::jobs::run_evaluation(baselines(out, true)).already_finished);
}

// More shards than frames: the empty shards complete as empty shards, and all of them merge to
// the single run.
TEST(OutputFolder, AnEmptyShardCompletesAndMerges) {
  TempDir dir;
  hdc::jobs::run_evaluation(baselines(dir / "single"));
  const std::size_t n = hdc::io::open_dataset(hdc::test::small_transcg())->size();
  const std::size_t shards = n + 2;
  std::vector<fs::path> parts;
  for (std::size_t k = 0; k < shards; ++k) {
    auto o = baselines(dir / ("s" + std::to_string(k)));
    o.shard_index = k;
    o.shard_count = shards;
    const auto run = hdc::jobs::run_evaluation(o);
    EXPECT_EQ(run.result.frames.size(), k < n ? 1u : 0u);
    EXPECT_TRUE(hdc::jobs::read_completion(o.out)) << k;
    parts.push_back(o.out);
  }
  hdc::jobs::run_merge({parts, dir / "merged", false, "merge"});
  for (const char* f : {"per_frame.csv", "summary.csv", "frames.csv", "frame_scores.jsonl"})
    EXPECT_EQ(read_text(dir / "merged" / f), read_text(dir / "single" / f)) << f;
}

TEST(ReportJob, RefusesFoldersThatAreNotItsOwnAndNamesRunsApart) {
  TempDir dir;
  hdc::jobs::run_evaluation(baselines(dir / "a" / "out"));
  hdc::jobs::run_evaluation(baselines(dir / "b" / "out"));
  const fs::path a = dir / "a" / "out", b = dir / "b" / "out";
  // Into a finished OUTDIR of the main job: refused (its own command would otherwise find a
  // report that is not its own).
  std::string e = job_error([&] { hdc::jobs::run_report({{a}, {}, b, false}); });
  EXPECT_NE(e.find("another job (evaluation, this is report)"), std::string::npos) << e;
  e = job_error([&] { hdc::jobs::run_report({{a}, {}, a, true}); });
  EXPECT_NE(e.find("is one of the --from folders"), std::string::npos) << e;
  e = job_error([&] {
    hdc::jobs::run_report({{a, dir / "a" / "." / "out"}, {}, dir / "r", false});
  });
  EXPECT_NE(e.find("given twice"), std::string::npos) << e;
  {
    OutputFolder held(dir / "locked");
    e = job_error([&] { hdc::jobs::run_report({{a}, {}, dir / "locked", false}); });
    EXPECT_NE(e.find("in use"), std::string::npos) << e;
  }
  // Two runs whose folders share a name: each keeps its own plots.
  hdc::jobs::run_report({{a, b}, {}, dir / "r", false});
  EXPECT_TRUE(hdc::jobs::read_completion(dir / "r"));
  EXPECT_TRUE(fs::exists(dir / "r" / "plot_rmse_distribution_a-out.svg"));
  EXPECT_TRUE(fs::exists(dir / "r" / "plot_rmse_distribution_b-out.svg"));
  EXPECT_FALSE(fs::exists(dir / "r" / "plot_rmse_distribution_out.svg"));
  // The same report again replaces its own folder.
  EXPECT_NO_THROW(hdc::jobs::run_report({{a, b}, {}, dir / "r", false}));
}

}  // namespace

namespace {

// Predictions written in millimetres (GT x1000): the main job warns once for the method, names
// the likely cause, counts the frames in summary.json and the report, and changes no number.
TEST(UnitsCheck, PredictionsInMillimetresAreNamedAndCountedNotConverted) {
  TempDir dir;
  const auto dataset = hdc::io::open_dataset(hdc::test::small_transcg());
  for (std::size_t i = 0; i < dataset->size(); ++i) {
    const hdc::io::Frame f = dataset->load(i);
    const cv::Mat mm = f.gt_depth * 1000.0;
    fs::create_directories((dir / "mm" / f.id).parent_path());
    hdc::io::write_npy(dir / "mm" / (f.id + ".npy"), {mm.rows, mm.cols}, mm.ptr<float>());
  }
  auto o = baselines(dir / "out", true);
  o.methods = {"raw"};
  o.predictions = {{"mm", dir / "mm"}};
  std::vector<std::string> notices;
  o.notice = [&notices](const std::string& text) { notices.push_back(text); };
  hdc::jobs::run_evaluation(o);
  std::size_t warnings = 0;
  for (const auto& n : notices)
    if (n.find("wrong depth unit") != std::string::npos) {
      ++warnings;
      EXPECT_NE(n.find("method mm"), std::string::npos) << n;
      EXPECT_NE(n.find("millimetres"), std::string::npos) << n;
    }
  EXPECT_EQ(warnings, 1u);
  const auto summary = nlohmann::json::parse(read_text(dir / "out" / "summary.json"));
  const auto& check = summary["methods"]["mm"]["units_check"];
  EXPECT_EQ(check["frames"], dataset->size());
  EXPECT_EQ(check["findings"]["x0.001"], dataset->size());
  EXPECT_FALSE(summary["methods"]["raw"].contains("units_check"));
  EXPECT_GT(summary["methods"]["mm"]["metrics"]["rmse"].get<double>(), 100.0);  // as scored
  EXPECT_NE(read_text(dir / "out" / "report.html").find("wrong depth unit"), std::string::npos);
}

}  // namespace
