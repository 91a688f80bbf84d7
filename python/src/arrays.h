// numpy <-> cv::Mat for the module: frames hand out views of their pixels, and depth maps given
// by Python code (numpy, the buffer protocol, __array__) become Mats the libraries read.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <opencv2/core.hpp>
#include <string>

namespace hdc::python {

// numpy.asarray(value) in the machine's byte order: a big- or little-endian array of the other
// order ('>f4' on x86) is converted, never reinterpreted (its bytes read as native floats would
// be garbage that looks like numbers).
pybind11::array native_array(const pybind11::handle& value);

// A numpy view of `mat` (CV_8UC1 -> (H, W) uint8, CV_8UC3 -> (H, W, 3) uint8, CV_32FC1 ->
// (H, W) float32) sharing its pixels: the view holds a reference to the Mat's buffer. An empty
// Mat gives None.
pybind11::object to_numpy(const cv::Mat& mat);

// A copy of a numpy array of the given Mat type (for unpickling frames); None -> empty Mat.
// Throws MetricsError naming `what` for another dtype or shape.
cv::Mat mat_from_numpy(const pybind11::object& array, int type, const std::string& what);

// A depth map from Python: anything numpy.asarray accepts (numpy float32 / float64 / float16,
// the buffer protocol, objects with __array__ such as CPU torch tensors), shape (H, W) with
// optional leading axes of size 1. float32 and float64 are used as they are (the Mat is a view of
// `holder`, which must outlive it), float16 is widened to float32 (exact). Integer or other
// dtypes raise TypeError: their units would be a guess.
cv::Mat depth_from_python(const pybind11::handle& value, pybind11::object& holder,
                          const std::string& what);

}  // namespace hdc::python
