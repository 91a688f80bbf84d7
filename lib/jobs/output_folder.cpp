#include "jobs/output_folder.h"

#include <algorithm>
#include <system_error>

#include "core/atomic_file.h"
#include "core/directory_lock.h"
#include "core/file_error.h"
#include "jobs/error.h"
#include "jobs/run_outputs.h"
#include "runs/run_journal.h"

namespace hdc::jobs {
namespace fs = std::filesystem;
namespace {

constexpr const char* kWriting = ".hdc-writing.json";
constexpr const char* kJournal = ".hdc-partial";

// {kind, fingerprint} of a JSON file, or nullopt where it is missing or unreadable.
struct Recorded {
  std::string kind;
  nlohmann::json fingerprint;
};

std::optional<Recorded> read_recorded(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return std::nullopt;
  try {
    const nlohmann::json j = nlohmann::json::parse(core::read_file(file));
    return Recorded{j.at("kind").get<std::string>(), j.at("fingerprint")};
  } catch (const std::exception&) {
    return Recorded{"unreadable", nullptr};
  }
}

// "a/b" for a path inside the folder.
std::string generic(const fs::path& relative) { return relative.generic_string(); }

// Every run output in the folder (jobs/run_outputs.h), relative paths sorted.
std::vector<fs::path> outputs_in(const fs::path& dir) {
  std::vector<fs::path> found;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const fs::path name = entry.path().filename();
    if (entry.is_directory(ec) && !entry.is_symlink(ec)) {
      for (const auto& inner : fs::directory_iterator(entry.path(), ec))
        if (inner.is_regular_file(ec) && is_run_output(name / inner.path().filename()))
          found.push_back(name / inner.path().filename());
    } else if (entry.is_regular_file(ec) && is_run_output(name)) {
      found.push_back(name);
    }
  }
  std::sort(found.begin(), found.end());
  return found;
}

void remove_file(const fs::path& file) {
  std::error_code ec;
  if (!fs::remove(file, ec) && ec)
    throw JobError(file.string() + ": cannot remove (" + ec.message() + ")");
}

}  // namespace

nlohmann::json to_json(const CompletionMarker& marker) {
  nlohmann::json files = nlohmann::json::array();
  for (const auto& f : marker.files) files.push_back({{"path", f.path}, {"bytes", f.bytes}});
  return {{"kind", marker.kind}, {"fingerprint", marker.fingerprint}, {"files", files}};
}

CompletionMarker completion_marker_from_json(const nlohmann::json& j, const std::string& where) {
  CompletionMarker m;
  try {
    m.kind = j.at("kind").get<std::string>();
    m.fingerprint = j.at("fingerprint");
    for (const auto& f : j.at("files"))
      m.files.push_back({f.at("path").get<std::string>(), f.at("bytes").get<std::uintmax_t>()});
  } catch (const nlohmann::json::exception& e) {
    throw JobError(where + ": not a completion marker (" + e.what() + ")");
  }
  return m;
}

std::optional<CompletionMarker> read_completion(const fs::path& dir, std::string* why) {
  const auto fail = [why](std::string text) -> std::optional<CompletionMarker> {
    if (why) *why = std::move(text);
    return std::nullopt;
  };
  const fs::path file = dir / kCompletionMarker;
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return fail(std::string(kCompletionMarker) + " is missing");
  CompletionMarker marker;
  try {
    marker =
        completion_marker_from_json(nlohmann::json::parse(core::read_file(file)), file.string());
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  for (const auto& f : marker.files) {
    const fs::path listed = dir / f.path;
    const std::uintmax_t bytes = fs::file_size(listed, ec);
    if (ec) return fail(f.path + ", listed in " + kCompletionMarker + ", is missing");
    if (bytes != f.bytes)
      return fail(f.path + " has " + std::to_string(bytes) + " bytes, " + kCompletionMarker +
                  " lists " + std::to_string(f.bytes));
  }
  return marker;
}

CompletionMarker require_complete(const fs::path& dir, std::string_view use) {
  std::string why;
  std::optional<CompletionMarker> marker = read_completion(dir, &why);
  if (marker) return *marker;
  std::error_code ec;
  std::string state;
  if (fs::exists(dir / kJournal, ec) || fs::exists(dir / kWriting, ec))
    state =
        "the run writing it was interrupted or is still running; run its command again "
        "(it resumes where it stopped) to finish it";
  else
    state =
        "it is not the output folder of a finished hdc-eval run (or one from before "
        "complete.json was written); run the command that made it again to finish it";
  throw JobError(std::string(use) + " " + dir.string() + ": not a complete output folder (" + why +
                 "): " + state);
}

OutputFolder::OutputFolder(fs::path dir, std::string option)
    : dir_(std::move(dir)), option_(std::move(option)) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec)
    throw JobError(option_ + " " + dir_.string() + ": cannot create folder (" + ec.message() + ")");
  try {
    lock_ = std::make_unique<core::DirectoryLock>(dir_);
  } catch (const core::FileError& e) {
    throw JobError(option_ + " " + e.file() + ": " + e.problem() +
                   "; wait for the other hdc-eval run to end or choose another folder");
  }
}

