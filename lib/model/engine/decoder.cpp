#include "engine/decoder.h"

#include <algorithm>

#include "engine/activations.h"
#include "engine/layout.h"
#include "engine/pooling.h"

namespace hdc::model {

Mffm::Mffm(WeightSource& w, const std::string& p, std::int64_t dim) {
  const std::int64_t reduced = dim / 8;  // ChannelAttention(dim, reduction=8) upstream
  sa_ = Conv2d::load(w, p + ".sa.sa", {2, 1, 7, 1, 3, 1, PadMode::Reflect, true});
  ca1_ = Conv2d::load(w, p + ".ca.ca.0", {dim, reduced, 1, 1, 0, 1, PadMode::Zeros, true});
  ca2_ = Conv2d::load(w, p + ".ca.ca.2", {reduced, dim, 1, 1, 0, 1, PadMode::Zeros, true});
  pa_ = Conv2d::load(w, p + ".pa.pa2", {2 * dim, dim, 7, 1, 3, dim, PadMode::Reflect, true});
  conv_ = Conv2d::load(w, p + ".conv", {dim, dim, 1, 1, 0, 1, PadMode::Zeros, true});
}

Tensor Mffm::forward(const Tensor& x, const Tensor& y) const {
  const Tensor s = add(x, y);
  const std::int64_t c = s.channels(), hw = s.height() * s.width();
  const Tensor mean = channel_mean(s), max = channel_max(s);
  const Tensor spatial = sa_.forward(concat_channels({&mean, &max}));
  std::vector<float> pooled = global_avg_pool(s);
  Tensor gap({1, c, 1, 1}, pooled);
  const Tensor channel = ca2_.forward(ca1_.forward(gap, Activation::ReLU));
  Tensor a = Tensor::map(c, s.height(), s.width());
  for (std::int64_t ch = 0; ch < c; ++ch)
    for (std::int64_t i = 0; i < hw; ++i) a.plane(ch)[i] = spatial[i] + channel[ch];
  Tensor weight = pa_.forward(interleave_channels(s, a), Activation::Sigmoid);
  apply(Activation::Sigmoid, weight);  // upstream applies the sigmoid twice
  Tensor mixed = s;
  for (std::int64_t i = 0; i < mixed.size(); ++i)
    mixed[i] += weight[i] * x[i] + (1.0f - weight[i]) * y[i];
  return conv_.forward(mixed);
}

Tensor avg_pool2_ceil(const Tensor& x) {
  const std::int64_t h = x.height(), w = x.width(), oh = (h + 1) / 2, ow = (w + 1) / 2;
  Tensor out = Tensor::map(x.channels(), oh, ow);
  for (std::int64_t c = 0; c < x.channels(); ++c)
    for (std::int64_t i = 0; i < oh; ++i)
      for (std::int64_t j = 0; j < ow; ++j) {
        float sum = 0.0f;
        int n = 0;
        for (std::int64_t y = 2 * i; y < std::min(2 * i + 2, h); ++y)
          for (std::int64_t xx = 2 * j; xx < std::min(2 * j + 2, w); ++xx, ++n)
            sum += x.at(c, y, xx);
        out.at(c, i, j) = sum / static_cast<float>(n);
      }
  return out;
}

UpSampleBn::UpSampleBn(WeightSource& w, const std::string& p, std::int64_t in, std::int64_t out) {
  conv1_ = Conv2d::load(w, p + "._net.0", {in, in, 3, 1, 1, 1, PadMode::Zeros, true});
  conv1_.fold(BatchNorm::load(w, p + "._net.1", in));
  conv2_ = Conv2d::load(w, p + "._net.3", {in, in, 3, 1, 1, 1, PadMode::Zeros, true});
  conv2_.fold(BatchNorm::load(w, p + "._net.4", in));
  up_ = ConvTranspose2d::load(w, p + ".up_net.0", in, out, 2);
  up_.fold(BatchNorm::load(w, p + ".up_net.1", out));
}

Tensor UpSampleBn::forward(const Tensor& x) const {
  // conv1's output is a temporary: freed before the (larger) upsampled map is allocated.
  const Tensor h =
      conv2_.forward(conv1_.forward(x, Activation::LeakyReLU), Activation::LeakyReLU, &x, true);
  return up_.forward(h, Activation::ReLU);
}

TdcDecoder::TdcDecoder(WeightSource& w, const std::vector<std::int64_t>& dims, std::int64_t width,
                       std::int64_t head_width) {
  for (int i = 1; i <= 3; ++i)
    mffm_.emplace_back(w, "decoder.MFFM" + std::to_string(i) + ".fusionmoudle",
                       dims[static_cast<std::size_t>(i)]);
  up_.emplace_back(w, "decoder.up1", dims[3], width);
  up_.emplace_back(w, "decoder.up2", width + dims[2], width);
  up_.emplace_back(w, "decoder.up3", width + dims[1], width);
  up_.emplace_back(w, "decoder.up4", width + dims[0], head_width);
  final1_ = Conv2d::load(w, "final.0", {head_width, head_width, 3, 1, 1, 1, PadMode::Zeros, true});
  final1_.fold(BatchNorm::load(w, "final.1", head_width));
  final2_ = Conv2d::load(w, "final.3", {head_width, 1, 3, 1, 1, 1, PadMode::Zeros, true});
}

Tensor TdcDecoder::forward(const std::vector<Tensor>& f, std::int64_t out_h,
                           std::int64_t out_w) const {
  // MFFMfusion(cur, prev) = MFFM(avgpool2(repeat(prev, 2)), cur)
  const Tensor f2 = mffm_[0].forward(avg_pool2_ceil(repeat_channels(f[0], 2)), f[1]);
  const Tensor f3 = mffm_[1].forward(avg_pool2_ceil(repeat_channels(f2, 2)), f[2]);
  const Tensor f4 = mffm_[2].forward(avg_pool2_ceil(repeat_channels(f3, 2)), f[3]);
  // Each map is released as soon as its successor no longer needs it (peak memory).
  Tensor d = crop(up_[0].forward(f4), f3.height(), f3.width());
  const auto up = [&](const UpSampleBn& block, const Tensor& skip, std::int64_t h, std::int64_t w) {
    Tensor in = concat_channels({&d, &skip});
    d = Tensor();
    d = crop(block.forward(in), h, w);
  };
  up(up_[1], f3, f2.height(), f2.width());
  up(up_[2], f2, f[0].height(), f[0].width());
  up(up_[3], f[0], out_h, out_w);
  Tensor h = final1_.forward(std::move(d), Activation::ReLU);  // over d where it can
  d = Tensor();
  return final2_.forward(h, Activation::ReLU);
}

}  // namespace hdc::model
