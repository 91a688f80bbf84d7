// Throughput of the evaluation path on TransCG-layout data, in frames per CPU-second (the machine
// is shared, so wall-clock rates are noisy; CPU time is what "per core" means), next to the way
// the peer repositories do it (tools/bench_metrics_python.py: cv2.imread, cv2.resize, numpy
// metrics, one frame at a time), run on the same folder in the same session.
//
//   HDC_BENCH_TRANSCG_ROOT=DIR bench_metrics   (DIR: `hdc-eval synth --layout transcg` output;
//                                               without it a small 1280x720 set is generated)
//   HDC_PYTHON3=/usr/bin/python3 (default)     the interpreter with cv2 and numpy
//
// Benchmarks:
//   BM_DecodePart/{0,1,2,3}  one file of a frame: RGB, raw depth, GT depth, mask
//   BM_DecodeFrame/{0,1}     a whole frame without RGB (scoring-only runs) / with RGB
//   BM_PrepareAndScore       nearest resize to 320x240, protocol rules, scoring (method `raw`)
//   BM_ScoringLoop/threads   runs::evaluate with `raw` (RGB not decoded), 1 and 2 threads;
//                            counters: frames_per_cpu_s, frames_per_wall_s, python_frames_per_cpu_s
//                            (the Python helper's figure, measured once before), per_core_ratio
#include <benchmark/benchmark.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <memory>
#include <random>
#include <string>

#include "io/dataset.h"
#include "io/image.h"
#include "io/synth.h"
#include "metrics/frame_metrics.h"
#include "metrics/protocol.h"
#include "metrics/scoring_reference.h"
#include "runs/evaluation.h"
#include "runs/predictor.h"

