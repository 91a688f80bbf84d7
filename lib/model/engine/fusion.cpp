#include "engine/fusion.h"

#include <algorithm>

#include "engine/activations.h"
#include "engine/layout.h"
#include "engine/pooling.h"

namespace hdc::model {

ChannelExcitation::ChannelExcitation(WeightSource& w, const std::string& p, std::int64_t dim,
                                     std::int64_t reduction, std::int64_t branches) {
  const std::int64_t hidden = std::max<std::int64_t>(1, dim / reduction);
  for (std::int64_t k = 0; k < branches; ++k)
    branches_.push_back(Linear::load(w, p + ".branches." + std::to_string(k), dim, hidden, true));
  excite_ = Linear::load(w, p + ".excite", branches * hidden, dim, true);
}

Tensor ChannelExcitation::forward(const Tensor& x) const {
  const std::vector<float> pooled = global_avg_pool(x);
  const Matrix z = ConstMatrixMap(pooled.data(), 1, static_cast<Eigen::Index>(pooled.size()));
  std::vector<Matrix> parts;
  Eigen::Index total = 0;
  for (const Linear& b : branches_) {
    parts.push_back(b.forward(z));
    apply(Activation::ReLU, parts.back());
    total += parts.back().cols();
  }
  Matrix s(1, total);
  Eigen::Index at = 0;
  for (const Matrix& m : parts) {
    s.middleCols(at, m.cols()) = m.eigen();
    at += m.cols();
  }
  Matrix e = excite_.forward(s);
  apply(Activation::Sigmoid, e);
  Tensor out = x;
  const std::int64_t hw = x.height() * x.width();
  for (std::int64_t c = 0; c < x.channels(); ++c) {
    float* p = out.plane(c);
    for (std::int64_t i = 0; i < hw; ++i) p[i] *= e(0, c);
  }
  return out;
}

Smfm::Smfm(WeightSource& w, const std::string& p, std::int64_t dim, std::int64_t reduction,
           std::int64_t branches)
    : rgb_(w, p + ".rgb", dim, reduction, branches),
      depth_(w, p + ".depth", dim, reduction, branches) {}

Tensor Smfm::forward(const Tensor& rgb, const Tensor& depth) const {
  return add(rgb_.forward(rgb), depth_.forward(depth));
}

Btmfm::Btmfm(WeightSource& w, const std::string& p, const BtmfmConfig& cfg)
    : config_(cfg),
      smfm_(w, p + ".smfm", cfg.dim, cfg.smfm_reduction, cfg.smfm_branches),
      attn_(w, p + ".attn", cfg.dim, cfg.heads),
      norm1_(LayerNorm::load(w, p + ".norm1", cfg.dim)),
      norm2_(LayerNorm::load(w, p + ".norm2", cfg.dim)),
      mamba_(w, p + ".mamba", cfg.mamba),
      fc1_(Linear::load(w, p + ".mlp.fc1", cfg.dim, cfg.dim * cfg.mlp_ratio, true)),
      fc2_(Linear::load(w, p + ".mlp.fc2", cfg.dim * cfg.mlp_ratio, cfg.dim, true)) {}

Tensor Btmfm::forward(const Tensor& rgb, const Tensor& depth) const {
  const Tensor fused = smfm_.forward(rgb, depth);
  Matrix f = to_tokens(fused);
  f += attn_.forward(f);
  norm1_.apply_in_place(f);
  Matrix m = mamba_.forward(f);
  if (config_.mamba_residual) m += f;
  f = std::move(m);
  f += fc2_.forward(fc1_.forward(f, Activation::GELU));
  norm2_.apply_in_place(f);
  return from_tokens(f, fused.height(), fused.width());
}

}  // namespace hdc::model
