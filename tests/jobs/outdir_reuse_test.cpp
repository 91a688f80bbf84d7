// A run into an OUTDIR that already holds a result: another command
// is refused naming --restart; --restart removes every file the earlier run wrote, and only
// those; the same command after a stored prediction changed scores that frame again, whether
// the earlier run finished or was interrupted.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/npy.h"
#include "io/prediction_store.h"
#include "job_fixture.h"
#include "jobs/error.h"
#include "jobs/evaluation_run.h"
#include "jobs/run_outputs.h"
#include "metrics/frame_metrics.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;
using hdc::jobs::EvaluationRunOptions;
using hdc::jobs::JobError;
using hdc::test::read_text;
using hdc::test::TempDir;

EvaluationRunOptions run_options(const fs::path& out, std::vector<std::string> methods,
                                 bool report) {
  EvaluationRunOptions o;
  o.dataset = hdc::test::small_transcg();
  o.methods = std::move(methods);
  o.out = out;
  o.write_report = report;
  o.command = "test";
  return o;
}

// Every regular file under `dir`, as paths relative to it.
std::set<std::string> files_in(const fs::path& dir) {
  std::set<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files.insert(fs::relative(e.path(), dir).string());
  return files;
}

std::size_t count_starting(const std::set<std::string>& files, const std::string& prefix) {
  std::size_t n = 0;
  for (const auto& f : files) n += f.rfind(prefix, 0) == 0;
  return n;
}

std::vector<std::string> frame_ids() {
  const auto dataset = hdc::io::open_dataset(hdc::test::small_transcg());
  std::vector<std::string> ids;
  for (std::size_t i = 0; i < dataset->size(); ++i) ids.push_back(dataset->record(i).id);
  return ids;
}

// Masked RMSE of `method` on every frame, in frame order (NaN where the frame has none).
std::vector<double> rmse_of(const hdc::jobs::EvaluationRunResult& run, const std::string& method) {
  for (const auto& m : run.result.methods) {
    if (m.name != method) continue;
    std::vector<double> values;
    for (const auto& f : m.frames) {
      const auto v = hdc::metrics::metric_values(f.object);
      values.push_back(v ? v->rmse : std::nan(""));
    }
    return values;
  }
  ADD_FAILURE() << "no method " << method;
  return {};
}

TEST(OutdirReuse, AFinishedOutdirOfAnotherCommandIsRefusedNamingRestart) {
  TempDir dir;
  const fs::path out = dir / "out";
  auto first = run_options(out, {"raw", "inpaint"}, true);
  first.save_predictions = true;
  hdc::jobs::run_evaluation(first);
  const std::set<std::string> before = files_in(out);
  const std::string summary = read_text(out / "summary.json");

  try {
    hdc::jobs::run_evaluation(run_options(out, {"raw"}, false));
    ADD_FAILURE() << "a different command replaced a finished OUTDIR";
  } catch (const JobError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(out.string()), std::string::npos) << message;
    EXPECT_NE(message.find("different command"), std::string::npos) << message;
    EXPECT_NE(message.find("methods"), std::string::npos) << message;
    EXPECT_NE(message.find("--restart"), std::string::npos) << message;
  }
  EXPECT_EQ(files_in(out), before);
  EXPECT_EQ(read_text(out / "summary.json"), summary);

  // OUTDIR's own predictions.h5 as an input of a run into OUTDIR: the run would remove it.
  auto rescore = run_options(out, {}, false);
  rescore.predictions = {{"raw", out / "predictions.h5"}};
  rescore.restart = true;
  try {
    hdc::jobs::run_evaluation(rescore);
    ADD_FAILURE() << "a run into OUTDIR read a file it replaces";
  } catch (const JobError& e) {
    EXPECT_NE(std::string(e.what()).find("--pred raw="), std::string::npos) << e.what();
  }
  EXPECT_EQ(files_in(out), before);
}

