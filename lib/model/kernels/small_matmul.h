// y (rows, out) = x (rows, in) W^T + b for layers with few inputs or few outputs (the first Swin
// stage's 24-channel projections and MLP): oneDNN's matmul runs those at a few GFLOP/s on
// K = 24, while a direct loop over blocks of rows, the weights transposed to (in, out) once at
// load, keeps the accumulators in L1 and vectorises over the outputs. Clones for AVX-512, AVX2
// and baseline x86-64 are picked at load time by the CPU's features. float32 only.
#pragma once

#include <cstdint>
#include <vector>

namespace hdc::model {

class SmallMatmul {
 public:
  // Whether a layer of this shape takes this kernel.
  static bool suits(std::int64_t in, std::int64_t out);

  SmallMatmul() = default;
  // weight (out, in) row-major as in PyTorch; bias (out) or nullptr.
  SmallMatmul(std::int64_t in, std::int64_t out, const float* weight, const float* bias);
  // x (rows, in) and y (rows, out) row-major; rows spread over the current thread count. Each
  // output is the same float sum for any thread count.
  void run(const float* x, std::int64_t rows, float* y) const;

 private:
  std::int64_t in_ = 0, out_ = 0, padded_ = 0;  // padded_: out rounded up to 16
  std::vector<float> weight_t_;                 // (in, padded_)
  std::vector<float> bias_;                     // (padded_)
};

}  // namespace hdc::model
