#include "runs/output_writer.h"

#include <cstdio>

#include "core/csv.h"
#include "io/atomic_file.h"
#include "metrics/metric_keys.h"

namespace hdc::runs {
namespace {

using core::csv_field;

void append_values(std::string& line, const std::optional<MetricValues>& v) {
  if (!v) {
    line += ",,,,,,";
    return;
  }
  for (const MetricKey& m : kMetricKeys) {
    line += ',';
    line += format_number((*v).*m.field);
  }
}

}  // namespace

std::string format_number(double value) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

nlohmann::json summary_json(const EvaluationResult& result, const Provenance& provenance) {
  return to_json(make_summary(result, provenance));
}

// Extra-metric columns (after the existing ones) where any method has them.
bool any_extra(const EvaluationResult& result, bool* aligned) {
  bool any = false;
  *aligned = false;
  for (const MethodResult& m : result.methods) {
    any = any || m.extra_frames > 0;
    *aligned = *aligned || m.aligned;
  }
  return any;
}

std::string extra_header(bool aligned) {
  std::string out;
  for (const auto& h : extra_csv_header(aligned)) out += ',' + h;
  return out;
}

std::string joined(const std::vector<std::string>& cells) {
  std::string out;
  for (const auto& c : cells) out += ',' + c;
  return out;
}

std::string per_frame_csv(const EvaluationResult& result) {
  bool aligned = false;
  const bool extra = any_extra(result, &aligned);
  std::string out = "method,frame_id,pixels," + metric_columns() +
                    (extra ? extra_header(aligned) : std::string()) + "\n";
  for (const MethodResult& m : result.methods) {
    for (std::size_t i = 0; i < m.frames.size(); ++i) {
      const FrameOutcome& f = m.frames[i];
      if (!f.scored) continue;
      std::string line = csv_field(m.name) + ',' + csv_field(result.frames[i].id) + ',' +
                         std::to_string(f.object.pixels);
      append_values(line, metric_values(f.object));
      if (extra)
        line += f.extra ? joined(extra_csv_cells(*f.extra, aligned))
                        : std::string(extra_csv_header(aligned).size(), ',');
      out += line + '\n';
    }
  }
  return out;
}

std::string summary_csv(const EvaluationResult& result) {
  bool aligned = false;
  const bool extra = any_extra(result, &aligned);
  std::string out =
      "method,frames," + metric_columns() + (extra ? extra_header(aligned) : std::string()) + "\n";
  for (const MethodResult& m : result.methods) {
    std::string line = csv_field(m.name) + ',' + std::to_string(m.summary.frames);
    append_values(line, m.summary.metrics);
    if (extra)
      line += m.extra_frames > 0 ? joined(extra_summary_csv_cells(m.extra.summary(), aligned))
                                 : std::string(extra_csv_header(aligned).size(), ',');
    out += line + '\n';
  }
  return out;
}

std::string frames_csv(const EvaluationResult& result) {
  std::string out = "frame_id,camera,scene_type,objects\n";
  for (const EvaluatedFrame& f : result.frames) {
    std::string objects;  // space-separated (ids hold no spaces: io/transcg_dataset.cpp)
    for (const auto& o : f.objects) objects += (objects.empty() ? "" : " ") + o;
    out += csv_field(f.id) + ',' + csv_field(f.camera) + ',' + csv_field(f.scene_type) + ',' +
           csv_field(objects) + '\n';
  }
  return out;
}

void write_evaluation_outputs(const EvaluationResult& result, const Provenance& provenance,
                              const std::filesystem::path& out_dir) {
  io::write_file_atomically(out_dir / "per_frame.csv", per_frame_csv(result));
  io::write_file_atomically(out_dir / "summary.csv", summary_csv(result));
  io::write_file_atomically(out_dir / "frames.csv", frames_csv(result));
  // summary.json last: its presence marks a complete OUTDIR.
  io::write_file_atomically(out_dir / "summary.json",
                            summary_json(result, provenance).dump(2) + "\n");
}

}  // namespace hdc::runs
