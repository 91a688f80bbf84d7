#include "metrics/evaluation.h"

#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <chrono>
#include <exception>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>

#include "io/error.h"
#include "io/prediction_store.h"
#include "metrics/error.h"

namespace hdc::metrics {
namespace {

// Everything the parallel stage produces for one frame, handed to the ordered stage.
struct FrameWork {
  std::size_t position = 0;  // index into EvaluationResult::frames
  struct PerMethod {
    std::optional<FrameScore> score;  // nullopt: skipped
    std::string error;
  };
  std::vector<PerMethod> methods;
};

void check_method_names(const std::vector<std::unique_ptr<Predictor>>& methods) {
  if (methods.empty()) throw MetricsError("no method to evaluate (give --pred or --method)");
  std::set<std::string> seen;
  for (const auto& m : methods) {
    if (!m) throw MetricsError("null method");
    const std::string& n = m->name();
    if (n.empty()) throw MetricsError("a method needs a non-empty name");
    for (char c : n) {
      const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '_' || c == '-' || c == '.' || c == '+';
      if (!ok) {
        throw MetricsError("method name '" + n + "': use letters, digits and _ - . + only");
      }
    }
    if (!seen.insert(n).second) throw MetricsError("method name '" + n + "' given twice");
  }
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

}  // namespace

std::set<std::string> read_frame_list(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw io::IoError(path.string(), "cannot open frame list");
  std::set<std::string> ids;
  std::string line;
  while (std::getline(in, line)) {
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    line = trim(line);
    if (!line.empty()) ids.insert(line);
  }
  if (in.bad()) throw io::IoError(path.string(), "read failed");
  return ids;
}

EvaluationResult evaluate(const io::Dataset& dataset,
                          const std::vector<std::unique_ptr<Predictor>>& methods,
                          const EvaluationOptions& options) {
  const Protocol& protocol = options.protocol;
  validate(protocol);
  check_method_names(methods);

  EvaluationResult result;
  result.dataset = dataset.name();
  result.protocol = protocol;
  std::vector<std::size_t> indices;
  std::set<std::string> matched;
  for (std::size_t i = 0; i < dataset.size(); ++i) {
    const io::FrameRecord& r = dataset.record(i);
    if (options.exclude.count(r.id)) {
      ++result.excluded;
      matched.insert(r.id);
      continue;
    }
    indices.push_back(i);
    result.frames.push_back({r.id, r.camera, r.scene_type});
  }
  result.unknown_excludes = options.exclude.size() - matched.size();
  if (indices.empty()) {
    throw MetricsError("no frame left to evaluate (dataset has " + std::to_string(dataset.size()) +
                       " frames, " + std::to_string(result.excluded) + " excluded)");
  }

  const std::size_t n_methods = methods.size();
  for (const auto& m : methods) {
    MethodResult mr{m->name(), m->kind(), m->source(), {}, {}, DatasetAccumulator(protocol), {}};
    mr.frames.resize(indices.size());
    result.methods.push_back(std::move(mr));
  }

  std::vector<std::unique_ptr<io::PredictionStoreWriter>> writers(n_methods);
  if (!options.save_predictions_dir.empty()) {
    for (std::size_t k = 0; k < n_methods; ++k) {
      writers[k] = std::make_unique<io::PredictionStoreWriter>(options.save_predictions_dir /
                                                               (methods[k]->name() + ".h5"));
    }
  }

  const bool skip = options.on_error == io::OnError::kSkip;
  const auto start = std::chrono::steady_clock::now();
  auto last_report = start;
  auto elapsed = [&start] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };

  // An exception must not leave a pipeline filter: oneTBB 2021.8 then leaks the items in flight.
  // Filters catch instead; the earliest failing frame (in dataset order) stops the input and its
  // error is rethrown once the pipeline has drained.
  std::mutex failure_mutex;
  std::exception_ptr failure;
  std::size_t failure_position = std::numeric_limits<std::size_t>::max();
  std::atomic<bool> failed{false};
  auto record_failure = [&](std::size_t position) {
    std::lock_guard<std::mutex> lock(failure_mutex);
    if (position < failure_position) {
      failure_position = position;
      failure = std::current_exception();
    }
    failed = true;
  };

