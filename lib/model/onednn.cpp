#include "model/onednn.h"

#include <omp.h>

#include <array>
#include <cstdlib>
#include <cstring>
#include <dnnl.hpp>
#include <map>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "model/error.h"
#include "model/parallel.h"

namespace hdc::model::onednn {
namespace {

using dnnl::memory;
using Tag = memory::format_tag;
using Dt = memory::data_type;
using Args = std::unordered_map<int, memory>;

const dnnl::engine& cpu() {
  static const dnnl::engine engine(dnnl::engine::kind::cpu, 0);
  return engine;
}

// One stream per thread: a stream is cheap but not meant to be shared between threads.
dnnl::stream& thread_stream() {
  thread_local dnnl::stream stream(cpu());
  return stream;
}

// Per-thread reusable buffers (64-byte aligned), one per role, so that a kernel call allocates
// nothing once the thread has seen the largest layer.
class ThreadBuffer {
 public:
  void* get(std::size_t bytes) {
    if (bytes > size_) {
      data_.reset(static_cast<char*>(std::aligned_alloc(64, (bytes + 63) / 64 * 64)));
      if (!data_) throw ModelError("out of memory for a " + std::to_string(bytes) + "-byte buffer");
      size_ = bytes;
    }
    return data_.get();
  }

 private:
  struct Free {
    void operator()(char* p) const { std::free(p); }
  };
  std::unique_ptr<char, Free> data_;
  std::size_t size_ = 0;
};

enum Role { kSrc, kDst, kScratch, kScores, kRoles };

void* buffer(Role role, std::size_t bytes) {
  thread_local std::array<ThreadBuffer, kRoles> buffers;
  return buffers[role].get(bytes);
}

dnnl::primitive_attr make_attr(const Epilogue& e) {
  dnnl::primitive_attr attr;
  attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);
  dnnl::post_ops ops;
  const bool residual = e.residual != nullptr;
  if (residual && !e.residual_after_act) ops.append_sum(1.0f);
  switch (e.act) {
    case Activation::None:
      break;
    case Activation::ReLU:
      ops.append_eltwise(1.0f, dnnl::algorithm::eltwise_relu, 0.0f, 0.0f);
      break;
    case Activation::LeakyReLU:
      ops.append_eltwise(1.0f, dnnl::algorithm::eltwise_relu, 0.01f, 0.0f);
      break;
    case Activation::GELU:
      ops.append_eltwise(1.0f, dnnl::algorithm::eltwise_gelu_erf, 0.0f, 0.0f);
      break;
    case Activation::SiLU:
      ops.append_eltwise(1.0f, dnnl::algorithm::eltwise_swish, 1.0f, 0.0f);
      break;
    case Activation::Sigmoid:
      ops.append_eltwise(1.0f, dnnl::algorithm::eltwise_logistic, 0.0f, 0.0f);
      break;
    default:
      throw ModelError("onednn: activation not supported as a fused epilogue");
  }
  if (residual && e.residual_after_act) ops.append_sum(1.0f);
  attr.set_post_ops(ops);
  return attr;
}

int epilogue_code(const Epilogue& e) {
  return static_cast<int>(e.act) * 4 + (e.residual ? 2 : 0) + (e.residual_after_act ? 1 : 0);
}

// A forward primitive whose src/dst may live in a blocked layout of oneDNN's choice, with the
// reorders from and to the caller's plain layout.
struct Compiled {
  dnnl::primitive prim;
  memory weights, bias;
  memory::desc user_src, user_dst, src, dst, scratch;
  bool reorder_src = false, reorder_dst = false;
  dnnl::reorder src_in, dst_in, dst_out;
};

void finish_compiled(Compiled& c, const memory::desc& user_src, const memory::desc& user_dst,
                     const memory::desc& src, const memory::desc& dst,
                     const memory::desc& scratch) {
  c.user_src = user_src;
  c.user_dst = user_dst;
  c.src = src;
  c.dst = dst;
  c.scratch = scratch;
  c.reorder_src = src != user_src;
  c.reorder_dst = dst != user_dst;
  if (c.reorder_src)
    c.src_in = dnnl::reorder(dnnl::reorder::primitive_desc(cpu(), user_src, cpu(), src));
  if (c.reorder_dst) {
    c.dst_in = dnnl::reorder(dnnl::reorder::primitive_desc(cpu(), user_dst, cpu(), dst));
    c.dst_out = dnnl::reorder(dnnl::reorder::primitive_desc(cpu(), dst, cpu(), user_dst));
  }
}

memory reordered_weights(const memory::desc& user, const float* data, const memory::desc& want) {
  memory src(user, cpu(), const_cast<float*>(data));
  if (user == want) {
    memory copy(want, cpu());
    std::memcpy(copy.get_data_handle(), data, user.get_size());
    return copy;
  }
  memory dst(want, cpu());
  dnnl::reorder(src, dst).execute(thread_stream(), src, dst);
  thread_stream().wait();
  return dst;
}

void execute(const Compiled& c, const float* src, float* dst, const Epilogue& e) {
  dnnl::stream& s = thread_stream();
  memory user_src(c.user_src, cpu(), const_cast<float*>(src));
  memory user_dst(c.user_dst, cpu(), dst);
  memory src_mem = user_src, dst_mem = user_dst;
  if (c.reorder_src) {
    src_mem = memory(c.src, cpu(), buffer(kSrc, c.src.get_size()));
    c.src_in.execute(s, user_src, src_mem);
  }
  if (c.reorder_dst) dst_mem = memory(c.dst, cpu(), buffer(kDst, c.dst.get_size()));
  if (e.residual) {
    memory res(c.user_dst, cpu(), const_cast<float*>(e.residual));
    if (c.reorder_dst)
      c.dst_in.execute(s, res, dst_mem);
    else if (e.residual != dst)
      std::memcpy(dst, e.residual, c.user_dst.get_size());
  }
  Args args{{DNNL_ARG_SRC, src_mem}, {DNNL_ARG_WEIGHTS, c.weights}, {DNNL_ARG_DST, dst_mem}};
  if (c.bias) args.emplace(DNNL_ARG_BIAS, c.bias);
  if (c.scratch.get_size())
    args.emplace(DNNL_ARG_SCRATCHPAD,
                 memory(c.scratch, cpu(), buffer(kScratch, c.scratch.get_size())));
  c.prim.execute(s, args);
  if (c.reorder_dst) c.dst_out.execute(s, dst_mem, user_dst);
  s.wait();
}

// Compiled primitives by (input size, threads, epilogue); built once, then shared read-only.
template <class Entry>
class Cache {
 public:
  using Key = std::array<std::int64_t, 4>;
  template <class Make>
  std::shared_ptr<const Entry> get(const Key& key, Make&& make) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = map_.find(key);
    if (it != map_.end()) return it->second;
    auto c = std::make_shared<const Entry>(make());
    map_.emplace(key, c);
    return c;
  }

