#include "model/onednn.h"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <cstring>
#include <dnnl.hpp>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "model/buffer_pool.h"
#include "model/error.h"
#include "model/parallel.h"
#include "model/precision.h"
#include "model/small_matmul.h"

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

// One buffer for all the temporaries of one kernel call (blocked copies of src/dst, oneDNN's
// scratchpad, attention scores), carved into 64-byte aligned parts. It comes from the model's
// buffer pool and goes back to it when the call ends: the same layer finds it again in the next
// pass, and while other layers run it does not sit idle inside a thread's private buffer (it
// was the largest block live at the peak of a pass). Sized for this call and written nearly in
// full, so huge pages suit it.
class Workspace {
 public:
  explicit Workspace(std::initializer_list<std::size_t> sizes) {
    for (std::size_t s : sizes) total_ += (s + 63) / 64 * 64;
    base_ = total_ ? static_cast<char*>(acquire_buffer(total_)) : nullptr;
    char* p = base_;
    for (std::size_t s : sizes) {
      parts_.push_back(s ? p : nullptr);
      p += (s + 63) / 64 * 64;
    }
  }
  ~Workspace() { release_buffer(base_, total_); }
  Workspace(const Workspace&) = delete;
  Workspace& operator=(const Workspace&) = delete;
  void* operator[](std::size_t i) const { return parts_[i]; }

 private:
  std::size_t total_ = 0;
  char* base_ = nullptr;
  std::vector<char*> parts_;
};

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

// Part of every kernel's cache key: what the kernel fuses, and the precision it computes in.
int epilogue_code(const Epilogue& e) {
  const int precision = current_precision() == Precision::BF16 ? 1 : 0;
  return (static_cast<int>(e.act) * 4 + (e.residual ? 2 : 0) + (e.residual_after_act ? 1 : 0)) * 2 +
         precision;
}

// Inputs and weights in bf16 where the pass asks for it; outputs, bias and accumulation f32.
Dt operand_type() { return current_precision() == Precision::BF16 ? Dt::bf16 : Dt::f32; }

// A forward primitive whose src/dst may live in a blocked layout of oneDNN's choice, with the
// reorders from and to the caller's plain layout.
struct Compiled {
  dnnl::primitive prim;
  memory weights, bias;
  memory::desc user_src, user_dst, src, dst, scratch;
  bool reorder_src = false, reorder_dst = false;
  // The primitive runs without the epilogue, which a loop over the output applies afterwards
  // (Winograd kernels take no LeakyReLU post-op, and are 1.5-3x faster than direct ones).
  bool deferred_epilogue = false;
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

// dst = act(dst [+ residual]) [+ residual] over n values, in parallel pieces; one pass over
// memory for the activations Winograd layers defer (None, ReLU, LeakyReLU), apply() otherwise.
template <class Act>
void epilogue_pass(float* dst, const float* r, bool before, bool after, std::int64_t begin,
                   std::int64_t end, Act act) {
  for (std::int64_t i = begin; i < end; ++i) {
    float v = dst[i];
    if (before) v += r[i];
    v = act(v);
    if (after) v += r[i];
    dst[i] = v;
  }
}

void apply_epilogue(float* dst, std::int64_t n, const Epilogue& e) {
  const float* r = e.residual;
  const bool before = r && !e.residual_after_act, after = r && e.residual_after_act;
  parallel_for(n, 1 << 16, [&](std::int64_t begin, std::int64_t end) {
    switch (e.act) {
      case Activation::None:
        epilogue_pass(dst, r, before, after, begin, end, [](float v) { return v; });
        break;
      case Activation::ReLU:
        epilogue_pass(dst, r, before, after, begin, end,
                      [](float v) { return v > 0.0f ? v : 0.0f; });
        break;
      case Activation::LeakyReLU:
        epilogue_pass(dst, r, before, after, begin, end,
                      [](float v) { return v > 0.0f ? v : 0.01f * v; });
        break;
      default:
        epilogue_pass(dst, r, before, false, begin, end, [](float v) { return v; });
        apply(e.act, dst + begin, end - begin);
        if (after) epilogue_pass(dst, r, false, true, begin, end, [](float v) { return v; });
    }
  });
}

// A layer's weights in PyTorch's layout, held once: after the first kernel is compiled, the
// plain copy is dropped where that kernel's (blocked) copy can be reordered back to it, and
// restored from there only when another kernel (another input size or thread count) is built.
// Winograd-transformed weights cannot be turned back, so those layers keep their plain copy.
// Only used under the owning layer's cache mutex, or before any kernel exists.
class PlainWeights {
 public:
  explicit PlainWeights(std::vector<float> values) : values_(std::move(values)) {}
  std::vector<float>& values() {
    if (values_.empty() && packed_) {
      values_.resize(plain_.get_size() / sizeof(float));
      memory plain(plain_, cpu(), values_.data());
      memory packed = packed_;
      dnnl::reorder(packed, plain).execute(thread_stream(), packed, plain);
      thread_stream().wait();
    }
    return values_;
  }
  // The plain values of a layer that never drops them (see keep_only's callers).
  const std::vector<float>& kept() const { return values_; }
  void keep_only(const memory& packed, const memory::desc& plain) {
    // A bf16 copy would not give the float32 values back.
    if (values_.empty() || packed.get_desc().data_type() != plain.data_type()) return;
    const dnnl::reorder::primitive_desc back(cpu(), packed.get_desc(), cpu(), plain,
                                             dnnl::primitive_attr(), true);
    if (!back) return;
    packed_ = packed;
    plain_ = plain;
    std::vector<float>().swap(values_);
  }

