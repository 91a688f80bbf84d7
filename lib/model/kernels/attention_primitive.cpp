#include "kernels/onednn_runtime.h"

#include <algorithm>
#include <cstring>
#include "kernels/parallel.h"

namespace hdc::model::onednn {

using namespace detail;

struct AttentionPlan {
  dnnl::matmul qk, pv;
  dnnl::softmax_forward softmax;
  memory::desc q, k, scores, v, out, scores_2d;
  memory::desc qk_scratch, pv_scratch, softmax_scratch;
};

struct Attention::Impl {
  Cache<AttentionPlan> cache;
};

Attention::Attention() : impl_(std::make_shared<Impl>()) {}

void Attention::run(const float* qkv, std::int64_t rows, std::int64_t c, std::int64_t heads,
                    std::int64_t group, float scale, const float* bias, const float* mask,
                    float* out) const {
  const std::int64_t d = c / heads, g = rows / group, n = group;
  // The scale is part of the key: it is baked into the q k^T primitive.
  std::int64_t scale_bits = 0;
  std::memcpy(&scale_bits, &scale, sizeof(float));
  const SerialIfSmall serial(4.0 * rows * group * c);
  auto plan = impl_->cache.get(
      {rows, c * 4096 + heads, group * 65536 + omp_get_max_threads(), scale_bits}, [&] {
        AttentionPlan p;
        // Batch dims (head, window); q/k/v are strided views into the qkv rows.
        p.q = memory::desc(dims({heads, g, n, d}), Dt::f32, dims({d, n * 3 * c, 3 * c, 1}));
        p.k = memory::desc(dims({heads, g, d, n}), Dt::f32, dims({d, n * 3 * c, 1, 3 * c}));
        p.scores = memory::desc(dims({heads, g, n, n}), Dt::f32, Tag::abcd);
        p.v = memory::desc(dims({heads, g, n, d}), Dt::f32, dims({d, n * 3 * c, 3 * c, 1}));
        p.out = memory::desc(dims({heads, g, n, d}), Dt::f32, dims({d, n * c, c, 1}));
        p.scores_2d = memory::desc(dims({heads * g * n, n}), Dt::f32, Tag::ab);
        dnnl::primitive_attr qk_attr;
        qk_attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);
        qk_attr.set_output_scales(0, {scale});
        dnnl::primitive_attr plain;
        plain.set_scratchpad_mode(dnnl::scratchpad_mode::user);
        dnnl::matmul::primitive_desc qk(dnnl::matmul::desc(p.q, p.k, p.scores), qk_attr, cpu());
        dnnl::matmul::primitive_desc pv(dnnl::matmul::desc(p.scores, p.v, p.out), plain, cpu());
        dnnl::softmax_forward::primitive_desc sm(
            dnnl::softmax_forward::desc(dnnl::prop_kind::forward_inference, p.scores_2d, 1), plain,
            cpu());
        p.qk = dnnl::matmul(qk);
        p.pv = dnnl::matmul(pv);
        p.softmax = dnnl::softmax_forward(sm);
        p.qk_scratch = qk.scratchpad_desc();
        p.pv_scratch = pv.scratchpad_desc();
        p.softmax_scratch = sm.scratchpad_desc();
        return p;
      });
  dnnl::stream& s = thread_stream();
  const Workspace ws{plan->scores.get_size(),
                     std::max({plan->qk_scratch.get_size(), plan->pv_scratch.get_size(),
                               plan->softmax_scratch.get_size()})};
  float* scores = static_cast<float*>(ws[0]);
  float* base = const_cast<float*>(qkv);
  memory q(plan->q, cpu(), base), k(plan->k, cpu(), base + c), v(plan->v, cpu(), base + 2 * c);
  memory sc(plan->scores, cpu(), scores), sc2(plan->scores_2d, cpu(), scores);
  memory o(plan->out, cpu(), out);
  auto scratch = [&](const memory::desc& md) { return memory(md, cpu(), ws[1]); };
  Args qk_args{{DNNL_ARG_SRC, q}, {DNNL_ARG_WEIGHTS, k}, {DNNL_ARG_DST, sc}};
  if (plan->qk_scratch.get_size()) qk_args.emplace(DNNL_ARG_SCRATCHPAD, scratch(plan->qk_scratch));
  plan->qk.execute(s, qk_args);
  s.wait();
  if (bias || mask) {
    const std::int64_t nn = n * n;
    parallel_for(heads * g, std::max<std::int64_t>(1, 65536 / nn),
                 [&](std::int64_t begin, std::int64_t end) {
                   for (std::int64_t t = begin; t < end; ++t) {
                     float* dst = scores + t * nn;
                     const float* b = bias ? bias + (t / g) * nn : nullptr;
                     const float* m = mask ? mask + (t % g) * nn : nullptr;
                     if (b && m)
                       for (std::int64_t i = 0; i < nn; ++i) dst[i] += b[i] + m[i];
                     else if (b)
                       for (std::int64_t i = 0; i < nn; ++i) dst[i] += b[i];
                     else
                       for (std::int64_t i = 0; i < nn; ++i) dst[i] += m[i];
                   }
                 });
  }
  Args sm_args{{DNNL_ARG_SRC, sc2}, {DNNL_ARG_DST, sc2}};
  if (plan->softmax_scratch.get_size())
    sm_args.emplace(DNNL_ARG_SCRATCHPAD, scratch(plan->softmax_scratch));
  plan->softmax.execute(s, sm_args);
  Args pv_args{{DNNL_ARG_SRC, sc}, {DNNL_ARG_WEIGHTS, v}, {DNNL_ARG_DST, o}};
  if (plan->pv_scratch.get_size()) pv_args.emplace(DNNL_ARG_SCRATCHPAD, scratch(plan->pv_scratch));
  plan->pv.execute(s, pv_args);
  s.wait();
}

}  // namespace hdc::model::onednn
