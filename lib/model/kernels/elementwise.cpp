#include "kernels/elementwise.h"

#include <cmath>

#include "model/forward_stats.h"

namespace hdc::model {

float activate(Activation a, float x) {
  switch (a) {
    case Activation::None:
      return x;
    case Activation::ReLU:
      return x > 0.0f ? x : 0.0f;
    case Activation::LeakyReLU:
      return x > 0.0f ? x : 0.01f * x;
    case Activation::GELU:
      return 0.5f * x * (1.0f + std::erf(x * 0.70710678118654752f));
    case Activation::SiLU:
      return x / (1.0f + std::exp(-x));
    case Activation::Sigmoid:
      return 1.0f / (1.0f + std::exp(-x));
    case Activation::Softplus:
      return x > 20.0f ? x : std::log1p(std::exp(x));
  }
  return x;
}

void apply(Activation a, float* data, std::int64_t n) {
  if (a == Activation::None) return;
  const LayerTimer timer("activation", 0.0);
  for (std::int64_t i = 0; i < n; ++i) data[i] = activate(a, data[i]);
}

}  // namespace hdc::model
