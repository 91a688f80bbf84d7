// hdc_eval.Protocol, hdc_eval.protocol(name, ...), hdc_eval.protocol_names().
#include <pybind11/stl.h>

#include <string>

#include "bindings.h"
#include "json_values.h"
#include "metrics/error.h"
#include "protocol_object.h"
#include "runs/run_record.h"

namespace hdc::python {
namespace py = pybind11;
namespace {

// One parameter's value as JSON. NaN, infinity or an object JSON cannot hold is refused here,
// naming the parameter, before it could reach the protocol (NaN passes every bound check).
nlohmann::json parameter_value(const std::string& protocol, const std::string& key,
                               const py::handle& value) {
  try {
    return from_python(value);
  } catch (const py::error_already_set&) {
    const std::string shown = py::repr(value).cast<std::string>();
    throw metrics::MetricsError("protocol '" + protocol + "': " + key + " = " + shown +
                                ": not a finite number or JSON value");
  }
}

// protocol_from_json checks the fields (Protocol::invalid_reason).
metrics::Protocol from_dict(const py::handle& fields) {
  if (!py::isinstance<py::dict>(fields)) return metrics::protocol_from_json(from_python(fields));
  const py::dict d = py::reinterpret_borrow<py::dict>(fields);
  const std::string name = d.contains("name") ? py::str(d["name"]).cast<std::string>() : "";
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [key, value] : d) {
    const std::string k = py::str(key);
    j[k] = parameter_value(name, k, value);
  }
  return metrics::protocol_from_json(j);
}

// Protocol(name='transcg', empty_mask_rule='exclude', ...): every parameter, Python-style.
std::string repr(const metrics::Protocol& p) {
  const nlohmann::json fields = metrics::to_json(p);  // items() does not own its object
  std::string text = "Protocol(name=" + py::repr(py::str(p.name)).cast<std::string>();
  for (const auto& [key, value] : fields.items()) {
    if (key == "name") continue;
    text += ", " + key + "=" + py::repr(to_python(value)).cast<std::string>();
  }
  return text + ")";
}

}  // namespace

metrics::Protocol protocol_argument(const py::handle& value) {
  if (py::isinstance<py::str>(value)) return metrics::make_protocol(value.cast<std::string>());
  return value.cast<metrics::Protocol>();
}

void register_protocols(py::module_& m) {
  py::class_<metrics::Protocol>(m, "Protocol",
                                "An evaluation protocol: every parameter that decides a number "
                                "(attributes as in summary.json's protocol block).")
      .def_static("from_dict", &from_dict, py::arg("fields"),
                  "a protocol from to_dict()'s form (validated)")
      .def("to_dict", [](const metrics::Protocol& p) { return to_python(metrics::to_json(p)); })
      .def("__getattr__",
           [](const metrics::Protocol& p, const std::string& name) -> py::object {
             const nlohmann::json j = metrics::to_json(p);
             if (!j.contains(name))
               throw py::attribute_error("Protocol has no parameter '" + name + "'");
             return to_python(j[name]);
           })
      .def("__dir__",
           [](const metrics::Protocol& p) {
             std::vector<std::string> names = {"to_dict", "from_dict"};
             const nlohmann::json fields = metrics::to_json(p);
             for (const auto& [key, value] : fields.items()) names.push_back(key);
             return names;
           })
      .def("__repr__", &repr)
      .def("__str__", &repr)
      .def("__eq__",
           [](const metrics::Protocol& a, const metrics::Protocol& b) {
             return metrics::to_json(a) == metrics::to_json(b);
           })
      .def(py::pickle([](const metrics::Protocol& p) { return metrics::to_json(p).dump(); },
                      [](const std::string& s) {
                        return metrics::protocol_from_json(nlohmann::json::parse(s));
                      }));

  m.def(
      "protocol",
      [](const std::string& name, const py::object& min_depth, const py::object& max_depth,
         bool compat, const py::kwargs& fields) {
        metrics::ProtocolOverrides o;
        if (!min_depth.is_none()) o.min_depth = min_depth.cast<double>();
        if (!max_depth.is_none()) o.max_depth = max_depth.cast<double>();
        o.compat = compat;
        metrics::Protocol p = metrics::make_protocol(name, o);
        if (fields.empty()) return p;
        nlohmann::json j = metrics::to_json(p);
        for (const auto& [key, value] : fields) {
          const std::string k = py::str(key);
          if (!j.contains(k))
            throw metrics::MetricsError("protocol " + name + ": no parameter '" + k + "'");
          j[k] = parameter_value(name, k, value);
        }
        return metrics::protocol_from_json(j);  // checked there, as from_dict
      },
      py::arg("name"), py::arg("min_depth") = py::none(), py::arg("max_depth") = py::none(),
      py::arg("compat") = false,
      "The named protocol with its published defaults. min_depth / max_depth / compat are the "
      "main job's --min-depth / --max-depth / --compat; any other parameter may be given by its "
      "name (see Protocol.to_dict()).");
  m.def("protocol_names", &metrics::protocol_names, "names accepted by protocol()");
}

}  // namespace hdc::python
