// The parts of the hdc_eval module, each registered by its own file.
#pragma once

#include <pybind11/pybind11.h>

namespace hdc::python {

void register_errors(pybind11::module_& m);     // errors.cpp
void register_protocols(pybind11::module_& m);  // protocols.cpp
void register_datasets(pybind11::module_& m);   // datasets.cpp
void register_readers(pybind11::module_& m);    // reader_classes.cpp, after register_datasets
void register_scoring(pybind11::module_& m);    // scoring.cpp
void register_evaluator(pybind11::module_& m);  // evaluator.cpp
void register_model(pybind11::module_& m);      // model_runner.cpp

}  // namespace hdc::python
