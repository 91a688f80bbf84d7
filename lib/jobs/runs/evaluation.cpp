#include "runs/evaluation.h"

#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>

#include "io/error.h"
#include "io/path_checks.h"
#include "metrics/error.h"

namespace hdc::runs {
namespace {

// Everything the parallel stage produces for one frame, handed to the ordered stage.
struct FrameWork {
  FrameResults results;
  std::vector<cv::Mat> kept;  // per method; empty unless kept
  bool previous = false;      // taken from EvaluationOptions::previous, not computed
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
  io::require_utf8_path(path, "frame list");
  std::ifstream in(path);
  if (!in) throw io::IoError(path.string(), "cannot open frame list");
  std::set<std::string> ids;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    // Frame ids end up in JSON outputs, which hold only UTF-8.
    if (!io::is_utf8(line))
      throw io::IoError(path.string(), "line " + std::to_string(number) +
                                           " is not valid UTF-8: " + io::escape_invalid_utf8(line));
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    line = trim(line);
    if (!line.empty()) ids.insert(line);
  }
  if (in.bad()) throw io::IoError(path.string(), "read failed");
  return ids;
}

void aggregate_frames(EvaluationResult& result, std::vector<FrameResults> frames) {
  std::sort(frames.begin(), frames.end(),
            [](const FrameResults& a, const FrameResults& b) { return a.position < b.position; });
  std::set<std::string> ids;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (i > 0 && frames[i].position == frames[i - 1].position) {
      throw MetricsError("frame position " + std::to_string(frames[i].position) +
                         " appears twice (" + frames[i - 1].frame_id + ", " + frames[i].frame_id +
                         ")");
    }
    if (!ids.insert(frames[i].frame_id).second)
      throw MetricsError("frame " + frames[i].frame_id + " appears twice");
    if (frames[i].methods.size() != result.methods.size()) {
      throw MetricsError("frame " + frames[i].frame_id + " has results for " +
                         std::to_string(frames[i].methods.size()) + " method(s), expected " +
                         std::to_string(result.methods.size()));
    }
  }
  result.frames.clear();
  for (MethodResult& mr : result.methods) {
    mr.frames.assign(frames.size(), FrameOutcome{});
    mr.skipped_frames.clear();
    mr.accumulator = DatasetAccumulator(result.protocol);
    mr.extra = ExtraAccumulator();
    mr.extra_frames = 0;
    mr.aligned = false;
    mr.units_findings.clear();
    mr.units_first_frame.clear();
  }
  for (std::size_t i = 0; i < frames.size(); ++i) {
    FrameResults& f = frames[i];
    result.frames.push_back({f.position, f.frame_id, f.camera, f.scene_type, f.objects});
    for (std::size_t k = 0; k < result.methods.size(); ++k) {
      MethodResult& mr = result.methods[k];
      MethodFrameResult& m = f.methods[k];
      if (!m.score) {
        mr.skipped_frames.push_back({f.frame_id, std::move(m.error)});
        mr.accumulator.add_failed();  // counts only under FailedFrameRule::kCountAsZero
        continue;
      }
      FrameOutcome& fo = mr.frames[i];
      fo.scored = true;
      fo.object = m.score->object;
      fo.whole = m.score->whole;
      fo.extra = m.extra;
      mr.accumulator.add(*m.score);
      if (!m.score->units.empty()) {
        ++mr.units_findings[m.score->units];
        if (mr.units_first_frame.empty()) mr.units_first_frame = f.frame_id;
      }
      if (m.extra) {
        mr.extra.add(*m.extra);
        ++mr.extra_frames;
        mr.aligned = mr.aligned || m.extra->aligned_requested;
      }
    }
  }
  for (MethodResult& mr : result.methods) mr.summary = mr.accumulator.summary();
}

