// Element-wise activations, in place, over feature maps and token matrices (the float-array
// forms and the Activation kinds are in kernels/elementwise.h).
#pragma once

#include "engine/matrix.h"
#include "kernels/elementwise.h"
#include "model/tensor.h"

namespace hdc::model {

void apply(Activation a, Tensor& x);
void apply(Activation a, Matrix& x);

}  // namespace hdc::model
