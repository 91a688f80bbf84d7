#include "cli/evaluation_report.h"

#include <stdexcept>
#include <string>

#include "metrics/nearest_resize.h"
#include "metrics/scoring_reference.h"
#include "reports/error_map.h"
#include "reports/eval_run.h"
#include "reports/report.h"

namespace hdc::cli {

void write_evaluation_report(const io::Dataset& dataset,
                             const std::vector<std::unique_ptr<metrics::Predictor>>& methods,
                             const metrics::Protocol& protocol, const std::filesystem::path& out) {
  const reports::EvalRun run = reports::load_eval_run(out);

  // A panel shows the frame as it was scored: everything at the scoring size, the sensor depth
  // as the protocol prepared it, the GT after the protocol's range rules.
  const reports::PanelLoader load = [&](const std::string& method, const std::string& frame_id) {
    const metrics::Predictor* predictor = nullptr;
    for (const auto& m : methods) {
      if (m->name() == method) predictor = m.get();
    }
    if (!predictor) throw std::runtime_error("error map: unknown method " + method);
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
  reports::write_report({out}, reports::ReportOptions{}, out);
}

}  // namespace hdc::cli