 private:
  std::mutex mutex_;
  std::map<Key, std::shared_ptr<const Entry>> map_;
};
using PrimitiveCache = Cache<Compiled>;

memory::dims dims(std::initializer_list<std::int64_t> v) { return memory::dims(v); }

memory bias_memory(const std::vector<float>& bias) {
  if (bias.empty()) return memory();
  memory::desc md(dims({static_cast<std::int64_t>(bias.size())}), Dt::f32, Tag::a);
  memory m(md, cpu());
  std::memcpy(m.get_data_handle(), bias.data(), bias.size() * sizeof(float));
  return m;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

struct Conv::Impl {
  ConvGeometry g;
  std::vector<float> weight, bias;
  PrimitiveCache cache;
};

Conv::Conv(const ConvGeometry& g, const float* weight, const float* bias)
    : impl_(std::make_shared<Impl>()) {
  impl_->g = g;
  const std::size_t n = static_cast<std::size_t>(g.out * (g.in / g.groups) * g.kernel * g.kernel);
  impl_->weight.assign(weight, weight + n);
  if (bias) impl_->bias.assign(bias, bias + g.out);
}

void Conv::run(const float* src, std::int64_t h, std::int64_t w, float* dst,
               const Epilogue& e) const {
  const ConvGeometry& g = impl_->g;
  const std::int64_t ho = (h + 2 * g.padding - g.kernel) / g.stride + 1;
  const std::int64_t wo = (w + 2 * g.padding - g.kernel) / g.stride + 1;
  auto compiled = impl_->cache.get({h, w, omp_get_max_threads(), epilogue_code(e)}, [&] {
    Compiled c;
    const memory::desc user_src(dims({1, g.in, h, w}), Dt::f32, Tag::nchw);
    const memory::desc user_dst(dims({1, g.out, ho, wo}), Dt::f32, Tag::nchw);
    const memory::desc any_src(dims({1, g.in, h, w}), Dt::f32, Tag::any);
    const memory::desc any_dst(dims({1, g.out, ho, wo}), Dt::f32, Tag::any);
    const bool grouped = g.groups > 1;
    const memory::dims wdims =
        grouped ? dims({g.groups, g.out / g.groups, g.in / g.groups, g.kernel, g.kernel})
                : dims({g.out, g.in, g.kernel, g.kernel});
    const memory::desc user_w(wdims, Dt::f32, grouped ? Tag::goihw : Tag::oihw);
    const memory::desc any_w(wdims, Dt::f32, Tag::any);
    const memory::desc bias_md =
        impl_->bias.empty() ? memory::desc() : memory::desc(dims({g.out}), Dt::f32, Tag::a);
    const dnnl::primitive_attr attr = make_attr(e);
    const memory::dims strides = dims({g.stride, g.stride}), pad = dims({g.padding, g.padding});
    // Winograd for 3x3 stride-1 convolutions with enough channels to pay for the transforms,
    // where the CPU has a kernel for it; otherwise direct.
    std::vector<dnnl::algorithm> algs;
    if (g.kernel == 3 && g.stride == 1 && !grouped && g.in >= 32 && g.out >= 32)
      algs.push_back(dnnl::algorithm::convolution_winograd);
    algs.push_back(dnnl::algorithm::convolution_direct);
    dnnl::convolution_forward::primitive_desc pd;
    for (dnnl::algorithm alg : algs) {
      dnnl::convolution_forward::desc d(dnnl::prop_kind::forward_inference, alg, any_src, any_w,
                                        bias_md, any_dst, strides, pad, pad);
      pd = dnnl::convolution_forward::primitive_desc(d, attr, cpu(), true);
      if (pd) break;
    }
    if (!pd) throw ModelError("onednn: no convolution kernel for this layer");
    c.prim = dnnl::convolution_forward(pd);
    c.weights = reordered_weights(user_w, impl_->weight.data(), pd.weights_desc());
    c.bias = bias_memory(impl_->bias);
    finish_compiled(c, user_src, user_dst, pd.src_desc(), pd.dst_desc(), pd.scratchpad_desc());
    return c;
  });
  execute(*compiled, src, dst, e);
}

// ---------------------------------------------------------------------------------------------

// One matrix product Y (out*k*k, h*w) = W (out*k*k, in) X (in, h*w) over the whole map, then
// each row of Y scattered to its output pixels with the bias and activation: oneDNN's own
// deconvolution kernel is several times slower for kernel == stride.
struct Deconv::Impl {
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

void Deconv::run(const float* src, std::int64_t h, std::int64_t w, float* dst,
                 const Epilogue& e) const {
  const Impl& d = *impl_;
  const std::int64_t k = d.kernel, taps = k * k, n = h * w, m = d.out * taps;
  if (e.residual) throw ModelError("onednn: no residual for a transposed convolution");
  auto compiled = impl_->cache.get({h, w, omp_get_max_threads(), 0}, [&] {
    Compiled c;
    const memory::desc a(dims({m, d.in}), Dt::f32, Tag::ab);
    const memory::desc b(dims({d.in, n}), Dt::f32, Tag::ab);
    const memory::desc y(dims({m, n}), Dt::f32, Tag::ab);
    dnnl::primitive_attr attr;
    attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);
    dnnl::matmul::primitive_desc pd(dnnl::matmul::desc(a, b, y), attr, cpu());
    c.prim = dnnl::matmul(pd);
    // The constant operand W is the product's "src"; the map X its "weights".
    c.weights = memory(a, cpu());
    std::memcpy(c.weights.get_data_handle(), d.rows.data(), d.rows.size() * sizeof(float));
    c.user_src = b;
    c.user_dst = y;
    c.scratch = pd.scratchpad_desc();
    return c;
  });
  const Compiled& c = *compiled;
  dnnl::stream& s = thread_stream();
  float* y = static_cast<float*>(buffer(kDst, c.user_dst.get_size()));
  Args args{{DNNL_ARG_SRC, c.weights},
            {DNNL_ARG_WEIGHTS, memory(c.user_src, cpu(), const_cast<float*>(src))},
            {DNNL_ARG_DST, memory(c.user_dst, cpu(), y)}};
  if (c.scratch.get_size())
    args.emplace(DNNL_ARG_SCRATCHPAD,
                 memory(c.scratch, cpu(), buffer(kScratch, c.scratch.get_size())));
  c.prim.execute(s, args);
  s.wait();
  const std::int64_t wo = w * k;
  const Activation act = e.act;
  parallel_for(d.out, 1, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t o = begin; o < end; ++o) {
      const float b = d.bias[static_cast<std::size_t>(o)];
      float* plane = dst + o * n * taps;
      for (std::int64_t t = 0; t < taps; ++t) {
        const std::int64_t dy = t / k, dx = t % k;
        const float* row = y + (o * taps + t) * n;
        for (std::int64_t iy = 0; iy < h; ++iy) {
          float* out_row = plane + (iy * k + dy) * wo + dx;
          const float* in_row = row + iy * w;
          for (std::int64_t ix = 0; ix < w; ++ix) out_row[ix * k] = in_row[ix] + b;
          if (act != Activation::None)
            for (std::int64_t ix = 0; ix < w; ++ix)
              out_row[ix * k] = activate(act, out_row[ix * k]);
        }
      }
    }
  });
}