  // Stage 2 (parallel): decode, prepare, predict, score one frame for every method.
  auto process_frame = [&](std::size_t position) {
    auto work = std::make_shared<FrameWork>();
    work->position = position;
    work->methods.resize(n_methods);
    const std::size_t index = indices[position];
    std::optional<io::Frame> frame;
    std::optional<ScoringReference> reference;
    std::string frame_error;
    try {
      frame = dataset.load(index);
      reference = prepare_reference(*frame, protocol);
    } catch (const io::IoError& e) {
      if (!skip) throw;
      frame_error = e.what();
    } catch (const MetricsError& e) {
      if (!skip) throw;
      frame_error = e.what();
    }
    for (std::size_t k = 0; k < n_methods; ++k) {
      FrameWork::PerMethod& out = work->methods[k];
      if (!reference) {
        out.error = frame_error;
        continue;
      }
      try {
        const cv::Mat prediction = prediction_at_scoring_size(
            methods[k]->predict(*frame, *reference), protocol, frame->id);
        out.score = score_frame(prediction, *reference, protocol);
        if (writers[k]) writers[k]->write(frame->id, prediction);
      } catch (const io::IoError& e) {
        if (!skip) throw;
        out.error = std::string("method ") + methods[k]->name() + ": " + e.what();
      } catch (const MetricsError& e) {
        if (!skip) throw;
        out.error = std::string("method ") + methods[k]->name() + ": " + e.what();
      }
    }
    return work;
  };

  auto process = [&](std::size_t position) -> std::shared_ptr<FrameWork> {
    try {
      return process_frame(position);
    } catch (...) {
      record_failure(position);
      return nullptr;
    }
  };

  // Stage 3 (serial, in frame order): aggregate, so results do not depend on scheduling.
  auto aggregate_frame = [&](const std::shared_ptr<FrameWork>& work) {
    const std::size_t position = work->position;
    for (std::size_t k = 0; k < n_methods; ++k) {
      MethodResult& mr = result.methods[k];
      FrameWork::PerMethod& pm = work->methods[k];
      FrameOutcome& fo = mr.frames[position];
      if (!pm.score) {
        mr.skipped_frames.push_back({result.frames[position].id, pm.error});
        continue;
      }
      fo.scored = true;
      fo.object = pm.score->object;
      fo.whole = pm.score->whole;
      mr.accumulator.add(*pm.score);
    }
    if (options.progress) {
      const auto now = std::chrono::steady_clock::now();
      const bool last = position + 1 == indices.size();
      if (last || std::chrono::duration<double>(now - last_report).count() >=
                      options.progress_interval_seconds) {
        last_report = now;
        options.progress({position + 1, indices.size(), elapsed()});
      }
    }
  };

  auto aggregate = [&](const std::shared_ptr<FrameWork>& work) {
    if (!work || failed) return;
    try {
      aggregate_frame(work);
    } catch (...) {
      record_failure(work->position);
    }
  };

  const int threads =
      options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
  tbb::task_arena arena(threads);
  arena.execute([&] {
    std::size_t next = 0;
    tbb::parallel_pipeline(
        static_cast<std::size_t>(2 * threads),
        tbb::make_filter<void, std::size_t>(tbb::filter_mode::serial_in_order,
                                            [&](tbb::flow_control& fc) -> std::size_t {
                                              if (next == indices.size() || failed) {
                                                fc.stop();
                                                return 0;
                                              }
                                              return next++;
                                            }) &
            tbb::make_filter<std::size_t, std::shared_ptr<FrameWork>>(tbb::filter_mode::parallel,
                                                                      process) &
            tbb::make_filter<std::shared_ptr<FrameWork>, void>(tbb::filter_mode::serial_in_order,
                                                               aggregate));
  });

  if (failure) std::rethrow_exception(failure);

  for (auto& w : writers) {
    if (w) w->finish();
  }
  for (auto& mr : result.methods) mr.summary = mr.accumulator.summary();
  return result;
}

}  // namespace hdc::metrics
