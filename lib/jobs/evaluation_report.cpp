#include "jobs/evaluation_report.h"

#include <algorithm>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>

#include "io/prediction_store.h"
#include "jobs/error.h"
#include "runs/predictor.h"

#include "metrics/nearest_resize.h"
#include "metrics/scoring_reference.h"
#include "reports/error_map.h"
#include "reports/eval_run.h"
#include "reports/report.h"

namespace hdc::jobs {

namespace {

// The predictor that reproduces a method's scored prediction for a panel.
std::unique_ptr<runs::Predictor> panel_predictor(const runs::RunMethod& method,
                                                 const std::vector<std::string>& kept,
                                                 const std::filesystem::path& out) {
  const std::string& name = method.name;
  const std::string& kind = method.kind;
  if (std::find(kept.begin(), kept.end(), name) != kept.end()) {
    return runs::make_store_predictor(name,
                                      io::PredictionSource::open(out / "predictions.h5", name));
  }
  if (kind == "raw") return runs::make_raw_predictor(name);
  if (kind == "inpaint") return runs::make_inpaint_predictor(name);
  if (kind == "store") {
    return runs::make_store_predictor(name, io::PredictionSource::open(method.file, name));
  }
  throw JobError("error map: no predictions kept for method " + name + " (" + kind + ")");
}

}  // namespace

void write_evaluation_report(const io::Dataset& dataset, const runs::RunFingerprint& fingerprint,
                             const metrics::Protocol& protocol,
                             const runs::EvaluationResult& result,
                             const runs::Provenance& provenance, const std::filesystem::path& out,
                             const reports::ReportOptions& options) {
  reports::EvalRun run = reports::make_eval_run(out, result, provenance);
  std::vector<std::unique_ptr<runs::Predictor>> methods;
  for (const auto& m : fingerprint.methods)
    methods.push_back(panel_predictor(m, fingerprint.kept_predictions, out));

  // A panel shows the frame as it was scored: everything at the scoring size, the sensor depth
  // as the protocol prepared it, the GT after the protocol's range rules.
  const reports::PanelLoader load = [&](const std::string& method, const std::string& frame_id) {
    const runs::Predictor* predictor = nullptr;
    for (const auto& m : methods) {
      if (m->name() == method) predictor = m.get();
    }
    if (!predictor) throw JobError("error map: unknown method " + method);
    const io::Frame frame = dataset.load(frame_id);
    const metrics::ScoringReference reference = metrics::prepare_reference(frame, protocol);
    reports::PanelInput input;
    input.frame = frame;
    input.frame.rgb = metrics::resize_nearest(frame.rgb, reference.gt.cols, reference.gt.rows);
    input.frame.raw_depth = reference.input_depth;
    input.frame.gt_depth = reference.gt;
    input.frame.mask = reference.mask;
    input.frame.intrinsics = frame.intrinsics.scaled_to(reference.gt.cols, reference.gt.rows);
    input.prediction = metrics::prediction_at_scoring_size(predictor->predict(frame, reference),
                                                           protocol, frame_id);
    return input;
  };
  reports::write_error_gallery(reports::select_error_map_frames(run.per_frame), run.per_frame, load,
                               out / "error_maps");
  std::vector<reports::EvalRun> runs;
  runs.push_back(std::move(run));
  reports::write_report(std::move(runs), options, out);
}

}  // namespace hdc::jobs