TEST(OutdirReuse, RestartRemovesEverythingTheEarlierRunWroteAndNothingElse) {
  TempDir dir;
  const fs::path out = dir / "out";
  auto first = run_options(out, {"raw", "inpaint"}, true);
  first.save_predictions = true;
  hdc::jobs::run_evaluation(first);
  const std::set<std::string> written = files_in(out);
  ASSERT_TRUE(written.count("predictions.h5"));
  ASSERT_TRUE(written.count("report.html"));
  ASSERT_GT(count_starting(written, "error_maps/inpaint__"), 0u);
  ASSERT_GT(count_starting(written, "plot_"), 0u);
  // The user's files in and beside the tool's.
  std::ofstream(out / "notes.txt") << "mine\n";
  std::ofstream(out / "error_maps" / "my-figure.png") << "mine\n";
  fs::create_directories(out / "mine");
  std::ofstream(out / "mine" / "summary.json") << "{}\n";

  // --no-report with fewer methods: no report, no predictions, only raw.
  auto second = run_options(out, {"raw"}, false);
  second.restart = true;
  hdc::jobs::run_evaluation(second);
  const std::set<std::string> after = files_in(out);
  EXPECT_EQ(after,
            (std::set<std::string>{"summary.json", "per_frame.csv", "summary.csv", "frames.csv",
                                   "frame_scores.jsonl", "run.json", "complete.json", "notes.txt",
                                   "error_maps/my-figure.png", "mine/summary.json"}));
  const auto summary = nlohmann::json::parse(read_text(out / "summary.json"));
  EXPECT_EQ(summary["methods"].size(), 1u);
  EXPECT_EQ(read_text(out / "per_frame.csv").find("inpaint"), std::string::npos);
  EXPECT_EQ(read_text(out / "notes.txt"), "mine\n");

  // The same command with its report: it is written (the earlier run had none), and its
  // gallery holds only this run's error maps.
  const auto third = hdc::jobs::run_evaluation(run_options(out, {"raw"}, true));
  EXPECT_FALSE(third.already_finished);
  const std::set<std::string> reported = files_in(out);
  EXPECT_TRUE(reported.count("report.html"));
  EXPECT_GT(count_starting(reported, "error_maps/raw__"), 0u);
  EXPECT_EQ(count_starting(reported, "error_maps/inpaint__"), 0u);
  EXPECT_EQ(read_text(out / "report.html").find("inpaint__"), std::string::npos);
  EXPECT_TRUE(reported.count("error_maps/my-figure.png"));
}

TEST(OutdirReuse, EveryFileARunWritesIsARunOutput) {
  TempDir dir;
  auto o = run_options(dir / "out", {"raw", "inpaint"}, true);
  o.save_predictions = true;
  o.aligned = true;  // the extra tables and plots too
  hdc::jobs::run_evaluation(o);
  for (const std::string& f : files_in(dir / "out"))
    EXPECT_TRUE(hdc::jobs::is_run_output(f)) << f << " is written but not removed by --restart";
  for (const char* mine : {"notes.txt", "error_maps/figure.png", "mine/summary.json", "plot_.svg",
                           ".hdc-partial/run.json", "error_maps", "summary.json.bak"})
    EXPECT_FALSE(hdc::jobs::is_run_output(mine)) << mine;
}

// A stored-prediction store of a constant depth per frame (metres), as a folder of .npy files
// or one .h5 file; in a folder only the first `count` frames' files are (re)written.
void write_store(const fs::path& store, const std::vector<std::string>& ids,
                 const std::vector<float>& metres, std::size_t count = SIZE_MAX) {
  const bool h5 = store.extension() == ".h5";
  std::unique_ptr<hdc::io::PredictionStoreWriter> writer;
  if (h5) writer = std::make_unique<hdc::io::PredictionStoreWriter>(store);
  for (std::size_t i = 0; i < ids.size() && (h5 || i < count); ++i) {
    const cv::Mat depth(240, 320, CV_32FC1, cv::Scalar(metres[i]));
    if (h5) {
      writer->write(ids[i], depth);
    } else {
      fs::create_directories((store / ids[i]).parent_path());
      hdc::io::write_npy(store / (ids[i] + ".npy"), {240, 320}, depth.ptr<float>());
    }
  }
  if (h5) writer->finish();
}

class StoredPredictionChange : public ::testing::TestWithParam<const char*> {
 protected:
  fs::path store() const { return dir_ / GetParam(); }
  EvaluationRunOptions stored(const fs::path& out, const fs::path& store) const {
    auto o = run_options(out, {"raw"}, false);
    o.predictions = {{"stored", store}};
    return o;
  }
  TempDir dir_;
};

