// One evaluation (OUTDIR) as the reports read it: summary.json (runs::Summary), per_frame.csv,
// summary.csv and frames.csv (docs/formats.md). Made from the in-memory result by the job that
// scored the frames, or read back from the folder (`hdc-eval report --from`): the same values
// either way.
#pragma once

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "reports/csv.h"
#include "reports/metric_set.h"
#include "runs/evaluation.h"
#include "runs/provenance.h"
#include "runs/summary.h"

namespace hdc::reports {

struct DepthBin {
  double lo = 0.0, hi = 0.0;
  long long pixels = 0;
  MetricValues values{};
};

// One method of summary.json as the tables read it.
struct MethodSummary {
  std::string name;
  long long frames = 0, skipped = 0, empty_mask = 0;
  MetricValues metrics{};      // masked headline metrics (the tables' numbers)
  MetricValues whole_image{};  // NaN where absent
  MetricValues pooled{};
  std::vector<DepthBin> depth_bins;
  std::optional<runs::WeightsProvenance> weights;  // provenance.weights[name] (models)
};

struct PerFrameRow {
  std::string method;
  std::string frame_id;
  long long pixels = 0;
  MetricValues values{};  // NaN for frames with an empty mask (pixels 0)
};

struct FrameInfo {
  std::string camera;
  std::string scene_type;
  std::vector<std::string> objects;  // frames.csv `objects` (absent in older files: empty)
};

struct EvalRun {
  std::filesystem::path dir;
  runs::Summary summary;  // summary.json: dataset, protocol, counts, methods, provenance
  std::vector<MethodSummary> methods;  // summary.methods for the tables, in its (name) order
  std::vector<PerFrameRow> per_frame;
  CsvTable summary_csv;                     // verbatim, for the report's read-back table
  std::map<std::string, FrameInfo> frames;  // frame_id -> camera / scene type (frames.csv)

  // What the run goes by in tables, plots and report.html: `label` where set (name_runs), else
  // its folder's name ("eval_a" for "/x/eval_a/", the current folder's name for ".").
  std::string name() const;
  std::string label;
  const std::string& dataset() const { return summary.dataset; }
  const nlohmann::json& protocol() const { return summary.protocol; }
  std::string protocol_name() const;
  const MethodSummary* find_method(const std::string& name) const;
};

// Reads and validates an evaluation folder. summary.json and per_frame.csv are required;
// summary.csv and frames.csv are read where present. Throws ReportsError naming the file and
// the field or line at fault.
EvalRun load_eval_run(const std::filesystem::path& dir);

// The evaluation `result` with `provenance`, as runs::write_evaluation_outputs writes it into
// `dir`, without reading the files back: equal to load_eval_run(dir) after that write.
EvalRun make_eval_run(const std::filesystem::path& dir, const runs::EvaluationResult& result,
                      const runs::Provenance& provenance);

// Gives every run of one report a distinct name (EvalRun::label): a folder name shared by
// several runs ("runs/a/out", "runs/b/out") takes as many parent folders as make it unique
// ("a/out", "b/out"), so no table row, plot file or gallery panel of one run is taken for
// another's. Throws ReportsError when one folder is given twice, or when two names would still
// share a plot file name.
void name_runs(std::vector<EvalRun>& runs);

// "name (key=value, key=value, ...)" from a protocol object; parameters in key order.
std::string describe_protocol(const nlohmann::json& protocol);

}  // namespace hdc::reports
