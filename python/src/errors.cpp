#include "bindings.h"

#include "io/error.h"
#include "metrics/error.h"
#include "model/error.h"

namespace hdc::python {
namespace py = pybind11;

void register_errors(py::module_& m) {
  // Module-lifetime objects (the translator outlives any function scope).
  static PyObject* base = PyErr_NewExceptionWithDoc(
      "hdc_eval.Error", "An hdc-eval library error; the message names the file, frame and field.",
      PyExc_RuntimeError, nullptr);
  static PyObject* io_error = PyErr_NewExceptionWithDoc(
      "hdc_eval.IoError",
      "Bad input data (missing or corrupt file, wrong bit depth, bad metadata). Attributes: file, "
      "frame_id, field, problem.",
      base, nullptr);
  static PyObject* metrics_error = PyErr_NewExceptionWithDoc(
      "hdc_eval.MetricsError", "A bad evaluation request (protocol, prediction, method).", base,
      nullptr);
  static PyObject* model_error = PyErr_NewExceptionWithDoc(
      "hdc_eval.ModelError", "A weights file or model input the runner cannot use.", base, nullptr);
  m.attr("Error") = py::handle(base);
  m.attr("IoError") = py::handle(io_error);
  m.attr("MetricsError") = py::handle(metrics_error);
  m.attr("ModelError") = py::handle(model_error);

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const io::IoError& e) {
      py::object error = py::reinterpret_borrow<py::object>(io_error)(e.what());
      error.attr("file") = e.file();
      error.attr("frame_id") = e.frame_id();
      error.attr("field") = e.field();
      error.attr("problem") = e.problem();
      PyErr_SetObject(io_error, error.ptr());
    } catch (const metrics::MetricsError& e) {
      PyErr_SetString(metrics_error, e.what());
    } catch (const model::ModelError& e) {
      PyErr_SetString(model_error, e.what());
    }
  });
}

}  // namespace hdc::python
