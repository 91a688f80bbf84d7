// The evaluation loop and the OUTDIR writers on an in-memory dataset: determinism across thread
// counts, error policy, exclusion, empty masks, invalid predictions, shard merging.
#include "runs/evaluation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "io/error.h"
#include "metrics/error.h"
#include "runs/output_writer.h"
#include "runs/summary.h"
#include "support/test_support.h"

namespace hdc::runs {
namespace {

// Frames at 640x480 with a GT ramp, a rectangular object, raw depth with holes. Frame 3 has an
// empty mask; frame `unreadable` (if >= 0) throws IoError on load like a corrupt file.
class MemoryDataset final : public io::Dataset {
 public:
  MemoryDataset(int frames, int unreadable) : unreadable_(unreadable) {
    for (int i = 0; i < frames; ++i) {
      io::FrameRecord r;
      r.id = "scene" + std::to_string(1 + i / 4) + "/" + std::to_string(i % 4) + "/d435";
      r.camera = i % 2 ? "l515" : "d435";
      r.scene_type = i % 3 ? "cluttered" : "isolated";
      r.sources.gt_depth = "/data/" + r.id + "/depth1-gt.png";
      records_.push_back(r);
    }
  }
  std::string name() const override { return "transcg"; }
  std::size_t size() const override { return records_.size(); }
  const io::FrameRecord& record(std::size_t i) const override { return records_.at(i); }
  using io::Dataset::load;

 protected:
  void decode_pixels(std::size_t i, const io::LoadParts&, io::Frame& out) const override {
    const io::FrameRecord& r = records_.at(i);
    if (static_cast<int>(i) == unreadable_) {
      throw io::IoError(r.sources.gt_depth, "truncated PNG", r.id);
    }
    io::Frame f;
    f.id = r.id;
    f.dataset = "transcg";
    f.camera = r.camera;
    f.scene_type = r.scene_type;
    f.gt_depth.create(480, 640, CV_32FC1);
    f.raw_depth.create(480, 640, CV_32FC1);
    for (int y = 0; y < 480; ++y) {
      for (int x = 0; x < 640; ++x) {
        const float g = 0.4f + 0.001f * static_cast<float>((x + 3 * y + 17 * i) % 1000);
        f.gt_depth.at<float>(y, x) = g;
        const bool hole = ((x * 7 + y * 13 + static_cast<int>(i)) % 11) == 0;
        f.raw_depth.at<float>(y, x) = hole ? 0.0f : g * (1.0f + 0.03f * ((x + y) % 5 - 2));
      }
    }
    f.mask = cv::Mat::zeros(480, 640, CV_8UC1);
    if (i != 3)
      cv::rectangle(f.mask, cv::Rect(100 + 10 * static_cast<int>(i), 80, 200, 150), cv::Scalar(255),
                    cv::FILLED);
    f.rgb = cv::Mat::zeros(480, 640, CV_8UC3);
    out = std::move(f);
  }

 private:
  std::vector<io::FrameRecord> records_;
  int unreadable_;
};

// GT scaled by (1 + 0.02 * k) with NaN / 0 / Inf on a few pixels; missing for one frame id.
class ScaledGtPredictor final : public Predictor {
 public:
  ScaledGtPredictor(std::string name, std::string missing = {})
      : name_(std::move(name)), missing_(std::move(missing)) {}
  const std::string& name() const override { return name_; }
  std::string kind() const override { return "test"; }
  cv::Mat predict(const io::Frame& frame, const ScoringReference&) const override {
    if (frame.id == missing_) {
      throw io::IoError("/preds/" + frame.id + ".npy", "no prediction for this frame", frame.id);
    }
    cv::Mat p = frame.gt_depth * 1.02;
    p.at<float>(100, 200) = std::numeric_limits<float>::quiet_NaN();
    p.at<float>(104, 204) = 0.0f;  // even coordinates: picked by the 2x nearest resize
    p.at<float>(102, 202) = std::numeric_limits<float>::infinity();
    return p;
  }

