// hdc_eval.Frame and hdc_eval.Dataset, which opens any registered reader
// (io/dataset_registry.h); the per-reader classes (hdc_eval.TransCG, ...) are reader_classes.cpp.
#include <pybind11/stl.h>

#include <algorithm>
#include <deque>
#include <future>
#include <optional>
#include <string>
#include <vector>

#include "arrays.h"
#include "bindings.h"
#include "frame_object.h"
#include "io/dataset_registry.h"
#include "metrics/error.h"

namespace hdc::python {
namespace py = pybind11;
namespace {

// A dataset selection opened by the C++ reader; cheap to copy (the index is shared).
struct DatasetObject {
  std::shared_ptr<const io::DatasetOptions> selection;
  std::shared_ptr<const io::Dataset> dataset;
  io::LoadParts parts;

  std::size_t size() const { return dataset->size(); }

  FrameObject load(std::size_t index) const {
    FrameObject f;
    f.frame = dataset->load(index, parts);
    f.selection = selection;
    f.index = index;
    return f;
  }
  // Python index (negative from the end) -> position; IndexError outside.
  std::size_t position(py::ssize_t i) const {
    const auto n = static_cast<py::ssize_t>(size());
    if (i < 0) i += n;
    if (i < 0 || i >= n) throw py::index_error("frame index out of range");
    return static_cast<std::size_t>(i);
  }
};

// `parts`: names of the parts to decode. Only RGB is optional; depth, gt and mask are what every
// frame is scored with, so they are always decoded.
io::LoadParts parse_parts(const py::object& parts) {
  io::LoadParts result;
  if (parts.is_none()) return result;
  result.rgb = false;
  for (const py::handle item : parts) {
    const std::string name = py::str(item);
    if (name == "rgb")
      result.rgb = true;
    else if (name != "depth" && name != "gt" && name != "mask")
      throw py::value_error("parts: unknown part '" + name + "' (rgb, depth, gt, mask)");
  }
  return result;
}

// The selection a Python caller gives: the reader's name, its root (str or os.PathLike) and
// the options as keywords (split=, camera=, subset=; None = not given).
io::DatasetOptions selection_from_keywords(const std::string& dataset, const py::object& root,
                                           const py::dict& options) {
  io::DatasetOptions o;
  o.dataset = dataset;
  o.root = py::module_::import("os").attr("fspath")(root).cast<std::string>();
  for (const auto& [key, value] : options) {
    const std::string keyword = py::str(key);
    const auto& all = io::all_dataset_options();
    const auto option = std::find_if(all.begin(), all.end(), [&](io::DatasetOption x) {
      return io::option_name(x, io::OptionSpelling::kPython) == keyword;
    });
    if (option == all.end()) {
      std::string names;
      for (const io::DatasetOption x : all)
        names += (names.empty() ? "" : ", ") + io::option_name(x, io::OptionSpelling::kPython);
      throw py::type_error("unexpected keyword argument '" + keyword +
                           "' (the selection options are " + names + ")");
    }
    if (value.is_none()) continue;
    const bool is_str = py::isinstance<py::str>(value);
    if (*option == io::DatasetOption::kSubsets) {
      o.subsets = is_str ? std::vector<std::string>{value.cast<std::string>()}
                         : value.cast<std::vector<std::string>>();
      continue;
    }
    if (!is_str) throw py::type_error(keyword + ": expected a str or None");
    (*option == io::DatasetOption::kSplit ? o.split : o.camera) = value.cast<std::string>();
  }
  return o;
}

// The options of a resolved selection as keywords: every option its reader takes.
py::dict selection_keywords(const io::DatasetOptions& o) {
  py::dict d;
  for (const io::ReaderOption& r : io::find_dataset_reader(o.dataset).options) {
    const std::string keyword = io::option_name(r.option, io::OptionSpelling::kPython);
    if (r.option == io::DatasetOption::kSplit) d[keyword.c_str()] = o.split;
    if (r.option == io::DatasetOption::kCamera) d[keyword.c_str()] = o.camera;
    if (r.option == io::DatasetOption::kSubsets) d[keyword.c_str()] = o.subsets;
  }
  return d;
}

DatasetObject open(const io::DatasetOptions& options, const py::object& parts) {
  DatasetObject d;
  d.parts = parse_parts(parts);
  // The resolved selection (defaults filled in) is what frames and the Evaluator compare:
  // TransCG(root) and TransCG(root, split="test") are one selection.
  auto selection = std::make_shared<const io::DatasetOptions>(
      io::resolve_dataset_options(options, io::OptionSpelling::kPython));
  {
    py::gil_scoped_release release;
    d.dataset = io::open_dataset(*selection);
  }
  d.selection = std::move(selection);
  return d;
}

py::tuple parts_state(const io::LoadParts& parts) {
  return parts.rgb ? py::make_tuple("rgb", "depth", "gt", "mask")
                   : py::make_tuple("depth", "gt", "mask");
}

// Decodes frames ahead of the caller on `ahead` background threads (the GIL is not needed for
// decoding), in order; a frame's error is raised when the loop reaches it.
class FrameIterator {
 public:
  FrameIterator(DatasetObject dataset, std::size_t ahead)
      : dataset_(std::move(dataset)), ahead_(std::max<std::size_t>(ahead, 1)) {}
  FrameIterator(FrameIterator&&) = default;
  FrameIterator(const FrameIterator&) = delete;

