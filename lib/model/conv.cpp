#include "model/conv.h"

#include <algorithm>

#include "model/error.h"
#include "model/forward_stats.h"
#include "model/layout.h"

namespace hdc::model {
namespace {

void check_residual(const char* op, const Tensor* residual, const Tensor& out) {
  if (residual && residual->shape() != out.shape())
    throw ModelError(std::string(op) + ": residual " + shape_string(residual->shape()) +
                     " does not match the output " + shape_string(out.shape()));
}

}  // namespace

Conv2d::Conv2d(ConvSpec spec, Tensor weight, std::vector<float> bias)
    : spec_(spec), weight_(std::move(weight)), bias_(std::move(bias)) {
  if (spec_.groups < 1 || spec_.in % spec_.groups || spec_.out % spec_.groups)
    throw ModelError("conv2d: channels " + std::to_string(spec_.in) + "->" +
                     std::to_string(spec_.out) + " do not split into " +
                     std::to_string(spec_.groups) + " groups");
  std::vector<std::int64_t> expected{spec_.out, spec_.in / spec_.groups, spec_.kernel,
                                     spec_.kernel};
  if (weight_.shape() != expected)
    throw ModelError("conv2d: weight has shape " + shape_string(weight_.shape()) + ", expected " +
                     shape_string(expected));
  if (bias_.empty()) bias_.assign(static_cast<std::size_t>(spec_.out), 0.0f);
  if (static_cast<std::int64_t>(bias_.size()) != spec_.out)
    throw ModelError("conv2d: bias has " + std::to_string(bias_.size()) + " values, expected " +
                     std::to_string(spec_.out));
  build_kernel();
}

Conv2d Conv2d::load(WeightSource& w, const std::string& prefix, ConvSpec spec) {
  Tensor weight = w.take(
      prefix + ".weight",
      {spec.out, spec.in / std::max<std::int64_t>(spec.groups, 1), spec.kernel, spec.kernel});
  std::vector<float> bias;
  if (spec.bias) bias = w.take(prefix + ".bias", {spec.out}).values();
  return Conv2d(spec, std::move(weight), std::move(bias));
}

void Conv2d::build_kernel() {
  const std::int64_t pad = spec_.pad_mode == PadMode::Reflect ? 0 : spec_.padding;
  kernel_ = onednn::Conv({spec_.in, spec_.out, spec_.kernel, spec_.stride, pad, spec_.groups},
                         weight_.data(), bias_.data());
}

void Conv2d::fold(const BatchNorm& bn) {
  std::int64_t per_out = weight_.size() / spec_.out;
  for (std::int64_t o = 0; o < spec_.out; ++o) {
    float s = bn.scale[static_cast<std::size_t>(o)];
    for (std::int64_t i = 0; i < per_out; ++i) weight_[o * per_out + i] *= s;
    bias_[static_cast<std::size_t>(o)] =
        bias_[static_cast<std::size_t>(o)] * s + bn.shift[static_cast<std::size_t>(o)];
  }
  build_kernel();
}

Tensor Conv2d::forward(const Tensor& input, Activation act, const Tensor* residual,
                       bool residual_after_act) const {
  if (input.rank() != 4 || input.dim(0) != 1 || input.channels() != spec_.in)
    throw ModelError("conv2d: input " + shape_string(input.shape()) + " does not have " +
                     std::to_string(spec_.in) + " channels");
  const std::int64_t k = spec_.kernel, s = spec_.stride;
  const std::int64_t ho = (input.height() + 2 * spec_.padding - k) / s + 1;
  const std::int64_t wo = (input.width() + 2 * spec_.padding - k) / s + 1;
  if (ho <= 0 || wo <= 0)
    throw ModelError("conv2d: input " + shape_string(input.shape()) + " is smaller than the " +
                     std::to_string(k) + "x" + std::to_string(k) + " kernel");
  const char* kind = spec_.groups > 1 ? "conv_grouped"
                     : k == 1         ? "conv1x1"
                     : k == 3         ? "conv3x3"
                                      : "conv_other";
  const LayerTimer timer(
      kind, 2.0 * static_cast<double>(spec_.out) * (spec_.in / spec_.groups) * k * k * ho * wo);
  const Tensor* xp = &input;
  Tensor padded;
  if (spec_.pad_mode == PadMode::Reflect && spec_.padding > 0) {
    padded = reflect_pad(input, spec_.padding);
    xp = &padded;
  }
  Tensor out = Tensor::map(spec_.out, ho, wo);
  check_residual("conv2d", residual, out);
  kernel_.run(xp->data(), xp->height(), xp->width(), out.data(),
              {act, residual ? residual->data() : nullptr, residual_after_act});
  return out;
}

ConvTranspose2d::ConvTranspose2d(std::int64_t kernel, Tensor weight, std::vector<float> bias)
    : kernel_(kernel), weight_(std::move(weight)), bias_(std::move(bias)) {
  if (weight_.rank() != 4 || weight_.dim(2) != kernel || weight_.dim(3) != kernel)
    throw ModelError("conv_transpose2d: weight has shape " + shape_string(weight_.shape()));
  in_ = weight_.dim(0);
  out_ = weight_.dim(1);
  if (bias_.empty()) bias_.assign(static_cast<std::size_t>(out_), 0.0f);
  if (static_cast<std::int64_t>(bias_.size()) != out_)
    throw ModelError("conv_transpose2d: bias has " + std::to_string(bias_.size()) +
                     " values, expected " + std::to_string(out_));
  deconv_ = onednn::Deconv(in_, out_, kernel_, weight_.data(), bias_.data());
}

ConvTranspose2d ConvTranspose2d::load(WeightSource& w, const std::string& prefix, std::int64_t in,
                                      std::int64_t out, std::int64_t kernel) {
  Tensor weight = w.take(prefix + ".weight", {in, out, kernel, kernel});
  std::vector<float> bias = w.take(prefix + ".bias", {out}).values();
  return ConvTranspose2d(kernel, std::move(weight), std::move(bias));
}

void ConvTranspose2d::fold(const BatchNorm& bn) {
  const std::int64_t taps = kernel_ * kernel_;
  for (std::int64_t i = 0; i < in_; ++i)
    for (std::int64_t o = 0; o < out_; ++o) {
      const float s = bn.scale[static_cast<std::size_t>(o)];
      for (std::int64_t t = 0; t < taps; ++t) weight_[(i * out_ + o) * taps + t] *= s;
    }
  for (std::int64_t o = 0; o < out_; ++o)
    bias_[static_cast<std::size_t>(o)] =
        bias_[static_cast<std::size_t>(o)] * bn.scale[static_cast<std::size_t>(o)] +
        bn.shift[static_cast<std::size_t>(o)];
  deconv_ = onednn::Deconv(in_, out_, kernel_, weight_.data(), bias_.data());
}

Tensor ConvTranspose2d::forward(const Tensor& x, Activation act) const {
  if (x.rank() != 4 || x.dim(0) != 1 || x.channels() != in_)
    throw ModelError("conv_transpose2d: input " + shape_string(x.shape()) + " does not have " +
                     std::to_string(in_) + " channels");
  const std::int64_t h = x.height(), w = x.width(), k = kernel_;
  const LayerTimer timer("conv_transpose", 2.0 * static_cast<double>(in_) * out_ * k * k * h * w);
  Tensor out = Tensor::map(out_, h * k, w * k);
  deconv_.run(x.data(), h, w, out.data(), {act, nullptr, false});
  return out;
}

}  // namespace hdc::model