// ---------------------------------------------------------------------------------------------

struct Matmul::Impl {
  std::int64_t in = 0, out = 0;
  std::vector<float> weight, bias;
  PrimitiveCache cache;
};

Matmul::Matmul(std::int64_t in, std::int64_t out, const float* weight, const float* bias)
    : impl_(std::make_shared<Impl>()) {
  impl_->in = in;
  impl_->out = out;
  impl_->weight.assign(weight, weight + in * out);
  if (bias) impl_->bias.assign(bias, bias + out);
}

void Matmul::run(const float* x, std::int64_t rows, float* y, const Epilogue& e) const {
  const Impl& m = *impl_;
  auto compiled = impl_->cache.get({rows, 0, omp_get_max_threads(), epilogue_code(e)}, [&] {
    Compiled c;
    const memory::desc src(dims({rows, m.in}), Dt::f32, Tag::ab);
    const memory::desc dst(dims({rows, m.out}), Dt::f32, Tag::ab);
    // PyTorch's (out, in) row-major weight is the (in, out) matrix in column-major ("ba").
    const memory::desc user_w(dims({m.in, m.out}), Dt::f32, Tag::ba);
    const memory::desc any_w(dims({m.in, m.out}), Dt::f32, Tag::any);
    const memory::desc bias_md =
        m.bias.empty() ? memory::desc() : memory::desc(dims({1, m.out}), Dt::f32, Tag::ab);
    dnnl::matmul::desc desc(src, any_w, bias_md, dst);
    dnnl::matmul::primitive_desc pd(desc, make_attr(e), cpu());
    c.prim = dnnl::matmul(pd);
    c.weights = reordered_weights(user_w, m.weight.data(), pd.weights_desc());
    if (!m.bias.empty()) {
      c.bias = memory(bias_md, cpu());
      std::memcpy(c.bias.get_data_handle(), m.bias.data(), m.bias.size() * sizeof(float));
    }
    finish_compiled(c, src, dst, pd.src_desc(), pd.dst_desc(), pd.scratchpad_desc());
    return c;
  });
  execute(*compiled, x, y, e);
}

// ---------------------------------------------------------------------------------------------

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
  float* scores = static_cast<float*>(buffer(kScores, plan->scores.get_size()));
  float* base = const_cast<float*>(qkv);
  memory q(plan->q, cpu(), base), k(plan->k, cpu(), base + c), v(plan->v, cpu(), base + 2 * c);
  memory sc(plan->scores, cpu(), scores), sc2(plan->scores_2d, cpu(), scores);
  memory o(plan->out, cpu(), out);
  auto scratch = [&](const memory::desc& md) {
    return memory(md, cpu(), buffer(kScratch, md.get_size()));
  };
  Args qk_args{{DNNL_ARG_SRC, q}, {DNNL_ARG_WEIGHTS, k}, {DNNL_ARG_DST, sc}};
  if (plan->qk_scratch.get_size()) qk_args.emplace(DNNL_ARG_SCRATCHPAD, scratch(plan->qk_scratch));
  plan->qk.execute(s, qk_args);
  s.wait();
  if (bias || mask) {
    const std::int64_t nn = n * n;
    parallel_for(heads * g, 8, [&](std::int64_t begin, std::int64_t end) {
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
