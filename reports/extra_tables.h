// The report's tables beyond the paper layout, read from each run's summary.json and
// per_frame.csv: accounting (frames in the selection, scored, empty mask, skipped with reasons,
// invalid predictions), the extra metrics (3D, normals, boundary; absent ones with their
// reason, never zeros), the scale/shift-aligned metrics beside the absolute ones, and the
// known-vs-novel-objects breakdown where the dataset defines it.
#pragma once

#include <string>
#include <vector>

#include "reports/eval_run.h"

namespace hdc::reports {

struct ExtraTables {
  std::string html;             // sections for report.html
  std::string accounting_csv;   // accounting.csv
  std::string extra_csv;        // table_extra.csv (only runs with extra metrics)
  std::string known_novel_csv;  // breakdown_known_novel.csv
};

// Known vs novel objects from the frame id: ClearGrasp real-test and synthetic-val hold the
// training (known) objects, real-val and synthetic-test the novel ones; "" where the dataset
// defines no such split (TransCG: its metadata lists object ids per scene, not read here).
std::string object_novelty(const std::string& dataset, const std::string& frame_id);

// Throws ReportsError naming summary.json when its `extra` entries are malformed.
ExtraTables build_extra_tables(const std::vector<EvalRun>& runs);

}  // namespace hdc::reports
