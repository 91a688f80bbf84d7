// The files a run of the main job (or `merge`) writes into its OUTDIR, by name: the metrics
// contract, predictions.h5, the report files and the error maps (docs/formats.md). A run that
// replaces an earlier result in the same folder removes them first, so that a completed OUTDIR
// holds the files of one run only: a file left from a run with other methods or with
// a report would otherwise sit beside the new result and, for error maps, be embedded in the new
// report. Only these names are touched; any other file in OUTDIR is the user's and is kept.
#pragma once

#include <cstddef>
#include <filesystem>

namespace hdc::jobs {

// True when `relative` (a path inside OUTDIR, e.g. "summary.json" or "error_maps/raw__a.png")
// is one a run writes. `.hdc-partial/` (the journal, runs/run_journal.h) is not among them.
bool is_run_output(const std::filesystem::path& relative);

// Removes every run output in `out` (and error_maps/ itself when nothing else is left in it),
// and the temporary files killed writers left of them (io/stale_temp_files.h). Returns how many
// run outputs were removed. Throws JobError naming a file that cannot be removed.
std::size_t remove_run_outputs(const std::filesystem::path& out);

}  // namespace hdc::jobs
