// 2-D convolution (any kernel, stride, zero or reflect padding, groups incl. depthwise) and the
// 2x2-stride-2 style transposed convolution, computed by oneDNN kernels (kernels/onednn.h) with
// the bias, an activation and a residual add fused into the same pass.
#pragma once

#include <string>
#include <vector>

#include "engine/activations.h"
#include "engine/batch_norm.h"
#include "engine/weight_source.h"
#include "kernels/onednn.h"
#include "model/tensor.h"

namespace hdc::model {

enum class PadMode { Zeros, Reflect };

struct ConvSpec {
  std::int64_t in = 0, out = 0, kernel = 1, stride = 1, padding = 0, groups = 1;
  PadMode pad_mode = PadMode::Zeros;
  bool bias = true;
};

class Conv2d {
 public:
  Conv2d() = default;
  // weight (out, in/groups, k, k) as in PyTorch; bias empty = zeros.
  Conv2d(ConvSpec spec, Tensor weight, std::vector<float> bias);
  // Reads <prefix>.weight (and <prefix>.bias when spec.bias).
  static Conv2d load(WeightSource& w, const std::string& prefix, ConvSpec spec);

  // y = bn(conv(x)) becomes one convolution.
  void fold(const BatchNorm& bn);
  // act(conv(x) + bias [+ residual]), or act(conv(x) + bias) + residual when
  // residual_after_act; residual has the output's shape.
  Tensor forward(const Tensor& x, Activation act = Activation::None,
                 const Tensor* residual = nullptr, bool residual_after_act = false) const;
  // The same; an input that is not needed afterwards may take the output (saves a map of
  // memory at the decoder's peak) where the shapes and the kernel allow it.
  Tensor forward(Tensor&& x, Activation act = Activation::None, const Tensor* residual = nullptr,
                 bool residual_after_act = false) const;
  // The same on raw maps of h x w pixels: src holds spec().in channels in src_layout (with
  // N = 1 the channel prefix of a wider map will do, as a dense block's growing concatenation),
  // dst receives spec().out channels in dst_layout (Blocked: onednn::blocked_channels(out)
  // channels, the padding zero), e.g. a channel slice of a wider map; the residual has dst's
  // layout. Chaining Blocked maps between convolutions skips the layout round trips. Zero
  // padding only.
  void run(const float* src, onednn::MapLayout src_layout, std::int64_t h, std::int64_t w,
           float* dst, onednn::MapLayout dst_layout, Activation act = Activation::None,
           const float* residual = nullptr, bool residual_after_act = false) const;
  std::int64_t out_size(std::int64_t in) const {  // output height (width) for an input's
    return (in + 2 * spec_.padding - spec_.kernel) / spec_.stride + 1;
  }
  const ConvSpec& spec() const { return spec_; }

 private:
  const char* timer_kind() const;                       // "conv3x3", ... (forward_stats.h)
  double flop(std::int64_t ho, std::int64_t wo) const;  // for an ho x wo output
  ConvSpec spec_;
  onednn::Conv kernel_;  // holds the (folded) weights
};

// ConvTranspose2d with kernel == stride (no overlap), padding 0, as in TDCNet's decoder.
class ConvTranspose2d {
 public:
  ConvTranspose2d() = default;
  // weight (in, out, k, k) as in PyTorch.
  ConvTranspose2d(std::int64_t kernel, Tensor weight, std::vector<float> bias);
  static ConvTranspose2d load(WeightSource& w, const std::string& prefix, std::int64_t in,
                              std::int64_t out, std::int64_t kernel);
  void fold(const BatchNorm& bn);
  Tensor forward(const Tensor& x, Activation act = Activation::None) const;

 private:
  std::int64_t kernel_ = 2, in_ = 0, out_ = 0;
  onednn::Deconv deconv_;  // holds the (folded) weights
};

}  // namespace hdc::model
