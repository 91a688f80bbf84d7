#include "runs/run_journal.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "core/durable_lines.h"
#include "core/file_error.h"
#include "io/atomic_file.h"
#include "io/error.h"
#include "io/prediction_store.h"
#include "metrics/error.h"
#include "runs/run_record.h"

namespace hdc::runs {
namespace fs = std::filesystem;
namespace {

constexpr const char* kJournal = "frame_scores.jsonl";

fs::path batch_path(const fs::path& partial, std::size_t batch) {
  char name[40];
  std::snprintf(name, sizeof name, "predictions-%06zu.h5", batch);
  return partial / name;
}

// The batch number of a file named predictions-NNNNNN.h5 (0 if it is not one).
std::size_t batch_number(const fs::path& file) {
  const std::string name = file.filename().string();
  unsigned long n = 0;
  char tail[8] = {0};
  if (std::sscanf(name.c_str(), "predictions-%6lu.%3s", &n, tail) == 2 &&
      std::string(tail) == "h5" && name.size() == std::strlen("predictions-000000.h5"))
    return n;
  return 0;
}

// core's durable line file, with its errors as io::IoError (lib/io's boundary type).
void append_durably(const fs::path& path, const std::string& text) {
  try {
    core::append_lines_durably(path, text);
  } catch (const core::FileError& e) {
    throw io::IoError(e.file(), e.problem());
  }
}

std::vector<std::string> complete_lines(const fs::path& path) {
  try {
    return core::read_complete_lines(path);
  } catch (const core::FileError& e) {
    throw io::IoError(e.file(), e.problem());
  }
}

}  // namespace

std::string fingerprint_difference(const nlohmann::json& a, const nlohmann::json& b) {
  std::string keys;
  if (a.is_object() && b.is_object()) {
    for (const auto& [k, v] : a.items()) {
      if (!b.contains(k) || b[k] != v) keys += (keys.empty() ? "" : ", ") + k;
    }
    for (const auto& [k, v] : b.items()) {
      if (!a.contains(k)) keys += (keys.empty() ? "" : ", ") + k;
    }
  }
  return keys.empty() ? "the run description" : keys;
}

std::vector<FrameResults> read_frame_scores(const fs::path& path, std::size_t methods,
                                            std::size_t bins) {
  const std::string text = io::read_file(path);
  std::vector<FrameResults> frames;
  std::size_t line_no = 0, begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    ++line_no;
    const std::string where = path.string() + ":" + std::to_string(line_no);
    const std::string line = text.substr(begin, end - begin);
    begin = end + 1;
    if (line.empty()) continue;
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (const nlohmann::json::exception& e) {
      throw MetricsError(where + ": not a JSON object (" + e.what() + ")");
    }
    frames.push_back(frame_results_from_json(j, methods, bins, where));
  }
  return frames;
}

std::string RunJournalOptions::invalid_reason() const {
  if (method_names.size() != methods)
    return "method_names: " + std::to_string(method_names.size()) +
           " names for methods = " + std::to_string(methods);
  // A kept method that is not run would silently keep nothing.
  for (const std::string& kept : kept_methods)
    if (std::find(method_names.begin(), method_names.end(), kept) == method_names.end())
      return "kept_methods: '" + kept + "' is not in method_names";
  if (batch_frames < 1) return "batch_frames = 0: a batch holds one frame at least";
  if (!(std::isfinite(batch_seconds) && batch_seconds >= 0.0))
    return "batch_seconds = " + std::to_string(batch_seconds) + ": must be a number >= 0";
  return "";
}

