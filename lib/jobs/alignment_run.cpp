#include "jobs/alignment_run.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <system_error>
#include <vector>

#include "calib/alignment_json.h"
#include "core/atomic_file.h"
#include "core/build_info.h"
#include "core/file_error.h"
#include "core/for_each_frame.h"
#include "io/path_checks.h"
#include "jobs/error.h"
#include "jobs/frame_journal.h"
#include "jobs/input_changes.h"
#include "jobs/output_folder.h"
#include "jobs/shards.h"
#include "runs/provenance.h"
#include "runs/run_journal.h"
#include "runs/run_record.h"

namespace hdc::jobs {
namespace fs = std::filesystem;
namespace {

constexpr const char* kFramesFile = "alignment_frames.jsonl";
constexpr const char* kRunFile = "alignment_run.json";

// One checked (or skipped) frame: a line of alignment_frames.jsonl.
struct Entry {
  std::size_t position = 0;  // in the dataset (all shards)
  std::string frame_id;
  std::optional<calib::FrameAlignment> alignment;  // absent: skipped
  io::Intrinsics intrinsics;
  std::string skipped;  // the error that made the frame unreadable
};

nlohmann::json to_json(const Entry& e) {
  nlohmann::json j = {{"position", e.position}, {"frame_id", e.frame_id}};
  if (e.alignment) {
    j["alignment"] = calib::to_json(*e.alignment);
    j["intrinsics"] = calib::to_json(e.intrinsics);
  } else {
    j["skipped"] = e.skipped;
  }
  return j;
}

Entry entry_from_json(const nlohmann::json& j, const std::string& where) {
  Entry e;
  try {
    e.position = j.at("position").get<std::size_t>();
    e.frame_id = j.at("frame_id").get<std::string>();
    if (j.contains("skipped")) {
      e.skipped = j.at("skipped").get<std::string>();
    } else {
      e.alignment = calib::frame_alignment_from_json(j.at("alignment"), where);
      e.intrinsics = calib::intrinsics_from_json(j.at("intrinsics"), where);
    }
  } catch (const nlohmann::json::exception& e) {
    throw JobError(where + ": not a frame of an alignment run (" + e.what() + ")");
  }
  return e;
}

nlohmann::json fingerprint_of(const AlignmentRunOptions& args) {
  return {{"dataset", runs::dataset_selection_json(args.dataset)},
          {"checks", calib::alignment_options_json(args.checks)},
          {"max_overlays", args.max_overlays},
          {"on_error", args.on_error == io::OnError::kSkip ? "skip" : "fail"},
          {"shard", {{"index", args.shard_index + 1}, {"count", args.shard_count}}}};
}

// The report from the entries (sorted by position): frames, intrinsics consistency in dataset
// order, skipped frames by id. Built from the JSON form of every frame, so a resumed or merged
// run rebuilds exactly what an uninterrupted one writes.
calib::AlignmentReport build_report(const std::vector<Entry>& entries, const std::string& dataset,
                                    const std::string& root,
                                    const calib::AlignmentOptions& checks) {
  calib::AlignmentReport report;
  report.dataset = dataset;
  report.root = root;
  report.options = checks;
  calib::IntrinsicsConsistency consistency(checks.intrinsics);
  std::vector<std::pair<std::string, std::string>> skipped;
  for (const Entry& e : entries) {
    if (!e.alignment) {
      skipped.emplace_back(e.frame_id, e.skipped);
      continue;
    }
    consistency.add(e.alignment->frame_id, e.alignment->camera, e.intrinsics);
    report.frames.push_back(*e.alignment);
  }
  std::sort(skipped.begin(), skipped.end());
  report.skipped = std::move(skipped);
  report.consistency = consistency.findings();
  report.intrinsics_by_camera = consistency.variants();
  return report;
}

// Indices into report.frames of the first `max` flagged frames (dataset order).
std::vector<std::size_t> overlay_frames(const calib::AlignmentReport& report, int max) {
  std::vector<std::size_t> flagged;
  for (std::size_t i = 0; i < report.frames.size(); ++i)
    if (report.frames[i].status == calib::CheckStatus::flagged &&
        static_cast<int>(flagged.size()) < max)
      flagged.push_back(i);
  return flagged;
}

void count(AlignmentRunResult& result) {
  for (const auto& f : result.report.frames) {
    ++result.by_status[static_cast<int>(f.status)];
    result.units_errors += f.depth.units.finding ? 1 : 0;
  }
  result.skipped = result.report.skipped.size();
}

// alignment_frames.jsonl, alignment_run.json and the report files; overlays already written.
void write_outputs(const fs::path& out, const std::vector<Entry>& entries,
                   const calib::AlignmentReport& report, nlohmann::json run) {
  std::string lines;
  for (const Entry& e : entries) lines += to_json(e).dump() + "\n";
  try {
    core::write_file_atomically(out / kFramesFile, lines);
    core::write_file_atomically(out / kRunFile, run.dump(1) + "\n");
  } catch (const core::FileError& e) {
    throw JobError(e.what());
  }
  calib::write_alignment_report(report, out);
}

nlohmann::json provenance(const std::string& command) {
  return {{"hdc_eval_version", core::hdc_eval_version()},
          {"git_commit", core::git_commit()},
          {"command", command},
          {"date", runs::utc_timestamp()}};
}

std::vector<Entry> read_entries(const fs::path& file) {
  std::vector<Entry> entries;
  std::string text;
  try {
    text = core::read_file(file);
  } catch (const core::FileError& e) {
    throw JobError(e.what());
  }
  std::size_t begin = 0, line = 0;
  while (begin < text.size()) {
    const std::size_t end = std::min(text.find('\n', begin), text.size());
    ++line;
    const std::string where = file.string() + ":" + std::to_string(line);
    const std::string content = text.substr(begin, end - begin);
    begin = end + 1;
    if (content.empty()) continue;
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(content);
    } catch (const nlohmann::json::exception& e) {
      throw JobError(where + ": not JSON (" + e.what() + ")");
    }
    entries.push_back(entry_from_json(j, where));
  }
  return entries;
}

}  // namespace

