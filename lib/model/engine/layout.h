// Reshaping, padding and combining feature maps (1, C, H, W) without arithmetic of their own.
#pragma once

#include <vector>

#include "engine/matrix.h"
#include "model/tensor.h"

namespace hdc::model {

// PyTorch 'reflect' padding by p on all four sides (edge pixel not repeated); p < H and p < W.
Tensor reflect_pad(const Tensor& x, std::int64_t p);
// Zero padding on the bottom and right up to (h, w).
Tensor zero_pad_to(const Tensor& x, std::int64_t h, std::int64_t w);
// Top-left (h, w) window.
Tensor crop(Tensor x, std::int64_t h, std::int64_t w);
// torch.cat(dim=1).
Tensor concat_channels(const std::vector<const Tensor*>& parts);
// Channel order [a_0, b_0, a_1, b_1, ...] (PixelAttention's rearrange 'b c t h w -> b (c t) h w').
Tensor interleave_channels(const Tensor& a, const Tensor& b);
// x.repeat(1, times, 1, 1): channel order [x_0..x_{C-1}, x_0..x_{C-1}, ...].
Tensor repeat_channels(const Tensor& x, std::int64_t times);
// nn.PixelShuffle(r): (C*r*r, H, W) -> (C, H*r, W*r).
Tensor pixel_shuffle(const Tensor& x, std::int64_t r);
// Element-wise a + b (same shape).
Tensor add(const Tensor& a, const Tensor& b);
void add_in_place(Tensor& a, const Tensor& b);

// (1, C, H, W) <-> tokens (H*W, C), row-major over (y, x).
Matrix to_tokens(const Tensor& x);
Tensor from_tokens(const Matrix& tokens, std::int64_t h, std::int64_t w);

}  // namespace hdc::model
