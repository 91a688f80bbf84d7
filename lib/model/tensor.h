// A dense float32 tensor in row-major (C) order; feature maps are NCHW with N = 1.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/buffer_pool.h"

namespace hdc::model {

// A tensor's values; pooled storage (model/buffer_pool.h).
using FloatBuffer = std::vector<float, PoolAllocator<float>>;

class Tensor {
 public:
  Tensor() = default;
  explicit Tensor(std::vector<std::int64_t> shape, float fill = 0.0f);
  Tensor(std::vector<std::int64_t> shape, const std::vector<float>& data);
  static Tensor from_buffer(std::vector<std::int64_t> shape, FloatBuffer data);

  // A (1, C, H, W) feature map of zeros.
  static Tensor map(std::int64_t c, std::int64_t h, std::int64_t w) { return Tensor({1, c, h, w}); }
  // Values left uninitialised: for outputs that a kernel writes in full before anyone reads them.
  static Tensor uninitialized(std::vector<std::int64_t> shape);
  static Tensor uninitialized_map(std::int64_t c, std::int64_t h, std::int64_t w) {
    return uninitialized({1, c, h, w});
  }

  const std::vector<std::int64_t>& shape() const { return shape_; }
  std::int64_t dim(std::size_t i) const { return shape_.at(i); }
  std::size_t rank() const { return shape_.size(); }
  std::int64_t size() const { return static_cast<std::int64_t>(data_.size()); }
  float* data() { return data_.data(); }
  const float* data() const { return data_.data(); }
  FloatBuffer& values() { return data_; }
  const FloatBuffer& values() const { return data_; }
  std::vector<float> to_vector() const { return {data_.begin(), data_.end()}; }
  float& operator[](std::int64_t i) { return data_[static_cast<std::size_t>(i)]; }
  float operator[](std::int64_t i) const { return data_[static_cast<std::size_t>(i)]; }

  // Feature-map accessors (rank 4, N = 1).
  std::int64_t channels() const { return shape_.at(1); }
  std::int64_t height() const { return shape_.at(2); }
  std::int64_t width() const { return shape_.at(3); }
  float* plane(std::int64_t c) { return data_.data() + c * height() * width(); }
  const float* plane(std::int64_t c) const { return data_.data() + c * height() * width(); }
  float& at(std::int64_t c, std::int64_t y, std::int64_t x) {
    return data_[static_cast<std::size_t>((c * height() + y) * width() + x)];
  }
  float at(std::int64_t c, std::int64_t y, std::int64_t x) const {
    return data_[static_cast<std::size_t>((c * height() + y) * width() + x)];
  }

  // Same data, new shape (element counts must agree).
  Tensor reshaped(std::vector<std::int64_t> shape) const;

 private:
  std::vector<std::int64_t> shape_;
  FloatBuffer data_;
};

// "(a, b, c)" as PyTorch prints shapes.
std::string shape_string(const std::vector<std::int64_t>& shape);
std::int64_t element_count(const std::vector<std::int64_t>& shape);

}  // namespace hdc::model
