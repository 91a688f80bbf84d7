#include "jobs/frame_journal.h"

#include <system_error>

#include "core/atomic_file.h"
#include "core/durable_lines.h"
#include "core/file_error.h"
#include "jobs/error.h"
#include "runs/run_journal.h"

namespace hdc::jobs {
namespace fs = std::filesystem;

FrameJournal::FrameJournal(fs::path out_dir, nlohmann::json fingerprint, std::string lines_file,
                           double flush_seconds, const std::string& restart_hint)
    : partial_(out_dir / ".hdc-partial"),
      lines_(partial_ / lines_file),
      flush_seconds_(flush_seconds),
      last_flush_(std::chrono::steady_clock::now()) {
  const fs::path run_file = partial_ / "run.json";
  std::error_code ec;
  try {
    if (fs::exists(run_file, ec)) {
      nlohmann::json earlier;
      try {
        earlier = nlohmann::json::parse(core::read_file(run_file));
      } catch (const nlohmann::json::exception& e) {
        throw JobError(run_file.string() + ": not JSON (" + e.what() + "); give " + restart_hint +
                       " to start over");
      }
      if (earlier != fingerprint)
        throw JobError(partial_.string() +
                       " holds an unfinished run of a different command (it differs in: " +
                       runs::fingerprint_difference(earlier, fingerprint) +
                       "); run that command again to resume it, or give " + restart_hint +
                       " to discard it and start over");
      const std::vector<std::string> lines = core::read_complete_lines(lines_);
      for (std::size_t i = 0; i < lines.size(); ++i) {
        if (lines[i].empty()) continue;
        try {
          previous_.push_back(nlohmann::json::parse(lines[i]));
        } catch (const nlohmann::json::exception& e) {
          throw JobError(lines_.string() + ":" + std::to_string(i + 1) + ": not JSON (" + e.what() +
                         "); give " + restart_hint + " to start over");
        }
      }
    } else {
      fs::create_directories(partial_, ec);
      if (ec) throw JobError(partial_.string() + ": cannot create folder (" + ec.message() + ")");
      // Lines of a run that never wrote run.json are not ours to resume.
      fs::remove(lines_, ec);
      core::write_file_atomically(run_file, fingerprint.dump(1) + "\n");
    }
  } catch (const core::FileError& e) {
    throw JobError(e.what());
  }
}

FrameJournal::~FrameJournal() = default;

void FrameJournal::add(const nlohmann::json& line) {
  std::lock_guard<std::mutex> lock(mutex_);
  pending_ += line.dump();
  pending_ += '\n';
  const double since =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - last_flush_).count();
  if (since >= flush_seconds_) flush_locked();
}

void FrameJournal::flush() {
  std::lock_guard<std::mutex> lock(mutex_);
  flush_locked();
}

void FrameJournal::flush_locked() {
  last_flush_ = std::chrono::steady_clock::now();
  if (pending_.empty()) return;
  try {
    core::append_lines_durably(lines_, pending_);
  } catch (const core::FileError& e) {
    throw JobError(e.what());
  }
  pending_.clear();
}

void FrameJournal::close() {
  std::error_code ec;
  fs::remove_all(partial_, ec);
  if (ec) throw JobError(partial_.string() + ": cannot remove (" + ec.message() + ")");
}

}  // namespace hdc::jobs
