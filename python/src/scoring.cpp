// hdc_eval.score(pred, frame, protocol).
#include "scoring.h"
#include "bindings.h"

#include "arrays.h"
#include "frame_object.h"
#include "protocol_object.h"

namespace hdc::python {
namespace py = pybind11;

metrics::FrameScore score_prediction(const cv::Mat& prediction, const io::Frame& frame,
                                     const metrics::ScoringReference& reference,
                                     const metrics::Protocol& protocol) {
  const cv::Mat at_size = metrics::prediction_at_scoring_size(prediction, protocol, frame.id);
  return metrics::score_frame(at_size, reference, protocol);
}

py::dict per_frame_values(const std::string& frame_id, const metrics::FrameScore& score) {
  py::dict d;
  d["frame_id"] = frame_id;
  d["pixels"] = score.object.pixels;
  const auto v = metrics::metric_values(score.object);
  const std::pair<const char*, double> values[] = {
      {"rmse", v ? v->rmse : 0.0}, {"rel", v ? v->rel : 0.0},   {"mae", v ? v->mae : 0.0},
      {"d105", v ? v->d105 : 0.0}, {"d110", v ? v->d110 : 0.0}, {"d125", v ? v->d125 : 0.0}};
  for (const auto& [key, value] : values) d[key] = v ? py::object(py::float_(value)) : py::none();
  return d;
}

void register_scoring(py::module_& m) {
  m.def(
      "score",
      [](const py::handle& pred, const FrameObject& frame, const py::handle& protocol) {
        const metrics::Protocol p =
            protocol.is_none()
                ? metrics::make_protocol(metrics::default_protocol_for(frame.frame.dataset))
                : protocol_argument(protocol);
        py::object holder;
        const cv::Mat prediction = depth_from_python(pred, holder, "frame " + frame.frame.id);
        metrics::FrameScore score;
        {
          py::gil_scoped_release release;
          const metrics::ScoringReference reference = metrics::prepare_reference(frame.frame, p);
          score = score_prediction(prediction, frame.frame, reference, p);
        }
        return per_frame_values(frame.frame.id, score);
      },
      py::arg("pred"), py::arg("frame"), py::arg("protocol") = py::none(),
      "Scores one prediction (HxW metres: numpy float32/float64, the buffer protocol or "
      "__array__, e.g. a CPU torch tensor; any size, resized by the protocol) of `frame` under "
      "`protocol` (a Protocol or a name; None: the dataset's own): the per_frame.csv values as a "
      "dict (None for a frame with no scored pixel).");
}

}  // namespace hdc::python
