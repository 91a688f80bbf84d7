// Element-wise activations, in place, with PyTorch's definitions.
#pragma once

#include <cstdint>

#include "model/matrix.h"
#include "model/tensor.h"

namespace hdc::model {

enum class Activation { None, ReLU, LeakyReLU, GELU, SiLU, Sigmoid, Softplus };

float activate(Activation a, float x);  // LeakyReLU slope 0.01; GELU exact (erf); softplus
                                        // with PyTorch's threshold 20
void apply(Activation a, float* data, std::int64_t n);
void apply(Activation a, Tensor& x);
void apply(Activation a, Matrix& x);

}  // namespace hdc::model
