// Element-wise activations over plain float arrays, with PyTorch's definitions: what the kernels
// fuse into their epilogues or apply after them (engine/activations.h adds the tensor forms).
#pragma once

#include <cstdint>

namespace hdc::model {

enum class Activation { None, ReLU, LeakyReLU, GELU, SiLU, Sigmoid, Softplus };

float activate(Activation a, float x);  // LeakyReLU slope 0.01; GELU exact (erf); softplus
                                        // with PyTorch's threshold 20
void apply(Activation a, float* data, std::int64_t n);

}  // namespace hdc::model
