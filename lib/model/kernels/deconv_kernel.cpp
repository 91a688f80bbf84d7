#include "kernels/onednn_runtime.h"

#include <algorithm>
#include "kernels/parallel.h"
#include "model/error.h"

namespace hdc::model::onednn {

using namespace detail;

// One matrix product Y (out*k*k, h*w) = W (out*k*k, in) X (in, h*w) over the whole map, then
// each row of Y scattered to its output pixels with the bias and activation: oneDNN's own
// deconvolution kernel is several times slower for kernel == stride.
struct Deconv::Impl {
  Impl() = default;
  Impl(const Impl& o) : in(o.in), out(o.out), kernel(o.kernel), rows(o.rows), bias(o.bias) {}
  std::int64_t in = 0, out = 0, kernel = 2;
  std::vector<float> rows;  // W: row o*k*k + t holds tap t of output channel o
  std::vector<float> bias;
  PrimitiveCache cache;
};

Deconv::Deconv(std::int64_t in, std::int64_t out, std::int64_t kernel, const float* weight,
               const float* bias)
    : impl_(std::make_shared<Impl>()) {
  impl_->in = in;
  impl_->out = out;
  impl_->kernel = kernel;
  const std::int64_t taps = kernel * kernel;
  impl_->rows.resize(static_cast<std::size_t>(in * out * taps));
  for (std::int64_t i = 0; i < in; ++i)
    for (std::int64_t o = 0; o < out; ++o)
      for (std::int64_t t = 0; t < taps; ++t)
        impl_->rows[static_cast<std::size_t>((o * taps + t) * in + i)] =
            weight[(i * out + o) * taps + t];
  impl_->bias.assign(static_cast<std::size_t>(out), 0.0f);
  if (bias) impl_->bias.assign(bias, bias + out);
}

void Deconv::fold(const std::vector<float>& scale, const std::vector<float>& shift) {
  if (impl_.use_count() > 1) impl_ = std::make_shared<Impl>(*impl_);
  impl_->cache.clear();
  Impl& d = *impl_;
  const std::size_t per_out = static_cast<std::size_t>(d.kernel * d.kernel * d.in);
  for (std::size_t o = 0; o < static_cast<std::size_t>(d.out); ++o) {
    for (std::size_t j = 0; j < per_out; ++j) d.rows[o * per_out + j] *= scale[o];
    d.bias[o] = d.bias[o] * scale[o] + shift[o];
  }
}

void Deconv::run(const float* src, std::int64_t h, std::int64_t w, float* dst,
                 const Epilogue& e) const {
  const Impl& d = *impl_;
  const std::int64_t k = d.kernel, taps = k * k, n = h * w;
  if (e.residual) throw ModelError("onednn: no residual for a transposed convolution");
  // Output channels in blocks whose product rows stay near 4 MB (the scatter reads them back
  // from cache, and the buffer stays small).
  const std::int64_t block =
      std::clamp<std::int64_t>((4 << 20) / std::max<std::int64_t>(taps * n * 4, 1), 1, d.out);
  auto product = [&](std::int64_t channels) {
    const std::int64_t m = channels * taps;
    return impl_->cache.get({h, w, omp_get_max_threads(), m}, [&] {
      Compiled c;
      const memory::desc a(dims({m, d.in}), Dt::f32, Tag::ab);
      const memory::desc b(dims({d.in, n}), Dt::f32, Tag::ab);
      const memory::desc y(dims({m, n}), Dt::f32, Tag::ab);
      dnnl::primitive_attr attr;
      attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);
      dnnl::matmul::primitive_desc pd(dnnl::matmul::desc(a, b, y), attr, cpu());
      c.prim = dnnl::matmul(pd);
      c.user_src = a;  // the constant operand W is the product's "src", the map its "weights"
      c.src = b;
      c.user_dst = y;
      c.scratch = pd.scratchpad_desc();
      return c;
    });
  };
  const SerialIfSmall serial(2.0 * d.in * d.out * taps * n);
  dnnl::stream& s = thread_stream();
  const std::int64_t wo = w * k;
  const Activation act = e.act;
  for (std::int64_t o0 = 0; o0 < d.out; o0 += block) {
    const std::int64_t channels = std::min(block, d.out - o0);
    const auto compiled = product(channels);
    const Compiled& c = *compiled;
    const Workspace ws{c.user_dst.get_size(), c.scratch.get_size()};
    float* y = static_cast<float*>(ws[0]);
    float* rows = const_cast<float*>(d.rows.data()) + o0 * taps * d.in;
    Args args{{DNNL_ARG_SRC, memory(c.user_src, cpu(), rows)},
              {DNNL_ARG_WEIGHTS, memory(c.src, cpu(), const_cast<float*>(src))},
              {DNNL_ARG_DST, memory(c.user_dst, cpu(), y)}};
    if (c.scratch.get_size()) args.emplace(DNNL_ARG_SCRATCHPAD, memory(c.scratch, cpu(), ws[1]));
    c.prim.execute(s, args);
    s.wait();
    // One task per (channel, output row phase dy): the k taps dx of a row phase are interleaved
    // into contiguous output rows, with the bias and activation in the same pass.
    parallel_for(channels * k, 1, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t r = begin; r < end; ++r) {
        const std::int64_t oc = r / k, dy = r % k, o = o0 + oc;
        const float b = d.bias[static_cast<std::size_t>(o)];
        const float* taps_rows = y + (oc * taps + dy * k) * n;  // rows of taps (dy, 0..k-1)
        float* plane = dst + o * n * taps;
        for (std::int64_t iy = 0; iy < h; ++iy) {
          float* out_row = plane + (iy * k + dy) * wo;
          const float* in = taps_rows + iy * w;
          if (k == 2) {
            const float* in1 = in + n;
            for (std::int64_t ix = 0; ix < w; ++ix) {
              out_row[2 * ix] = in[ix] + b;
              out_row[2 * ix + 1] = in1[ix] + b;
            }
          } else {
            for (std::int64_t ix = 0; ix < w; ++ix)
              for (std::int64_t dx = 0; dx < k; ++dx) out_row[ix * k + dx] = in[dx * n + ix] + b;
          }
          if (act == Activation::ReLU)
            for (std::int64_t x = 0; x < wo; ++x) out_row[x] = std::max(out_row[x], 0.0f);
          else if (act != Activation::None)
            apply(act, out_row, wo);
        }
      }
    });
  }
}

}  // namespace hdc::model::onednn
