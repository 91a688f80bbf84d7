// The compute kernels behind convolutions and matrix products, on oneDNN (Intel's deep-learning
// primitives, Debian libdnnl): it picks AVX2 / AVX-512 / AMX code for the CPU at run time,
// blocks the products for the caches and runs Winograd F(2x2, 3x3) / F(4x4, 3x3) for 3x3
// convolutions where the CPU has a kernel for it. Only kernels/*.cpp include dnnl.hpp; one file
// per primitive (conv_kernel, deconv_kernel, matmul_kernel, attention_primitive), what they
// share in onednn_runtime.h.
//
// Every kernel keeps one oneDNN primitive per input size and thread count (built on first use,
// behind a mutex); run() is const and may be called from several threads at once: each call
// takes its temporaries from the model's buffer pool (model/buffer_pool.h) and returns them.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "kernels/elementwise.h"

namespace hdc::model::onednn {

// What a kernel does to its result after the bias: y = act(conv + bias [+ residual]) or
// act(conv + bias) [+ residual]. Only None, ReLU, LeakyReLU (0.01), GELU, SiLU and Sigmoid.

struct Epilogue {
  Activation act = Activation::None;
  const float* residual = nullptr;  // same shape and layout as the output
  bool residual_after_act = false;
};

// How a feature map (N = 1) lies in memory: Plain is NCHW; Blocked is oneDNN's channel-blocked
// layout for this CPU (nChw16c on AVX-512, nChw8c otherwise): channel_block() channels of a
// pixel side by side, the channel count padded up to a whole block with zeros. Consecutive
// convolutions that pass Blocked maps to each other skip the reorders to and from NCHW.
enum class MapLayout { Plain, Blocked };

// Channels per block of MapLayout::Blocked on this CPU (16 or 8); and c padded up to a block.
std::int64_t channel_block();
inline std::int64_t blocked_channels(std::int64_t c) {
  const std::int64_t b = channel_block();
  return (c + b - 1) / b * b;
}

// A map of c channels, h x w, between layouts (dst holds blocked_channels(c) x h x w floats when
// it is Blocked; its padding comes out zero).
void reorder_map(const float* src, MapLayout from, float* dst, MapLayout to, std::int64_t c,
                 std::int64_t h, std::int64_t w);

struct ConvGeometry {
  std::int64_t in = 0, out = 0, kernel = 1, stride = 1, padding = 0, groups = 1;
};

// Zero-padded 2-D convolution, NCHW (N = 1) in and out. weight (out, in/groups, k, k), bias
// (out) as in PyTorch; both are copied.
class Conv {
 public:
  Conv() = default;
  Conv(const ConvGeometry& g, const float* weight, const float* bias);
  // Weights and bias of output channel o become w * scale[o], b * scale[o] + shift[o] (a
  // BatchNorm folded in).
  void fold(const std::vector<float>& scale, const std::vector<float>& shift);
  void run(const float* src, std::int64_t h, std::int64_t w, float* dst, const Epilogue& e) const;
  // The same with src and dst (and the residual, which has dst's layout) in the given layouts.
  void run(const float* src, MapLayout src_layout, std::int64_t h, std::int64_t w, float* dst,
           MapLayout dst_layout, const Epilogue& e) const;
  // Whether run_in_place may write the output over the input (same shape, and the kernel works
  // on a blocked copy of its input); builds the kernel if needed.
  bool can_run_in_place(std::int64_t h, std::int64_t w, const Epilogue& e) const;
  void run_in_place(float* data, std::int64_t h, std::int64_t w, const Epilogue& e) const;

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

// ConvTranspose2d with kernel == stride, padding 0, NCHW in and out. weight (in, out, k, k).
class Deconv {
 public:
  Deconv() = default;
  Deconv(std::int64_t in, std::int64_t out, std::int64_t kernel, const float* weight,
         const float* bias);
  void fold(const std::vector<float>& scale, const std::vector<float>& shift);
  void run(const float* src, std::int64_t h, std::int64_t w, float* dst, const Epilogue& e) const;

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

// y (rows, out) = x (rows, in) W^T + b, row-major; weight (out, in) as in PyTorch, bias may be
// nullptr.
class Matmul {
 public:
  Matmul() = default;
  Matmul(std::int64_t in, std::int64_t out, const float* weight, const float* bias);
  void run(const float* x, std::int64_t rows, float* y, const Epilogue& e) const;

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

// softmax(scale q k^T + bias + mask) v for every head and every group of `group` consecutive rows
// (a window), the products batched over windows and heads straight from the qkv rows (no
// copies). qkv (rows, 3C) holds [q | k | v], head h in columns [h*d, (h+1)*d) of each; bias
// (heads, group, group) or nullptr; mask (rows/group, group, group) or nullptr; out (rows, C).
class Attention {
 public:
  Attention();
  void run(const float* qkv, std::int64_t rows, std::int64_t channels, std::int64_t heads,
           std::int64_t group, float scale, const float* bias, const float* mask, float* out) const;

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

}  // namespace hdc::model::onednn
