#include "kernels/onednn_runtime.h"

#include <string>

#include "kernels/direct_conv.h"
#include "kernels/parallel.h"
#include "model/error.h"

namespace hdc::model::onednn {

using namespace detail;

struct Conv::Impl {
  Impl(const ConvGeometry& geometry, std::vector<float> w, std::vector<float> b)
      : g(geometry), weight(std::move(w)), bias(std::move(b)) {}
  ConvGeometry g;
  PlainWeights weight;
  std::vector<float> bias;
  PrimitiveCache cache;
  // The compiled kernel for this input size, thread count, epilogue and layouts (built on first
  // use).
  std::shared_ptr<const Compiled> kernel(std::int64_t h, std::int64_t w, const Epilogue& e,
                                         MapLayout src_layout = MapLayout::Plain,
                                         MapLayout dst_layout = MapLayout::Plain);
};

std::shared_ptr<const Compiled> Conv::Impl::kernel(std::int64_t h, std::int64_t w,
                                                   const Epilogue& e, MapLayout src_layout,
                                                   MapLayout dst_layout) {
  const std::int64_t ho = (h + 2 * g.padding - g.kernel) / g.stride + 1;
  const std::int64_t wo = (w + 2 * g.padding - g.kernel) / g.stride + 1;
  const int layouts =
      (src_layout == MapLayout::Blocked ? 1 : 0) + (dst_layout == MapLayout::Blocked ? 2 : 0);
  return cache.get({h, w, omp_get_max_threads(), epilogue_code(e) * 4 + layouts}, [&] {
    Compiled c;
    const memory::desc user_src(dims({1, g.in, h, w}), Dt::f32, map_tag(src_layout));
    const memory::desc user_dst(dims({1, g.out, ho, wo}), Dt::f32, map_tag(dst_layout));
    // A Blocked map is taken as it is where a kernel reads or writes that layout (float32;
    // bf16 kernels read bf16, converted from it); otherwise oneDNN picks.
    const bool f32 = operand_type() == Dt::f32;
    const memory::desc any_src =
        src_layout == MapLayout::Blocked && f32
            ? user_src
            : memory::desc(dims({1, g.in, h, w}), operand_type(), Tag::any);
    const memory::desc any_dst = dst_layout == MapLayout::Blocked
                                     ? user_dst
                                     : memory::desc(dims({1, g.out, ho, wo}), Dt::f32, Tag::any);
    const bool grouped = g.groups > 1;
    const memory::dims wdims =
        grouped ? dims({g.groups, g.out / g.groups, g.in / g.groups, g.kernel, g.kernel})
                : dims({g.out, g.in, g.kernel, g.kernel});
    const memory::desc user_w(wdims, Dt::f32, grouped ? Tag::goihw : Tag::oihw);
    const memory::desc any_w(wdims, operand_type(), Tag::any);
    const memory::desc bias_md =
        bias.empty() ? memory::desc() : memory::desc(dims({g.out}), Dt::f32, Tag::a);
    const dnnl::primitive_attr attr = make_attr(e);
    const memory::dims strides = dims({g.stride, g.stride}), pad = dims({g.padding, g.padding});
    // Winograd for 3x3 stride-1 convolutions with enough channels and pixels to pay for the
    // transforms (its weights take 1.8-4x the memory; small maps gain little time from it),
    // where the CPU has a kernel for it, with the epilogue fused or, where the kernel cannot
    // fuse it (LeakyReLU), applied by a loop afterwards; otherwise direct.
    // (bf16 has no Winograd kernels; the direct ones run on the bf16 / AMX units.)
    const bool winograd = operand_type() == Dt::f32 && g.kernel == 3 && g.stride == 1 && !grouped &&
                          g.in >= 32 && g.out >= 32 && ho * wo >= 1024;
    auto make_with = [&](dnnl::algorithm alg, const dnnl::primitive_attr& a, const memory::desc& s,
                         const memory::desc& d) {
      dnnl::convolution_forward::desc cd(dnnl::prop_kind::forward_inference, alg, s, any_w, bias_md,
                                         d, strides, pad, pad);
      return dnnl::convolution_forward::primitive_desc(cd, a, cpu(), true);
    };
    // The given layouts where a kernel takes them, else oneDNN's choice (with reorders).
    // (oneDNN's reference kernel takes any layout, at a small fraction of the speed.)
    auto make = [&](dnnl::algorithm alg, const dnnl::primitive_attr& a) {
      auto pd = make_with(alg, a, any_src, any_dst);
      if (layouts && pd && std::string(pd.impl_info_str()).rfind("ref", 0) == 0)
        pd = dnnl::convolution_forward::primitive_desc();
      if (!pd && layouts)
        pd = make_with(alg, a, memory::desc(dims({1, g.in, h, w}), operand_type(), Tag::any),
                       memory::desc(dims({1, g.out, ho, wo}), Dt::f32, Tag::any));
      return pd;
    };
    dnnl::convolution_forward::primitive_desc pd;
    if (winograd) {
      pd = make(dnnl::algorithm::convolution_winograd, attr);
      if (!pd && (e.act != Activation::None || e.residual)) {
        dnnl::primitive_attr bare;
        bare.set_scratchpad_mode(dnnl::scratchpad_mode::user);
        pd = make(dnnl::algorithm::convolution_winograd, bare);
        c.deferred_epilogue = static_cast<bool>(pd);
      }
    }
    if (!pd) pd = make(dnnl::algorithm::convolution_direct, attr);
    if (!pd) throw ModelError("onednn: no convolution kernel for this layer");
    c.prim = dnnl::convolution_forward(pd);
    c.weights = reordered_weights(user_w, weight.values().data(), pd.weights_desc());
    // Layers that the direct loops above may run keep their plain weights (those loops read
    // them without the cache's lock).
    if (!grouped && g.out > 2) weight.keep_only(c.weights, user_w);
    c.bias = bias_memory(bias);
    finish_compiled(c, user_src, user_dst, pd.src_desc(), pd.dst_desc(), pd.scratchpad_desc());
    return c;
  });
}

Conv::Conv(const ConvGeometry& g, const float* weight, const float* bias) {
  const std::size_t n = static_cast<std::size_t>(g.out * (g.in / g.groups) * g.kernel * g.kernel);
  impl_ = std::make_shared<Impl>(g, std::vector<float>(weight, weight + n),
                                 bias ? std::vector<float>(bias, bias + g.out)
                                      : std::vector<float>(static_cast<std::size_t>(g.out), 0.0f));
}

void Conv::fold(const std::vector<float>& scale, const std::vector<float>& shift) {
  // Copies of a Conv share their weights until one of them changes.
  if (impl_.use_count() > 1)
    impl_ = std::make_shared<Impl>(impl_->g, impl_->weight.values(), impl_->bias);
  impl_->cache.clear();
  const ConvGeometry& g = impl_->g;
  std::vector<float>& weight = impl_->weight.values();
  const std::size_t per_out = weight.size() / static_cast<std::size_t>(g.out);
  if (impl_->bias.empty()) impl_->bias.assign(static_cast<std::size_t>(g.out), 0.0f);
  for (std::size_t o = 0; o < static_cast<std::size_t>(g.out); ++o) {
    for (std::size_t i = 0; i < per_out; ++i) weight[o * per_out + i] *= scale[o];
    impl_->bias[o] = impl_->bias[o] * scale[o] + shift[o];
  }
}

void Conv::run(const float* src, MapLayout src_layout, std::int64_t h, std::int64_t w, float* dst,
               MapLayout dst_layout, const Epilogue& e) const {
  if (src_layout == MapLayout::Plain && dst_layout == MapLayout::Plain) {
    run(src, h, w, dst, e);
    return;
  }
  const ConvGeometry& g = impl_->g;
  const std::int64_t ho = (h + 2 * g.padding - g.kernel) / g.stride + 1;
  const std::int64_t wo = (w + 2 * g.padding - g.kernel) / g.stride + 1;
  const SerialIfSmall serial(2.0 * g.out * (g.in / g.groups) * g.kernel * g.kernel * ho * wo);
  const auto compiled = impl_->kernel(h, w, e, src_layout, dst_layout);
  // A deferred epilogue runs over the whole blocked map, padding included, which must stay zero.
  if (compiled->deferred_epilogue && g.out != blocked_channels(g.out) &&
      activate(e.act, 0.0f) != 0.0f)
    throw ModelError("onednn: this activation would fill a blocked map's padding");
  execute(*compiled, src, dst, e);
}

void Conv::run(const float* src, std::int64_t h, std::int64_t w, float* dst,
               const Epilogue& e) const {
  const ConvGeometry& g = impl_->g;
  const std::int64_t ho = (h + 2 * g.padding - g.kernel) / g.stride + 1;
  const std::int64_t wo = (w + 2 * g.padding - g.kernel) / g.stride + 1;
  const SerialIfSmall serial(2.0 * g.out * (g.in / g.groups) * g.kernel * g.kernel * ho * wo);
  if (g.groups > 1 && g.in / g.groups <= 4 && g.stride == 1 && g.padding == 0 &&
      (e.act == Activation::None || e.act == Activation::Sigmoid || e.act == Activation::ReLU) &&
      !e.residual) {
    const Impl& im = *impl_;
    parallel_for(g.out, 1, [&](std::int64_t begin, std::int64_t end) {
      grouped_direct_rows(src, h, w, im.weight.kept().data(), im.bias.data(), g.in / g.groups,
                          g.out / g.groups, g.kernel, begin, end, dst);
      if (e.act != Activation::None) apply(e.act, dst + begin * ho * wo, (end - begin) * ho * wo);
    });
    return;
  }
  if (g.groups == 1 && g.out <= 2 && g.stride == 1 && !e.residual) {
    const Impl& im = *impl_;
    parallel_for(ho, 8, [&](std::int64_t begin, std::int64_t end) {
      few_outputs_rows(src, g.in, h, w, im.weight.kept().data(), im.bias.data(), g.out, g.kernel,
                       g.padding, begin, end, dst);
      if (e.act != Activation::None)
        for (std::int64_t o = 0; o < g.out; ++o)
          apply(e.act, dst + (o * ho + begin) * wo, (end - begin) * wo);
    });
    return;
  }
  execute(*impl_->kernel(h, w, e), src, dst, e);
}

bool Conv::can_run_in_place(std::int64_t h, std::int64_t w, const Epilogue& e) const {
  const ConvGeometry& g = impl_->g;
  const std::int64_t ho = (h + 2 * g.padding - g.kernel) / g.stride + 1;
  const std::int64_t wo = (w + 2 * g.padding - g.kernel) / g.stride + 1;
  if (g.in != g.out || ho != h || wo != w || g.groups != 1 || g.out <= 2) return false;
  // The kernel must read a blocked copy of its input, made before anything is written.
  const SerialIfSmall serial(2.0 * g.out * g.in * g.kernel * g.kernel * ho * wo);
  return impl_->kernel(h, w, e)->reorder_src;
}

void Conv::run_in_place(float* data, std::int64_t h, std::int64_t w, const Epilogue& e) const {
  if (e.residual == data || !can_run_in_place(h, w, e))
    throw ModelError("onednn: this convolution cannot write over its input");
  const ConvGeometry& g = impl_->g;
  const SerialIfSmall serial(2.0 * g.out * g.in * g.kernel * g.kernel * h * w);
  execute(*impl_->kernel(h, w, e), data, data, e);
}

}  // namespace hdc::model::onednn
