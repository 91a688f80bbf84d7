// One evaluation folder (OUTDIR) as the reports read it: summary.json, per_frame.csv,
// summary.csv and frames.csv (contract in the project's interfaces).
#pragma once

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "reports/csv.h"
#include "reports/metric_set.h"

namespace hdc::reports {

struct DepthBin {
  double lo = 0.0, hi = 0.0;
  long long pixels = 0;
  MetricValues values{};
};

// Where a method's weights came from (summary.json provenance.weights[NAME]).
struct WeightsProvenance {
  std::string file;
  std::string sha256;
  std::string arch;
  std::optional<bool> smfm;  // present only where the weights record the fusion flags
  std::optional<bool> btmfm;
};

struct MethodSummary {
  std::string name;
  long long frames = 0, skipped = 0, empty_mask = 0;
  MetricValues metrics{};      // masked headline metrics (the tables' numbers)
  MetricValues whole_image{};  // NaN where absent
  MetricValues pooled{};
  std::vector<DepthBin> depth_bins;
  std::optional<WeightsProvenance> weights;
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
  std::string dataset;
  nlohmann::json protocol;  // {"name": ..., every parameter}
  long long frames_total = 0;
  std::vector<MethodSummary> methods;  // in summary.json order (alphabetical: JSON object)
  nlohmann::json provenance;           // as stored (object; may be empty)
  std::vector<PerFrameRow> per_frame;
  CsvTable summary_csv;                     // verbatim, for the report's read-back table
  std::map<std::string, FrameInfo> frames;  // frame_id -> camera / scene type (frames.csv)

  // What the run goes by in tables and report.html: its folder's name ("eval_a" for
  // "/x/eval_a/", the current folder's name for ".").
  std::string name() const;
  std::string protocol_name() const;
  const MethodSummary* find_method(const std::string& name) const;
};

// Reads and validates an evaluation folder. summary.json and per_frame.csv are required;
// summary.csv and frames.csv are read where present. Throws ReportsError naming the file and
// the field or line at fault.
EvalRun load_eval_run(const std::filesystem::path& dir);

// "name (key=value, key=value, ...)" from a protocol object; parameters in key order.
std::string describe_protocol(const nlohmann::json& protocol);

}  // namespace hdc::reports