MethodResult empty_method_result(std::string name, std::string kind, std::string source,
                                 const Protocol& protocol) {
  return MethodResult{std::move(name),
                      std::move(kind),
                      std::move(source),
                      {},
                      {},
                      DatasetAccumulator(protocol),
                      {},
                      {},
                      0,
                      false,
                      {},
                      {}};
}

std::string EvaluationOptions::invalid_reason() const {
  if (std::string reason = protocol.invalid_reason(); !reason.empty())
    return "protocol '" + protocol.name + "': " + reason;
  if (threads < 0)
    return "threads = " + std::to_string(threads) + ": must be 0 (all cores) or more";
  if (shard_count < 1 || shard_index >= shard_count)
    return "shard_index = " + std::to_string(shard_index) +
           ", shard_count = " + std::to_string(shard_count) + ": shard " +
           std::to_string(shard_index + 1) + "/" + std::to_string(shard_count) +
           " does not exist (0 <= shard_index < shard_count)";
  if (!(std::isfinite(progress_interval_seconds) && progress_interval_seconds >= 0.0))
    return "progress_interval_seconds = " + std::to_string(progress_interval_seconds) +
           ": must be a number >= 0";
  if (std::string reason = extra.invalid_reason(); !reason.empty()) return "extra." + reason;
  return "";
}

