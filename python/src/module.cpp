// The hdc_eval extension module: the exact readers, protocols and scoring of lib/io and
// lib/metrics and the CPU runner of lib/model, for Python training and evaluation loops.
#include <pybind11/pybind11.h>

#include "bindings.h"
#include "core/build_info.h"

PYBIND11_MODULE(_native, m) {
  m.doc() = "hdc-eval's C++ readers, protocols, scoring and CPU model runner";
  m.attr("__version__") = hdc::core::hdc_eval_version();
  hdc::python::register_errors(m);
  hdc::python::register_protocols(m);
  hdc::python::register_datasets(m);
  hdc::python::register_readers(m);
  hdc::python::register_scoring(m);
  hdc::python::register_evaluator(m);
  hdc::python::register_model(m);
}
