#include "engine/mamba.h"

#include <cmath>

#include "engine/activations.h"
#include "kernels/parallel.h"
#include "model/error.h"
#include "model/forward_stats.h"

namespace hdc::model {

Matrix selective_scan(const Matrix& x, const Matrix& dt, const Matrix& a, const Matrix& b,
                      const Matrix& c, const Vector& d) {
  const std::int64_t length = x.rows(), channels = x.cols(), states = a.cols();
  if (dt.rows() != length || dt.cols() != channels || a.rows() != channels || b.rows() != length ||
      c.rows() != length || b.cols() != states || c.cols() != states || d.size() != channels)
    throw ModelError("selective_scan: inconsistent shapes");
  const LayerTimer timer("mamba_scan", 0.0);
  Matrix y(length, channels);
  parallel_for(channels, 16, [&](std::int64_t begin, std::int64_t end) {
    std::vector<float> h(static_cast<std::size_t>(states));
    for (std::int64_t e = begin; e < end; ++e) {
      std::fill(h.begin(), h.end(), 0.0f);
      for (std::int64_t t = 0; t < length; ++t) {
        const float delta = dt(t, e), u = x(t, e);
        float acc = 0.0f;
        for (std::int64_t n = 0; n < states; ++n) {
          float& state = h[static_cast<std::size_t>(n)];
          state = std::exp(delta * a(e, n)) * state + delta * b(t, n) * u;
          acc += c(t, n) * state;
        }
        y(t, e) = acc + d(e) * u;
      }
    }
  });
  return y;
}

Matrix causal_depthwise_conv1d(const Matrix& x, const Matrix& weight, const Vector& bias) {
  const std::int64_t length = x.rows(), channels = x.cols(), k = weight.cols();
  Matrix y(length, channels);
  for (std::int64_t t = 0; t < length; ++t)
    for (std::int64_t e = 0; e < channels; ++e) {
      float acc = bias(e);
      for (std::int64_t j = 0; j < k; ++j) {
        const std::int64_t s = t - (k - 1) + j;
        if (s >= 0) acc += weight(e, j) * x(s, e);
      }
      y(t, e) = acc;
    }
  return y;
}

MambaBlock::MambaBlock(WeightSource& w, const std::string& p, const MambaConfig& cfg)
    : config_(cfg) {
  const std::int64_t e = cfg.expand * cfg.dim, n = cfg.d_state, r = cfg.dt_rank;
  in_proj_ = Linear::load(w, p + ".in_proj", cfg.dim, 2 * e, false);
  Tensor conv_w = w.take(p + ".conv1d.weight", {e, 1, cfg.d_conv});
  conv_weight_ = ConstMatrixMap(conv_w.data(), e, cfg.d_conv);
  Tensor conv_b = w.take(p + ".conv1d.bias", {e});
  conv_bias_ = Eigen::Map<const Vector>(conv_b.data(), e);
  x_proj_ = Linear::load(w, p + ".x_proj", e, r + 2 * n, false);
  dt_proj_ = Linear::load(w, p + ".dt_proj", r, e, true);
  Tensor a_log = w.take(p + ".A_log", {e, n});
  a_ = -ConstMatrixMap(a_log.data(), e, n).array().exp().matrix();
  Tensor d = w.take(p + ".D", {e});
  d_ = Eigen::Map<const Vector>(d.data(), e);
  out_proj_ = Linear::load(w, p + ".out_proj", e, cfg.dim, false);
}

Matrix MambaBlock::forward(const Matrix& u) const {
  const std::int64_t e = config_.expand * config_.dim, n = config_.d_state, r = config_.dt_rank;
  const Matrix xz = in_proj_.forward(u);
  Matrix x = causal_depthwise_conv1d(xz.leftCols(e), conv_weight_, conv_bias_);
  apply(Activation::SiLU, x);
  const Matrix proj = x_proj_.forward(x);
  Matrix dt = dt_proj_.forward(proj.leftCols(r));
  apply(Activation::Softplus, dt);
  Matrix y = selective_scan(x, dt, a_, proj.middleCols(r, n), proj.middleCols(r + n, n), d_);
  Matrix z = xz.rightCols(e);
  apply(Activation::SiLU, z);
  y.array() *= z.array();
  return out_proj_.forward(y);
}

}  // namespace hdc::model