RunJournal::RunJournal(fs::path out_dir, nlohmann::json fingerprint, RunJournalOptions options)
    : out_dir_(std::move(out_dir)),
      partial_(out_dir_ / ".hdc-partial"),
      fingerprint_(std::move(fingerprint)),
      options_(std::move(options)),
      last_batch_(std::chrono::steady_clock::now()) {
  if (const std::string reason = options_.invalid_reason(); !reason.empty())
    throw MetricsError("run journal options: " + reason);
  for (const std::string& name : options_.method_names) {
    kept_.push_back(std::find(options_.kept_methods.begin(), options_.kept_methods.end(), name) !=
                    options_.kept_methods.end());
  }
  const fs::path run_file = partial_ / "run.json";
  std::error_code ec;
  if (fs::exists(run_file, ec)) {
    nlohmann::json earlier;
    try {
      earlier = nlohmann::json::parse(io::read_file(run_file));
    } catch (const nlohmann::json::exception& e) {
      throw MetricsError(run_file.string() + ": not JSON (" + e.what() +
                         "); give --restart (or remove " + partial_.string() + ") to start over");
    }
    if (earlier != fingerprint_) {
      throw MetricsError(
          partial_.string() + " holds an unfinished run of a different command (it differs in: " +
          fingerprint_difference(earlier, fingerprint_) +
          "); run that command again to resume it, or give --restart to discard it and start "
          "over");
    }
    try {
      load_previous();
    } catch (const MetricsError& e) {
      // A damaged journal (two runs into one OUTDIR, a crash mid-write) is not resumable.
      throw MetricsError(std::string(e.what()) + " (give --restart to discard the unfinished run)");
    }
  } else {
    fs::create_directories(partial_, ec);
    if (ec) throw io::IoError(partial_.string(), "cannot create folder: " + ec.message());
    // A half-written journal of a run that never wrote run.json is not ours to resume.
    fs::remove(partial_ / kJournal, ec);
    io::write_file_atomically(run_file, fingerprint_.dump(1) + "\n");
  }
}

RunJournal::~RunJournal() = default;

void RunJournal::load_previous() {
  const fs::path journal = partial_ / kJournal;
  std::error_code ec;
  std::size_t max_batch = 0;
  if (fs::exists(journal, ec)) {
    // A run killed while appending leaves a torn last line: complete_lines drops it.
    const std::vector<std::string> lines = complete_lines(journal);
    std::string unchanged;  // the journal without the lines of changed frames
    for (std::size_t line_no = 1; line_no <= lines.size(); ++line_no) {
      const std::string& line = lines[line_no - 1];
      if (line.empty()) continue;
      const std::string where = journal.string() + ":" + std::to_string(line_no);
      nlohmann::json j;
      try {
        j = nlohmann::json::parse(line);
      } catch (const nlohmann::json::exception& e) {
        throw MetricsError(where + ": not a JSON object (" + e.what() + "); remove " +
                           partial_.string() + " to start over");
      }
      Entry entry;
      try {
        entry.batch = j.at("batch").get<std::size_t>();
        entry.predictions = j.at("predictions").get<std::vector<std::size_t>>();
      } catch (const nlohmann::json::exception& e) {
        throw MetricsError(where + ": bad batch fields (" + e.what() + ")");
      }
      entry.frame = frame_results_from_json(j.contains("frame") ? j["frame"] : nlohmann::json(),
                                            options_.methods, options_.bins, where);
      if (j.contains("inputs") && j["inputs"].is_string()) entry.inputs = j["inputs"];
      if (options_.input_fingerprint &&
          entry.inputs != options_.input_fingerprint(entry.frame.frame_id)) {
        changed_.push_back(entry.frame.frame_id);
        continue;
      }
      unchanged.append(line).append(1, '\n');
      for (std::size_t k : entry.predictions) {
        if (k >= options_.methods || !kept_[k])
          throw MetricsError(where + ": prediction of method index " + std::to_string(k) +
                             " is not one this run keeps");
      }
      if (entry.batch > 0 && !fs::exists(batch_path(partial_, entry.batch), ec))
        throw MetricsError(where + ": its predictions file " +
                           batch_path(partial_, entry.batch).string() + " is missing");
      if (previous_.count(entry.frame.frame_id))
        throw MetricsError(where + ": frame " + entry.frame.frame_id + " is listed twice");
      max_batch = std::max(max_batch, entry.batch);
      previous_.emplace(entry.frame.frame_id, entry.frame);
      entries_.push_back(std::move(entry));
    }
    // Rewritten so that the frames scored again are not listed twice at the next resume.
    if (!changed_.empty()) io::write_file_atomically(journal, unchanged);
  }
  // Batches written after the last journal line (killed in between) are not referenced: drop.
  for (const auto& file : fs::directory_iterator(partial_, ec)) {
    const std::size_t n = batch_number(file.path());
    if (n > max_batch) fs::remove(file.path(), ec);
  }
  next_batch_ = max_batch + 1;
}

