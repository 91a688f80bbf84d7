#include "engine/swin_window.h"

namespace hdc::model {
namespace {

// Row/column region label of the mask: [0, n-window), [n-window, n-shift), [n-shift, n).
int region(std::int64_t i, std::int64_t n, std::int64_t window, std::int64_t shift) {
  if (i < n - window) return 0;
  if (i < n - shift) return 1;
  return 2;
}

}  // namespace

IndexBuffer window_positions(std::int64_t hp, std::int64_t wp, std::int64_t window,
                             std::int64_t shift) {
  IndexBuffer pos;
  pos.reserve(static_cast<std::size_t>(hp * wp));
  for (std::int64_t wy = 0; wy < hp / window; ++wy)
    for (std::int64_t wx = 0; wx < wp / window; ++wx)
      for (std::int64_t ty = 0; ty < window; ++ty)
        for (std::int64_t tx = 0; tx < window; ++tx) {
          const std::int64_t y = (wy * window + ty + shift) % hp;
          const std::int64_t x = (wx * window + tx + shift) % wp;
          pos.push_back(y * wp + x);
        }
  return pos;
}

FloatBuffer shifted_window_mask(std::int64_t hp, std::int64_t wp, std::int64_t window,
                                std::int64_t shift) {
  const std::int64_t n = window * window, nw = (hp / window) * (wp / window);
  FloatBuffer mask(static_cast<std::size_t>(nw * n * n), 0.0f);
  std::vector<int> label(static_cast<std::size_t>(n));
  std::int64_t w = 0;
  for (std::int64_t wy = 0; wy < hp / window; ++wy)
    for (std::int64_t wx = 0; wx < wp / window; ++wx, ++w) {
      for (std::int64_t t = 0; t < n; ++t)
        label[static_cast<std::size_t>(t)] =
            3 * region(wy * window + t / window, hp, window, shift) +
            region(wx * window + t % window, wp, window, shift);
      for (std::int64_t i = 0; i < n; ++i)
        for (std::int64_t j = 0; j < n; ++j)
          if (label[static_cast<std::size_t>(i)] != label[static_cast<std::size_t>(j)])
            mask[static_cast<std::size_t>((w * n + i) * n + j)] = -100.0f;
    }
  return mask;
}

}  // namespace hdc::model
