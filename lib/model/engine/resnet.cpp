#include "engine/resnet.h"

#include "engine/activations.h"
#include "engine/layout.h"

namespace hdc::model {
namespace {

Conv2d conv_bn(WeightSource& w, const std::string& conv, const std::string& bn, ConvSpec spec) {
  Conv2d c = Conv2d::load(w, conv, spec);
  c.fold(BatchNorm::load(w, bn, spec.out));
  return c;
}

}  // namespace

BasicBlock::BasicBlock(WeightSource& w, const std::string& p, std::int64_t in, std::int64_t out,
                       std::int64_t stride) {
  conv1_ = conv_bn(w, p + ".conv1", p + ".bn1", {in, out, 3, stride, 1, 1, PadMode::Zeros, false});
  conv2_ = conv_bn(w, p + ".conv2", p + ".bn2", {out, out, 3, 1, 1, 1, PadMode::Zeros, false});
  if (stride != 1 || in != out) {
    has_downsample_ = true;
    downsample_ = conv_bn(w, p + ".downsample.0", p + ".downsample.1",
                          {in, out, 1, stride, 0, 1, PadMode::Zeros, false});
  }
}

Tensor BasicBlock::forward(const Tensor& x) const {
  const Tensor h = conv1_.forward(x, Activation::ReLU);
  if (!has_downsample_) return conv2_.forward(h, Activation::ReLU, &x);
  const Tensor shortcut = downsample_.forward(x);
  return conv2_.forward(h, Activation::ReLU, &shortcut);
}

Tensor BasicBlock::forward_blocked(const Tensor& x, std::int64_t& h, std::int64_t& w) const {
  constexpr onednn::MapLayout kBlocked = onednn::MapLayout::Blocked;
  const std::int64_t ho = conv1_.out_size(h), wo = conv1_.out_size(w);
  const std::int64_t c = onednn::blocked_channels(conv2_.spec().out);
  Tensor mid = Tensor::uninitialized_map(c, ho, wo), out = Tensor::uninitialized_map(c, ho, wo);
  conv1_.run(x.data(), kBlocked, h, w, mid.data(), kBlocked, Activation::ReLU);
  if (!has_downsample_) {
    conv2_.run(mid.data(), kBlocked, ho, wo, out.data(), kBlocked, Activation::ReLU, x.data());
  } else {
    Tensor shortcut = Tensor::uninitialized_map(c, ho, wo);
    downsample_.run(x.data(), kBlocked, h, w, shortcut.data(), kBlocked);
    conv2_.run(mid.data(), kBlocked, ho, wo, out.data(), kBlocked, Activation::ReLU,
               shortcut.data());
  }
  h = ho;
  w = wo;
  return out;
}

DepthResNet::DepthResNet(WeightSource& w, const std::string& p, const std::vector<int>& widths,
                         const std::vector<int>& blocks) {
  stem_ = conv_bn(w, p + ".conv1", p + ".bn1", {1, kStemWidth, 7, 2, 3, 1, PadMode::Zeros, false});
  std::int64_t in = kStemWidth;
  for (std::size_t i = 0; i < widths.size(); ++i) {
    std::vector<BasicBlock> layer;
    const std::string lp = p + ".layer" + std::to_string(i + 1);
    for (int b = 0; b < blocks[i]; ++b) {
      layer.emplace_back(w, lp + "." + std::to_string(b), b == 0 ? in : widths[i], widths[i],
                         (b == 0 && i > 0) ? 2 : 1);
    }
    in = widths[i];
    layers_.push_back(std::move(layer));
  }
  w.allow_unused(p + ".fc.");  // torchvision classifier, unused
}

// The maps stay blocked from the stem to the last block; each stage's output is also given to
// the fusion in plain NCHW.
std::vector<Tensor> DepthResNet::forward(const Tensor& depth) const {
  constexpr onednn::MapLayout kPlain = onednn::MapLayout::Plain,
                              kBlocked = onednn::MapLayout::Blocked;
  std::int64_t h = stem_.out_size(depth.height()), w = stem_.out_size(depth.width());
  Tensor x = Tensor::uninitialized_map(onednn::blocked_channels(kStemWidth), h, w);
  stem_.run(depth.data(), kPlain, depth.height(), depth.width(), x.data(), kBlocked,
            Activation::ReLU);
  std::vector<Tensor> out;
  for (const auto& layer : layers_) {
    for (const BasicBlock& b : layer) x = b.forward_blocked(x, h, w);
    const std::int64_t c = layer.back().out_channels();
    Tensor plain = Tensor::uninitialized_map(c, h, w);
    onednn::reorder_map(x.data(), kBlocked, plain.data(), kPlain, c, h, w);
    out.push_back(std::move(plain));
  }
  return out;
}

}  // namespace hdc::model
