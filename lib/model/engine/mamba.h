// The Mamba block of mamba_simple (inference path, no state cache) over a token sequence:
// (x, z) = in_proj(u); x = SiLU(causal depthwise conv1d(x)); (dt, B, C) = x_proj(x);
// dt = softplus(dt_proj(dt)); selective scan; y = y * SiLU(z); out_proj(y).
#pragma once

#include <string>

#include "engine/linear.h"

namespace hdc::model {

struct MambaConfig {
  std::int64_t dim = 192, d_state = 16, d_conv = 4, expand = 2, dt_rank = 12;
};

// h_t = exp(dt_t * A) h_{t-1} + dt_t * B_t * x_t;  y_t = C_t . h_t + D * x_t, per channel e.
// x, dt: (L, E); A: (E, N) (already -exp(A_log)); B, C: (L, N); D: (E). Returns y (L, E).
Matrix selective_scan(const Matrix& x, const Matrix& dt, const Matrix& a, const Matrix& b,
                      const Matrix& c, const Vector& d);

// Causal depthwise conv1d along the sequence: y[t, e] = bias[e] + sum_k w[e, k] x[t - K + 1 + k,
// e].
Matrix causal_depthwise_conv1d(const Matrix& x, const Matrix& weight, const Vector& bias);

class MambaBlock {
 public:
  MambaBlock(WeightSource& w, const std::string& prefix, const MambaConfig& config);
  Matrix forward(const Matrix& u) const;  // (L, dim) -> (L, dim)

 private:
  MambaConfig config_;
  Linear in_proj_, x_proj_, dt_proj_, out_proj_;
  Matrix conv_weight_;  // (E, d_conv)
  Vector conv_bias_, d_;
  Matrix a_;  // (E, N) = -exp(A_log)
};

}  // namespace hdc::model