namespace {

using namespace hdc;

// A generated dataset is removed when the program ends.
struct BenchData {
  std::filesystem::path root;
  bool generated = false;
  std::unique_ptr<io::Dataset> dataset;
  ~BenchData() {
    std::error_code ec;
    if (generated) std::filesystem::remove_all(root, ec);
  }
};

BenchData& bench_data() {
  static BenchData d;
  if (d.dataset) return d;  // the benchmarks run on one thread
  if (const char* env = std::getenv("HDC_BENCH_TRANSCG_ROOT")) {
    d.root = env;
  } else {
    d.root = std::filesystem::temp_directory_path() /
             ("hdc-bench-transcg-" + std::to_string(std::random_device{}()));
    d.generated = true;
    io::synth::SynthOptions o;
    o.scenes = 1;
    o.perspectives = 2;
    o.width = 1280;
    o.height = 720;
    io::synth::write_transcg(d.root, o);
  }
  io::DatasetOptions options;
  options.dataset = "transcg";
  options.root = d.root;
  options.split = "all";
  d.dataset = io::open_dataset(options);
  return d;
}

const io::Dataset& dataset() { return *bench_data().dataset; }

double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// tools/bench_metrics_python.py's frames per CPU-second on the benchmark's folder (run once,
// --repeat 2); 0 if it could not run (the reason is printed).
double python_frames_per_cpu_second() {
  static const double value = [] {
    const std::filesystem::path script =
        std::filesystem::path(__FILE__).parent_path().parent_path().parent_path() / "tools" /
        "bench_metrics_python.py";
    const char* env = std::getenv("HDC_PYTHON3");
    const std::string python = env ? env : "/usr/bin/python3";
    const std::string command = "'" + python + "' '" + script.string() + "' '" +
                                bench_data().root.string() + "' --repeat 2 --json 2>&1";
    std::string output;
    if (FILE* pipe = popen(command.c_str(), "r")) {
      std::array<char, 4096> buffer{};
      std::size_t n = 0;
      while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
        output.append(buffer.data(), n);
      pclose(pipe);
    }
    const std::string key = "\"frames_per_cpu_second\": ";
    const auto at = output.find(key);
    if (at == std::string::npos) {
      std::fprintf(stderr, "bench_metrics: the Python helper did not run (%s): %s\n",
                   command.c_str(), output.c_str());
      return 0.0;
    }
    std::fprintf(stderr, "bench_metrics: Python helper on %s: %s", bench_data().root.c_str(),
                 output.c_str());
    return std::strtod(output.c_str() + at + key.size(), nullptr);
  }();
  return value;
}

io::DepthUnits depth_units(const io::FrameRecord& r) {
  return io::DepthUnits(r.camera == "l515" ? 4000.0 : 1000.0);
}

// One file of each frame in turn; Arg: 0 RGB, 1 raw depth, 2 GT depth, 3 mask.
void BM_DecodePart(benchmark::State& state) {
  const io::Dataset& ds = dataset();
  const int part = static_cast<int>(state.range(0));
  std::size_t i = 0;
  for (auto _ : state) {
    const io::FrameRecord& r = ds.record(i++ % ds.size());
    cv::Mat m;
    switch (part) {
      case 0:
        m = io::read_rgb(r.sources.rgb);
        break;
      case 1:
        m = io::read_depth(r.sources.raw_depth, depth_units(r));
        break;
      case 2:
        m = io::read_depth(r.sources.gt_depth, depth_units(r));
        break;
      default:
        m = io::read_mask(r.sources.mask);
        break;
    }
    benchmark::DoNotOptimize(m.data);
  }
  static const char* const kNames[] = {"rgb", "raw_depth", "gt_depth", "mask"};
  state.SetLabel(kNames[part]);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_DecodePart)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

// A whole frame; Arg: 0 without RGB (what scoring-only runs load), 1 with RGB.
void BM_DecodeFrame(benchmark::State& state) {
  const io::Dataset& ds = dataset();
  const io::LoadParts parts{.rgb = state.range(0) != 0};
  std::size_t i = 0;
  for (auto _ : state) {
    io::Frame f = ds.load(i++ % ds.size(), parts);
    benchmark::DoNotOptimize(f.gt_depth.data);
  }
  state.SetLabel(parts.rgb ? "with rgb" : "without rgb");
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_DecodeFrame)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// Everything after decoding, for the `raw` method: nearest resize of GT/mask/raw to 320x240,
// protocol rules, scoring of both pixel sets and the depth bins.
void BM_PrepareAndScore(benchmark::State& state) {
  const io::Dataset& ds = dataset();
  std::vector<io::Frame> frames;
  for (std::size_t i = 0; i < std::min<std::size_t>(ds.size(), 8); ++i)
    frames.push_back(ds.load(i, {.rgb = false}));
  const metrics::Protocol p = metrics::make_protocol("transcg");
  const auto raw = runs::make_raw_predictor();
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

// The whole scoring loop (decode without RGB + prepare + score + aggregate) with `raw`, as
// `hdc-eval evaluate --methods raw` runs it; Arg = threads. Rates per CPU-second of the whole
// process (all threads) and per wall second, next to the Python helper's.
void BM_ScoringLoop(benchmark::State& state) {
  const io::Dataset& ds = dataset();
  const double python = python_frames_per_cpu_second();
  std::vector<std::unique_ptr<runs::Predictor>> methods;
  methods.push_back(runs::make_raw_predictor());
  runs::EvaluationOptions o;
  o.protocol = metrics::make_protocol("transcg");
  o.threads = static_cast<int>(state.range(0));
  const double cpu_start = process_cpu_seconds();
  const auto wall_start = std::chrono::steady_clock::now();
  for (auto _ : state) {
    runs::EvaluationResult r = runs::evaluate(ds, methods, o);
    benchmark::DoNotOptimize(r.methods.front().summary.frames);
  }
  const double cpu = process_cpu_seconds() - cpu_start;
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  const double frames = static_cast<double>(state.iterations() * ds.size());
  state.counters["frames_per_cpu_s"] = frames / cpu;
  state.counters["frames_per_wall_s"] = frames / wall;
  state.counters["python_frames_per_cpu_s"] = python;
  if (python > 0) state.counters["per_core_ratio"] = frames / cpu / python;
  state.SetItemsProcessed(static_cast<std::int64_t>(frames));
}
BENCHMARK(BM_ScoringLoop)
    ->Arg(1)
    ->Arg(2)
    ->MinTime(3.0)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime();

}  // namespace

BENCHMARK_MAIN();