 private:
  std::vector<float> values_;
  memory packed_;
  memory::desc plain_;
};

void execute(const Compiled& c, const float* src, float* dst, const Epilogue& given) {
  if (c.deferred_epilogue && given.residual == dst)
    throw ModelError("onednn: an in-place residual needs the fused epilogue");
  const Epilogue e = c.deferred_epilogue ? Epilogue{} : given;
  dnnl::stream& s = thread_stream();
  memory user_src(c.user_src, cpu(), const_cast<float*>(src));
  memory user_dst(c.user_dst, cpu(), dst);
  memory src_mem = user_src, dst_mem = user_dst;
  const Workspace ws{c.reorder_src ? c.src.get_size() : 0, c.reorder_dst ? c.dst.get_size() : 0,
                     c.scratch.get_size()};
  if (c.reorder_src) {
    src_mem = memory(c.src, cpu(), ws[0]);
    c.src_in.execute(s, user_src, src_mem);
  }
  if (c.reorder_dst) dst_mem = memory(c.dst, cpu(), ws[1]);
  if (e.residual) {
    memory res(c.user_dst, cpu(), const_cast<float*>(e.residual));
    if (c.reorder_dst)
      c.dst_in.execute(s, res, dst_mem);
    else if (e.residual != dst)
      std::memcpy(dst, e.residual, c.user_dst.get_size());
  }
  Args args{{DNNL_ARG_SRC, src_mem}, {DNNL_ARG_WEIGHTS, c.weights}, {DNNL_ARG_DST, dst_mem}};
  if (c.bias) args.emplace(DNNL_ARG_BIAS, c.bias);
  if (c.scratch.get_size()) args.emplace(DNNL_ARG_SCRATCHPAD, memory(c.scratch, cpu(), ws[2]));
  c.prim.execute(s, args);
  if (c.reorder_dst) c.dst_out.execute(s, dst_mem, user_dst);
  s.wait();
  if (c.deferred_epilogue && (given.residual || given.act != Activation::None))
    apply_epilogue(dst, static_cast<std::int64_t>(c.user_dst.get_size() / sizeof(float)), given);
}

// Compiled primitives by (input size, threads, epilogue); built once, then shared read-only.
template <class Entry>
class Cache {
 public:
  using Key = std::array<std::int64_t, 4>;
  void clear() {
    std::lock_guard<std::mutex> lock(mutex_);
    map_.clear();
  }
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

// Kernels below this much work run on the calling thread alone: starting and joining a team
// costs more than it saves, and on a loaded machine each join waits for a descheduled worker.
// The choice depends only on the shape, so results stay bit-identical for a thread count.
constexpr double kSerialFlop = 32e6;

class SerialIfSmall {
 public:
  explicit SerialIfSmall(double flop) : previous_(omp_get_max_threads()) {
    if (flop < kSerialFlop && previous_ > 1) omp_set_num_threads(1);
  }
  ~SerialIfSmall() { omp_set_num_threads(previous_); }
  SerialIfSmall(const SerialIfSmall&) = delete;
  SerialIfSmall& operator=(const SerialIfSmall&) = delete;

