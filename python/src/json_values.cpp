#include "json_values.h"

#include <string>

namespace hdc::python {
namespace py = pybind11;

py::object to_python(const nlohmann::json& value) {
  return py::module_::import("json").attr("loads")(value.dump());
}

nlohmann::json from_python(const py::handle& value) {
  const std::string text = py::module_::import("json")
                               .attr("dumps")(value, py::arg("allow_nan") = false)
                               .cast<std::string>();
  return nlohmann::json::parse(text);
}

}  // namespace hdc::python
