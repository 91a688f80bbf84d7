#include "kernels/onednn_runtime.h"

#include <cstring>
#include <optional>
#include "kernels/parallel.h"
#include "kernels/small_matmul.h"
#include "model/precision.h"

namespace hdc::model::onednn {

using namespace detail;

struct Matmul::Impl {
  std::int64_t in = 0, out = 0;
  PlainWeights weight{{}};
  std::vector<float> bias;
  PrimitiveCache cache;
  // float32 passes of few-channel layers (kernels/small_matmul.h); bf16 ones stay on oneDNN.
  std::optional<SmallMatmul> small;
};

Matmul::Matmul(std::int64_t in, std::int64_t out, const float* weight, const float* bias)
    : impl_(std::make_shared<Impl>()) {
  impl_->in = in;
  impl_->out = out;
  impl_->weight = PlainWeights(std::vector<float>(weight, weight + in * out));
  if (bias) impl_->bias.assign(bias, bias + out);
  if (SmallMatmul::suits(in, out)) impl_->small.emplace(in, out, weight, bias);
}

void Matmul::run(const float* x, std::int64_t rows, float* y, const Epilogue& e) const {
  const Impl& m = *impl_;
  const SerialIfSmall serial(2.0 * rows * m.in * m.out);
  if (m.small && current_precision() == Precision::F32 && !e.residual) {
    m.small->run(x, rows, y);
    if (e.act != Activation::None)
      parallel_for(rows * m.out, 1 << 15, [&](std::int64_t begin, std::int64_t end) {
        apply(e.act, y + begin, end - begin);
      });
    return;
  }
  auto compiled = impl_->cache.get({rows, 0, omp_get_max_threads(), epilogue_code(e)}, [&] {
    Compiled c;
    const memory::desc user_src(dims({rows, m.in}), Dt::f32, Tag::ab);
    const memory::desc src(dims({rows, m.in}), operand_type(), Tag::ab);  // bf16: converted
    const memory::desc dst(dims({rows, m.out}), Dt::f32, Tag::ab);
    // PyTorch's (out, in) row-major weight is the (in, out) matrix in column-major ("ba").
    const memory::desc user_w(dims({m.in, m.out}), Dt::f32, Tag::ba);
    const memory::desc any_w(dims({m.in, m.out}), operand_type(), Tag::any);
    const memory::desc bias_md =
        m.bias.empty() ? memory::desc() : memory::desc(dims({1, m.out}), Dt::f32, Tag::ab);
    dnnl::matmul::desc desc(src, any_w, bias_md, dst);
    dnnl::matmul::primitive_desc pd(desc, make_attr(e), cpu());
    c.prim = dnnl::matmul(pd);
    c.weights = reordered_weights(user_w, impl_->weight.values().data(), pd.weights_desc());
    impl_->weight.keep_only(c.weights, user_w);
    if (!m.bias.empty()) {
      c.bias = memory(bias_md, cpu());
      std::memcpy(c.bias.get_data_handle(), m.bias.data(), m.bias.size() * sizeof(float));
    }
    finish_compiled(c, user_src, dst, pd.src_desc(), pd.dst_desc(), pd.scratchpad_desc());
    return c;
  });
  execute(*compiled, x, y, e);
}

}  // namespace hdc::model::onednn
