// The one life cycle of an output folder (OUTDIR), for every job that writes one: the main job,
// merge, ablate, compare, `report --out`, align and the Python Evaluator.
//
//   OutputFolder folder(out);             // creates and locks OUTDIR (one writer at a time)
//   folder.claim(kind, fingerprint, ...); // the same run may go on; another is refused
//   folder.begin_outputs();               // the marker goes first, then the earlier run's files
//   ... write the outputs ...
//   folder.mark_complete();               // complete.json, last
//
// complete.json is the marker that means "complete" (as SQLite's commit record): it is written
// only after every output is on disk (core/atomic_file.h flushes each file), and lists each
// output with its size. A folder without it, or whose listed files are missing or of another
// size, is not complete, whatever else it holds. While the outputs are written,
// `.hdc-writing.json` records which run writes them, so a killed write is recognised (and
// finished by the same command) rather than taken for a foreign folder.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace hdc::core {
class DirectoryLock;
}

namespace hdc::jobs {

inline constexpr const char* kCompletionMarker = "complete.json";

// What a folder holds (CompletionMarker::kind): an evaluation (the main job, merge, ablate,
// compare, the Python Evaluator), an alignment check (align and its merge), or a report of other
// folders (`report --out`).
inline constexpr const char* kEvaluationKind = "evaluation";
inline constexpr const char* kAlignmentKind = "alignment";
inline constexpr const char* kReportKind = "report";

// What complete.json holds (docs/formats.md).
struct CompletionMarker {
  std::string kind;            // "evaluation" | "alignment" | "report"
  nlohmann::json fingerprint;  // what decides the result (run.json's fingerprint, ...)
  struct File {
    std::string path;  // relative to the folder, '/'-separated
    std::uintmax_t bytes = 0;
  };
  std::vector<File> files;  // every output of the run, sorted by path
};

nlohmann::json to_json(const CompletionMarker& marker);
// Throws JobError naming `where` and the field at fault.
CompletionMarker completion_marker_from_json(const nlohmann::json& j, const std::string& where);

// The marker of `dir` when the folder is complete (marker readable, every listed file there
// with its size); otherwise nullopt, and `why` (if given) says what is missing.
std::optional<CompletionMarker> read_completion(const std::filesystem::path& dir,
                                                std::string* why = nullptr);

// As read_completion, but an incomplete folder is a JobError naming it, what is missing and how
// to finish it (`use` says who asked, e.g. "report --from").
CompletionMarker require_complete(const std::filesystem::path& dir, std::string_view use);

class OutputFolder {
 public:
  // Creates `dir` where missing and locks it for this object's life (core/directory_lock.h).
  // Throws JobError naming `option` and the folder when another run holds it.
  explicit OutputFolder(std::filesystem::path dir, std::string option = "--out");
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  const std::filesystem::path& path() const { return dir_; }

  struct ClaimOptions {
    bool restart = false;  // discard whatever an earlier run left (its outputs, its journal)
    // The same fingerprint may replace a complete result (a job that rewrites it, e.g. with a
    // report added); false for writers whose fingerprint does not cover their whole input
    // (the Python Evaluator): then any earlier result is refused.
    bool same_may_replace = true;
    std::string restart_hint = "--restart";  // how the user asks for `restart`
  };
  // Makes the folder this run's. With `restart`, removes the earlier run's outputs, marker and
  // journal (.hdc-partial/). Otherwise a folder holding a result (complete, or being written)
  // of another kind or fingerprint is refused (JobError naming what differs and the hint), as
  // is one holding outputs that no marker explains (an older or foreign run); an unfinished
  // journal is left to the job's own journal, which checks its fingerprint.
  void claim(std::string kind, nlohmann::json fingerprint, const ClaimOptions& options);
  // Starts the final writes: removes complete.json first (from here on the folder is not
  // complete), records the writer in .hdc-writing.json, then removes every earlier output
  // (jobs/run_outputs.h). Call after claim().
  void begin_outputs();
  // Writes complete.json listing the outputs now in the folder, last; removes .hdc-writing.json.
  // Returns the marker.
  CompletionMarker mark_complete();

 private:
  std::filesystem::path dir_;
  std::string option_;
  std::unique_ptr<core::DirectoryLock> lock_;
  std::string kind_;
  nlohmann::json fingerprint_;
  bool claimed_ = false;
};

}  // namespace hdc::jobs
