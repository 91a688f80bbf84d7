#include "model/dfnet.h"

#include "model/activations.h"
#include "model/error.h"
#include "model/layout.h"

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

Tensor relu(Tensor x) {
  apply(Activation::ReLU, x);
  return x;
}

}  // namespace

DenseBlock::DenseBlock(WeightSource& w, const std::string& p, std::int64_t in, std::int64_t layers,
                       std::int64_t k) {
  for (std::int64_t i = 0; i < layers; ++i) {
    const std::string lp = p + ".layers." + std::to_string(i);
    Conv2d a =
        Conv2d::load(w, lp + ".0", {in + 1 + i * k, 4 * k, 1, 1, 0, 1, PadMode::Zeros, true});
    a.fold(BatchNorm::load(w, lp + ".1", 4 * k));
    Conv2d b = Conv2d::load(w, lp + ".3", {4 * k, k, 3, 1, 1, 1, PadMode::Zeros, true});
    b.fold(BatchNorm::load(w, lp + ".4", k));
    bottleneck_.push_back(std::move(a));
    conv_.push_back(std::move(b));
  }
}

Tensor DenseBlock::forward(const Tensor& x) const {
  std::vector<Tensor> feats{x};
  Tensor h;
  for (std::size_t i = 0; i < conv_.size(); ++i) {
    std::vector<const Tensor*> parts;
    for (const Tensor& f : feats) parts.push_back(&f);
    h = relu(conv_[i].forward(relu(bottleneck_[i].forward(concat_channels(parts)))));
    feats.push_back(h);
  }
  return h;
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

Tensor DfNet::run(const Stage& s, const Tensor& h, const Tensor& d) const {
  const Tensor a = relu(s.conv1.forward(h));
  return relu(s.conv2.forward(s.dense.forward(concat_channels({&a, &d}))));
}

Tensor DfNet::run_up(const Stage& s, const Tensor& h, const Tensor& d) const {
  const Tensor a = relu(s.conv1.forward(h));
  return pixel_shuffle(relu(s.conv2.forward(s.dense.forward(concat_channels({&a, &d})))), 2);
}

Tensor DfNet::forward(const Tensor& rgb_in, const Tensor& depth_in) const {
  // The reference only runs sizes divisible by 16 (its skips are joined at 1/2..1/16); pad with
  // zeros at the bottom/right and crop the output back.
  const std::int64_t h0 = rgb_in.height(), w0 = rgb_in.width();
  const std::int64_t hp = (h0 + 15) / 16 * 16, wp = (w0 + 15) / 16 * 16;
  const Tensor rgb = zero_pad_to(rgb_in, hp, wp), d0 = zero_pad_to(depth_in, hp, wp);
  Tensor h = relu(first_.forward(concat_channels({&rgb, &d0})));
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
  return crop(final2_.forward(relu(final1_.forward(h))), h0, w0);
}

}  // namespace hdc::model
