#include "engine/batch_norm.h"

#include <cmath>

namespace hdc::model {

BatchNorm BatchNorm::from_statistics(const std::vector<float>& gamma,
                                     const std::vector<float>& beta, const std::vector<float>& mean,
                                     const std::vector<float>& var, double eps) {
  BatchNorm bn;
  bn.scale.resize(gamma.size());
  bn.shift.resize(gamma.size());
  for (std::size_t c = 0; c < gamma.size(); ++c) {
    double s = static_cast<double>(gamma[c]) / std::sqrt(static_cast<double>(var[c]) + eps);
    bn.scale[c] = static_cast<float>(s);
    bn.shift[c] = static_cast<float>(static_cast<double>(beta[c]) - mean[c] * s);
  }
  return bn;
}

BatchNorm BatchNorm::load(WeightSource& w, const std::string& module, std::int64_t channels) {
  std::vector<std::int64_t> shape{channels};
  Tensor gamma = w.take(module + ".weight", shape);
  Tensor beta = w.take(module + ".bias", shape);
  Tensor mean = w.take(module + ".running_mean", shape);
  Tensor var = w.take(module + ".running_var", shape);
  return from_statistics(gamma.to_vector(), beta.to_vector(), mean.to_vector(), var.to_vector(),
                         w.bn_eps(module));
}

}  // namespace hdc::model
