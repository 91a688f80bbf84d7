// Window bookkeeping of the Swin Transformer on a padded grid of Hp x Wp tokens.
#pragma once

#include <cstdint>
#include <vector>

#include "model/tensor.h"

namespace hdc::model {

// For each row of the stacked windows (window after window in row-major window order, tokens
// row-major inside a window) the grid index y * Wp + x of the token it holds, after the cyclic
// shift torch.roll(-shift, -shift). Scattering rows back to the same indices undoes the shift.
// (Pooled storage, as the mask below: both are rebuilt in every pass.)
using IndexBuffer = std::vector<std::int64_t, PoolAllocator<std::int64_t>>;
IndexBuffer window_positions(std::int64_t hp, std::int64_t wp, std::int64_t window,
                             std::int64_t shift);

// The shifted-window attention mask (num_windows, N, N): 0 where two tokens come from the same
// region of the shifted grid, -100 elsewhere (regions split at Hp-window and Hp-shift, likewise
// for columns). In the runner's pooled storage: it is rebuilt in every pass.
FloatBuffer shifted_window_mask(std::int64_t hp, std::int64_t wp, std::int64_t window,
                                std::int64_t shift);

}  // namespace hdc::model
