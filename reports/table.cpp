#include "reports/table.h"

#include <cmath>
#include <initializer_list>
#include <map>
#include <set>
#include <string_view>

#include "reports/accounting.h"
#include "reports/csv.h"
#include "reports/error.h"
#include "reports/paper_tables.h"
#include "reports/text_encoding.h"

namespace hdc::reports {
namespace {

namespace fs = std::filesystem;

constexpr const char* kBoldRule =
    "Bold: best value of each column within its block (measured rows and reported rows are ranked "
    "separately), decided on the printed values; ties are all bold.";

std::string origin_key(RowOrigin origin) {
  return origin == RowOrigin::Measured ? "measured" : "reported";
}

std::string measured_source(const EvalRun& run, const MethodSummary& m) {
  std::string source = "measured by hdc-eval: eval folder " + run.name() + ", protocol " +
                       run.protocol_name() + ", " + std::to_string(m.frames) + " frames";
  if (m.empty_mask > 0) source += " (" + std::to_string(m.empty_mask) + " empty-mask excluded)";
  if (m.weights && !m.weights->file.empty())
    source += ", weights " + fs::path(m.weights->file).filename().string();
  return source;
}

// Runs grouped by (dataset, protocol, frames): each group is one measured block.
std::vector<std::vector<const EvalRun*>> group_runs(const std::vector<EvalRun>& runs) {
  std::vector<std::vector<const EvalRun*>> groups;
  for (const auto& run : runs) {
    bool placed = false;
    for (auto& group : groups) {
      // Best values are ranked within a block: only rows over the same frames compare.
      if (group.front()->dataset() == run.dataset() &&
          group.front()->protocol() == run.protocol() &&
          group.front()->summary.frames_total == run.summary.frames_total &&
          group.front()->summary.frames_selected == run.summary.frames_selected) {
        group.push_back(&run);
        placed = true;
        break;
      }
    }
    if (!placed) groups.push_back({&run});
  }
  return groups;
}

std::string group_note(const std::vector<const EvalRun*>& group, bool several) {
  const EvalRun& first = *group.front();
  std::string note = several ? "Measured block (" + first.dataset() + ", " + first.protocol_name() +
                                   ", " + std::to_string(first.summary.frames_total) + " frames)"
                             : "Measured rows";
  note +=
      ": dataset " + first.dataset() + ", protocol " + describe_protocol(first.protocol()) + ".";
  return note;
}

// Under every table: where each measured row's frames went (reports/accounting.h), so that a
// row's numbers can be read against how many frames it covers.
std::string frames_note(const EvalRun& run, const MethodSummary& m, bool name_run) {
  const auto method = run.summary.methods.find(m.name);
  if (method == run.summary.methods.end()) return "";
  return "Frames of " + m.name + (name_run ? " (" + run.name() + ")" : std::string()) + ": " +
         accounting_note(accounting(run.summary, method->second)) + ".";
}

// The (empty) measured block of the runs grouped with `first`, titled by dataset and protocol
// where there are several blocks.
TableSection measured_section(const EvalRun& first, bool several) {
  TableSection section;
  section.origin = RowOrigin::Measured;
  section.title = several ? "Measured (hdc-eval): " + first.dataset() + ", protocol " +
                                first.protocol_name() + ", " +
                                std::to_string(first.summary.frames_total) + " frames"
                          : "Measured (hdc-eval)";
  return section;
}

// Makes row names unique inside a block by appending the eval folder where a name repeats.
void disambiguate(std::vector<TableRow>& rows, const std::vector<std::string>& folders) {
  std::map<std::string, int> count;
  for (const auto& r : rows) ++count[r.method];
  for (std::size_t i = 0; i < rows.size(); ++i)
    if (count[rows[i].method] > 1) rows[i].method += " [" + folders[i] + "]";
}

// A model of the HDCNet family (TDCNet = both modules off; its weights provenance records both
// flags); other architectures (DFNet) are not ablation variants even if the flags are written.
bool is_fusion_variant(const MethodSummary& m) {
  if (!m.weights) return false;
  const std::string& arch = m.weights->arch;
  return arch.empty() || arch == "hdcnet" || arch == "tdcnet";
}

std::string check_mark(const std::optional<bool>& flag, const char* yes) {
  return flag.value_or(false) ? yes : "";
}

// Appends pieces one by one (GCC 12 warns falsely, -Wrestrict, on "literal" + std::string&&).
void append(std::string& out, std::initializer_list<std::string_view> pieces) {
  for (std::string_view piece : pieces) out += piece;
}

std::size_t column_count(const ComparisonTable& t) {
  return 1 + (t.fusion_columns ? 2 : 0) + kMetricCount + 1;
}

}  // namespace

BoldCells best_cells(const TableSection& section) {
  BoldCells bold(section.rows.size());
  for (auto& row : bold) row.fill(false);
  for (std::size_t m = 0; m < kMetricCount; ++m) {
    const bool lower = metric_infos()[m].lower_is_better;
    std::optional<double> best;
    std::vector<double> printed(section.rows.size(), NAN);
    for (std::size_t r = 0; r < section.rows.size(); ++r) {
      const double v = section.rows[r].values[m];
      if (!std::isfinite(v)) continue;
      printed[r] = std::stod(format_metric(v, m));
      if (!best || (lower ? printed[r] < *best : printed[r] > *best)) best = printed[r];
    }
    if (!best) continue;
    for (std::size_t r = 0; r < section.rows.size(); ++r)
      bold[r][m] = std::isfinite(printed[r]) && printed[r] == *best;
  }
  return bold;
}

ComparisonTable build_comparison_table(const std::vector<EvalRun>& runs,
                                       const std::string& reported_key) {
  ComparisonTable table;
  std::optional<ReportedTable> reported;
  if (!reported_key.empty()) reported = reported_table(reported_key);
  table.title = reported ? reported->title + ": measured and reported"
                         : "Measured results (layout of HDCNet Tables I/II)";

  const auto groups = group_runs(runs);
  for (const auto& group : groups) {
    TableSection section = measured_section(*group.front(), groups.size() > 1);
    std::vector<std::string> folders;
    for (const EvalRun* run : group) {
      for (const auto& m : run->methods) {
        section.rows.push_back(
            {m.name, measured_source(*run, m), std::nullopt, std::nullopt, m.metrics});
        folders.push_back(run->name());
      }
    }
    disambiguate(section.rows, folders);
    table.sections.push_back(std::move(section));
    table.notes.push_back(group_note(group, groups.size() > 1));
    for (const EvalRun* run : group)
      for (const auto& m : run->methods)
        if (auto note = frames_note(*run, m, runs.size() > 1); !note.empty())
          table.notes.push_back(std::move(note));
  }
  if (reported) {
    TableSection section;
    section.origin = RowOrigin::Reported;
    section.title = "Reported in the literature (" + reported->paper_table + ")";
    for (const auto& r : reported->rows)
      section.rows.push_back({r.method, r.source, std::nullopt, std::nullopt, r.values});
    table.sections.push_back(std::move(section));
    table.notes.push_back("Reported rows: numbers as printed in " + reported->paper_table +
                          " of the HDCNet paper (Xie et al.), each under the protocol of its own "
                          "paper; the source of every row is named in its row.");
    // The paper protocol hdc-eval names for that table (datasets.md, "Protocol presets").
    const std::string paper_protocol = reported_key == "transcg" ? "transcg" : "cleargrasp";
    for (const auto& group : groups) {
      const std::string measured = group.front()->protocol_name();
      if (measured.rfind(paper_protocol, 0) == 0 && measured.find("-code") == std::string::npos &&
          measured.find("-two-step") == std::string::npos)
        continue;
      table.notes.push_back(
          "The reported rows come from another protocol than the measured "
          "ones: measured under " +
          measured + ", reported under the paper's " + paper_protocol +
          " (`hdc-eval protocols --diff " + paper_protocol + " " + measured +
          "` lists the differences).");
    }
  }
  table.notes.push_back(kBoldRule);
  return table;
}

ComparisonTable build_ablation_table(const std::vector<EvalRun>& runs, bool include_reported) {
  ComparisonTable table;
  table.fusion_columns = true;
  const ReportedTable paper = reported_ablation();
  table.title = "Ablation of the fusion modules (layout of " + paper.paper_table + ")";

  const auto groups = group_runs(runs);
  bool any_measured = false;
  for (const auto& group : groups) {
    TableSection section = measured_section(*group.front(), groups.size() > 1);
    std::vector<std::string> folders;
    for (const EvalRun* run : group) {
      for (const auto& m : run->methods) {
        if (!is_fusion_variant(m)) continue;
        section.rows.push_back(
            {m.name, measured_source(*run, m), m.weights->smfm, m.weights->btmfm, m.metrics});
        folders.push_back(run->name());
      }
    }
    if (section.rows.empty()) continue;
    any_measured = true;
    disambiguate(section.rows, folders);
    table.sections.push_back(std::move(section));
    table.notes.push_back(group_note(group, groups.size() > 1));
    for (const EvalRun* run : group)
      for (const auto& m : run->methods)
        if (is_fusion_variant(m))
          if (auto note = frames_note(*run, m, runs.size() > 1); !note.empty())
            table.notes.push_back(std::move(note));
  }
  if (!any_measured)
    table.notes.push_back(
        "No measured method records smfm/btmfm flags in its weights provenance "
        "(summary.json provenance.weights), so there are no measured ablation rows.");
  if (include_reported) {
    TableSection section;
    section.origin = RowOrigin::Reported;
    section.title = "Reported in the literature (" + paper.paper_table + ")";
    for (const auto& r : paper.rows)
      section.rows.push_back({r.method, r.source, r.smfm, r.btmfm, r.values});
    table.sections.push_back(std::move(section));
    table.notes.push_back("Reported rows: " + paper.title +
                          ", numbers as printed in the HDCNet "
                          "paper (Xie et al.), TransCG protocol of that paper.");
  }
  table.notes.push_back(kBoldRule);
  return table;
}

std::string table_to_csv(const ComparisonTable& table) {
  std::vector<std::string> header = {"block", "method"};
  if (table.fusion_columns) {
    header.push_back("smfm");
    header.push_back("btmfm");
  }
  for (const auto& info : metric_infos()) header.push_back(info.key);
  header.push_back("best");
  header.push_back("source");
  std::string out = csv_row(header);
  for (const auto& section : table.sections) {
    const BoldCells bold = best_cells(section);
    for (std::size_t r = 0; r < section.rows.size(); ++r) {
      const auto& row = section.rows[r];
      std::vector<std::string> cells = {origin_key(section.origin), row.method};
      if (table.fusion_columns) {
        cells.push_back(row.smfm.value_or(false) ? "yes" : "no");
        cells.push_back(row.btmfm.value_or(false) ? "yes" : "no");
      }
      std::string best;
      for (std::size_t m = 0; m < kMetricCount; ++m) {
        cells.push_back(format_metric(row.values[m], m));
        if (bold[r][m]) {
          if (!best.empty()) best += ';';
          best += metric_infos()[m].key;
        }
      }
      cells.push_back(best);
      cells.push_back(row.source);
      out += csv_row(cells);
    }
  }
  // Notes follow the rows as '#' comment lines (pandas: comment='#').
  for (const auto& note : table.notes) out += "# " + note + "\n";
  return out;
}

std::string table_to_markdown(const ComparisonTable& table) {
  std::string out = "**" + markdown_escape(table.title) + "**\n\n| Method |";
  std::string rule = "|---|";
  if (table.fusion_columns) {
    out += " SMFM | BTMFM |";
    rule += ":---:|:---:|";
  }
  for (const auto& info : metric_infos()) {
    out += " " + std::string(info.markdown) + " |";
    rule += "---:|";
  }
  out += " Source |\n" + rule + "---|\n";
  const std::size_t empty_cells = column_count(table) - 1;
  for (const auto& section : table.sections) {
    out += "| *" + markdown_escape(section.title) + "* |";
    for (std::size_t i = 0; i < empty_cells; ++i) out += " |";
    out += "\n";
    const BoldCells bold = best_cells(section);
    for (std::size_t r = 0; r < section.rows.size(); ++r) {
      const auto& row = section.rows[r];
      out += "| " + markdown_escape(row.method) + " |";
      if (table.fusion_columns)
        append(out, {" ", check_mark(row.smfm, "✓"), " | ", check_mark(row.btmfm, "✓"), " |"});
      for (std::size_t m = 0; m < kMetricCount; ++m) {
        const std::string v = format_metric(row.values[m], m);
        out += bold[r][m] ? " **" : " ";
        out += v;
        out += bold[r][m] ? "** |" : " |";
      }
      append(out, {" ", markdown_escape(row.source), " |\n"});
    }
  }
  out += "\n";
  for (const auto& note : table.notes) out += markdown_escape(note) + "\n\n";
  return out;
}

std::string table_to_latex(const ComparisonTable& table) {
  const std::size_t columns = column_count(table);
  std::string spec = "l";
  if (table.fusion_columns) spec += "cc";
  spec += std::string(kMetricCount, 'r') + "l";
  std::string out = "% Requires \\usepackage{booktabs} and \\usepackage{amssymb}.\n";
  out += "\\begin{table}[t]\n\\centering\n\\caption{" + latex_escape(table.title) + "}\n";
  out += "\\begin{tabular}{" + spec + "}\n\\toprule\nMethod";
  if (table.fusion_columns) out += " & SMFM & BTMFM";
  for (const auto& info : metric_infos()) out += " & " + std::string(info.latex);
  out += " & Source \\\\\n";
  for (const auto& section : table.sections) {
    out += "\\midrule\n\\multicolumn{" + std::to_string(columns) + "}{l}{\\textit{" +
           latex_escape(section.title) + "}} \\\\\n";
    const BoldCells bold = best_cells(section);
    for (std::size_t r = 0; r < section.rows.size(); ++r) {
      const auto& row = section.rows[r];
      out += latex_escape(row.method);
      if (table.fusion_columns)
        out += " & " + check_mark(row.smfm, "\\checkmark") + " & " +
               check_mark(row.btmfm, "\\checkmark");
      for (std::size_t m = 0; m < kMetricCount; ++m) {
        const std::string v = format_metric(row.values[m], m);
        out += bold[r][m] ? " & \\textbf{" : " & ";
        out += v;
        if (bold[r][m]) out += '}';
      }
      out += " & {\\footnotesize " + latex_escape(row.source) + "} \\\\\n";
    }
  }
  out += "\\bottomrule\n\\end{tabular}\n\n\\smallskip\n";
  for (const auto& note : table.notes) out += "{\\footnotesize " + latex_escape(note) + "}\\par\n";
  out += "\\end{table}\n";
  return out;
}

std::string table_to_html(const ComparisonTable& table) {
  std::string out = "<table class=\"results\">\n<caption>" + html_escape(table.title) +
                    "</caption>\n<thead><tr><th>Method</th>";
  if (table.fusion_columns) out += "<th>SMFM</th><th>BTMFM</th>";
  for (const auto& info : metric_infos()) out += "<th>" + html_escape(info.markdown) + "</th>";
  out += "<th>Source</th></tr></thead>\n";
  const std::size_t columns = column_count(table);
  for (const auto& section : table.sections) {
    out += "<tbody class=\"" + origin_key(section.origin) +
           "\"><tr class=\"block\"><th colspan=\"" + std::to_string(columns) + "\">" +
           html_escape(section.title) + "</th></tr>\n";
    const BoldCells bold = best_cells(section);
    for (std::size_t r = 0; r < section.rows.size(); ++r) {
      const auto& row = section.rows[r];
      out += "<tr><td>" + html_escape(row.method) + "</td>";
      if (table.fusion_columns)
        out += "<td>" + check_mark(row.smfm, "&#10003;") + "</td><td>" +
               check_mark(row.btmfm, "&#10003;") + "</td>";
      for (std::size_t m = 0; m < kMetricCount; ++m) {
        const std::string v = html_escape(format_metric(row.values[m], m));
        out += bold[r][m] ? "<td class=\"num\"><strong>" + v + "</strong></td>"
                          : "<td class=\"num\">" + v + "</td>";
      }
      out += "<td class=\"source\">" + html_escape(row.source) + "</td></tr>\n";
    }
    out += "</tbody>\n";
  }
  out += "</table>\n";
  for (const auto& note : table.notes) out += "<p class=\"note\">" + html_escape(note) + "</p>\n";
  return out;
}

}  // namespace hdc::reports