 private:
  std::string name_;
  std::string missing_;
};

std::vector<std::unique_ptr<Predictor>> methods(std::string missing = {}) {
  std::vector<std::unique_ptr<Predictor>> m;
  m.push_back(std::make_unique<ScaledGtPredictor>("scaled", std::move(missing)));
  m.push_back(make_raw_predictor());
  m.push_back(make_inpaint_predictor());
  return m;
}

EvaluationOptions options(int threads) {
  EvaluationOptions o;
  o.protocol = make_protocol("transcg");
  o.threads = threads;
  return o;
}

Provenance fixed_provenance() {
  Provenance p;
  p.hdc_eval_version = "test";
  p.git_commit = "abc";
  p.date = "2000-01-01T00:00:00Z";
  return p;
}

TEST(Evaluation, ResultsDoNotDependOnThreadCount) {
  const MemoryDataset dataset(12, -1);
  const auto m = methods();
  const EvaluationResult one = evaluate(dataset, m, options(1));
  const EvaluationResult four = evaluate(dataset, m, options(4));
  EXPECT_EQ(summary_json(one, fixed_provenance()), summary_json(four, fixed_provenance()));
  EXPECT_EQ(per_frame_csv(one), per_frame_csv(four));
  ASSERT_EQ(one.methods.size(), 3u);
  EXPECT_EQ(one.methods[0].summary.frames, 11u);  // frame 3 has an empty mask
  EXPECT_EQ(one.methods[0].summary.empty_mask, 1u);
}

TEST(Evaluation, InvalidPredictionsAreFailuresNeverNaN) {
  const MemoryDataset dataset(6, -1);
  const EvaluationResult r = evaluate(dataset, methods(), options(2));
  // nlohmann writes a NaN or Inf double as null: every metric of every method must be a
  // finite number.
  const nlohmann::json j = summary_json(r, fixed_provenance());
  for (const auto& [name, m] : j.at("methods").items()) {
    for (const char* set : {"metrics", "whole_image", "pooled"}) {
      for (const auto& [key, v] : m.at(set).items()) {
        EXPECT_TRUE(v.is_number() && std::isfinite(v.get<double>())) << name << " " << set << key;
      }
    }
  }
  std::istringstream csv(per_frame_csv(r));
  std::string line;
  std::getline(csv, line);  // header
  while (std::getline(csv, line)) {
    std::istringstream cells(line);
    std::string cell;
    for (int column = 0; std::getline(cells, cell, ','); ++column) {
      if (column < 2 || cell.empty()) continue;
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      EXPECT_TRUE(*end == '\0' && std::isfinite(v)) << line;
    }
  }
  // The scaled predictor is 2% off everywhere (inside delta 1.05) except its 3 invalid pixels,
  // which sit in frame 0's object rectangle (100..300 x 80..230) only for frames whose
  // rectangle covers x = 200..202: every frame here (x from 100 + 10 i to 300 + 10 i).
  const DatasetSummary& s = r.methods[0].summary;
  EXPECT_EQ(s.invalid_predictions, 3u * 5u);  // 5 frames with a non-empty mask
  EXPECT_LT(s.metrics->d105, 100.0);
  EXPECT_GT(s.metrics->d105, 99.9);
}

TEST(Evaluation, UnreadableFrameFailsOrIsSkippedAndCounted) {
  const MemoryDataset dataset(8, 5);
  try {
    evaluate(dataset, methods(), options(2));
    FAIL() << "expected IoError";
  } catch (const io::IoError& e) {
    EXPECT_EQ(e.frame_id(), "scene2/1/d435");
    EXPECT_NE(std::string(e.what()).find("depth1-gt.png"), std::string::npos);
  }
  EvaluationOptions o = options(2);
  o.on_error = io::OnError::kSkip;
  const EvaluationResult r = evaluate(dataset, methods(), o);
  for (const MethodResult& m : r.methods) {
    ASSERT_EQ(m.skipped_frames.size(), 1u) << m.name;
    EXPECT_EQ(m.skipped_frames[0].frame_id, "scene2/1/d435");
    EXPECT_NE(m.skipped_frames[0].message.find("truncated PNG"), std::string::npos);
    EXPECT_EQ(m.summary.frames, 6u);  // 8 - skipped - empty mask
  }
  EXPECT_EQ(per_frame_csv(r).find("scene2/1/d435"), std::string::npos);
}

TEST(Evaluation, MissingPredictionFailsOrIsSkippedForThatMethodOnly) {
  const MemoryDataset dataset(6, -1);
  EXPECT_THROW(evaluate(dataset, methods("scene1/2/d435"), options(2)), io::IoError);
  EvaluationOptions o = options(2);
  o.on_error = io::OnError::kSkip;
  const EvaluationResult r = evaluate(dataset, methods("scene1/2/d435"), o);
  EXPECT_EQ(r.methods[0].skipped_frames.size(), 1u);
  EXPECT_NE(r.methods[0].skipped_frames[0].message.find("/preds/scene1/2/d435.npy"),
            std::string::npos);
  EXPECT_EQ(r.methods[1].skipped_frames.size(), 0u);
  EXPECT_EQ(r.methods[0].summary.frames + 1, r.methods[1].summary.frames);
  // ClearGrasp's eval script: the skipped frame stays in the denominator with every value 0.
  o.protocol.failed_frame = FailedFrameRule::kCountAsZero;
  const EvaluationResult z = evaluate(dataset, methods("scene1/2/d435"), o);
  const DatasetSummary& a = r.methods[0].summary;
  const DatasetSummary& b = z.methods[0].summary;
  EXPECT_EQ(z.methods[0].skipped_frames.size(), 1u);
  EXPECT_EQ(b.frames, a.frames + 1);
  EXPECT_NEAR(b.metrics->mae, a.metrics->mae * a.frames / b.frames, 1e-15);
  EXPECT_NEAR(b.metrics->d125, a.metrics->d125 * a.frames / b.frames, 1e-12);
  EXPECT_EQ(b.pixels, a.pixels);  // pooled sums are not touched
  EXPECT_EQ(z.methods[1].summary.frames, r.methods[1].summary.frames);
}

TEST(Evaluation, ExcludedFramesAreLeftOutAndCounted) {
  const MemoryDataset dataset(8, -1);
  EvaluationOptions o = options(1);
  o.exclude = {"scene1/0/d435", "scene2/3/d435", "not/a/frame"};
  const EvaluationResult r = evaluate(dataset, methods(), o);
  EXPECT_EQ(r.frames.size(), 6u);
  EXPECT_EQ(r.excluded, 2u);
  EXPECT_EQ(r.unknown_excludes, 1u);
  EXPECT_EQ(frames_csv(r).find("scene1/0/d435"), std::string::npos);
}

TEST(Evaluation, CompatCountsTheEmptyMaskFrame) {
  const MemoryDataset dataset(6, -1);
  EvaluationOptions o = options(1);
  const EvaluationResult strict = evaluate(dataset, methods(), o);
  o.protocol.empty_mask = EmptyMaskRule::kZeroErrorFullDelta;
  const EvaluationResult compat = evaluate(dataset, methods(), o);
  const DatasetSummary& a = strict.methods[0].summary;
  const DatasetSummary& b = compat.methods[0].summary;
  EXPECT_EQ(a.frames, 5u);
  EXPECT_EQ(b.frames, 6u);
  EXPECT_EQ(b.empty_mask, 1u);
  EXPECT_NEAR(b.metrics->mae, a.metrics->mae * 5 / 6, 1e-15);
  EXPECT_NEAR(b.metrics->d125, (a.metrics->d125 * 5 + 100.0) / 6, 1e-12);
}

TEST(Evaluation, ShardsMergeToTheWholeRun) {
  const MemoryDataset dataset(10, -1);
  const EvaluationResult whole = evaluate(dataset, methods(), options(2));
  EvaluationOptions first = options(2), second = options(1);
  for (std::size_t i = 0; i < dataset.size(); ++i) {
    (i < 4 ? second : first).exclude.insert(dataset.record(i).id);
  }
  const EvaluationResult a = evaluate(dataset, methods(), first);
  const EvaluationResult b = evaluate(dataset, methods(), second);
  for (std::size_t k = 0; k < whole.methods.size(); ++k) {
    DatasetAccumulator merged = b.methods[k].accumulator;
    merged.merge(a.methods[k].accumulator);
    const DatasetSummary m = merged.summary();
    const DatasetSummary& w = whole.methods[k].summary;
    ASSERT_EQ(m.frames, w.frames);
    for (auto f : {&MetricValues::rmse, &MetricValues::rel, &MetricValues::mae, &MetricValues::d105,
                   &MetricValues::d110, &MetricValues::d125}) {
      EXPECT_NEAR((*m.metrics).*f, (*w.metrics).*f, 1e-12 * std::fabs((*w.metrics).*f));
      EXPECT_NEAR((*m.pooled).*f, (*w.pooled).*f, 1e-12 * std::fabs((*w.pooled).*f));
    }
  }
}

TEST(Evaluation, BadRequestsAreClearErrors) {
  const MemoryDataset dataset(3, -1);
  EXPECT_THROW(evaluate(dataset, {}, options(1)), MetricsError);
  std::vector<std::unique_ptr<Predictor>> twice;
  twice.push_back(make_raw_predictor());
  twice.push_back(make_raw_predictor());
  EXPECT_THROW(evaluate(dataset, twice, options(1)), MetricsError);
  EvaluationOptions all_out = options(1);
  for (std::size_t i = 0; i < 3; ++i) all_out.exclude.insert(dataset.record(i).id);
  EXPECT_THROW(evaluate(dataset, methods(), all_out), MetricsError);
}

// evaluate() refuses invalid options before any frame, naming the field.
TEST(Evaluation, InvalidOptionsAreRefusedByField) {
  const MemoryDataset dataset(3, -1);
  const auto refusal = [&dataset](const std::function<void(EvaluationOptions&)>& change) {
    EvaluationOptions o = options(1);
    change(o);
    try {
      evaluate(dataset, methods(), o);
    } catch (const MetricsError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_NE(refusal([](EvaluationOptions& o) { o.threads = -2; }).find("threads = -2"),
            std::string::npos);
  EXPECT_NE(refusal([](EvaluationOptions& o) {
              o.shard_index = 2;
              o.shard_count = 2;
            }).find("shard 3/2 does not exist"),
            std::string::npos);
  EXPECT_NE(refusal([](EvaluationOptions& o) { o.shard_count = 0; }).find("shard_count = 0"),
            std::string::npos);
  EXPECT_NE(refusal([](EvaluationOptions& o) {
              o.progress_interval_seconds = std::nan("");
            }).find("progress_interval_seconds"),
            std::string::npos);
  EXPECT_NE(refusal([](EvaluationOptions& o) { o.extra.aligned = true; }).find("extra.aligned"),
            std::string::npos);
  EXPECT_NE(refusal([](EvaluationOptions& o) {
              o.protocol.score_height = -1;
            }).find("protocol 'transcg': score_height = -1"),
            std::string::npos);
}

using hdc::test::read_text;

TEST(OutputWriter, WritesTheOutdirContract) {
  const MemoryDataset dataset(5, -1);
  const EvaluationResult r = evaluate(dataset, methods(), options(2));
  test::TempDir dir;
  write_evaluation_outputs(r, fixed_provenance(), dir / "out");
  const std::string per_frame = read_text(dir / "out/per_frame.csv");
  EXPECT_EQ(per_frame.substr(0, per_frame.find('\n')),
            "method,frame_id,pixels,rmse,rel,mae,d105,d110,d125");
  // The empty-mask frame: pixels 0, empty metric cells.
  EXPECT_NE(per_frame.find("scaled,scene1/3/d435,0,,,,,,\n"), std::string::npos);
  const std::string summary = read_text(dir / "out/summary.csv");
  EXPECT_EQ(summary.substr(0, summary.find('\n')), "method,frames,rmse,rel,mae,d105,d110,d125");
  EXPECT_EQ(read_text(dir / "out/frames.csv").substr(0, 35),
            "frame_id,camera,scene_type,objects\n");
  const auto j = nlohmann::json::parse(read_text(dir / "out/summary.json"));
  EXPECT_EQ(j.at("dataset"), "transcg");
  EXPECT_EQ(j.at("protocol").at("name"), "transcg");
  EXPECT_EQ(j.at("frames_total"), 5);
  const auto& m = j.at("methods").at("raw");
  for (const char* key :
       {"frames", "skipped", "empty_mask", "metrics", "whole_image", "pooled", "depth_bins"}) {
    EXPECT_TRUE(m.contains(key)) << key;
  }
  for (const char* key : {"rmse", "rel", "mae", "d105", "d110", "d125"}) {
    EXPECT_TRUE(m.at("metrics").at(key).is_number()) << key;
  }
  EXPECT_EQ(m.at("depth_bins").size(), 6u);
  EXPECT_TRUE(m.at("depth_bins")[0].contains("lo"));
  for (const char* key :
       {"hdc_eval_version", "git_commit", "dataset_root", "date", "command", "weights"}) {
    EXPECT_TRUE(j.at("provenance").contains(key)) << key;
  }
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir / "out")) ++files;
  EXPECT_EQ(files, 4u);  // no temporaries left
}

// summary.json is one type: the writer's JSON is to_json(make_summary(...)), and reading it back
// gives the same summary, field for field (skipped frames and weights included).
TEST(SummaryJson, ReadsBackWhatTheWriterWrote) {
  const MemoryDataset dataset(6, -1);
  EvaluationOptions o = options(2);
  o.on_error = io::OnError::kSkip;
  const EvaluationResult r = evaluate(dataset, methods("scene1/1/d435"), o);
  Provenance p = fixed_provenance();
  p.weights["scaled"] = {"/w/scaled.h5", std::string(64, 'a'), "hdcnet", true, false, "bf16"};
  const Summary written = make_summary(r, p);
  const nlohmann::json j = summary_json(r, p);
  EXPECT_EQ(j, to_json(written));
  const Summary back = summary_from_json(nlohmann::json::parse(j.dump(2)), "summary.json");
  EXPECT_EQ(to_json(back), j);
  ASSERT_EQ(back.methods.size(), 3u);
  const SummaryMethod& scaled = back.methods.at("scaled");
  EXPECT_EQ(scaled.kind, "test");
  EXPECT_EQ(scaled.skipped, 1u);
  ASSERT_EQ(scaled.skipped_frames.size(), 1u);
  EXPECT_EQ(scaled.skipped_frames[0].frame_id, "scene1/1/d435");
  EXPECT_EQ(scaled.summary.frames, written.methods.at("scaled").summary.frames);
  EXPECT_EQ(scaled.summary.metrics->rmse, written.methods.at("scaled").summary.metrics->rmse);
  EXPECT_EQ(scaled.summary.depth_bins.size(), 6u);
  EXPECT_TRUE(back.provenance.weights.at("scaled").smfm);
  EXPECT_EQ(back.provenance.weights.at("scaled").precision, "bf16");
  EXPECT_EQ(back.frames_selected, 6u);
  EXPECT_EQ(back.shard_count, 1u);
}

TEST(SummaryJson, MalformedFieldsAreNamed) {
  auto error = [](const std::string& text) {
    try {
      summary_from_json(nlohmann::json::parse(text), "x/summary.json");
    } catch (const MetricsError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string head = R"({"dataset": "transcg", "protocol": {"name": "transcg"}, )";
  EXPECT_EQ(error(R"({"protocol": {"name": "t"}})"),
            "x/summary.json: dataset is missing or not a string");
  EXPECT_EQ(error(head + R"("methods": {}})"), "x/summary.json: methods is missing or empty");
  EXPECT_EQ(error(head + R"("methods": {"A": {"metrics": null}}})"),
            "x/summary.json: methods.A.frames is missing");
  EXPECT_EQ(error(head + R"("methods": {"A": {"frames": 1, "metrics": {"rmse": "high"}}}})"),
            "x/summary.json: methods.A.metrics.rmse is not a number");
  EXPECT_EQ(error(head + R"("methods": {"A": {"frames": -1, "metrics": null}}})"),
            "x/summary.json: methods.A.frames is not an integer >= 0");
  EXPECT_EQ(error(head + R"("shard": {"index": 3, "count": 2}, "methods": {"A": {"frames": 1,
            "metrics": null}}})"),
            "x/summary.json: shard 3/2 is not K/N with 1 <= K <= N");
  // Keys older versions did not write are optional.
  const Summary old = summary_from_json(
      nlohmann::json::parse(head + R"("frames_total": 4, "methods": {"A": {"frames": 2,
      "metrics": {"rmse": 0.5}}}})"),
      "x");
  EXPECT_EQ(old.frames_selected, 4u);
  EXPECT_EQ(old.methods.at("A").summary.metrics->rmse, 0.5);
  EXPECT_TRUE(std::isnan(old.methods.at("A").summary.metrics->mae));
  EXPECT_FALSE(old.methods.at("A").summary.pooled.has_value());
}

}  // namespace
}  // namespace hdc::runs
