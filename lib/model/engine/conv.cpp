#include "engine/conv.h"

#include <algorithm>

#include "engine/layout.h"
#include "model/error.h"
#include "model/forward_stats.h"

namespace hdc::model {
namespace {

void check_residual(const char* op, const Tensor* residual, const Tensor& out) {
  if (residual && residual->shape() != out.shape())
    throw ModelError(std::string(op) + ": residual " + shape_string(residual->shape()) +
                     " does not match the output " + shape_string(out.shape()));
}

}  // namespace

Conv2d::Conv2d(ConvSpec spec, Tensor weight, std::vector<float> bias) : spec_(spec) {
  if (spec_.groups < 1 || spec_.in % spec_.groups || spec_.out % spec_.groups)
    throw ModelError("conv2d: channels " + std::to_string(spec_.in) + "->" +
                     std::to_string(spec_.out) + " do not split into " +
                     std::to_string(spec_.groups) + " groups");
  std::vector<std::int64_t> expected{spec_.out, spec_.in / spec_.groups, spec_.kernel,
                                     spec_.kernel};
  if (weight.shape() != expected)
    throw ModelError("conv2d: weight has shape " + shape_string(weight.shape()) + ", expected " +
                     shape_string(expected));
  if (bias.empty()) bias.assign(static_cast<std::size_t>(spec_.out), 0.0f);
  if (static_cast<std::int64_t>(bias.size()) != spec_.out)
    throw ModelError("conv2d: bias has " + std::to_string(bias.size()) + " values, expected " +
                     std::to_string(spec_.out));
  const std::int64_t pad = spec_.pad_mode == PadMode::Reflect ? 0 : spec_.padding;
  kernel_ = onednn::Conv({spec_.in, spec_.out, spec_.kernel, spec_.stride, pad, spec_.groups},
                         weight.data(), bias.data());
}

Conv2d Conv2d::load(WeightSource& w, const std::string& prefix, ConvSpec spec) {
  Tensor weight = w.take(
      prefix + ".weight",
      {spec.out, spec.in / std::max<std::int64_t>(spec.groups, 1), spec.kernel, spec.kernel});
  std::vector<float> bias;
  if (spec.bias) bias = w.take(prefix + ".bias", {spec.out}).to_vector();
  return Conv2d(spec, std::move(weight), std::move(bias));
}

void Conv2d::fold(const BatchNorm& bn) { kernel_.fold(bn.scale, bn.shift); }

const char* Conv2d::timer_kind() const {
  return spec_.groups > 1    ? "conv_grouped"
         : spec_.kernel == 1 ? "conv1x1"
         : spec_.kernel == 3 ? "conv3x3"
                             : "conv_other";
}

double Conv2d::flop(std::int64_t ho, std::int64_t wo) const {
  const std::int64_t k = spec_.kernel;
  return 2.0 * static_cast<double>(spec_.out) * (spec_.in / spec_.groups) * k * k * ho * wo;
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
  const LayerTimer timer(timer_kind(), flop(ho, wo));
  const Tensor* xp = &input;
  Tensor padded;
  if (spec_.pad_mode == PadMode::Reflect && spec_.padding > 0) {
    padded = reflect_pad(input, spec_.padding);
    xp = &padded;
  }
  Tensor out = Tensor::uninitialized_map(spec_.out, ho, wo);
  check_residual("conv2d", residual, out);
  kernel_.run(xp->data(), xp->height(), xp->width(), out.data(),
              {act, residual ? residual->data() : nullptr, residual_after_act});
  return out;
}

Tensor Conv2d::forward(Tensor&& x, Activation act, const Tensor* residual,
                       bool residual_after_act) const {
  const onednn::Epilogue e{act, residual ? residual->data() : nullptr, residual_after_act};
  // The kernel decides whether the shapes allow it (output shape = input shape, a blocked copy
  // of the input made first); reflect padding makes a padded copy anyway.
  const bool usable = x.rank() == 4 && x.dim(0) == 1 && x.channels() == spec_.in &&
                      (spec_.pad_mode == PadMode::Zeros || spec_.padding == 0) &&
                      !(residual && residual->data() == x.data());
  if (!usable || !kernel_.can_run_in_place(x.height(), x.width(), e))
    return forward(static_cast<const Tensor&>(x), act, residual, residual_after_act);
  check_residual("conv2d", residual, x);
  const LayerTimer timer(timer_kind(), flop(x.height(), x.width()));
  kernel_.run_in_place(x.data(), x.height(), x.width(), e);
  return std::move(x);
}

void Conv2d::run(const float* src, onednn::MapLayout src_layout, std::int64_t h, std::int64_t w,
                 float* dst, onednn::MapLayout dst_layout, Activation act, const float* residual,
                 bool residual_after_act) const {
  if (spec_.pad_mode == PadMode::Reflect && spec_.padding > 0)
    throw ModelError("conv2d: a raw-map run takes zero padding only");
  const std::int64_t ho = out_size(h), wo = out_size(w);
  if (ho <= 0 || wo <= 0)
    throw ModelError("conv2d: a " + std::to_string(h) + "x" + std::to_string(w) +
                     " map is smaller than the " + std::to_string(spec_.kernel) + "x" +
                     std::to_string(spec_.kernel) + " kernel");
  const LayerTimer timer(timer_kind(), flop(ho, wo));
  kernel_.run(src, src_layout, h, w, dst, dst_layout, {act, residual, residual_after_act});
}

ConvTranspose2d::ConvTranspose2d(std::int64_t kernel, Tensor weight, std::vector<float> bias)
    : kernel_(kernel) {
  if (weight.rank() != 4 || weight.dim(2) != kernel || weight.dim(3) != kernel)
    throw ModelError("conv_transpose2d: weight has shape " + shape_string(weight.shape()));
  in_ = weight.dim(0);
  out_ = weight.dim(1);
  if (bias.empty()) bias.assign(static_cast<std::size_t>(out_), 0.0f);
  if (static_cast<std::int64_t>(bias.size()) != out_)
    throw ModelError("conv_transpose2d: bias has " + std::to_string(bias.size()) +
                     " values, expected " + std::to_string(out_));
  deconv_ = onednn::Deconv(in_, out_, kernel_, weight.data(), bias.data());
}

ConvTranspose2d ConvTranspose2d::load(WeightSource& w, const std::string& prefix, std::int64_t in,
                                      std::int64_t out, std::int64_t kernel) {
  Tensor weight = w.take(prefix + ".weight", {in, out, kernel, kernel});
  std::vector<float> bias = w.take(prefix + ".bias", {out}).to_vector();
  return ConvTranspose2d(kernel, std::move(weight), std::move(bias));
}

void ConvTranspose2d::fold(const BatchNorm& bn) { deconv_.fold(bn.scale, bn.shift); }

Tensor ConvTranspose2d::forward(const Tensor& x, Activation act) const {
  if (x.rank() != 4 || x.dim(0) != 1 || x.channels() != in_)
    throw ModelError("conv_transpose2d: input " + shape_string(x.shape()) + " does not have " +
                     std::to_string(in_) + " channels");
  const std::int64_t h = x.height(), w = x.width(), k = kernel_;
  const LayerTimer timer("conv_transpose", 2.0 * static_cast<double>(in_) * out_ * k * k * h * w);
  Tensor out =
      Tensor::uninitialized_map(out_, h * k, w * k);  // kernel == stride: every pixel written
  deconv_.run(x.data(), h, w, out.data(), {act, nullptr, false});
  return out;
}

}  // namespace hdc::model
