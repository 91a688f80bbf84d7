#include "kernels/direct_conv.h"

#include <algorithm>

namespace hdc::model::onednn::detail {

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

}  // namespace hdc::model::onednn::detail
