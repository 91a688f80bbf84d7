// One hdc_eval.Dataset subclass per registered reader (io/dataset_registry.h), named by its
// display name (hdc_eval.TransCG, hdc_eval.ClearGrasp, ...): Cls(root, <the reader's options in
// registration order>, parts=None), each option also as a keyword. The class only maps its
// arguments onto Dataset(dataset, root, parts, **options), which checks and opens the selection,
// so pickling and everything else are Dataset's.
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "bindings.h"
#include "io/dataset_registry.h"

namespace hdc::python {
namespace py = pybind11;
namespace {

// "TransCG(root, split='test', camera='both', parts=None): <description>. <options>."
std::string class_doc(const io::DatasetReaderInfo& reader) {
  std::string signature = "root";
  std::string options;
  for (const io::ReaderOption& o : reader.options) {
    const std::string keyword = io::option_name(o.option, io::OptionSpelling::kPython);
    signature += ", " + keyword + "=" +
                 (o.default_value.empty() ? std::string("None") : "'" + o.default_value + "'");
    options += "; " + keyword + ": " + io::describe_option(o);
  }
  return reader.display_name + "(" + signature + ", parts=None): " + reader.description + options +
         "; None = the default. parts: the parts to decode, e.g. ('depth', 'gt', " +
         "'mask') leaves out rgb (default: all).";
}

// __init__(self, root, *options, parts=None, **keywords) -> Dataset.__init__(self, name, root,
// parts, **options). Another reader's option is passed on, so that the check names it.
py::cpp_function reader_init(const io::DatasetReaderInfo& reader, py::object base_init) {
  std::vector<std::string> keywords;
  for (const io::ReaderOption& o : reader.options)
    keywords.push_back(io::option_name(o.option, io::OptionSpelling::kPython));
  return py::cpp_function([name = reader.name, display = reader.display_name, keywords, base_init](
                              py::object self, py::args args, py::kwargs kwargs) {
    const std::size_t most = keywords.size() + 2;  // root, the options, parts
    if (args.size() > most)
      throw py::type_error(display + "() takes at most " + std::to_string(most) +
                           " positional arguments (" + std::to_string(args.size()) + " given)");
    py::object root, parts = py::none();
    py::dict options;
    for (std::size_t i = 0; i < args.size(); ++i) {
      if (i == 0)
        root = args[i];
      else if (i <= keywords.size())
        options[keywords[i - 1].c_str()] = args[i];
      else
        parts = args[i];
    }
    for (const auto& [key, value] : kwargs) {
      const std::string keyword = py::str(key);
      const bool given = keyword == "root"    ? bool(root)
                         : keyword == "parts" ? args.size() == most
                                              : options.contains(keyword);
      if (given)
        throw py::type_error(display + "() got multiple values for argument '" + keyword + "'");
      if (keyword == "root")
        root = py::reinterpret_borrow<py::object>(value);
      else if (keyword == "parts")
        parts = py::reinterpret_borrow<py::object>(value);
      else
        options[key] = value;
    }
    if (!root) throw py::type_error(display + "() missing required argument 'root'");
    base_init(self, name, root, parts, **options);
  });
}

}  // namespace

void register_readers(py::module_& m) {
  const py::object base = m.attr("Dataset");
  // A class statement's equivalent: the base's metaclass called with (name, bases, namespace).
  const py::object metaclass =
      py::reinterpret_borrow<py::object>(reinterpret_cast<PyObject*>(Py_TYPE(base.ptr())));
  py::list classes;
  for (const io::DatasetReaderInfo& reader : io::dataset_readers()) {
    py::dict ns;
    ns["__module__"] = m.attr("__name__");
    ns["__doc__"] = class_doc(reader);
    // A plain function in a class namespace does not bind `self`; an instance method does.
    const py::cpp_function init = reader_init(reader, base.attr("__init__"));
    ns["__init__"] = py::reinterpret_steal<py::object>(PyInstanceMethod_New(init.ptr()));
    py::object cls = metaclass(reader.display_name, py::make_tuple(base), ns);
    m.attr(reader.display_name.c_str()) = cls;
    classes.append(cls);
  }
  m.attr("reader_classes") = py::tuple(classes);
}

}  // namespace hdc::python
