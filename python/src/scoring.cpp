// hdc_eval.score(pred, frame, protocol, extra_metrics, aligned).
#include "scoring.h"
#include "bindings.h"

#include "arrays.h"
#include "frame_object.h"
#include "metrics/error.h"
#include "protocol_object.h"

namespace hdc::python {
namespace py = pybind11;

metrics::ExtraOptions extra_options(bool extra_metrics, bool aligned) {
  metrics::ExtraOptions options;
  options.enabled = extra_metrics || aligned;
  options.aligned = aligned;
  if (const std::string reason = options.invalid_reason(); !reason.empty())
    throw metrics::MetricsError("extra metrics: " + reason);
  return options;
}

ScoredPrediction score_prediction(const cv::Mat& prediction, const io::Frame& frame,
                                  const metrics::ScoringReference& reference,
                                  const metrics::Protocol& protocol,
                                  const metrics::ExtraOptions& extra, const std::string& source) {
  metrics::check_prediction_shape(prediction.size(), frame.size(), protocol, frame.id, source);
  const cv::Mat at_size = metrics::prediction_at_scoring_size(prediction, protocol, frame.id);
  ScoredPrediction out;
  out.score = metrics::score_frame(at_size, reference, protocol);
  if (extra.enabled) {
    // A malformed normals file is an error naming it, as in the main job.
    const metrics::ScoringNormals normals = metrics::prepare_scoring_normals(frame, protocol);
    out.extra = metrics::score_extras(frame, at_size, reference, normals, protocol, extra);
  }
  return out;
}

py::dict per_frame_values(const std::string& frame_id, const ScoredPrediction& scored) {
  py::dict d;
  d["frame_id"] = frame_id;
  d["pixels"] = scored.score.object.pixels;
  const auto v = metrics::metric_values(scored.score.object);
  const std::pair<const char*, double> values[] = {
      {"rmse", v ? v->rmse : 0.0}, {"rel", v ? v->rel : 0.0},   {"mae", v ? v->mae : 0.0},
      {"d105", v ? v->d105 : 0.0}, {"d110", v ? v->d110 : 0.0}, {"d125", v ? v->d125 : 0.0}};
  for (const auto& [key, value] : values) d[key] = v ? py::object(py::float_(value)) : py::none();
  if (!scored.extra) return d;
  // The same columns and cells as per_frame.csv, so the two cannot drift apart.
  const metrics::ExtraFrameScore& e = *scored.extra;
  const auto header = metrics::extra_csv_header(e.aligned_requested);
  const auto cells = metrics::extra_csv_cells(e, e.aligned_requested);
  for (std::size_t i = 0; i < header.size(); ++i)
    d[py::str(header[i])] =
        cells[i].empty() ? py::object(py::none()) : py::object(py::float_(std::stod(cells[i])));
  py::dict absent;
  const std::pair<const char*, const std::string*> reasons[] = {{"geometry", &e.geometry_absent},
                                                                {"normals", &e.normals_absent},
                                                                {"boundary", &e.boundary_absent},
                                                                {"aligned", &e.aligned_absent}};
  for (const auto& [group, reason] : reasons)
    if (!reason->empty()) absent[group] = *reason;
  d["extra_absent"] = absent;
  return d;
}

void warn_units(const ScoredPrediction& scored, const std::string& subject) {
  if (scored.score.units.empty()) return;
  const std::string text = subject + ": the prediction looks like the wrong depth unit (" +
                           metrics::units_finding_text(scored.score.units) +
                           "); it is scored as given, nothing was converted";
  if (PyErr_WarnEx(PyExc_UserWarning, text.c_str(), 1) != 0) throw py::error_already_set();
}

void register_scoring(py::module_& m) {
  m.def(
      "score",
      [](const py::handle& pred, const FrameObject& frame, const py::handle& protocol,
         bool extra_metrics, bool aligned) {
        const metrics::Protocol p =
            protocol.is_none()
                ? metrics::make_protocol(metrics::default_protocol_for(frame.frame.dataset))
                : protocol_argument(protocol);
        py::object holder;
        const std::string source = "frame " + frame.frame.id;
        const cv::Mat prediction = depth_from_python(pred, holder, source);
        ScoredPrediction scored;
        {
          py::gil_scoped_release release;
          const metrics::ScoringReference reference = metrics::prepare_reference(frame.frame, p);
          scored = score_prediction(prediction, frame.frame, reference, p,
                                    extra_options(extra_metrics, aligned),
                                    "the prediction given to score()");
        }
        warn_units(scored, "frame " + frame.frame.id);
        return per_frame_values(frame.frame.id, scored);
      },
      py::arg("pred"), py::arg("frame"), py::arg("protocol") = py::none(),
      py::arg("extra_metrics") = false, py::arg("aligned") = false,
      "Scores one prediction (HxW metres: numpy float32/float64, the buffer protocol or "
      "__array__, e.g. a CPU torch tensor; the frame's size or a documented resize of it, "
      "resized by the protocol) of `frame` under `protocol` (a Protocol or a name; None: the "
      "dataset's own): the per_frame.csv values as a dict (None for a frame with no scored "
      "pixel). extra_metrics=True adds the main job's --extra-metrics columns (bias_mm, "
      "chamfer_mm, normal_*, boundary_*; None where absent, the reasons in 'extra_absent'); "
      "aligned=True also the scale/shift-aligned aligned_* columns (as --aligned).");
}

}  // namespace hdc::python
