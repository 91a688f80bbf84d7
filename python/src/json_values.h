// nlohmann::json <-> Python values (dict, list, str, int, float, None), through Python's json
// module: doubles round-trip exactly both ways.
#pragma once

#include <pybind11/pybind11.h>

#include <nlohmann/json.hpp>

namespace hdc::python {

pybind11::object to_python(const nlohmann::json& value);
nlohmann::json from_python(const pybind11::handle& value);

}  // namespace hdc::python