std::string AlignmentRunOptions::invalid_reason() const {
  if (out.empty()) return "--out is required";
  const auto& t = checks.thresholds;
  for (const auto& [name, value] :
       {std::pair<const char*, double>{"--threshold-rot-deg", t.rot_deg},
        {"--threshold-trans-mm", t.trans_mm},
        {"--threshold-scale", t.scale},
        {"--threshold-px", t.px}}) {
    if (!(std::isfinite(value) && value > 0.0))
      return std::string(name) + ": expected a positive number";
  }
  if (threads < 0) return "--threads: expected 0 (all cores) or more";
  if (max_overlays < 0) return "--max-overlays: expected 0 or more";
  if (shard_count < 1 || shard_index >= shard_count)
    return "--shard " + std::to_string(shard_index + 1) + "/" + std::to_string(shard_count) +
           ": expected K/N with 1 <= K <= N";
  if (!std::isfinite(checkpoint_seconds) || checkpoint_seconds < 0.0)
    return "--checkpoint-seconds must be a number >= 0";
  if (const std::string reason = checks.invalid_reason(); !reason.empty())
    return "alignment option " + reason;
  return {};
}

AlignmentRunResult run_alignment(const AlignmentRunOptions& args) {
  if (const std::string reason = args.invalid_reason(); !reason.empty()) throw JobError(reason);
  io::require_utf8_path(args.out, "--out");  // JSON outputs hold UTF-8
  const auto notice = [&args](const std::string& text) {
    if (args.notice) args.notice(text);
  };
  const std::unique_ptr<io::Dataset> dataset = io::open_dataset(args.dataset);
  const std::size_t n = dataset->size();
  const nlohmann::json fingerprint = fingerprint_of(args);

  AlignmentRunResult result;
  if (!args.restart) {
    const std::optional<CompletionMarker> marker = read_completion(args.out);
    std::error_code ec;
    if (marker && marker->kind == kAlignmentKind && marker->fingerprint == fingerprint &&
        !fs::exists(args.out / ".hdc-partial", ec)) {
      const auto finished = fs::last_write_time(args.out / kCompletionMarker, ec);
      if (!ec && !inputs_modified_since(*dataset, {}, finished)) {
        notice(args.out.string() +
               " already holds the finished result of this command; nothing to do (--restart "
               "computes it again)");
        result.already_finished = true;
        return result;
      }
    }
  }
  OutputFolder folder(args.out);
  folder.claim(kAlignmentKind, fingerprint, {.restart = args.restart});
  FrameJournal journal(args.out, fingerprint, kFramesFile, args.checkpoint_seconds);

  // This shard's frames; those the interrupted run finished are taken as they are.
  std::map<std::size_t, Entry> done;
  for (std::size_t i = 0; i < journal.previous().size(); ++i) {
    Entry e =
        entry_from_json(journal.previous()[i], (args.out / ".hdc-partial" / kFramesFile).string() +
                                                   ":" + std::to_string(i + 1));
    if (e.position >= n || e.position % args.shard_count != args.shard_index ||
        dataset->record(e.position).id != e.frame_id)
      throw JobError((args.out / ".hdc-partial" / kFramesFile).string() + ": frame " + e.frame_id +
                     " is not at position " + std::to_string(e.position) +
                     " of this run's selection; give --restart to start over");
    done.emplace(e.position, std::move(e));
  }
  result.resumed_frames = done.size();
  if (!done.empty())
    notice("resuming the unfinished run in " + args.out.string() + ": " +
           std::to_string(done.size()) + " frame(s) already done");
  std::vector<std::size_t> todo;
  std::size_t total = 0;
  for (std::size_t p = args.shard_index; p < n; p += args.shard_count) {
    ++total;
    if (!done.count(p)) todo.push_back(p);
  }

  std::mutex progress_mutex;
  std::size_t finished = done.size();
  const auto start = std::chrono::steady_clock::now();
  auto last_report = start - std::chrono::hours(1);
  const auto report_progress = [&](bool force) {
    if (!args.progress) return;
    const auto now = std::chrono::steady_clock::now();
    if (!force &&
        std::chrono::duration<double>(now - last_report).count() < args.progress_interval_seconds)
      return;
    last_report = now;
    args.progress(
        {finished, done.size(), total, std::chrono::duration<double>(now - start).count()});
  };
  report_progress(true);
  core::for_each_frame(todo.size(), args.threads, [&](std::size_t k) {
    const std::size_t p = todo[k];
    io::SkipLog skips;
    const std::optional<io::Frame> frame = io::load_frame(*dataset, p, args.on_error, &skips);
    Entry e;
    e.position = p;
    e.frame_id = dataset->record(p).id;
    if (frame) {
      e.alignment = calib::check_frame(*frame, args.checks);
      e.intrinsics = frame->intrinsics;
    } else {
      e.skipped = skips.entries().front().message;
    }
    journal.add(to_json(e));
    std::lock_guard<std::mutex> lock(progress_mutex);
    ++finished;
    report_progress(false);
  });
  journal.flush();
  report_progress(true);
  if (args.progress_done) args.progress_done();

  // Every frame through its JSON form, as the journal holds it: a resumed run and a merge build
  // the report from exactly what an uninterrupted run builds it from.
  std::vector<Entry> entries;
  {
    std::map<std::size_t, Entry> all;
    for (Entry& e : read_entries(args.out / ".hdc-partial" / kFramesFile))
      all.insert_or_assign(e.position, std::move(e));
    for (auto& [p, e] : all) entries.push_back(std::move(e));
  }
  if (entries.size() != total)
    throw JobError("align: " + std::to_string(entries.size()) + " frames finished of " +
                   std::to_string(total) + " (the journal in " +
                   (args.out / ".hdc-partial").string() + " is damaged; give --restart)");

  AlignmentRunResult& r = result;
  r.report = build_report(entries, dataset->name(), fingerprint["dataset"]["root"], args.checks);
  folder.begin_outputs();
  // Overlays for the first flagged frames in dataset order (frames are decoded again: keeping
  // every frame's images in memory would not scale).
  const std::vector<std::size_t> flagged = overlay_frames(r.report, args.max_overlays);
  std::vector<std::string> overlay_paths(flagged.size());
  core::for_each_frame(flagged.size(), args.threads, [&](std::size_t k) {
    const calib::FrameAlignment& a = r.report.frames[flagged[k]];
    const io::Frame frame = dataset->load(a.frame_id);
    overlay_paths[k] = calib::write_overlay_png(
        args.out, a.frame_id, calib::render_alignment_overlay(frame, a, args.checks.edge_maps));
  });
  for (std::size_t k = 0; k < flagged.size(); ++k)
    r.report.overlays[r.report.frames[flagged[k]].frame_id] = overlay_paths[k];
  write_outputs(args.out, entries, r.report,
                {{"fingerprint", fingerprint},
                 {"selected", n},
                 {"frames", entries.size()},
                 {"merged_from", nlohmann::json::array()},
                 {"provenance", provenance(args.command)}});
  folder.mark_complete();
  journal.close();
  count(r);
  return result;
}

