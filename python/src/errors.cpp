#include "bindings.h"

#include "calib/error.h"
#include "core/error.h"
#include "io/error.h"
#include "jobs/error.h"
#include "metrics/error.h"
#include "model/error.h"
#include "reports/error.h"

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
  static PyObject* job_error = PyErr_NewExceptionWithDoc(
      "hdc_eval.JobError",
      "A job's options or output folder do not make a run (a folder holding another result, "
      "an incomplete input folder, shards of different runs).",
      base, nullptr);
  static PyObject* calib_error = PyErr_NewExceptionWithDoc(
      "hdc_eval.CalibError", "Inputs the alignment checks cannot work on at all.", base, nullptr);
  static PyObject* reports_error = PyErr_NewExceptionWithDoc(
      "hdc_eval.ReportsError", "An unreadable or malformed evaluation folder for a report.", base,
      nullptr);
  m.attr("Error") = py::handle(base);
  m.attr("JobError") = py::handle(job_error);
  m.attr("CalibError") = py::handle(calib_error);
  m.attr("ReportsError") = py::handle(reports_error);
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
    } catch (const jobs::JobError& e) {
      PyErr_SetString(job_error, e.what());
    } catch (const calib::CalibError& e) {
      PyErr_SetString(calib_error, e.what());
    } catch (const reports::ReportsError& e) {
      PyErr_SetString(reports_error, e.what());
    } catch (const hdc::Error& e) {
      // The root (core::FileError and any later subclass): never a bare RuntimeError.
      PyErr_SetString(base, e.what());
    }
  });
}

}  // namespace hdc::python