 private:
  int previous_;
};

// Grouped convolution with few input channels per group, stride 1, no padding (PixelAttention's
// 7x7 over a reflect-padded map): oneDNN has no fast kernel for it (its gemm fallback runs at
// ~1 GFLOP/s), a direct loop over output rows vectorises well. AVX2 and baseline clones are
// picked at load time.
__attribute__((target_clones("avx2", "default"))) void grouped_direct_rows(
    const float* src, std::int64_t h, std::int64_t w, const float* weight, const float* bias,
    std::int64_t g_in, std::int64_t g_out, std::int64_t k, std::int64_t o_begin, std::int64_t o_end,
    float* dst) {
  const std::int64_t ho = h - k + 1, wo = w - k + 1;
  for (std::int64_t o = o_begin; o < o_end; ++o) {
    const std::int64_t first_in = (o / g_out) * g_in;
    float* out = dst + o * ho * wo;
    for (std::int64_t y = 0; y < ho; ++y) {
      float* row = out + y * wo;
      for (std::int64_t x = 0; x < wo; ++x) row[x] = bias[o];
      for (std::int64_t c = 0; c < g_in; ++c) {
        const float* plane = src + (first_in + c) * h * w;
        const float* wk = weight + (o * g_in + c) * k * k;
        for (std::int64_t ky = 0; ky < k; ++ky) {
          const float* in = plane + (y + ky) * w;
          for (std::int64_t kx = 0; kx < k; ++kx) {
            const float wv = wk[ky * k + kx];
            const float* in_x = in + kx;
            for (std::int64_t x = 0; x < wo; ++x) row[x] += wv * in_x[x];
          }
        }
      }
    }
  }
}

// Stride-1 zero-padded convolution with very few output channels (the depth head's 64 -> 1
// 3x3): oneDNN's kernels block over output channels and run it at ~13 GFLOP/s after a full
// reorder of the input; a direct loop over output rows reads the planar input once per tap.
__attribute__((target_clones("avx2", "default"))) void few_outputs_rows(
    const float* src, std::int64_t in, std::int64_t h, std::int64_t w, const float* weight,
    const float* bias, std::int64_t out, std::int64_t k, std::int64_t pad, std::int64_t y_begin,
    std::int64_t y_end, float* dst) {
  const std::int64_t ho = h + 2 * pad - k + 1, wo = w + 2 * pad - k + 1;
  for (std::int64_t o = 0; o < out; ++o)
    for (std::int64_t y = y_begin; y < y_end; ++y) {
      float* row = dst + (o * ho + y) * wo;
      for (std::int64_t x = 0; x < wo; ++x) row[x] = bias[o];
      for (std::int64_t c = 0; c < in; ++c)
        for (std::int64_t ky = 0; ky < k; ++ky) {
          const std::int64_t iy = y + ky - pad;
          if (iy < 0 || iy >= h) continue;
          const float* in_row = src + (c * h + iy) * w;
          const float* wk = weight + ((o * in + c) * k + ky) * k;
          for (std::int64_t kx = 0; kx < k; ++kx) {
            const float wv = wk[kx];
            const std::int64_t x0 = std::max<std::int64_t>(0, pad - kx);
            const std::int64_t x1 = std::min<std::int64_t>(wo, w + pad - kx);
            const float* in_x = in_row + kx - pad;
            for (std::int64_t x = x0; x < x1; ++x) row[x] += wv * in_x[x];
          }
        }
    }
}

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

}  // namespace hdc::model::onednn

namespace hdc::model {

// Declared in model/precision.h; defined here, the one file that includes dnnl.hpp.
bool bf16_supported() {
  static const bool supported = [] {
    const dnnl::cpu_isa isa = dnnl::get_effective_cpu_isa();
    return isa == dnnl::cpu_isa::avx512_core_bf16 || isa == dnnl::cpu_isa::avx512_core_amx;
  }();
  return supported;
}

}  // namespace hdc::model

namespace hdc::model::onednn {

struct Conv::Impl {
  Impl(const ConvGeometry& geometry, std::vector<float> w, std::vector<float> b)
      : g(geometry), weight(std::move(w)), bias(std::move(b)) {}
  ConvGeometry g;
  PlainWeights weight;
  std::vector<float> bias;
  PrimitiveCache cache;
  // The compiled kernel for this input size, thread count and epilogue (built on first use).
  std::shared_ptr<const Compiled> kernel(std::int64_t h, std::int64_t w, const Epilogue& e);
};

std::shared_ptr<const Compiled> Conv::Impl::kernel(std::int64_t h, std::int64_t w,
                                                   const Epilogue& e) {
  const std::int64_t ho = (h + 2 * g.padding - g.kernel) / g.stride + 1;
  const std::int64_t wo = (w + 2 * g.padding - g.kernel) / g.stride + 1;
  return cache.get({h, w, omp_get_max_threads(), epilogue_code(e)}, [&] {
    Compiled c;
    const memory::desc user_src(dims({1, g.in, h, w}), Dt::f32, Tag::nchw);
    const memory::desc user_dst(dims({1, g.out, ho, wo}), Dt::f32, Tag::nchw);
    const memory::desc any_src(dims({1, g.in, h, w}), operand_type(), Tag::any);
    const memory::desc any_dst(dims({1, g.out, ho, wo}), Dt::f32, Tag::any);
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
    auto make = [&](dnnl::algorithm alg, const dnnl::primitive_attr& a) {
      dnnl::convolution_forward::desc d(dnnl::prop_kind::forward_inference, alg, any_src, any_w,
                                        bias_md, any_dst, strides, pad, pad);
      return dnnl::convolution_forward::primitive_desc(d, a, cpu(), true);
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

// ---------------------------------------------------------------------------------------------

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

// ---------------------------------------------------------------------------------------------

struct Matmul::Impl {
  std::int64_t in = 0, out = 0;
  PlainWeights weight{{}};
  std::vector<float> bias;
  PrimitiveCache cache;
  // float32 passes of few-channel layers (model/small_matmul.h); bf16 ones stay on oneDNN.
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