AlignmentRunResult run_alignment_merge(const std::vector<fs::path>& inputs, const fs::path& out,
                                       bool restart, const std::string& command) {
  if (inputs.empty()) throw JobError("merge: no shard OUTDIR given");
  io::require_utf8_path(out, "--out");
  struct Shard {
    fs::path dir;
    nlohmann::json run;
    nlohmann::json fingerprint;  // without its shard
    std::size_t index = 0, count = 0;
  };
  std::vector<Shard> shards;
  for (const fs::path& dir : inputs) {
    const CompletionMarker marker = require_complete(dir, "merge");
    if (marker.kind != kAlignmentKind)
      throw JobError("merge " + dir.string() + ": holds " + marker.kind +
                     " results, not an alignment check");
    Shard s;
    s.dir = dir;
    const fs::path file = dir / kRunFile;
    try {
      s.run = nlohmann::json::parse(core::read_file(file));
      s.fingerprint = s.run.at("fingerprint");
      s.index = s.fingerprint.at("shard").at("index").get<std::size_t>();
      s.count = s.fingerprint.at("shard").at("count").get<std::size_t>();
    } catch (const std::exception& e) {
      throw JobError(file.string() + ": not an alignment run description (" + e.what() + ")");
    }
    s.fingerprint.erase("shard");
    shards.push_back(std::move(s));
  }
  const Shard& first = shards.front();
  std::vector<ShardFolder> folders;
  for (const Shard& s : shards) {
    if (s.fingerprint != first.fingerprint || s.run["selected"] != first.run["selected"])
      throw JobError(s.dir.string() + " is not a shard of the same alignment run as " +
                     first.dir.string() + " (it differs in: " +
                     runs::fingerprint_difference(first.fingerprint, s.fingerprint) + ")");
    folders.push_back({s.dir, s.index, s.count});
  }
  check_shard_set(folders, out);

  std::map<std::size_t, std::pair<Entry, const Shard*>> all;
  for (const Shard& s : shards) {
    for (Entry& e : read_entries(s.dir / kFramesFile)) {
      if (e.position % s.count != s.index - 1)
        throw JobError((s.dir / kFramesFile).string() + ": frame " + e.frame_id +
                       " does not belong to shard " + std::to_string(s.index));
      const std::size_t p = e.position;
      if (!all.emplace(p, std::make_pair(std::move(e), &s)).second)
        throw JobError((s.dir / kFramesFile).string() + ": position " + std::to_string(p) +
                       " listed twice");
    }
  }
  const std::size_t selected = first.run.value("selected", std::size_t{0});
  if (all.size() != selected)
    throw JobError("the shards hold " + std::to_string(all.size()) + " frames, the selection has " +
                   std::to_string(selected));

  nlohmann::json fingerprint = first.fingerprint;
  fingerprint["shard"] = {{"index", 1}, {"count", 1}};
  std::vector<Entry> entries;
  std::map<std::string, const Shard*> owner;  // frame id -> the shard that checked it
  for (auto& [p, pair] : all) {
    owner[pair.first.frame_id] = pair.second;
    entries.push_back(std::move(pair.first));
  }
  const std::string where = (first.dir / kRunFile).string();
  const calib::AlignmentOptions checks =
      calib::alignment_options_from_json(fingerprint.at("checks"), where + ": checks");
  AlignmentRunResult result;
  result.shards = shards.size();
  try {
    result.report = build_report(entries, fingerprint.at("dataset").at("name"),
                                 fingerprint.at("dataset").at("root"), checks);
  } catch (const nlohmann::json::exception& e) {
    throw JobError(where + ": no dataset in its fingerprint (" + e.what() + ")");
  }

  OutputFolder folder(out);
  folder.claim(kAlignmentKind, fingerprint, {.restart = restart});
  folder.begin_outputs();
  // The single run's overlays are of its first flagged frames; each shard drew its own first
  // ones, which include every one of those it holds.
  for (std::size_t i : overlay_frames(result.report, fingerprint.value("max_overlays", 0))) {
    const std::string& id = result.report.frames[i].frame_id;
    const std::string relative = calib::overlay_path(id);
    try {
      core::write_file_atomically(out / relative, core::read_file(owner.at(id)->dir / relative));
    } catch (const core::FileError& e) {
      throw JobError(std::string("merge: overlay of frame ") + id + ": " + e.what());
    }
    result.report.overlays[id] = relative;
  }
  std::vector<std::string> merged_from;
  for (const Shard& s : shards)
    merged_from.push_back(fs::absolute(s.dir).lexically_normal().string());
  write_outputs(out, entries, result.report,
                {{"fingerprint", fingerprint},
                 {"selected", selected},
                 {"frames", entries.size()},
                 {"merged_from", merged_from},
                 {"provenance", provenance(command)}});
  folder.mark_complete();
  count(result);
  return result;
}

}  // namespace hdc::jobs
