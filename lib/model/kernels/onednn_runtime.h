// What the oneDNN kernels (kernels/*_kernel.cpp) share: the engine and per-thread streams, the
// per-call workspace from the model's buffer pool, fused epilogues, a compiled primitive with its
// reorders from and to the caller's plain layout, the weights held once, and the per-shape
// primitive cache. Internal to kernels/: only these files include dnnl.hpp.
#pragma once

#include <omp.h>

#include <array>
#include <cstdint>
#include <dnnl.hpp>
#include <initializer_list>
#include <map>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "kernels/onednn.h"
#include "model/buffer_pool.h"

namespace hdc::model::onednn::detail {

using dnnl::memory;
using Tag = memory::format_tag;
using Dt = memory::data_type;
using Args = std::unordered_map<int, memory>;

const dnnl::engine& cpu();
// One stream per thread: a stream is cheap but not meant to be shared between threads.
dnnl::stream& thread_stream();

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

// The epilogue as oneDNN post-ops (sum for the residual, eltwise for the activation).
dnnl::primitive_attr make_attr(const Epilogue& e);
// Part of every kernel's cache key: what the kernel fuses, and the precision it computes in.
int epilogue_code(const Epilogue& e);
// Inputs and weights in bf16 where the pass asks for it; outputs, bias and accumulation f32.
Dt operand_type();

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
                     const memory::desc& src, const memory::desc& dst, const memory::desc& scratch);
// A copy of the weights in the layout `want` (reordered from `user` where they differ).
memory reordered_weights(const memory::desc& user, const float* data, const memory::desc& want);
// dst = act(dst [+ residual]) [+ residual] over n values, in parallel pieces (the epilogue of a
// kernel that could not fuse it).
void apply_epilogue(float* dst, std::int64_t n, const Epilogue& e);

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

// Runs a compiled primitive from and to the caller's plain buffers, its blocked copies and
// scratchpad in one Workspace.
void execute(const Compiled& c, const float* src, float* dst, const Epilogue& given);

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

memory::dims dims(std::initializer_list<std::int64_t> v);
// nchw, or this CPU's blocked tag (nChw16c / nChw8c).
Tag map_tag(MapLayout layout);
memory bias_memory(const std::vector<float>& bias);

}  // namespace hdc::model::onednn::detail
