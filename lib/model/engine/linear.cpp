#include "engine/linear.h"

#include <cmath>

#include "kernels/parallel.h"
#include "model/error.h"
#include "model/forward_stats.h"

namespace hdc::model {

Linear::Linear(const Tensor& weight, std::vector<float> bias) {
  if (weight.rank() != 2)
    throw ModelError("linear: weight " + shape_string(weight.shape()) + " is not 2-D");
  out_ = weight.dim(0);
  in_ = weight.dim(1);
  if (!bias.empty() && static_cast<std::int64_t>(bias.size()) != out_)
    throw ModelError("linear: bias has " + std::to_string(bias.size()) + " values");
  kernel_ = onednn::Matmul(in_, out_, weight.data(), bias.empty() ? nullptr : bias.data());
}

Linear Linear::load(WeightSource& w, const std::string& prefix, std::int64_t in, std::int64_t out,
                    bool bias) {
  Tensor weight = w.take(prefix + ".weight", {out, in});
  std::vector<float> b;
  if (bias) b = w.take(prefix + ".bias", {out}).to_vector();
  return Linear(weight, std::move(b));
}

Matrix Linear::forward(const Matrix& x, Activation act) const {
  if (x.cols() != in())
    throw ModelError("linear: input has " + std::to_string(x.cols()) + " features, expected " +
                     std::to_string(in()));
  const LayerTimer timer("linear", 2.0 * static_cast<double>(x.rows()) * in() * out());
  Matrix y(x.rows(), out());
  if (x.rows() > 0) kernel_.run(x.data(), x.rows(), y.data(), {act, nullptr, false});
  return y;
}

LayerNorm::LayerNorm(std::vector<float> gamma, std::vector<float> beta, float eps)
    : gamma_(std::move(gamma)), beta_(std::move(beta)), eps_(eps) {}

LayerNorm LayerNorm::load(WeightSource& w, const std::string& prefix, std::int64_t channels) {
  return LayerNorm(w.take(prefix + ".weight", {channels}).to_vector(),
                   w.take(prefix + ".bias", {channels}).to_vector());
}

void LayerNorm::apply_in_place(Matrix& x) const {
  const std::int64_t c = x.cols();
  if (c != static_cast<std::int64_t>(gamma_.size()))
    throw ModelError("layer_norm: input has " + std::to_string(c) + " features, expected " +
                     std::to_string(gamma_.size()));
  const LayerTimer timer("layer_norm", 0.0);
  // Pieces of ~64K values: smaller ones cost more in thread hand-off than they save.
  const std::int64_t rows_per_piece =
      std::max<std::int64_t>(1, 65536 / std::max<std::int64_t>(c, 1));
  parallel_for(x.rows(), rows_per_piece, [&](std::int64_t b, std::int64_t e) {
    // Two passes in float, as PyTorch's CPU kernel computes it; the sums vectorise (lane-wise
    // partial sums, which also keep the rounding error of a row of a few hundred values small).
    const float* gamma = gamma_.data();
    const float* beta = beta_.data();
    const float n = static_cast<float>(c);
    for (std::int64_t r = b; r < e; ++r) {
      float* row = x.data() + r * c;
      float sum = 0.0f;
#pragma omp simd reduction(+ : sum)
      for (std::int64_t i = 0; i < c; ++i) sum += row[i];
      const float mean = sum / n;
      float sq = 0.0f;
#pragma omp simd reduction(+ : sq)
      for (std::int64_t i = 0; i < c; ++i) sq += (row[i] - mean) * (row[i] - mean);
      const float inv = 1.0f / std::sqrt(sq / n + static_cast<float>(eps_));
#pragma omp simd
      for (std::int64_t i = 0; i < c; ++i) row[i] = (row[i] - mean) * inv * gamma[i] + beta[i];
    }
  });
}

Matrix LayerNorm::forward(const Matrix& x) const {
  Matrix y = x;
  apply_in_place(y);
  return y;
}

}  // namespace hdc::model
