#include "kernels/small_matmul.h"

#include <algorithm>
#include <cstring>

#include "kernels/parallel.h"

namespace hdc::model {
namespace {

constexpr std::int64_t kMaxOut = 512;   // accumulators of a row block: 4 x 512 floats, 8 KB
constexpr std::int64_t kBlockRows = 4;  // rows sharing each loaded weight row

// Rows [begin, end): acc = bias, then acc += x[r, k] * Wt[k, :] for every k, in k order.
__attribute__((target_clones("avx512f", "avx2", "default"))) void small_matmul_rows(
    const float* x, std::int64_t in, const float* wt, const float* bias, std::int64_t out,
    std::int64_t padded, std::int64_t begin, std::int64_t end, float* y) {
  alignas(64) float acc[kBlockRows][kMaxOut];
  for (std::int64_t r = begin; r < end; r += kBlockRows) {
    const std::int64_t nr = std::min(kBlockRows, end - r);
    for (std::int64_t i = 0; i < nr; ++i) std::memcpy(acc[i], bias, sizeof(float) * padded);
    for (std::int64_t k = 0; k < in; ++k) {
      const float* w = wt + k * padded;
      if (nr == kBlockRows) {
        const float x0 = x[r * in + k], x1 = x[(r + 1) * in + k], x2 = x[(r + 2) * in + k],
                    x3 = x[(r + 3) * in + k];
        for (std::int64_t n = 0; n < padded; ++n) {
          const float wn = w[n];
          acc[0][n] += x0 * wn;
          acc[1][n] += x1 * wn;
          acc[2][n] += x2 * wn;
          acc[3][n] += x3 * wn;
        }
      } else {
        for (std::int64_t i = 0; i < nr; ++i) {
          const float xi = x[(r + i) * in + k];
          for (std::int64_t n = 0; n < padded; ++n) acc[i][n] += xi * w[n];
        }
      }
    }
    for (std::int64_t i = 0; i < nr; ++i)
      std::memcpy(y + (r + i) * out, acc[i], sizeof(float) * out);
  }
}

}  // namespace

bool SmallMatmul::suits(std::int64_t in, std::int64_t out) {
  return in >= 1 && out >= 1 && out <= kMaxOut && (in <= 32 || out <= 32);
}

SmallMatmul::SmallMatmul(std::int64_t in, std::int64_t out, const float* weight, const float* bias)
    : in_(in), out_(out), padded_((out + 15) / 16 * 16) {
  weight_t_.assign(static_cast<std::size_t>(in * padded_), 0.0f);
  for (std::int64_t o = 0; o < out; ++o)
    for (std::int64_t k = 0; k < in; ++k)
      weight_t_[static_cast<std::size_t>(k * padded_ + o)] = weight[o * in + k];
  bias_.assign(static_cast<std::size_t>(padded_), 0.0f);
  if (bias) std::copy(bias, bias + out, bias_.begin());
}

void SmallMatmul::run(const float* x, std::int64_t rows, float* y) const {
  // Pieces of ~256 rows: enough work per hand-off, and whole row blocks, so that the split
  // changes no sum.
  parallel_for(rows, 256, [&](std::int64_t begin, std::int64_t end) {
    small_matmul_rows(x, in_, weight_t_.data(), bias_.data(), out_, padded_, begin, end, y);
  });
}

}  // namespace hdc::model