  FrameObject next() {
    while (pending_.size() < ahead_ && scheduled_ < dataset_.size()) {
      const std::size_t index = scheduled_++;
      pending_.push_back(
          std::async(std::launch::async, [d = dataset_, index] { return d.load(index); }));
    }
    if (pending_.empty()) throw py::stop_iteration();
    std::future<FrameObject> f = std::move(pending_.front());
    pending_.pop_front();
    py::gil_scoped_release release;
    return f.get();
  }

  ~FrameIterator() {
    // Frames still decoding finish without the GIL (they never take it).
    py::gil_scoped_release release;
    pending_.clear();
  }

 private:
  DatasetObject dataset_;
  std::size_t ahead_;
  std::size_t scheduled_ = 0;
  std::deque<std::future<FrameObject>> pending_;
};

py::array_t<double> intrinsics_matrix(const io::Intrinsics& k) {
  py::array_t<double> m({3, 3});
  auto v = m.mutable_unchecked<2>();
  const double values[3][3] = {{k.fx, 0.0, k.cx}, {0.0, k.fy, k.cy}, {0.0, 0.0, 1.0}};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) v(r, c) = values[r][c];
  return m;
}

py::dict sources_dict(const io::FrameSources& s) {
  py::dict d;
  d["rgb"] = s.rgb;
  d["depth"] = s.raw_depth;
  d["gt"] = s.gt_depth;
  d["mask"] = s.mask;
  d["intrinsics"] = s.intrinsics;
  d["metadata"] = s.metadata;
  return d;
}

py::tuple selection_state(const std::shared_ptr<const io::DatasetOptions>& s) {
  if (!s) return py::make_tuple();
  return py::make_tuple(s->dataset, s->root.string(), s->split, s->camera, s->subsets);
}

std::shared_ptr<const io::DatasetOptions> selection_from_state(const py::tuple& t) {
  if (t.size() == 0) return nullptr;
  io::DatasetOptions o;
  o.dataset = t[0].cast<std::string>();
  o.root = t[1].cast<std::string>();
  o.split = t[2].cast<std::optional<std::string>>();
  o.camera = t[3].cast<std::optional<std::string>>();
  o.subsets = t[4].cast<std::vector<std::string>>();
  return std::make_shared<const io::DatasetOptions>(std::move(o));
}

const char* const kMaterialNames[] = {"unknown", "diffuse", "transparent", "specular"};

std::string material_name(io::InstanceMaterial m) { return kMaterialNames[static_cast<int>(m)]; }

io::InstanceMaterial material_from_name(const std::string& name) {
  for (int k = 0; k < 4; ++k)
    if (name == kMaterialNames[k]) return static_cast<io::InstanceMaterial>(k);
  throw py::value_error("unknown instance material '" + name + "'");
}

py::list instance_table_list(const std::vector<io::Instance>& table) {
  py::list out;
  for (const io::Instance& i : table) {
    py::dict d;
    d["id"] = i.id;
    d["label"] = i.label;
    d["name"] = i.name;
    d["material"] = material_name(i.material);
    out.append(d);
  }
  return out;
}

py::list instance_table_state(const std::vector<io::Instance>& table) {
  py::list out;
  for (const io::Instance& i : table)
    out.append(py::make_tuple(i.id, i.label, i.name, material_name(i.material)));
  return out;
}

std::vector<io::Instance> instance_table_from_state(const py::list& state) {
  std::vector<io::Instance> table;
  for (const py::handle& h : state) {
    const py::tuple e = h.cast<py::tuple>();
    table.push_back({e[0].cast<int>(), e[1].cast<int>(), e[2].cast<std::string>(),
                     material_from_name(e[3].cast<std::string>())});
  }
  return table;
}

// Pickled frames carry their pixels as numpy arrays (DataLoader workers send frames this way).
py::tuple frame_state(const FrameObject& f) {
  const io::Frame& x = f.frame;
  const io::Intrinsics& k = x.intrinsics;
  const io::FrameSources& s = x.sources;
  return py::make_tuple(
      py::make_tuple(x.id, x.dataset, x.camera, x.scene_type, x.objects),
      py::make_tuple(to_numpy(x.rgb), to_numpy(x.raw_depth), to_numpy(x.gt_depth),
                     to_numpy(x.mask)),
      py::make_tuple(k.fx, k.fy, k.cx, k.cy, k.width, k.height),
      py::make_tuple(s.rgb, s.raw_depth, s.gt_depth, s.mask, s.intrinsics, s.metadata),
      py::make_tuple(x.raw_non_finite, x.gt_non_finite, f.index), selection_state(f.selection),
      py::make_tuple(to_numpy(x.instances), instance_table_state(x.instance_table)));
}

FrameObject frame_from_state(const py::tuple& t) {
  // 6 entries: a frame pickled before frames carried instances.
  if (t.size() != 6 && t.size() != 7) throw py::value_error("not a pickled hdc_eval.Frame");
  FrameObject f;
  io::Frame& x = f.frame;
  const py::tuple names = t[0], pixels = t[1], k = t[2], s = t[3], counts = t[4];
  x.id = names[0].cast<std::string>();
  x.dataset = names[1].cast<std::string>();
  x.camera = names[2].cast<std::string>();
  x.scene_type = names[3].cast<std::string>();
  if (names.size() > 4) x.objects = names[4].cast<std::vector<std::string>>();
  x.rgb = mat_from_numpy(pixels[0], CV_8UC3, "frame " + x.id + " rgb");
  x.raw_depth = mat_from_numpy(pixels[1], CV_32FC1, "frame " + x.id + " depth");
  x.gt_depth = mat_from_numpy(pixels[2], CV_32FC1, "frame " + x.id + " gt");
  x.mask = mat_from_numpy(pixels[3], CV_8UC1, "frame " + x.id + " mask");
  x.intrinsics = {k[0].cast<double>(), k[1].cast<double>(), k[2].cast<double>(),
                  k[3].cast<double>(), k[4].cast<int>(),    k[5].cast<int>()};
  x.sources = {s[0].cast<std::string>(), s[1].cast<std::string>(), s[2].cast<std::string>(),
               s[3].cast<std::string>(), s[4].cast<std::string>(), s[5].cast<std::string>()};
  x.raw_non_finite = counts[0].cast<std::size_t>();
  x.gt_non_finite = counts[1].cast<std::size_t>();
  f.index = counts[2].cast<std::size_t>();
  f.selection = selection_from_state(t[5]);
  if (t.size() == 7) {
    const py::tuple instances = t[6];
    x.instances = mat_from_numpy(instances[0], CV_32SC1, "frame " + x.id + " instances");
    x.instance_table = instance_table_from_state(instances[1].cast<py::list>());
  }
  return f;
}

py::dict record_dict(const io::FrameRecord& r) {
  py::dict d;
  d["id"] = r.id;
  d["camera"] = r.camera;
  d["scene_type"] = r.scene_type;
  d["split"] = r.split;
  d["objects"] = r.objects;
  d["sources"] = sources_dict(r.sources);
  return d;
}

void bind_frame(py::module_& m) {
  py::class_<FrameObject>(m, "Frame",
                          "One decoded frame: numpy views of its pixels (rgb HxWx3 uint8 R,G,B or "
                          "None when not decoded, depth and gt HxW float32 metres with 0 = no "
                          "depth, mask HxW uint8 255 = object) and its facts.")
      .def_property_readonly("id", [](const FrameObject& f) { return f.frame.id; })
      .def_property_readonly("dataset", [](const FrameObject& f) { return f.frame.dataset; })
      .def_property_readonly("camera", [](const FrameObject& f) { return f.frame.camera; })
      .def_property_readonly("scene_type", [](const FrameObject& f) { return f.frame.scene_type; })
      .def_property_readonly(
          "objects", [](const FrameObject& f) { return f.frame.objects; },
          "TransCG: the object ids of the frame's scene (model_list); [] where none are listed")
      .def_property_readonly(
          "index", [](const FrameObject& f) { return f.index; },
          "position in the dataset it was loaded from")
      .def_property_readonly("rgb", [](const FrameObject& f) { return to_numpy(f.frame.rgb); })
      .def_property_readonly("depth",
                             [](const FrameObject& f) { return to_numpy(f.frame.raw_depth); })
      .def_property_readonly("gt", [](const FrameObject& f) { return to_numpy(f.frame.gt_depth); })
      .def_property_readonly("mask", [](const FrameObject& f) { return to_numpy(f.frame.mask); })
      .def_property_readonly(
          "intrinsics", [](const FrameObject& f) { return intrinsics_matrix(f.frame.intrinsics); },
          "3x3 float64 [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] at the frame's size")
      .def_property_readonly(
          "instances", [](const FrameObject& f) { return to_numpy(f.frame.instances); },
          "HxW int32 instance ids as the dataset stores them (DREDS, STD), or None; a pixel is "
          "of an instance when its id is in instance_table")
      .def_property_readonly(
          "instance_table",
          [](const FrameObject& f) { return instance_table_list(f.frame.instance_table); },
          "the frame's instances (DREDS/STD meta.txt), dicts with id, label, name and material "
          "('diffuse', 'transparent', 'specular'); [] where the dataset has none")
      .def_property_readonly("width", [](const FrameObject& f) { return f.frame.width(); })
      .def_property_readonly("height", [](const FrameObject& f) { return f.frame.height(); })
      .def_property_readonly("sources",
                             [](const FrameObject& f) { return sources_dict(f.frame.sources); })
      .def_property_readonly("depth_non_finite",
                             [](const FrameObject& f) { return f.frame.raw_non_finite; })
      .def_property_readonly("gt_non_finite",
                             [](const FrameObject& f) { return f.frame.gt_non_finite; })
      .def("__repr__",
           [](const FrameObject& f) {
             return "<hdc_eval.Frame " + f.frame.id + " (" + f.frame.dataset + ", " +
                    f.frame.camera + ", " + std::to_string(f.frame.width()) + "x" +
                    std::to_string(f.frame.height()) + ")>";
           })
      .def(py::pickle(&frame_state, &frame_from_state));
}

void bind_datasets(py::module_& m) {
  py::class_<FrameIterator>(m, "FrameIterator")
      .def("__iter__", [](py::object self) { return self; })
      .def("__next__", &FrameIterator::next);

  py::class_<DatasetObject> dataset(
      m, "Dataset",
      "A dataset selection indexed at open time; len(), indexing (decodes that frame, GIL "
      "released) and iteration (decodes ahead on background threads). Pickles as its selection, "
      "so it works as a torch.utils.data.Dataset with DataLoader workers. "
      "Dataset(dataset, root, parts=None, **options) opens any registered reader with its "
      "selection options as keywords; each reader also has its own class (hdc_eval.TransCG, ...), "
      "whose arguments are the reader's options.");
  dataset
      .def(py::init([](const std::string& name, const py::object& root, const py::object& parts,
                       const py::kwargs& options) {
             return open(selection_from_keywords(name, root, options), parts);
           }),
           py::arg("dataset"), py::arg("root"), py::arg("parts") = py::none())
      .def("__len__", &DatasetObject::size)
      .def(
          "__getitem__",
          [](const DatasetObject& d, py::ssize_t i) {
            const std::size_t index = d.position(i);
            py::gil_scoped_release release;
            return d.load(index);
          },
          py::arg("index"))
      .def(
          "load",
          [](const DatasetObject& d, const std::string& id) {
            const auto index = d.dataset->find(id);
            if (!index) throw py::key_error("no frame '" + id + "' in this selection");
            py::gil_scoped_release release;
            return d.load(*index);
          },
          py::arg("id"), "the frame with this id")
      .def(
          "__iter__", [](const DatasetObject& d) { return FrameIterator(d, 2); },
          "frames in order, two decoded ahead")
      .def(
          "frames",
          [](const DatasetObject& d, std::size_t ahead) { return FrameIterator(d, ahead); },
          py::arg("ahead") = 2, "frames in order, `ahead` decoded ahead on background threads")
      .def("ids",
           [](const DatasetObject& d) {
             std::vector<std::string> ids;
             for (std::size_t i = 0; i < d.size(); ++i) ids.push_back(d.dataset->record(i).id);
             return ids;
           })
      .def(
          "record",
          [](const DatasetObject& d, py::ssize_t i) {
            return record_dict(d.dataset->record(d.position(i)));
          },
          py::arg("index"), "id, camera, scene_type, split and source files, without decoding")
      .def_property_readonly("name", [](const DatasetObject& d) { return d.dataset->name(); })
      .def_property_readonly("root",
                             [](const DatasetObject& d) { return d.selection->root.string(); })
      .def_property_readonly("parts", [](const DatasetObject& d) { return parts_state(d.parts); })
      .def_property_readonly(
          "options", [](const DatasetObject& d) { return selection_keywords(*d.selection); },
          "the reader's selection options, defaults filled in, e.g. {'split': 'test', ...}")
      .def("__repr__",
           [](const DatasetObject& d) {
             return "<hdc_eval." + io::find_dataset_reader(d.selection->dataset).display_name +
                    " " + d.selection->root.string() + ", " + std::to_string(d.size()) + " frames>";
           })
      // A pickle holds the selection; unpickling opens it again (DataLoader workers).
      .def(py::pickle(
          [](const DatasetObject& d) {
            return py::make_tuple(d.selection->dataset, d.selection->root.string(),
                                  selection_keywords(*d.selection), parts_state(d.parts));
          },
          [](const py::tuple& t) {
            if (t.size() != 4) throw py::value_error("not a pickled hdc_eval.Dataset");
            return open(
                selection_from_keywords(t[0].cast<std::string>(), t[1], t[2].cast<py::dict>()),
                t[3]);
          }));
}

}  // namespace

void register_datasets(py::module_& m) {
  bind_frame(m);
  bind_datasets(m);
}

}  // namespace hdc::python
