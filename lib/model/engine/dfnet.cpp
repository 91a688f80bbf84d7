#include "engine/dfnet.h"

#include <algorithm>

#include "engine/activations.h"
#include "engine/layout.h"
#include "model/error.h"

namespace hdc::model {
namespace {

// Conv -> BN (folded); the ReLU is applied by the caller.
Conv2d conv_bn(WeightSource& w, const std::string& seq, std::int64_t in, std::int64_t out,
               std::int64_t kernel, std::int64_t stride) {
  Conv2d c =
      Conv2d::load(w, seq + ".0", {in, out, kernel, stride, kernel / 2, 1, PadMode::Zeros, true});
  c.fold(BatchNorm::load(w, seq + ".1", out));
  return c;
}

constexpr Activation kReLU = Activation::ReLU;
constexpr onednn::MapLayout kPlain = onednn::MapLayout::Plain,
                            kBlocked = onednn::MapLayout::Blocked;

}  // namespace

DenseBlock::DenseBlock(WeightSource& w, const std::string& p, std::int64_t in, std::int64_t layers,
                       std::int64_t k)
    : in_(in + 1), k_(k) {
  // Channel c of the reference's concatenation sits at blocked channel at(c) of the grown map.
  const std::int64_t first = onednn::blocked_channels(in_), step = onednn::blocked_channels(k);
  auto at = [&](std::int64_t c) {
    return c < in_ ? c : first + (c - in_) / k * step + (c - in_) % k;
  };
  for (std::int64_t i = 0; i < layers; ++i) {
    const std::string lp = p + ".layers." + std::to_string(i);
    const std::int64_t cin = in_ + i * k, mid = 4 * k;
    const Tensor weight = w.take(lp + ".0.weight", {mid, cin, 1, 1});
    std::vector<float> bias = w.take(lp + ".0.bias", {mid}).to_vector();
    const std::int64_t wide = first + i * step;
    Tensor spread({mid, wide, 1, 1});  // zero columns for the padding channels
    for (std::int64_t o = 0; o < mid; ++o)
      for (std::int64_t c = 0; c < cin; ++c) spread[o * wide + at(c)] = weight[o * cin + c];
    Conv2d a({wide, mid, 1, 1, 0, 1, PadMode::Zeros, true}, std::move(spread), std::move(bias));
    a.fold(BatchNorm::load(w, lp + ".1", mid));
    Conv2d b = Conv2d::load(w, lp + ".3", {mid, k, 3, 1, 1, 1, PadMode::Zeros, true});
    b.fold(BatchNorm::load(w, lp + ".4", k));
    bottleneck_.push_back(std::move(a));
    conv_.push_back(std::move(b));
  }
}

Tensor DenseBlock::run(Tensor& grown, std::int64_t h, std::int64_t w) const {
  if (grown.size() != grown_channels() * h * w)
    throw ModelError("dense block: the grown map holds " + std::to_string(grown.size()) +
                     " values, expected " + std::to_string(grown_channels() * h * w));
  Tensor out = Tensor::uninitialized_map(onednn::blocked_channels(k_), h, w);
  for (std::size_t i = 0; i < conv_.size(); ++i) {
    const Conv2d& a = bottleneck_[i];
    Tensor mid = Tensor::uninitialized_map(onednn::blocked_channels(a.spec().out), h, w);
    a.run(grown.data(), kBlocked, h, w, mid.data(), kBlocked, kReLU);
    // Layer i's output goes where layer i + 1's input ends (the last one apart).
    float* dst = i + 1 < conv_.size() ? grown.data() + bottleneck_[i + 1].spec().in * h * w -
                                            onednn::blocked_channels(k_) * h * w
                                      : out.data();
    conv_[i].run(mid.data(), kBlocked, h, w, dst, kBlocked, kReLU);
  }
  return out;
}

Tensor nearest_half(const Tensor& x) {
  Tensor out = Tensor::map(x.channels(), x.height() / 2, x.width() / 2);
  for (std::int64_t c = 0; c < x.channels(); ++c)
    for (std::int64_t y = 0; y < out.height(); ++y)
      for (std::int64_t xx = 0; xx < out.width(); ++xx) out.at(c, y, xx) = x.at(c, 2 * y, 2 * xx);
  return out;
}

DfNet::Stage DfNet::stage(WeightSource& w, const std::string& name, std::int64_t in,
                          std::int64_t last_stride) const {
  return Stage{conv_bn(w, name + "_conv1", in, hidden_, 3, 1),
               DenseBlock(w, name, hidden_, layers_, k_),
               conv_bn(w, name + "_conv2", k_, hidden_, 3, last_stride)};
}

DfNet::DfNet(WeightSource& w) {
  const std::int64_t in = config_int(w, "in_channels");
  hidden_ = config_int(w, "hidden");
  layers_ = config_int(w, "L");
  k_ = config_int(w, "k");
  const std::string where = "weights file '" + w.path().string() + "': ";
  if (in != 4) throw ModelError(where + "config field 'in_channels' must be 4 (RGB + depth)");
  if (hidden_ < 1 || layers_ < 1 || k_ < 1)
    throw ModelError(where + "config fields 'hidden', 'L' and 'k' must be >= 1");
  first_ = conv_bn(w, "first", in, hidden_, 3, 2);
  const std::pair<const char*, int> down[] = {{"dense1s", 1}, {"dense1", 2},  {"dense2s", 1},
                                              {"dense2", 2},  {"dense3s", 1}, {"dense3", 2},
                                              {"dense4", 1}};
  for (const auto& [name, stride] : down) down_.push_back(stage(w, name, hidden_, stride));
  for (int i = 1; i <= 4; ++i) {
    const std::string name = "updense" + std::to_string(i);
    up_.push_back(Stage{conv_bn(w, name + "_conv", i == 1 ? hidden_ : 2 * hidden_, hidden_, 3, 1),
                        DenseBlock(w, name, hidden_, layers_, k_),
                        conv_bn(w, name + "_duc.layer", k_, 4 * hidden_, 3, 1)});
  }
  final1_ = conv_bn(w, "final", hidden_, hidden_, 3, 1);
  final2_ = Conv2d::load(w, "final.3", {hidden_, 1, 1, 1, 0, 1, PadMode::Zeros, true});
}

// conv1 writes its output, and d follows it, into the first channels of the dense block's
// growing map (the reference's cat(conv1(h), d)), in the blocked layout; conv2 reads the block's
// blocked output.
Tensor DfNet::run(const Stage& s, const Tensor& h, const Tensor& d) const {
  const std::int64_t c = s.conv1.spec().out, ht = d.height(), wt = d.width();
  if (d.rank() != 4 || d.channels() != 1 || c + 1 != s.dense.input_channels() || h.height() != ht ||
      h.width() != wt)
    throw ModelError("dfnet: stage input " + shape_string(h.shape()) + " does not match " +
                     shape_string(d.shape()));
  Tensor grown = Tensor::uninitialized_map(s.dense.grown_channels(), ht, wt);
  s.conv1.run(h.data(), kPlain, ht, wt, grown.data(), kBlocked, kReLU);
  // d is channel c: lane c % b of block c / b; a block that conv1 did not write starts at zero.
  const std::int64_t b = onednn::channel_block(), lane = c % b, hw = ht * wt;
  float* block = grown.data() + (c / b) * b * hw;
  if (lane == 0) std::fill(block, block + b * hw, 0.0f);
  for (std::int64_t i = 0; i < hw; ++i) block[i * b + lane] = d[i];
  const Tensor last = s.dense.run(grown, ht, wt);
  Tensor out =
      Tensor::uninitialized_map(s.conv2.spec().out, s.conv2.out_size(ht), s.conv2.out_size(wt));
  s.conv2.run(last.data(), kBlocked, ht, wt, out.data(), kPlain, kReLU);
  return out;
}

Tensor DfNet::run_up(const Stage& s, const Tensor& h, const Tensor& d) const {
  return pixel_shuffle(run(s, h, d), 2);
}

Tensor DfNet::forward(const Tensor& rgb_in, const Tensor& depth_in) const {
  // The reference only runs sizes divisible by 16 (its skips are joined at 1/2..1/16); pad with
  // zeros at the bottom/right and crop the output back.
  const std::int64_t h0 = rgb_in.height(), w0 = rgb_in.width();
  const std::int64_t hp = (h0 + 15) / 16 * 16, wp = (w0 + 15) / 16 * 16;
  const Tensor rgb = zero_pad_to(rgb_in, hp, wp), d0 = zero_pad_to(depth_in, hp, wp);
  Tensor h = first_.forward(concat_channels({&rgb, &d0}), kReLU);
  const Tensor d1 = nearest_half(d0), d2 = nearest_half(d1), d3 = nearest_half(d2),
               d4 = nearest_half(d3);
  const Tensor s1 = run(down_[0], h, d1);
  h = run(down_[1], h, d1);
  const Tensor s2 = run(down_[2], h, d2);
  h = run(down_[3], h, d2);
  const Tensor s3 = run(down_[4], h, d3);
  h = run(down_[5], h, d3);
  h = run(down_[6], h, d4);
  h = run_up(up_[0], h, d4);
  h = run_up(up_[1], concat_channels({&h, &s3}), d3);
  h = run_up(up_[2], concat_channels({&h, &s2}), d2);
  h = run_up(up_[3], concat_channels({&h, &s1}), d1);
  return crop(final2_.forward(final1_.forward(h, kReLU)), h0, w0);
}

}  // namespace hdc::model
