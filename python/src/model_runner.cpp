// hdc_eval.Model: the CPU runner (lib/model) on numpy inputs, as `hdc-eval run-model` runs it.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "arrays.h"
#include "bindings.h"
#include "frame_object.h"
#include "jobs/model_tensor.h"
#include "json_values.h"
#include "metrics/model_input.h"
#include "model/model.h"
#include "protocol_object.h"

namespace hdc::python {
namespace py = pybind11;
namespace {

class ModelObject {
 public:
  ModelObject(const std::string& path, int threads, const std::string& precision)
      : model_(std::make_unique<model::Model>(model::Model::load(path))) {
    model_->set_threads(threads);
    model_->set_precision(model::parse_precision(precision));
  }

  // One forward pass; one at a time (the runner parallelises inside a pass).
  model::Tensor forward(const model::Tensor& rgb, const model::Tensor& depth) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return model_->forward(rgb, depth);
  }
  void prepare(std::int64_t height, std::int64_t width) const {
    std::lock_guard<std::mutex> lock(mutex_);
    model_->prepare(height, width);
  }
  const model::Model& model() const { return *model_; }

 private:
  std::unique_ptr<model::Model> model_;
  mutable std::mutex mutex_;
};

std::string shape_of(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + ")";
}

// RGB as the runner takes it, (1, 3, H, W) in [0, 1]: uint8 (H, W, 3) R,G,B divided by 255 (as
// run-model does for an image file), or float32 (3, H, W) / (1, 3, H, W) already in [0, 1] (as
// run-model takes a .npy).
model::Tensor rgb_tensor(const py::handle& value) {
  py::array a = native_array(value);
  if (a.dtype().equal(py::dtype::of<std::uint8_t>())) {
    if (a.ndim() != 3 || a.shape(2) != 3)
      throw py::value_error("rgb: a uint8 image must have shape (H, W, 3), got " + shape_of(a));
    const auto img = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>(a);
    const auto h = img.shape(0), w = img.shape(1);
    model::Tensor t = model::Tensor::map(3, h, w);
    const std::uint8_t* p = img.data();
    for (py::ssize_t y = 0; y < h; ++y)
      for (py::ssize_t x = 0; x < w; ++x)
        for (int c = 0; c < 3; ++c)
          t.at(c, y, x) = static_cast<float>(p[(y * w + x) * 3 + c]) / 255.0f;
    return t;
  }
  if (a.dtype().kind() != 'f')
    throw py::type_error("rgb: expected uint8 (H, W, 3) or float (3, H, W) in [0, 1], got dtype " +
                         py::str(a.dtype()).cast<std::string>());
  const bool chw =
      (a.ndim() == 3 && a.shape(0) == 3) || (a.ndim() == 4 && a.shape(0) == 1 && a.shape(1) == 3);
  if (!chw)
    throw py::value_error("rgb: a float array must have shape (3, H, W) or (1, 3, H, W), got " +
                          shape_of(a));
  const auto f = py::array_t<float, py::array::c_style | py::array::forcecast>(a);
  const auto h = f.shape(f.ndim() - 2), w = f.shape(f.ndim() - 1);
  std::vector<float> data(f.data(), f.data() + f.size());
  model::Tensor t({1, 3, h, w}, data);
  jobs::check_model_rgb(t, "rgb");  // run-model's checks: 0..255 given as float is refused
  return t;
}

// Depth (1, H, W) metres from float (H, W), (1, H, W) or (1, 1, H, W).
model::Tensor depth_tensor(const py::handle& value) {
  py::array a = native_array(value);
  if (a.dtype().kind() != 'f')
    throw py::type_error("depth: expected float metres, got dtype " +
                         py::str(a.dtype()).cast<std::string>());
  std::vector<py::ssize_t> shape(a.shape(), a.shape() + a.ndim());
  while (shape.size() > 2 && shape.front() == 1) shape.erase(shape.begin());
  if (shape.size() != 2) throw py::value_error("depth: expected shape (H, W), got " + shape_of(a));
  const auto f = py::array_t<float, py::array::c_style | py::array::forcecast>(a);
  std::vector<float> data(f.data(), f.data() + f.size());
  model::Tensor t({1, shape[0], shape[1]}, data);
  jobs::check_model_depth(t, "depth");
  return t;
}

metrics::Protocol protocol_for(const FrameObject& frame, const py::handle& protocol) {
  return protocol.is_none()
             ? metrics::make_protocol(metrics::default_protocol_for(frame.frame.dataset))
             : protocol_argument(protocol);
}

py::array_t<float> to_array(const model::Tensor& out) {
  const auto h = out.dim(out.rank() - 2), w = out.dim(out.rank() - 1);
  py::array_t<float> result({h, w});
  std::copy(out.data(), out.data() + h * w, result.mutable_data());
  return result;
}

}  // namespace

