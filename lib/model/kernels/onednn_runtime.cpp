#include "kernels/onednn_runtime.h"

#include <cstring>

#include "kernels/parallel.h"
#include "model/error.h"
#include "model/precision.h"

namespace hdc::model::onednn::detail {

const dnnl::engine& cpu() {
  static const dnnl::engine engine(dnnl::engine::kind::cpu, 0);
  return engine;
}

dnnl::stream& thread_stream() {
  thread_local dnnl::stream stream(cpu());
  return stream;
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
  const int precision = current_precision() == Precision::BF16 ? 1 : 0;
  return (static_cast<int>(e.act) * 4 + (e.residual ? 2 : 0) + (e.residual_after_act ? 1 : 0)) * 2 +
         precision;
}

Dt operand_type() { return current_precision() == Precision::BF16 ? Dt::bf16 : Dt::f32; }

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

namespace {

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

}  // namespace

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

memory::dims dims(std::initializer_list<std::int64_t> v) { return memory::dims(v); }

memory bias_memory(const std::vector<float>& bias) {
  if (bias.empty()) return memory();
  memory::desc md(dims({static_cast<std::int64_t>(bias.size())}), Dt::f32, Tag::a);
  memory m(md, cpu());
  std::memcpy(m.get_data_handle(), bias.data(), bias.size() * sizeof(float));
  return m;
}

Tag map_tag(MapLayout layout) {
  if (layout == MapLayout::Plain) return Tag::nchw;
  return channel_block() == 16 ? Tag::nChw16c : Tag::nChw8c;
}

}  // namespace hdc::model::onednn::detail

namespace hdc::model::onednn {

// The block width of oneDNN's own kernels for this CPU: AVX-512 registers hold 16 floats, AVX2
// and older ones 8 (a feature test of the ISA oneDNN runs, not of the vendor).
std::int64_t channel_block() {
  static const std::int64_t block = [] {
    switch (dnnl::get_effective_cpu_isa()) {
      case dnnl::cpu_isa::avx512_core:
      case dnnl::cpu_isa::avx512_core_vnni:
      case dnnl::cpu_isa::avx512_core_bf16:
      case dnnl::cpu_isa::avx512_core_amx:
      case dnnl::cpu_isa::avx512_mic:
      case dnnl::cpu_isa::avx512_mic_4ops:
        return std::int64_t{16};
      default:
        return std::int64_t{8};
    }
  }();
  return block;
}

void reorder_map(const float* src, MapLayout from, float* dst, MapLayout to, std::int64_t c,
                 std::int64_t h, std::int64_t w) {
  using namespace detail;
  const memory::desc a(dims({1, c, h, w}), Dt::f32, map_tag(from));
  const memory::desc b(dims({1, c, h, w}), Dt::f32, map_tag(to));
  if (a == b) {
    std::memcpy(dst, src, a.get_size());
    return;
  }
  // Reorders by shape, built once (a pass converts a few maps of the same shapes every time).
  static Cache<dnnl::reorder> reorders;
  const auto r = reorders.get(
      {c, h, w, (from == MapLayout::Blocked ? 1 : 0) * 2 + (to == MapLayout::Blocked ? 1 : 0)},
      [&] { return dnnl::reorder(dnnl::reorder::primitive_desc(cpu(), a, cpu(), b)); });
  memory ma(a, cpu(), const_cast<float*>(src)), mb(b, cpu(), dst);
  r->execute(thread_stream(), ma, mb);
  thread_stream().wait();
}

}  // namespace hdc::model::onednn

namespace hdc::model {

// Declared in model/precision.h; defined here, where oneDNN reports the CPU.
bool bf16_supported() {
  static const bool supported = [] {
    const dnnl::cpu_isa isa = dnnl::get_effective_cpu_isa();
    return isa == dnnl::cpu_isa::avx512_core_bf16 || isa == dnnl::cpu_isa::avx512_core_amx;
  }();
  return supported;
}

}  // namespace hdc::model
