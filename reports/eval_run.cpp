#include "reports/eval_run.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "metrics/error.h"
#include "metrics/metric_keys.h"
#include "reports/error.h"
#include "reports/report_plots.h"
#include "runs/output_writer.h"

namespace hdc::reports {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
namespace fs = std::filesystem;

// The per_frame.csv / summary.csv header up to the metric columns, then the metric keys.
std::vector<std::string> with_metric_columns(std::vector<std::string> head) {
  for (const metrics::MetricKey& m : metrics::kMetricKeys) head.push_back(m.key);
  return head;
}

MethodSummary method_summary(const std::string& name, const runs::SummaryMethod& m,
                             const runs::Provenance& provenance) {
  MethodSummary out;
  out.name = name;
  out.frames = static_cast<long long>(m.summary.frames);
  out.skipped = static_cast<long long>(m.skipped);
  out.empty_mask = static_cast<long long>(m.summary.empty_mask);
  out.metrics = metric_array(m.summary.metrics);
  out.whole_image = metric_array(m.summary.whole_image);
  out.pooled = metric_array(m.summary.pooled);
  for (const metrics::DepthBinSummary& b : m.summary.depth_bins)
    out.depth_bins.push_back(
        {b.lo, b.hi, static_cast<long long>(b.pixels), metric_array(b.metrics)});
  if (auto w = provenance.weights.find(name); w != provenance.weights.end())
    out.weights = w->second;
  return out;
}

// The tables' view of the summary (EvalRun::methods).
void set_summary(EvalRun& run, runs::Summary summary) {
  run.summary = std::move(summary);
  for (const auto& [name, m] : run.summary.methods)
    run.methods.push_back(method_summary(name, m, run.summary.provenance));
}

double parse_cell(const std::string& cell, const std::string& file, std::size_t line,
                  const char* column) {
  if (cell.empty() || cell == "nan" || cell == "NaN") return kNaN;
  std::size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(cell, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != cell.size())
    throw ReportsError(file, "line " + std::to_string(line) + ": column " + column +
                                 " is not a number: '" + cell + "'");
  return value;
}

void require_header(const CsvTable& table, const std::vector<std::string>& expected,
                    const std::string& file) {
  // Columns added after the expected ones (e.g. the extra metrics) are allowed:
  // consumers of the contract read the columns they know, by position.
  if (table.header.size() < expected.size() ||
      !std::equal(expected.begin(), expected.end(), table.header.begin())) {
    std::string want;
    for (const auto& h : expected) want += (want.empty() ? "" : ",") + h;
    throw ReportsError(file, "unexpected header, want '" + want + "'");
  }
}

}  // namespace

std::string EvalRun::name() const {
  if (!label.empty()) return label;
  std::error_code ec;
  fs::path full = fs::weakly_canonical(fs::absolute(dir, ec), ec);
  if (ec || full.empty()) full = dir;
  std::string label = full.filename().string();
  if (label.empty()) label = full.parent_path().filename().string();
  return label.empty() ? dir.string() : label;
}

void name_runs(std::vector<EvalRun>& runs) {
  std::vector<std::vector<std::string>> parts(runs.size());  // path components, last first
  for (std::size_t i = 0; i < runs.size(); ++i) {
    std::error_code ec;
    fs::path full = fs::weakly_canonical(fs::absolute(runs[i].dir, ec), ec);
    if (ec || full.empty()) full = runs[i].dir;
    for (std::size_t j = 0; j < i; ++j)
      if (fs::equivalent(runs[j].dir, runs[i].dir, ec))
        throw ReportsError(runs[i].dir.string(), "given twice (as " + runs[j].dir.string() +
                                                     " and " + runs[i].dir.string() + ")");
    for (const fs::path& p : full)
      if (!p.empty() && p != "/") parts[i].insert(parts[i].begin(), p.string());
  }
  std::vector<std::size_t> depth(runs.size(), 1);
  const auto named = [&](std::size_t i) {
    std::string name;
    for (std::size_t k = std::min(depth[i], parts[i].size()); k-- > 0;)
      name += (name.empty() ? "" : "/") + parts[i][k];
    return name.empty() ? runs[i].name() : name;
  };
  for (bool changed = true; changed;) {
    changed = false;
    for (std::size_t i = 0; i < runs.size(); ++i)
      for (std::size_t j = i + 1; j < runs.size(); ++j)
        if (named(i) == named(j)) {
          for (std::size_t k : {i, j})
            if (depth[k] < parts[k].size()) ++depth[k], changed = true;
        }
  }
  for (std::size_t i = 0; i < runs.size(); ++i) runs[i].label = runs.size() > 1 ? named(i) : "";
  std::map<std::string, std::size_t> stems;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto [it, fresh] = stems.emplace(plot_file_stem(runs[i].name()), i);
    if (!fresh)
      throw ReportsError(runs[i].dir.string(),
                         "its name " + runs[i].name() + " and that of " +
                             runs[it->second].dir.string() +
                             " give the same plot file names; rename one folder");
  }
}

