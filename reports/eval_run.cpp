#include "reports/eval_run.h"

#include <sstream>

#include <algorithm>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>

#include "reports/error.h"

namespace hdc::reports {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
namespace fs = std::filesystem;

double number_or_nan(const nlohmann::json& object, const char* key, const std::string& file,
                     const std::string& where) {
  auto it = object.find(key);
  if (it == object.end() || it->is_null()) return kNaN;
  if (!it->is_number()) throw ReportsError(file, where + "." + key + " is not a number");
  return it->get<double>();
}

MetricValues metric_values(const nlohmann::json& object, const std::string& file,
                           const std::string& where) {
  MetricValues values;
  if (object.is_null()) {  // a method that scored no frame
    values.fill(kNaN);
    return values;
  }
  if (!object.is_object()) throw ReportsError(file, where + " is not an object");
  for (std::size_t m = 0; m < kMetricCount; ++m)
    values[m] = number_or_nan(object, metric_infos()[m].key, file, where);
  return values;
}

MetricValues all_nan() {
  MetricValues values;
  values.fill(kNaN);
  return values;
}

long long integer_field(const nlohmann::json& object, const char* key, const std::string& file,
                        const std::string& where, bool required) {
  auto it = object.find(key);
  if (it == object.end()) {
    if (required) throw ReportsError(file, where + "." + key + " is missing");
    return 0;
  }
  if (!it->is_number_integer() && !it->is_number_unsigned())
    throw ReportsError(file, where + "." + key + " is not an integer");
  return it->get<long long>();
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
  // Columns added after the expected ones (e.g. the extra metrics of issue 17) are allowed:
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
  std::error_code ec;
  fs::path full = fs::weakly_canonical(fs::absolute(dir, ec), ec);
  if (ec || full.empty()) full = dir;
  std::string label = full.filename().string();
  if (label.empty()) label = full.parent_path().filename().string();
  return label.empty() ? dir.string() : label;
}

std::string EvalRun::protocol_name() const {
  auto it = protocol.find("name");
  return it != protocol.end() && it->is_string() ? it->get<std::string>() : "unnamed";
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
  if (!summary.is_object()) throw ReportsError(sfile, "top level is not an object");
  if (auto it = summary.find("dataset"); it != summary.end() && it->is_string())
    run.dataset = it->get<std::string>();
  else
    throw ReportsError(sfile, "dataset is missing or not a string");
  auto protocol = summary.find("protocol");
  if (protocol == summary.end() || !protocol->is_object() || !protocol->contains("name"))
    throw ReportsError(sfile, "protocol is missing or has no name");
  run.protocol = *protocol;
  run.frames_total = integer_field(summary, "frames_total", sfile, "summary", false);
  if (auto p = summary.find("provenance"); p != summary.end() && p->is_object())
    run.provenance = *p;
  else
    run.provenance = nlohmann::json::object();

  auto methods = summary.find("methods");
  if (methods == summary.end() || !methods->is_object() || methods->empty())
    throw ReportsError(sfile, "methods is missing or empty");
  const nlohmann::json weights = run.provenance.value("weights", nlohmann::json::object());
  for (auto it = methods->begin(); it != methods->end(); ++it) {
    const std::string where = "methods." + it.key();
    MethodSummary m;
    m.name = it.key();
    m.frames = integer_field(*it, "frames", sfile, where, true);
    m.skipped = integer_field(*it, "skipped", sfile, where, false);
    m.empty_mask = integer_field(*it, "empty_mask", sfile, where, false);
    auto metrics = it->find("metrics");
    if (metrics == it->end()) throw ReportsError(sfile, where + ".metrics is missing");
    m.metrics = metric_values(*metrics, sfile, where + ".metrics");
    m.whole_image = it->contains("whole_image")
                        ? metric_values((*it)["whole_image"], sfile, where + ".whole_image")
                        : all_nan();
    m.pooled = it->contains("pooled") ? metric_values((*it)["pooled"], sfile, where + ".pooled")
                                      : all_nan();
    if (auto bins = it->find("depth_bins"); bins != it->end()) {
      if (!bins->is_array()) throw ReportsError(sfile, where + ".depth_bins is not an array");
      for (std::size_t b = 0; b < bins->size(); ++b) {
        const auto& bin = (*bins)[b];
        const std::string bwhere = where + ".depth_bins[" + std::to_string(b) + "]";
        DepthBin d;
        d.lo = number_or_nan(bin, "lo", sfile, bwhere);
        d.hi = number_or_nan(bin, "hi", sfile, bwhere);
        if (!std::isfinite(d.lo) || !std::isfinite(d.hi))
          throw ReportsError(sfile, bwhere + " needs numeric lo and hi");
        d.pixels = integer_field(bin, "pixels", sfile, bwhere, false);
        d.values = metric_values(bin, sfile, bwhere);
        m.depth_bins.push_back(d);
      }
    }
    if (auto w = weights.find(m.name); w != weights.end() && w->is_object()) {
      WeightsProvenance p;
      p.file = w->value("file", "");
      p.sha256 = w->value("sha256", "");
      p.arch = w->value("arch", "");
      if (auto f = w->find("smfm"); f != w->end() && f->is_boolean()) p.smfm = f->get<bool>();
      if (auto f = w->find("btmfm"); f != w->end() && f->is_boolean()) p.btmfm = f->get<bool>();
      m.weights = p;
    }
    run.methods.push_back(std::move(m));
  }

  const fs::path per_frame_path = dir / "per_frame.csv";
  const std::string pfile = per_frame_path.string();
  const CsvTable per_frame = read_csv(per_frame_path);
  require_header(per_frame,
                 {"method", "frame_id", "pixels", "rmse", "rel", "mae", "d105", "d110", "d125"},
                 pfile);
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
      row.values[m] = parse_cell(cells[3 + m], pfile, line, metric_infos()[m].key);
    if (!run.find_method(row.method))
      throw ReportsError(pfile, "line " + std::to_string(line) + ": method '" + row.method +
                                    "' is not in summary.json");
    run.per_frame.push_back(std::move(row));
  }

  if (fs::exists(dir / "summary.csv")) {
    run.summary_csv = read_csv(dir / "summary.csv");
    require_header(run.summary_csv,
                   {"method", "frames", "rmse", "rel", "mae", "d105", "d110", "d125"},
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

}  // namespace hdc::reports
