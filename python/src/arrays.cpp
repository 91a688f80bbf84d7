#include "arrays.h"

#include <cstdint>
#include <memory>
#include <vector>

#include "metrics/error.h"

namespace hdc::python {
namespace py = pybind11;

py::array native_array(const py::handle& value) {
  py::array a = py::module_::import("numpy").attr("asarray")(value);
  // '=' native, '|' not applicable (uint8), '<' / '>' explicit: native when it is this machine's.
  const char order = py::cast<std::string>(a.dtype().attr("byteorder")).front();
  const char native =
      py::cast<std::string>(py::module_::import("sys").attr("byteorder")) == "little" ? '<' : '>';
  if ((order == '<' || order == '>') && order != native)
    a = a.attr("astype")(a.dtype().attr("newbyteorder")("="));
  return a;
}

py::object to_numpy(const cv::Mat& mat) {
  if (mat.empty()) return py::none();
  py::dtype dtype = mat.depth() == CV_32F   ? py::dtype::of<float>()
                    : mat.depth() == CV_32S ? py::dtype::of<std::int32_t>()
                                            : py::dtype::of<std::uint8_t>();
  std::vector<py::ssize_t> shape = {mat.rows, mat.cols};
  std::vector<py::ssize_t> strides = {static_cast<py::ssize_t>(mat.step[0]),
                                      static_cast<py::ssize_t>(mat.elemSize())};
  if (mat.channels() > 1) {
    shape.push_back(mat.channels());
    strides.push_back(static_cast<py::ssize_t>(mat.elemSize1()));
  }
  // The capsule owns a Mat header: the pixels live as long as any view of them.
  auto* owner = new cv::Mat(mat);
  py::capsule base(owner, [](void* p) { delete static_cast<cv::Mat*>(p); });
  return py::array(dtype, shape, strides, owner->data, base);
}

cv::Mat mat_from_numpy(const py::object& value, int type, const std::string& what) {
  if (value.is_none()) return {};
  const int channels = CV_MAT_CN(type);
  const bool is_float = CV_MAT_DEPTH(type) == CV_32F;
  const bool is_int = CV_MAT_DEPTH(type) == CV_32S;  // instance maps
  py::array a = native_array(value);
  const bool dtype_ok = is_float ? a.dtype().equal(py::dtype::of<float>())
                        : is_int ? a.dtype().equal(py::dtype::of<std::int32_t>())
                                 : a.dtype().equal(py::dtype::of<std::uint8_t>());
  const bool shape_ok = channels == 1 ? a.ndim() == 2 : (a.ndim() == 3 && a.shape(2) == channels);
  if (!a || !dtype_ok || !shape_ok)
    throw metrics::MetricsError(what + ": expected a " +
                                (is_float ? "float32"
                                 : is_int ? "int32"
                                          : "uint8") +
                                " array of shape (H, W" + (channels > 1 ? ", 3)" : ")"));
  a = py::array::ensure(a, py::array::c_style);
  cv::Mat view(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)), type,
               const_cast<void*>(a.data()));
  return view.clone();
}

cv::Mat depth_from_python(const py::handle& value, py::object& holder, const std::string& what) {
  py::module_ np = py::module_::import("numpy");
  py::array a = native_array(value);
  const char kind = a.dtype().kind();
  if (kind != 'f')
    throw py::type_error(what + ": expected a float array (float32 or float64 metres), got dtype " +
                         py::str(a.dtype()).cast<std::string>());
  if (a.itemsize() == 2) a = a.attr("astype")(np.attr("float32"));
  if (a.itemsize() != 4 && a.itemsize() != 8)
    throw py::type_error(what + ": expected float32 or float64, got " +
                         py::str(a.dtype()).cast<std::string>());
  std::vector<py::ssize_t> shape(a.shape(), a.shape() + a.ndim());
  while (shape.size() > 2 && shape.front() == 1) shape.erase(shape.begin());
  if (shape.size() != 2 || shape[0] == 0 || shape[1] == 0) {
    std::string dims;
    for (py::ssize_t i = 0; i < a.ndim(); ++i) dims += (i ? ", " : "") + std::to_string(a.shape(i));
    throw py::value_error(what + ": expected a depth map of shape (H, W), got (" + dims + ")");
  }
  a = np.attr("ascontiguousarray")(a).attr("reshape")(shape[0], shape[1]);
  holder = a;
  return cv::Mat(static_cast<int>(shape[0]), static_cast<int>(shape[1]),
                 a.itemsize() == 4 ? CV_32FC1 : CV_64FC1, const_cast<void*>(a.data()));
}

}  // namespace hdc::python
