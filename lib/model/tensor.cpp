#include "model/tensor.h"

#include <stdexcept>

#include "model/error.h"

namespace hdc::model {

std::int64_t element_count(const std::vector<std::int64_t>& shape) {
  std::int64_t n = 1;
  for (std::int64_t d : shape) n *= d;
  return n;
}

std::string shape_string(const std::vector<std::int64_t>& shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(shape[i]);
  }
  if (shape.size() == 1) s += ",";
  return s + ")";
}

Tensor::Tensor(std::vector<std::int64_t> shape, float fill)
    : shape_(std::move(shape)), data_(static_cast<std::size_t>(element_count(shape_)), fill) {}

Tensor::Tensor(std::vector<std::int64_t> shape, const std::vector<float>& data)
    : Tensor(from_buffer(std::move(shape), FloatBuffer(data.begin(), data.end()))) {}

Tensor Tensor::from_buffer(std::vector<std::int64_t> shape, FloatBuffer data) {
  Tensor t;
  t.shape_ = std::move(shape);
  t.data_ = std::move(data);
  if (element_count(t.shape_) != static_cast<std::int64_t>(t.data_.size()))
    throw ModelError("tensor of shape " + shape_string(t.shape_) + " given " +
                     std::to_string(t.data_.size()) + " values");
  return t;
}

Tensor Tensor::uninitialized(std::vector<std::int64_t> shape) {
  const auto n = static_cast<std::size_t>(element_count(shape));
  return from_buffer(std::move(shape), FloatBuffer(n));
}

Tensor Tensor::reshaped(std::vector<std::int64_t> shape) const {
  return from_buffer(std::move(shape), data_);
}

}  // namespace hdc::model