EvaluationResult evaluate(const io::Dataset& dataset,
                          const std::vector<std::unique_ptr<Predictor>>& methods,
                          const EvaluationOptions& options) {
  if (const std::string reason = options.invalid_reason(); !reason.empty())
    throw MetricsError("evaluation options: " + reason);
  const Protocol& protocol = options.protocol;
  check_method_names(methods);

  EvaluationResult result;
  result.dataset = dataset.name();
  result.protocol = protocol;
  result.shard_index = options.shard_index;
  result.shard_count = options.shard_count;
  struct Selected {
    std::size_t index;     // in the dataset
    std::size_t position;  // in the selection
  };
  std::vector<Selected> selected;
  std::set<std::string> matched;
  for (std::size_t i = 0; i < dataset.size(); ++i) {
    const io::FrameRecord& r = dataset.record(i);
    if (options.exclude.count(r.id)) {
      ++result.excluded;
      matched.insert(r.id);
      continue;
    }
    const std::size_t position = result.selected++;
    if (position % options.shard_count == options.shard_index) selected.push_back({i, position});
  }
  result.unknown_excludes = options.exclude.size() - matched.size();
  // An empty shard (more shards than frames) is a valid, empty part of the run: it completes
  // and merges. Only an empty selection is an error.
  if (result.selected == 0) {
    throw MetricsError("no frame left to evaluate (dataset has " + std::to_string(dataset.size()) +
                       " frames, " + std::to_string(result.excluded) + " excluded)");
  }

  const std::size_t n_methods = methods.size();
  bool need_rgb = false;
  std::vector<bool> keep(n_methods, false);
  for (std::size_t k = 0; k < n_methods; ++k) {
    const auto& m = methods[k];
    need_rgb = need_rgb || m->needs_rgb();
    keep[k] = options.keep_predictions.count(m->name()) > 0;
    result.methods.push_back(empty_method_result(m->name(), m->kind(), m->source(), protocol));
  }
  const io::LoadParts parts{need_rgb};

  const bool skip = options.on_error == io::OnError::kSkip;
  for (const auto& m : methods) m->wait_until_ready();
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
  std::size_t failure_order = std::numeric_limits<std::size_t>::max();
  std::atomic<bool> failed{false};
  auto record_failure = [&](std::size_t order) {
    std::lock_guard<std::mutex> lock(failure_mutex);
    if (order < failure_order) {
      failure_order = order;
      failure = std::current_exception();
    }
    failed = true;
  };

  // Stage 2 (parallel): decode, prepare, predict, score one frame for every method.
  auto process_frame = [&](std::size_t order) {
    auto work = std::make_shared<FrameWork>();
    const Selected& sel = selected[order];
    const io::FrameRecord& record = dataset.record(sel.index);
    FrameResults& fr = work->results;
    fr.position = sel.position;
    fr.frame_id = record.id;
    fr.camera = record.camera;
    fr.scene_type = record.scene_type;
    fr.objects = record.objects;
    if (options.previous) {
      if (auto it = options.previous->find(record.id); it != options.previous->end()) {
        if (it->second.position != sel.position || it->second.methods.size() != n_methods) {
          throw MetricsError("frame " + record.id +
                             ": the earlier results do not belong to this selection (position " +
                             std::to_string(it->second.position) + ", now " +
                             std::to_string(sel.position) + ")");
        }
        fr.methods = it->second.methods;
        work->previous = true;
        return work;
      }
    }
    fr.methods.resize(n_methods);
    work->kept.resize(n_methods);
    std::optional<io::Frame> frame;
    std::optional<ScoringReference> reference;
    ScoringNormals gt_normals;
    std::string frame_error;
    try {
      frame = dataset.load(sel.index, parts);
      reference = prepare_reference(*frame, protocol);
      // A malformed normals file is the frame's error (named, skipped or fatal as any other).
      if (options.extra.enabled) gt_normals = prepare_scoring_normals(*frame, protocol);
    } catch (const io::IoError& e) {
      if (!skip) throw;
      frame_error = e.what();
      reference.reset();  // the frame is skipped as a whole, also for a bad normals file
    } catch (const MetricsError& e) {
      if (!skip) throw;
      frame_error = e.what();
      reference.reset();
    }
    for (std::size_t k = 0; k < n_methods; ++k) {
      MethodFrameResult& out = fr.methods[k];
      if (!reference) {
        out.error = frame_error;
        continue;
      }
      try {
        cv::Mat raw_prediction = methods[k]->predict(*frame, *reference);
        check_prediction_shape(raw_prediction.size(), frame->size(), protocol, frame->id,
                               methods[k]->source());
        const cv::Mat prediction = prediction_at_scoring_size(raw_prediction, protocol, frame->id);
        out.score = score_frame(prediction, *reference, protocol);
        if (options.extra.enabled)
          out.extra =
              score_extras(*frame, prediction, *reference, gt_normals, protocol, options.extra);
        if (keep[k]) work->kept[k] = std::move(raw_prediction);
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

  auto process = [&](std::size_t order) -> std::shared_ptr<FrameWork> {
    try {
      return process_frame(order);
    } catch (...) {
      record_failure(order);
      return nullptr;
    }
  };

  // Stage 3 (serial, in frame order): hand new frames to on_frame and collect, so results do
  // not depend on scheduling.
  std::vector<FrameResults> collected;
  collected.reserve(selected.size());
  std::size_t order_done = 0, reused = 0;
  auto collect = [&](const std::shared_ptr<FrameWork>& work) {
    if (!work || failed) return;
    try {
      if (!work->previous && options.on_frame) options.on_frame(work->results, work->kept);
      collected.push_back(std::move(work->results));
      ++order_done;
      if (work->previous) ++reused;
      if (options.progress) {
        const auto now = std::chrono::steady_clock::now();
        const bool last = order_done == selected.size();
        if (last || std::chrono::duration<double>(now - last_report).count() >=
                        options.progress_interval_seconds) {
          last_report = now;
          options.progress({order_done, reused, selected.size(), elapsed()});
        }
      }
    } catch (...) {
      record_failure(order_done);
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
                                              if (next == selected.size() || failed) {
                                                fc.stop();
                                                return 0;
                                              }
                                              return next++;
                                            }) &
            tbb::make_filter<std::size_t, std::shared_ptr<FrameWork>>(tbb::filter_mode::parallel,
                                                                      process) &
            tbb::make_filter<std::shared_ptr<FrameWork>, void>(tbb::filter_mode::serial_in_order,
                                                               collect));
  });

  if (failure) std::rethrow_exception(failure);
  aggregate_frames(result, std::move(collected));
  return result;
}

}  // namespace hdc::runs
