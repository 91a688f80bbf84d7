// nn.Linear and nn.LayerNorm over token matrices (L, C).
#pragma once

#include <string>
#include <vector>

#include "model/matrix.h"
#include "model/weight_source.h"

namespace hdc::model {

class Linear {
 public:
  Linear() = default;
  // weight (out, in) as in PyTorch; bias empty = none.
  Linear(const Tensor& weight, std::vector<float> bias);
  static Linear load(WeightSource& w, const std::string& prefix, std::int64_t in, std::int64_t out,
                     bool bias);
  Matrix forward(const Matrix& x) const;  // x (L, in) -> (L, out)
  std::int64_t in() const { return transposed_.rows(); }
  std::int64_t out() const { return transposed_.cols(); }

 private:
  Matrix transposed_;  // (in, out)
  Eigen::RowVectorXf bias_;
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
