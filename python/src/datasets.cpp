// hdc_eval.Frame, hdc_eval.Dataset and its two readers, TransCG and ClearGrasp.
#include <pybind11/stl.h>

#include <deque>
#include <future>
#include <string>
#include <vector>

#include "arrays.h"
#include "bindings.h"
#include "frame_object.h"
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

DatasetObject open(io::DatasetOptions options, const py::object& parts) {
  DatasetObject d;
  d.parts = parse_parts(parts);
  {
    py::gil_scoped_release release;
    d.dataset = io::open_dataset(options);
  }
  d.selection = std::make_shared<const io::DatasetOptions>(std::move(options));
  return d;
}

struct TransCgObject : DatasetObject {};
struct ClearGraspObject : DatasetObject {};

template <typename T>
T open_as(io::DatasetOptions options, const py::object& parts) {
  T t;
  static_cast<DatasetObject&>(t) = open(std::move(options), parts);
  return t;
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
  o.split = t[2].cast<std::string>();
  o.camera = t[3].cast<std::string>();
  o.subsets = t[4].cast<std::vector<std::string>>();
  return std::make_shared<const io::DatasetOptions>(std::move(o));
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
      py::make_tuple(x.raw_non_finite, x.gt_non_finite, f.index), selection_state(f.selection));
}

FrameObject frame_from_state(const py::tuple& t) {
  if (t.size() != 6) throw py::value_error("not a pickled hdc_eval.Frame");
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
      "so it works as a torch.utils.data.Dataset with DataLoader workers.");
  dataset.def("__len__", &DatasetObject::size)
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
      .def("__repr__", [](const DatasetObject& d) {
        return "<hdc_eval." +
               std::string(d.selection->dataset == "transcg" ? "TransCG" : "ClearGrasp") + " " +
               d.selection->root.string() + ", " + std::to_string(d.size()) + " frames>";
      });

  py::class_<TransCgObject, DatasetObject>(
      m, "TransCG",
      "TransCG layout (metadata.json, sceneN/P/): split train | test | all, "
      "camera d435 | l515 | None (both).")
      .def(py::init([](const std::string& root, const std::string& split, const py::object& camera,
                       const py::object& parts) {
             io::DatasetOptions o;
             o.dataset = "transcg";
             o.root = root;
             o.split = split;
             o.camera = camera.is_none() ? "both" : camera.cast<std::string>();
             return open_as<TransCgObject>(std::move(o), parts);
           }),
           py::arg("root"), py::arg("split") = "test", py::arg("camera") = py::none(),
           py::arg("parts") = py::none())
      .def(py::pickle(
          [](const TransCgObject& d) {
            return py::make_tuple(d.selection->root.string(), d.selection->split,
                                  d.selection->camera, parts_state(d.parts));
          },
          [](const py::tuple& t) {
            io::DatasetOptions o;
            o.dataset = "transcg";
            o.root = t[0].cast<std::string>();
            o.split = t[1].cast<std::string>();
            o.camera = t[2].cast<std::string>();
            return open_as<TransCgObject>(std::move(o), t[3]);
          }));

  py::class_<ClearGraspObject, DatasetObject>(
      m, "ClearGrasp",
      "ClearGrasp layout (real-test/, real-val/, synthetic-val/, ...): "
      "subset a name or list such as 'real-val/d435' (None: every subset "
      "present).")
      .def(py::init([](const std::string& root, const py::object& subset, const py::object& parts) {
             io::DatasetOptions o;
             o.dataset = "cleargrasp";
             o.root = root;
             if (py::isinstance<py::str>(subset))
               o.subsets = {subset.cast<std::string>()};
             else if (!subset.is_none())
               o.subsets = subset.cast<std::vector<std::string>>();
             return open_as<ClearGraspObject>(std::move(o), parts);
           }),
           py::arg("root"), py::arg("subset") = py::none(), py::arg("parts") = py::none())
      .def(py::pickle(
          [](const ClearGraspObject& d) {
            return py::make_tuple(d.selection->root.string(), d.selection->subsets,
                                  parts_state(d.parts));
          },
          [](const py::tuple& t) {
            io::DatasetOptions o;
            o.dataset = "cleargrasp";
            o.root = t[0].cast<std::string>();
            o.subsets = t[1].cast<std::vector<std::string>>();
            return open_as<ClearGraspObject>(std::move(o), t[2]);
          }));
}

}  // namespace

void register_datasets(py::module_& m) {
  bind_frame(m);
  bind_datasets(m);
}

}  // namespace hdc::python
