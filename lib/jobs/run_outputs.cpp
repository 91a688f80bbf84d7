#include "jobs/run_outputs.h"

#include <algorithm>
#include <array>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "io/stale_temp_files.h"
#include "jobs/error.h"

namespace hdc::jobs {
namespace fs = std::filesystem;
namespace {

// The fixed names: runs/output_writer.h, runs/run_journal.h (finish), reports/report.h
// (write_report) and calib/alignment_report.h with jobs/alignment_run.h (align). The test
// EveryFileARunWritesIsARunOutput keeps the lists complete.
constexpr std::array<std::string_view, 32> kFiles = {
    "summary.json",         "per_frame.csv",
    "summary.csv",          "frames.csv",
    "frame_scores.jsonl",   "run.json",
    "predictions.h5",       "report.html",
    "table_main.csv",       "table_main.md",
    "table_main.tex",       "table_main.html",
    "table_ablation.csv",   "table_ablation.md",
    "table_ablation.tex",   "table_ablation.html",
    "intervals.csv",        "paired_differences.csv",
    "breakdown_camera.csv", "breakdown_scene_type.csv",
    "depth_bins.csv",       "accounting.csv",
    "table_extra.csv",      "breakdown_known_novel.csv",
    "breakdown_object.csv", "alignment.csv",
    "alignment.json",       "flagged.txt",
    "alignment.html",       "alignment_frames.jsonl",
    "alignment_run.json",   "complete.json"};

// reports/report_plots.h: plot_<kind>_<run or metric>.svg.
constexpr std::array<std::string_view, 4> kPlotKinds = {
    "plot_depth_bins_", "plot_delta_curve_", "plot_rmse_distribution_", "plot_ablation_"};

bool is_plot(std::string_view name) {
  if (!name.ends_with(".svg")) return false;
  for (std::string_view kind : kPlotKinds)
    if (name.starts_with(kind) && name.size() > kind.size() + 4) return true;
  return false;
}

// reports/error_map.h: "<method>__<frame id>.png".
bool is_error_map(std::string_view name) {
  const std::size_t split = name.find("__");
  return name.ends_with(".png") && split != std::string_view::npos && split > 0 &&
         split + 2 < name.size() - 4;
}

// calib/alignment_report.h: overlays/<frame id>.png.
bool is_overlay(std::string_view name) { return name.ends_with(".png") && name.size() > 4; }

// The subfolders a run writes, each with the files in it that are the run's.
constexpr std::array<std::string_view, 2> kFolders = {"error_maps", "overlays"};

}  // namespace

bool is_run_output(const fs::path& relative) {
  const fs::path normal = relative.lexically_normal();
  std::vector<std::string> parts;
  for (const fs::path& p : normal) parts.push_back(p.string());
  if (parts.size() == 2 && parts[0] == "error_maps") return is_error_map(parts[1]);
  if (parts.size() == 2 && parts[0] == "overlays") return is_overlay(parts[1]);
  if (parts.size() != 1) return false;
  const std::string& name = parts[0];
  if (is_plot(name)) return true;
  for (std::string_view f : kFiles)
    if (name == f) return true;
  return false;  // the subfolders themselves included: removed only once emptied
}

std::size_t remove_run_outputs(const fs::path& out) {
  std::vector<fs::path> doomed;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(out, ec)) {
    const fs::path name = entry.path().filename();
    const bool folder =
        std::find(kFolders.begin(), kFolders.end(), name.string()) != kFolders.end();
    if (folder && entry.is_directory(ec) && !entry.is_symlink(ec)) {
      for (const auto& map : fs::directory_iterator(entry.path(), ec))
        if (map.is_regular_file(ec) && is_run_output(name / map.path().filename()))
          doomed.push_back(map.path());
    } else if (entry.is_regular_file(ec) && is_run_output(name)) {
      doomed.push_back(entry.path());
    }
  }
  for (const fs::path& file : doomed) {
    if (!fs::remove(file, ec) && ec)
      throw JobError(file.string() + ": cannot remove the earlier run's file (" + ec.message() +
                     ")");
  }
  // Half-written temporaries of killed writers of these files (a live run's are kept).
  for (std::string_view f : kFiles) io::remove_stale_temp_files(out / std::string(f));
  // rmdir only: a folder still holding the user's files stays.
  for (std::string_view folder : kFolders) {
    const fs::path sub = out / std::string(folder);
    std::error_code rm;
    if (fs::is_directory(sub, rm) && !fs::is_symlink(sub, rm) && fs::is_empty(sub, rm) && !rm)
      fs::remove(sub, rm);
  }
  return doomed.size();
}

}  // namespace hdc::jobs
