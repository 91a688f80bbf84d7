// Comparison tables in the layout of the HDCNet paper: Table I / II (methods x metrics) and
// Table III (SMFM / BTMFM ablation), written as CSV, Markdown, LaTeX (booktabs) and HTML.
//
// Bolding rule: the best value of each column is bold WITHIN EACH BLOCK (the measured block, the
// reported-in-the-literature block). Measured numbers come from one named protocol on our data;
// reported numbers come from papers with their own protocols, so ranking across blocks would
// compare numbers that are not comparable. "Best" is decided on the printed (rounded) values, so
// every row that prints the best value is bold (ties all bold, as the paper does).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "reports/eval_run.h"
#include "reports/metric_set.h"

namespace hdc::reports {

enum class RowOrigin { Measured, Reported };

struct TableRow {
  std::string method;
  std::string source;  // measured: which run/weights; reported: paper and table
  std::optional<bool> smfm, btmfm;
  MetricValues values{};
};

struct TableSection {
  RowOrigin origin = RowOrigin::Measured;
  std::string title;  // "Measured (hdc-eval)", "Reported in the literature"
  std::vector<TableRow> rows;
};

struct ComparisonTable {
  std::string title;
  bool fusion_columns = false;  // Table III layout: SMFM / BTMFM check-mark columns
  std::vector<TableSection> sections;
  std::vector<std::string> notes;  // printed under the table: protocol(s), bolding rule
};

using BoldCells = std::vector<std::array<bool, kMetricCount>>;  // one entry per section row
// The cells printed in bold for one section (see the rule above).
BoldCells best_cells(const TableSection& section);

// Table I / II layout: every method of every run (measured block, grouped by dataset+protocol)
// and, if `reported_key` is not empty, the paper's rows for it ("transcg" | "cleargrasp_real").
ComparisonTable build_comparison_table(const std::vector<EvalRun>& runs,
                                       const std::string& reported_key);
// Table III layout: measured rows are the methods whose weights provenance records both smfm and
// btmfm flags and whose arch is hdcnet/tdcnet (or unstated); reported rows are the paper's
// ablation (if include_reported).
ComparisonTable build_ablation_table(const std::vector<EvalRun>& runs, bool include_reported);

std::string table_to_csv(const ComparisonTable& table);
std::string table_to_markdown(const ComparisonTable& table);
std::string table_to_latex(const ComparisonTable& table);  // needs \usepackage{booktabs,amssymb}
std::string table_to_html(const ComparisonTable& table);   // a fragment: <table> + notes

}  // namespace hdc::reports
