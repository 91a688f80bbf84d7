#include "kernels/attention_kernel.h"

#include <algorithm>
#include <cstring>
#include <vector>

#include "kernels/parallel.h"
#include "model/buffer_pool.h"

namespace hdc::model {
namespace {

// e^x for x <= 0 (scores minus their maximum), vectorisable: 2^k * p(r) with x = k ln2 + r,
// |r| <= ln2 / 2, p the degree-6 Taylor polynomial (relative error < 2e-7). Below -80 (the
// shifted-window mask's -100) it is 0: e^-80 ~ 2e-35 is nothing beside the row's maximum, and
// values near the bottom of the float range would be subnormal, which the CPU handles ~100x
// slower than normal numbers.
inline float exp_nonpositive(float x) {
  const bool negligible = x < -80.0f;
  x = std::max(x, -80.0f);
  // Round to nearest by adding and subtracting 1.5 * 2^23 (no call to floorf, so the loop
  // vectorises on every instruction set).
  const float k = (x * 1.44269504f + 12582912.0f) - 12582912.0f;
  const float r = x - k * 0.693145752f - k * 1.42860677e-6f;
  float p = 1.0f / 720.0f;
  p = p * r + 1.0f / 120.0f;
  p = p * r + 1.0f / 24.0f;
  p = p * r + 1.0f / 6.0f;
  p = p * r + 0.5f;
  p = p * r + 1.0f;
  p = p * r + 1.0f;
  const std::int32_t bits = (static_cast<std::int32_t>(k) + 127) << 23;
  float scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return negligible ? 0.0f : p * scale;
}

// One (head, group) of n rows of width D (a compile-time constant), computed transposed so
// that every inner loop runs over the queries i, padded to np (a multiple of 16) lanes: scores
// st[j][i] = k_j . q_i, softmax down each column, out^T[c][i] = sum_j v_j[c] st[j][i]. Padded
// query lanes are zeros and never written out. bias and mask (n, n), natural (i, j) order, may
// each be nullptr. q/k/v rows are `stride` apart; scratch holds (2 D + n + 2) np floats.
template <int D>
__attribute__((always_inline)) inline void attend_group(
    const float* __restrict q, const float* __restrict k, const float* __restrict v,
    std::int64_t stride, std::int64_t n, std::int64_t np, float scale, const float* __restrict bias,
    const float* __restrict mask, float* __restrict out, std::int64_t out_stride,
    float* __restrict scratch) {
  float* __restrict qt = scratch;      // (D, np)
  float* __restrict ot = qt + D * np;  // (D, np)
  float* __restrict st = ot + D * np;  // (n, np)
  float* __restrict mx = st + n * np;  // (np)
  float* __restrict sum = mx + np;     // (np)
  for (int c = 0; c < D; ++c)
    for (std::int64_t i = 0; i < np; ++i) {
      qt[c * np + i] = 0.0f;
      ot[c * np + i] = 0.0f;
    }
  for (std::int64_t i = 0; i < n; ++i)
    for (int c = 0; c < D; ++c) qt[c * np + i] = q[i * stride + c] * scale;
  for (std::int64_t j = 0; j < n; ++j) {
    float* __restrict row = st + j * np;
    const float* kj = k + j * stride;
    for (std::int64_t i = 0; i < np; ++i) row[i] = kj[0] * qt[i];
    for (int c = 1; c < D; ++c) {
      const float kc = kj[c];
      const float* qc = qt + c * np;
      for (std::int64_t i = 0; i < np; ++i) row[i] += kc * qc[i];
    }
  }
  if (bias && mask)
    for (std::int64_t i = 0; i < n; ++i)
      for (std::int64_t j = 0; j < n; ++j) st[j * np + i] += bias[i * n + j] + mask[i * n + j];
  else if (const float* add = bias ? bias : mask)
    for (std::int64_t i = 0; i < n; ++i)
      for (std::int64_t j = 0; j < n; ++j) st[j * np + i] += add[i * n + j];
  for (std::int64_t i = 0; i < np; ++i) mx[i] = st[i];
  for (std::int64_t j = 1; j < n; ++j)
    for (std::int64_t i = 0; i < np; ++i) mx[i] = mx[i] > st[j * np + i] ? mx[i] : st[j * np + i];
  for (std::int64_t i = 0; i < np; ++i) sum[i] = 0.0f;
  for (std::int64_t j = 0; j < n; ++j) {
    float* __restrict row = st + j * np;
    for (std::int64_t i = 0; i < np; ++i) {
      row[i] = exp_nonpositive(row[i] - mx[i]);
      sum[i] += row[i];
    }
  }
  for (std::int64_t j = 0; j < n; ++j) {
    const float* row = st + j * np;
    const float* vj = v + j * stride;
    for (int c = 0; c < D; ++c) {
      const float vc = vj[c];
      float* __restrict oc = ot + c * np;
      for (std::int64_t i = 0; i < np; ++i) oc[i] += vc * row[i];
    }
  }
  for (std::int64_t i = 0; i < n; ++i) {
    const float inv = 1.0f / sum[i];
    for (int c = 0; c < D; ++c) out[i * out_stride + c] = ot[c * np + i] * inv;
  }
}

// The head widths of the configurations in use; others take the oneDNN path.
bool supported_head_width(std::int64_t d) { return d == 8 || d == 16 || d == 32 || d == 64; }

__attribute__((target_clones("avx512f", "avx2", "default"))) void attend_groups(
    const float* qkv, std::int64_t c, std::int64_t heads, std::int64_t n, std::int64_t groups,
    float scale, const float* bias, const float* mask, float* out, std::int64_t begin,
    std::int64_t end, float* scratch) {
  const std::int64_t d = c / heads, stride = 3 * c, np = (n + 15) / 16 * 16;
  for (std::int64_t t = begin; t < end; ++t) {
    const std::int64_t h = t / groups, g = t % groups;
    const float* base = qkv + g * n * stride + h * d;
    const float* b = bias ? bias + h * n * n : nullptr;
    const float* m = mask ? mask + g * n * n : nullptr;
    float* o = out + g * n * c + h * d;
    switch (d) {
      case 8:
        attend_group<8>(base, base + c, base + 2 * c, stride, n, np, scale, b, m, o, c, scratch);
        break;
      case 16:
        attend_group<16>(base, base + c, base + 2 * c, stride, n, np, scale, b, m, o, c, scratch);
        break;
      case 32:
        attend_group<32>(base, base + c, base + 2 * c, stride, n, np, scale, b, m, o, c, scratch);
        break;
      default:
        attend_group<64>(base, base + c, base + 2 * c, stride, n, np, scale, b, m, o, c, scratch);
        break;
    }
  }
}

}  // namespace

bool fused_attention_supports(std::int64_t channels, std::int64_t heads, std::int64_t group) {
  return heads > 0 && channels % heads == 0 && supported_head_width(channels / heads) &&
         group <= kFusedAttentionMaxGroup;
}

void fused_attention(const float* qkv, std::int64_t rows, std::int64_t c, std::int64_t heads,
                     std::int64_t group, float scale, const float* bias, const float* mask,
                     float* out) {
  const std::int64_t d = c / heads, n = group, groups = rows / group;
  // Work items (head, group) in pieces of about 64k multiply-adds.
  const std::int64_t grain =
      std::max<std::int64_t>(1, 65536 / std::max<std::int64_t>(n * n * d, 1));
  // One scratch slice per thread, taken here from the pass's memory: a thread-local buffer
  // grew inside a planned pass whenever a thread ran this loop for the first time (on a loaded
  // machine, whichever thread was free took the pieces, so that could be any later pass).
  const std::int64_t np = (n + 15) / 16 * 16;
  const auto per_thread = static_cast<std::size_t>((2 * d + n + 2) * np);
  std::vector<float, PoolAllocator<float>> scratch(per_thread *
                                                   static_cast<std::size_t>(parallel_slots()));
  parallel_for(heads * groups, grain, [&](std::int64_t begin, std::int64_t end) {
    float* mine = scratch.data() + per_thread * static_cast<std::size_t>(parallel_slot());
    attend_groups(qkv, c, heads, n, groups, scale, bias, mask, out, begin, end, mine);
  });
}

}  // namespace hdc::model