std::string EvalRun::protocol_name() const {
  auto it = summary.protocol.find("name");
  return it != summary.protocol.end() && it->is_string() ? it->get<std::string>() : "unnamed";
}

const MethodSummary* EvalRun::find_method(const std::string& name) const {
  for (const auto& m : methods)
    if (m.name == name) return &m;
  return nullptr;
}

std::string describe_protocol(const nlohmann::json& protocol) {
  std::string name = "unnamed";
  std::string params;
  if (protocol.is_object()) {
    for (auto it = protocol.begin(); it != protocol.end(); ++it) {
      if (it.key() == "name" && it->is_string()) {
        name = it->get<std::string>();
        continue;
      }
      if (!params.empty()) params += ", ";
      params += it.key() + "=" + (it->is_string() ? it->get<std::string>() : it->dump());
    }
  }
  return params.empty() ? name : name + " (" + params + ")";
}

EvalRun load_eval_run(const fs::path& dir) {
  EvalRun run;
  run.dir = dir;
  if (!fs::is_directory(dir)) throw ReportsError(dir.string(), "evaluation folder not found");

  const fs::path summary_path = dir / "summary.json";
  const std::string sfile = summary_path.string();
  std::ifstream in(summary_path);
  if (!in) throw ReportsError(sfile, "cannot open (is this an hdc-eval output folder?)");
  nlohmann::json summary;
  try {
    summary = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw ReportsError(sfile, std::string("invalid JSON: ") + e.what());
  }
  try {
    set_summary(run, runs::summary_from_json(summary, sfile));
  } catch (const metrics::MetricsError& e) {
    throw ReportsError(e.what());  // names the file and the field
  }

  const fs::path per_frame_path = dir / "per_frame.csv";
  const std::string pfile = per_frame_path.string();
  const CsvTable per_frame = read_csv(per_frame_path);
  require_header(per_frame, with_metric_columns({"method", "frame_id", "pixels"}), pfile);
  run.per_frame.reserve(per_frame.rows.size());
  for (std::size_t r = 0; r < per_frame.rows.size(); ++r) {
    const auto& cells = per_frame.rows[r];
    const std::size_t line = r + 2;
    PerFrameRow row;
    row.method = cells[0];
    row.frame_id = cells[1];
    const double pixels = parse_cell(cells[2], pfile, line, "pixels");
    if (!std::isfinite(pixels) || pixels < 0)
      throw ReportsError(pfile, "line " + std::to_string(line) + ": pixels must be >= 0");
    row.pixels = static_cast<long long>(pixels);
    for (std::size_t m = 0; m < kMetricCount; ++m)
      row.values[m] = parse_cell(cells[3 + m], pfile, line, metrics::kMetricKeys[m].key);
    if (!run.find_method(row.method))
      throw ReportsError(pfile, "line " + std::to_string(line) + ": method '" + row.method +
                                    "' is not in summary.json");
    run.per_frame.push_back(std::move(row));
  }

  if (fs::exists(dir / "summary.csv")) {
    run.summary_csv = read_csv(dir / "summary.csv");
    require_header(run.summary_csv, with_metric_columns({"method", "frames"}),
                   (dir / "summary.csv").string());
  }
  if (fs::exists(dir / "frames.csv")) {
    const CsvTable frames = read_csv(dir / "frames.csv");
    require_header(frames, {"frame_id", "camera", "scene_type"}, (dir / "frames.csv").string());
    const auto objects_column =
        std::find(frames.header.begin(), frames.header.end(), "objects") - frames.header.begin();
    for (const auto& cells : frames.rows) {
      FrameInfo info{cells[1], cells[2], {}};
      if (static_cast<std::size_t>(objects_column) < cells.size()) {
        std::istringstream ids(cells[objects_column]);
        for (std::string id; ids >> id;) info.objects.push_back(id);
      }
      run.frames[cells[0]] = std::move(info);
    }
  }
  return run;
}

EvalRun make_eval_run(const fs::path& dir, const runs::EvaluationResult& result,
                      const runs::Provenance& provenance) {
  EvalRun run;
  run.dir = dir;
  set_summary(run, runs::make_summary(result, provenance));
  // per_frame.csv's rows: round-tripping numbers (%.17g) read back as these very values.
  for (const runs::MethodResult& m : result.methods)
    for (std::size_t i = 0; i < m.frames.size(); ++i) {
      const runs::FrameOutcome& f = m.frames[i];
      if (!f.scored) continue;
      run.per_frame.push_back({m.name, result.frames[i].id, static_cast<long long>(f.object.pixels),
                               metric_array(metrics::metric_values(f.object))});
    }
  run.summary_csv = parse_csv(runs::summary_csv(result), (dir / "summary.csv").string());
  for (const runs::EvaluatedFrame& f : result.frames)
    run.frames[f.id] = FrameInfo{f.camera, f.scene_type, f.objects};
  return run;
}

}  // namespace hdc::reports
