// Throughput of the evaluation path on synthetic TransCG data (frames/s), split into decode,
// protocol preparation + scoring, and the whole loop. Compare with
// tools/bench_metrics_python.py on the same folder.
//
//   HDC_BENCH_TRANSCG_ROOT=DIR bench_metrics   (DIR: `hdc-eval synth --layout transcg` output;
//                                               without it a small 1280x720 set is generated)
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <random>

#include "io/dataset.h"
#include "io/synth.h"
#include "metrics/evaluation.h"
#include "metrics/frame_metrics.h"
#include "metrics/predictor.h"
#include "metrics/protocol.h"
#include "metrics/scoring_reference.h"

namespace {

using namespace hdc;

// The dataset every benchmark reads, opened (and if needed generated) once.
const io::Dataset& dataset() {
  static std::unique_ptr<io::Dataset> ds = [] {
    std::filesystem::path root;
    if (const char* env = std::getenv("HDC_BENCH_TRANSCG_ROOT")) {
      root = env;
    } else {
      root = std::filesystem::temp_directory_path() /
             ("hdc-bench-transcg-" + std::to_string(std::random_device{}()));
      io::synth::SynthOptions o;
      o.scenes = 1;
      o.perspectives = 2;
      o.width = 1280;
      o.height = 720;
      io::synth::write_transcg(root, o);
    }
    io::DatasetOptions options;
    options.dataset = "transcg";
    options.root = root;
    options.split = "all";
    return io::open_dataset(options);
  }();
  return *ds;
}

void BM_DecodeFrame(benchmark::State& state) {
  const io::Dataset& ds = dataset();
  std::size_t i = 0;
  for (auto _ : state) {
    io::Frame f = ds.load(i++ % ds.size());
    benchmark::DoNotOptimize(f.gt_depth.data);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.SetLabel("frames/s = items_per_second");
}
BENCHMARK(BM_DecodeFrame)->Unit(benchmark::kMillisecond);

// Everything after decoding, for the `raw` method: nearest resize of GT/mask/raw to 320x240,
// protocol rules, scoring of both pixel sets and the depth bins.
void BM_PrepareAndScore(benchmark::State& state) {
  const io::Dataset& ds = dataset();
  std::vector<io::Frame> frames;
  for (std::size_t i = 0; i < std::min<std::size_t>(ds.size(), 8); ++i)
    frames.push_back(ds.load(i));
  const metrics::Protocol p = metrics::make_protocol("transcg");
  const auto raw = metrics::make_raw_predictor();
  std::size_t i = 0;
  for (auto _ : state) {
    const io::Frame& f = frames[i++ % frames.size()];
    const metrics::ScoringReference ref = metrics::prepare_reference(f, p);
    const cv::Mat pred = metrics::prediction_at_scoring_size(raw->predict(f, ref), p, f.id);
    metrics::FrameScore s = metrics::score_frame(pred, ref, p);
    benchmark::DoNotOptimize(s.object.sum_squared_error);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_PrepareAndScore)->Unit(benchmark::kMicrosecond);

// The whole loop (decode + prepare + score + aggregate) with `raw`, Arg = threads.
void BM_EvaluateRaw(benchmark::State& state) {
  const io::Dataset& ds = dataset();
  std::vector<std::unique_ptr<metrics::Predictor>> methods;
  methods.push_back(metrics::make_raw_predictor());
  metrics::EvaluationOptions o;
  o.protocol = metrics::make_protocol("transcg");
  o.threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    metrics::EvaluationResult r = metrics::evaluate(ds, methods, o);
    benchmark::DoNotOptimize(r.methods.front().summary.frames);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * ds.size()));
}
BENCHMARK(BM_EvaluateRaw)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
