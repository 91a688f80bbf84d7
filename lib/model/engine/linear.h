// nn.Linear and nn.LayerNorm over token matrices (L, C).
#pragma once

#include <string>
#include <vector>

#include "engine/activations.h"
#include "engine/matrix.h"
#include "engine/weight_source.h"
#include "kernels/onednn.h"

namespace hdc::model {

class Linear {
 public:
  Linear() = default;
  // weight (out, in) as in PyTorch; bias empty = none.
  Linear(const Tensor& weight, std::vector<float> bias);
  static Linear load(WeightSource& w, const std::string& prefix, std::int64_t in, std::int64_t out,
                     bool bias);
  // x (L, in) -> act(x W^T + b) (L, out)
  Matrix forward(const Matrix& x, Activation act = Activation::None) const;
  std::int64_t in() const { return in_; }
  std::int64_t out() const { return out_; }

 private:
  std::int64_t in_ = 0, out_ = 0;
  onednn::Matmul kernel_;
};

class LayerNorm {
 public:
  LayerNorm() = default;
  LayerNorm(std::vector<float> gamma, std::vector<float> beta, float eps = 1e-5f);
  static LayerNorm load(WeightSource& w, const std::string& prefix, std::int64_t channels);
  void apply_in_place(Matrix& x) const;  // normalises every row
  Matrix forward(const Matrix& x) const;

 private:
  std::vector<float> gamma_, beta_;
  float eps_ = 1e-5f;
};

}  // namespace hdc::model