void RunJournal::add(const FrameResults& frame, const std::vector<cv::Mat>& predictions) {
  const std::size_t index = entries_.size();
  entries_.push_back(
      {frame,
       0,
       {},
       options_.input_fingerprint ? options_.input_fingerprint(frame.frame_id) : std::string()});
  pending_.push_back(index);
  for (std::size_t k = 0; k < options_.methods && k < predictions.size(); ++k) {
    if (kept_[k] && !predictions[k].empty()) {
      pending_predictions_[index * options_.methods + k] = predictions[k];
      entries_[index].predictions.push_back(k);
    }
  }
  const double since =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - last_batch_).count();
  if (pending_.size() >= options_.batch_frames || since >= options_.batch_seconds) write_batch();
}

void RunJournal::write_batch() {
  last_batch_ = std::chrono::steady_clock::now();
  if (pending_.empty()) return;
  if (!pending_predictions_.empty()) {
    const std::size_t batch = next_batch_++;
    io::PredictionStoreWriter writer(batch_path(partial_, batch));
    writer.set_methods(options_.kept_methods);
    for (std::size_t index : pending_) {
      Entry& e = entries_[index];
      e.batch = batch;
      for (std::size_t k : e.predictions) {
        writer.write(options_.method_names[k] + "/" + e.frame.frame_id,
                     pending_predictions_.at(index * options_.methods + k));
      }
    }
    writer.finish();
  }
  std::string lines;
  for (std::size_t index : pending_) {
    const Entry& e = entries_[index];
    nlohmann::json line{
        {"batch", e.batch}, {"predictions", e.predictions}, {"frame", to_json(e.frame)}};
    if (!e.inputs.empty()) line["inputs"] = e.inputs;
    lines += line.dump();
    lines += '\n';
  }
  append_durably(partial_ / kJournal, lines);
  pending_.clear();
  pending_predictions_.clear();
}

void RunJournal::finish(const RunDescription& run) {
  write_batch();
  std::vector<const Entry*> order;
  for (const Entry& e : entries_) order.push_back(&e);
  std::sort(order.begin(), order.end(),
            [](const Entry* a, const Entry* b) { return a->frame.position < b->frame.position; });

  if (!options_.kept_methods.empty()) {
    io::PredictionStoreWriter writer(out_dir_ / "predictions.h5");
    writer.set_methods(options_.kept_methods);
    // Batches hold consecutive positions, so only the current batch's files are kept open.
    std::map<std::size_t, std::unique_ptr<io::PredictionSource>> sources;  // by method
    std::size_t open_batch = 0;
    for (const Entry* e : order) {
      if (e->batch != open_batch) {
        sources.clear();
        open_batch = e->batch;
      }
      for (std::size_t k : e->predictions) {
        auto& source = sources[k];
        if (!source) {
          source =
              io::PredictionSource::open(batch_path(partial_, e->batch), options_.method_names[k]);
        }
        writer.write(options_.method_names[k] + "/" + e->frame.frame_id,
                     source->read(e->frame.frame_id));
      }
    }
    writer.finish();
  }

  std::vector<const FrameResults*> frames;
  for (const Entry* e : order) frames.push_back(&e->frame);
  if (to_json(run.fingerprint) != fingerprint_)
    throw MetricsError("run journal: finished with another fingerprint than it was opened with");
  write_run_record(out_dir_, std::move(frames), run);
}

void RunJournal::close() {
  std::error_code ec;
  fs::remove_all(partial_, ec);
  if (ec) throw io::IoError(partial_.string(), "cannot remove: " + ec.message());
}

}  // namespace hdc::runs
