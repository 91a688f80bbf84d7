// HDCNet's fusion modules (the paper; decisions recorded as config fields):
// SMFM (`smfm.<i>.`) replaces the plain addition at stages 1-3, BTMFM (`btmfm.`) at stage 4.
#pragma once

#include <string>
#include <vector>

#include "engine/attention.h"
#include "engine/mamba.h"
#include "model/tensor.h"

namespace hdc::model {

// One modality: z = GAP(F); s = concat_k ReLU(W_k z); e = sigmoid(W_e s); returns e * F.
class ChannelExcitation {
 public:
  ChannelExcitation(WeightSource& w, const std::string& prefix, std::int64_t dim,
                    std::int64_t reduction, std::int64_t branches);
  Tensor forward(const Tensor& x) const;

 private:
  std::vector<Linear> branches_;
  Linear excite_;
};

// SMFM(Fr, Fd) = excite_rgb(Fr) + excite_depth(Fd).
class Smfm {
 public:
  Smfm(WeightSource& w, const std::string& prefix, std::int64_t dim, std::int64_t reduction,
       std::int64_t branches);
  Tensor forward(const Tensor& rgb, const Tensor& depth) const;

 private:
  ChannelExcitation rgb_, depth_;
};

struct BtmfmConfig {
  std::int64_t dim = 192, heads = 8, mlp_ratio = 4, smfm_reduction = 8, smfm_branches = 4;
  MambaConfig mamba;
  bool mamba_residual = false;
};

// F = SMFM; F = LN1(F + MHA(F)); F = Mamba(F) (+ F if mamba_residual); F = LN2(F + MLP(F)),
// MLP with exact GELU; tokens row-major over (y, x).
class Btmfm {
 public:
  Btmfm(WeightSource& w, const std::string& prefix, const BtmfmConfig& config);
  Tensor forward(const Tensor& rgb, const Tensor& depth) const;

 private:
  BtmfmConfig config_;
  Smfm smfm_;
  MultiHeadAttention attn_;
  LayerNorm norm1_, norm2_;
  MambaBlock mamba_;
  Linear fc1_, fc2_;
};

}  // namespace hdc::model
