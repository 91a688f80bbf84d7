// The numbers published in the HDCNet paper (Tables I, II, III), compiled in from
// reports/data/paper_tables.json, each row with the source it was taken from.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "reports/metric_set.h"

namespace hdc::reports {

struct ReportedRow {
  std::string method;  // as printed in the paper ("DFNet"), or an ablation variant label
  std::string
      source;  // e.g. "DFNet (Fang et al., TransCG, RA-L 2022), as reported in HDCNet Table I"
  std::optional<bool> smfm, btmfm;  // ablation rows only
  MetricValues values{};
};

struct ReportedTable {
  std::string key;          // "transcg" | "cleargrasp_real" | "ablation"
  std::string title;        // "TransCG test set (HDCNet Table I)"
  std::string paper_table;  // "HDCNet Table I"
  std::vector<ReportedRow> rows;
};

// Keys accepted by reported_table().
std::vector<std::string> reported_table_keys();
// Table I ("transcg") or Table II ("cleargrasp_real"); throws ReportsError for another key.
ReportedTable reported_table(const std::string& key);
// Table III: the SMFM / BTMFM ablation on TransCG.
ReportedTable reported_ablation();

}  // namespace hdc::reports