void register_model(py::module_& m) {
  m.def(
      "model_input",
      [](const FrameObject& frame, const py::handle& protocol) {
        const metrics::Protocol p = protocol_for(frame, protocol);
        metrics::ModelInput input;
        {
          py::gil_scoped_release release;
          input = metrics::model_input(frame.frame, p);
        }
        py::array_t<float> rgb(
            {py::ssize_t{3}, py::ssize_t{input.height}, py::ssize_t{input.width}});
        std::copy(input.rgb.begin(), input.rgb.end(), rgb.mutable_data());
        py::array_t<float> depth({py::ssize_t{input.height}, py::ssize_t{input.width}});
        for (int y = 0; y < input.height; ++y)
          std::copy(input.depth.ptr<float>(y), input.depth.ptr<float>(y) + input.width,
                    depth.mutable_data() + static_cast<std::ptrdiff_t>(y) * input.width);
        return py::make_tuple(rgb, depth);
      },
      py::arg("frame"), py::arg("protocol") = py::none(),
      "(rgb (3, H, W) float32 in [0, 1], depth (H, W) float32 metres) at the protocol's model "
      "input size, prepared exactly as the main job prepares a model method's input (RGB "
      "bilinear / 255, depth floor-nearest then the protocol's input depth range)");

  py::class_<ModelObject>(m, "Model",
                          "A TDCNet / HDCNet / DFNet weights file (.h5, format v1) on the CPU "
                          "runner.")
      .def(py::init([](const std::string& path, int threads, const std::string& precision) {
             py::gil_scoped_release release;
             return new ModelObject(path, threads, precision);
           }),
           py::arg("path"), py::arg("threads") = 0, py::arg("precision") = "fp32",
           "threads: runner threads (0 = all cores); precision: fp32 or bf16 (CPUs with native "
           "bf16 only)")
      .def(
          "predict",
          [](const ModelObject& self, const py::handle& rgb, const py::handle& depth) {
            const model::Tensor r = rgb_tensor(rgb);
            const model::Tensor d = depth_tensor(depth);
            model::Tensor out;
            {
              py::gil_scoped_release release;
              out = self.forward(r, d);
            }
            return to_array(out);
          },
          py::arg("rgb"), py::arg("depth"),
          "completed depth (H, W) float32 metres from rgb (uint8 (H, W, 3), or float (3, H, W) "
          "in [0, 1]) and raw depth (float (H, W) metres, 0 = hole); GIL released")
      .def(
          "prepare",
          [](const ModelObject& self, std::int64_t height, std::int64_t width) {
            py::gil_scoped_release release;
            self.prepare(height, width);
          },
          py::arg("height"), py::arg("width"),
          "compile the kernels, lay out the weights and plan the memory for inputs of this size "
          "now (one pass on a neutral input), so that the first predict() at that size runs at "
          "the steady-state speed; GIL released")
      .def(
          "predict_frame",
          [](const ModelObject& self, const FrameObject& frame, const py::handle& protocol) {
            const metrics::Protocol p = protocol_for(frame, protocol);
            model::Tensor out;
            {
              py::gil_scoped_release release;
              const jobs::ModelTensors input =
                  jobs::model_tensors(metrics::model_input(frame.frame, p));
              out = self.forward(input.rgb, input.depth);
            }
            return to_array(out);
          },
          py::arg("frame"), py::arg("protocol") = py::none(),
          "the main job's prediction of this model method for `frame` (model_input(), one "
          "forward pass; at the model input size, which scoring resizes)")
      .def_property_readonly("arch", [](const ModelObject& self) { return self.model().arch(); })
      .def_property_readonly(
          "config", [](const ModelObject& self) { return to_python(self.model().config()); })
      .def_property_readonly("path",
                             [](const ModelObject& self) { return self.model().path().string(); });
}

}  // namespace hdc::python