TEST_P(StoredPredictionChange, AFinishedRunScoresTheChangedFrameAgain) {
  const std::vector<std::string> ids = frame_ids();
  std::vector<float> metres(ids.size(), 0.5f);
  write_store(store(), ids, metres);
  const fs::path out = dir_ / "out";
  const auto first = hdc::jobs::run_evaluation(stored(out, store()));
  const std::vector<double> before = rmse_of(first, "stored");
  // Leftovers of an earlier result in the folder (as a run with a report would have left).
  std::ofstream(out / "table_main.md") << "old\n";
  fs::create_directories(out / "error_maps");
  std::ofstream(out / "error_maps" / "gone__scene9_0_d435.png") << "old\n";

  metres[0] = 0.9f;
  write_store(store(), ids, metres);
  const auto again = hdc::jobs::run_evaluation(stored(out, store()));
  ASSERT_FALSE(again.already_finished) << "the changed prediction was not noticed";
  const auto fresh = hdc::jobs::run_evaluation(stored(dir_ / "fresh", store()));
  const std::vector<double> after = rmse_of(again, "stored");
  ASSERT_EQ(after.size(), ids.size());
  ASSERT_TRUE(std::isfinite(before[0]) && std::isfinite(after[0]));
  EXPECT_NE(after[0], before[0]);
  EXPECT_EQ(after[0], rmse_of(fresh, "stored")[0]);
  EXPECT_EQ(read_text(out / "per_frame.csv"), read_text(dir_ / "fresh" / "per_frame.csv"));
  EXPECT_FALSE(fs::exists(out / "table_main.md"));
  EXPECT_FALSE(fs::exists(out / "error_maps"));

  // Unchanged since: nothing to do.
  EXPECT_TRUE(hdc::jobs::run_evaluation(stored(out, store())).already_finished);
}

TEST_P(StoredPredictionChange, AnInterruptedRunScoresTheChangedFrameAgain) {
  const std::vector<std::string> ids = frame_ids();
  std::vector<float> metres(ids.size(), 0.5f);
  write_store(store(), ids, metres);
  const fs::path out = dir_ / "out";
  auto interrupted = stored(out, store());
  interrupted.threads = 1;
  interrupted.checkpoint_seconds = 0.0;  // every finished frame is durable at once
  interrupted.progress_interval_seconds = 0.0;
  interrupted.progress = [](const hdc::runs::EvaluationProgress& p) {
    if (p.done >= 3 && p.done < p.total) throw std::runtime_error("interrupted");
  };
  try {
    hdc::jobs::run_evaluation(interrupted);
    ADD_FAILURE() << "the run was not interrupted";
  } catch (const std::runtime_error& e) {
    ASSERT_EQ(std::string(e.what()), "interrupted");
  }
  const std::string journal = read_text(out / ".hdc-partial" / "frame_scores.jsonl");
  const auto journaled = static_cast<std::size_t>(std::count(journal.begin(), journal.end(), '\n'));
  ASSERT_GE(journaled, 3u);
  ASSERT_LT(journaled, ids.size());

  metres[0] = 0.9f;  // frame 0 is among the finished ones; in a folder only its file changes
  write_store(store(), ids, metres, store().extension() == ".h5" ? ids.size() : 1);
  auto resumed = stored(out, store());
  std::vector<std::string> notices;
  resumed.notice = [&notices](const std::string& text) { notices.push_back(text); };
  const auto run = hdc::jobs::run_evaluation(resumed);
  const bool h5 = store().extension() == ".h5";
  // A folder: only frame 0's file changed. An .h5 store is one file: every frame of it.
  EXPECT_EQ(run.resumed_frames, h5 ? 0u : journaled - 1);
  std::string all;
  for (const auto& n : notices) all += n + "\n";
  EXPECT_NE(all.find("scored again (first: " + ids[0] + ")"), std::string::npos) << all;
  const auto fresh = hdc::jobs::run_evaluation(stored(dir_ / "fresh", store()));
  EXPECT_EQ(rmse_of(run, "stored")[0], rmse_of(fresh, "stored")[0]);
  EXPECT_EQ(read_text(out / "per_frame.csv"), read_text(dir_ / "fresh" / "per_frame.csv"));
}

INSTANTIATE_TEST_SUITE_P(Layouts, StoredPredictionChange, ::testing::Values("store", "store.h5"),
                         [](const auto& info) {
                           return std::string(fs::path(info.param).extension().empty() ? "Folder"
                                                                                       : "Hdf5");
                         });

}  // namespace
