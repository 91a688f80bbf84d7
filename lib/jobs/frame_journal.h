// The journal of a resumable per-frame job (align): while it runs, OUTDIR/.hdc-partial/ holds
// run.json (the fingerprint of the command) and one JSON line per finished frame, appended and
// flushed to disk in batches (core/durable_lines.h). A job killed at any point keeps every
// flushed frame; the same command run again finds them in previous() and computes only the
// rest. close() removes the folder once the job's outputs are complete.
#pragma once

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace hdc::jobs {

class FrameJournal {
 public:
  // Opens OUTDIR/.hdc-partial/ for the run `fingerprint` describes: an unfinished run with the
  // same fingerprint is resumed (its lines are in previous()); one with another fingerprint is
  // a JobError naming what differs and `restart_hint`. Lines are flushed at least every
  // `flush_seconds` (0: after every frame).
  FrameJournal(std::filesystem::path out_dir, nlohmann::json fingerprint, std::string lines_file,
               double flush_seconds, const std::string& restart_hint = "--restart");
  ~FrameJournal();
  FrameJournal(const FrameJournal&) = delete;
  FrameJournal& operator=(const FrameJournal&) = delete;

  // The lines the interrupted run finished, in the order they were written.
  const std::vector<nlohmann::json>& previous() const { return previous_; }

  // A newly finished frame's line; thread-safe. Flushes when a batch is due. Throws JobError.
  void add(const nlohmann::json& line);
  // Flushes the pending lines (call before writing the outputs).
  void flush();
  // Removes .hdc-partial/ (call once every output of the run is written).
  void close();

 private:
  void flush_locked();

  std::filesystem::path partial_;
  std::filesystem::path lines_;
  double flush_seconds_;
  std::vector<nlohmann::json> previous_;
  std::mutex mutex_;
  std::string pending_;
  std::chrono::steady_clock::time_point last_flush_;
};

}  // namespace hdc::jobs