OutputFolder::~OutputFolder() = default;

void OutputFolder::claim(std::string kind, nlohmann::json fingerprint,
                         const ClaimOptions& options) {
  kind_ = std::move(kind);
  fingerprint_ = std::move(fingerprint);
  claimed_ = true;
  if (options.restart) {
    std::error_code ec;
    fs::remove_all(dir_ / kJournal, ec);
    if (ec) throw JobError((dir_ / kJournal).string() + ": cannot remove (" + ec.message() + ")");
    remove_file(dir_ / kCompletionMarker);
    remove_file(dir_ / kWriting);
    remove_run_outputs(dir_);
    return;
  }
  const std::string where = option_ + " " + dir_.string();
  const std::string choose = "; give " + options.restart_hint +
                             " to replace it (the files the earlier run wrote are removed "
                             "first; other files are kept), or choose another folder";
  std::optional<Recorded> recorded = read_recorded(dir_ / kCompletionMarker);
  const bool complete = recorded.has_value();
  if (!recorded) recorded = read_recorded(dir_ / kWriting);
  if (recorded) {
    const std::string what = complete ? "the finished result" : "the unfinished result";
    if (recorded->kind != kind_)
      throw JobError(where + " holds " + what + " of another job (" + recorded->kind +
                     ", this is " + kind_ + ")" + choose);
    if (recorded->fingerprint != fingerprint_)
      throw JobError(where + " holds " + what + " of a different command (it differs in: " +
                     runs::fingerprint_difference(recorded->fingerprint, fingerprint_) + ")" +
                     choose);
    if (complete && !options.same_may_replace)
      throw JobError(where + " already holds a finished result" + choose);
    return;
  }
  std::error_code ec;
  if (fs::exists(dir_ / kJournal, ec)) return;  // the job's journal checks its own fingerprint
  const std::vector<fs::path> found = outputs_in(dir_);
  if (!found.empty())
    throw JobError(where + " holds " + generic(found.front()) +
                   " and other outputs of a run that did not finish, or of an older hdc-eval "
                   "(no " +
                   kCompletionMarker + ")" + choose);
}

void OutputFolder::begin_outputs() {
  if (!claimed_) throw JobError("output folder " + dir_.string() + ": begin_outputs before claim");
  remove_file(dir_ / kCompletionMarker);
  try {
    core::write_file_atomically(
        dir_ / kWriting,
        nlohmann::json{{"kind", kind_}, {"fingerprint", fingerprint_}}.dump(1) + "\n");
  } catch (const core::FileError& e) {
    throw JobError(e.what());
  }
  remove_run_outputs(dir_);
}

CompletionMarker OutputFolder::mark_complete() {
  CompletionMarker marker;
  marker.kind = kind_;
  marker.fingerprint = fingerprint_;
  std::error_code ec;
  for (const fs::path& relative : outputs_in(dir_)) {
    const std::uintmax_t bytes = fs::file_size(dir_ / relative, ec);
    if (ec)
      throw JobError((dir_ / relative).string() + ": cannot read its size (" + ec.message() + ")");
    marker.files.push_back({generic(relative), bytes});
  }
  try {
    core::write_file_atomically(dir_ / kCompletionMarker, to_json(marker).dump(1) + "\n");
  } catch (const core::FileError& e) {
    throw JobError(e.what());
  }
  remove_file(dir_ / kWriting);
  return marker;
}

}  // namespace hdc::jobs
