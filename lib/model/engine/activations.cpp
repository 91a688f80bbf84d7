#include "engine/activations.h"

namespace hdc::model {

void apply(Activation a, Tensor& x) { apply(a, x.data(), x.size()); }
void apply(Activation a, Matrix& x) { apply(a, x.data(), x.size()); }

}  // namespace hdc::model
