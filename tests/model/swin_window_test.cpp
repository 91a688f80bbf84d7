// Window partition, cyclic shift and shifted-window mask on a 4x4 grid with window 2, shift 1,
// and the relative position index of a 2x2 window, all worked out by hand.
#include <gtest/gtest.h>

#include "engine/attention.h"
#include "engine/swin_window.h"

namespace hdc::model {
namespace {

TEST(SwinWindow, PartitionWithoutShift) {
  // Windows in row-major order, tokens row-major inside: window 1 is the top-right 2x2 block.
  const IndexBuffer pos = window_positions(4, 4, 2, 0);
  ASSERT_EQ(pos.size(), 16u);
  EXPECT_EQ(std::vector<std::int64_t>(pos.begin(), pos.begin() + 8),
            (std::vector<std::int64_t>{0, 1, 4, 5, 2, 3, 6, 7}));
}

TEST(SwinWindow, PartitionAfterCyclicShift) {
  // torch.roll(x, (-1, -1)): the shifted grid at (y, x) holds the original token at
  // ((y + 1) % 4, (x + 1) % 4).
  const IndexBuffer pos = window_positions(4, 4, 2, 1);
  EXPECT_EQ(std::vector<std::int64_t>(pos.begin(), pos.begin() + 4),
            (std::vector<std::int64_t>{5, 6, 9, 10}));
  // Last window (shifted rows/cols 2-3) wraps around to original rows/cols 3 and 0.
  EXPECT_EQ(std::vector<std::int64_t>(pos.begin() + 12, pos.end()),
            (std::vector<std::int64_t>{15, 12, 3, 0}));
}

TEST(SwinWindow, ShiftedWindowMask) {
  // Regions of each axis (n 4, window 2, shift 1): [0, 2) -> 0, [2, 3) -> 1, [3, 4) -> 2.
  const FloatBuffer mask = shifted_window_mask(4, 4, 2, 1);
  ASSERT_EQ(mask.size(), 4u * 4u * 4u);
  auto at = [&](int w, int i, int j) {
    return mask[static_cast<std::size_t>((w * 4 + i) * 4 + j)];
  };
  // Window 0 lies in region (0, 0): nothing masked.
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) EXPECT_EQ(at(0, i, j), 0.0f);
  // Window 1 (rows 0-1, cols 2-3): labels 1, 2, 1, 2 -> tokens 0&2 and 1&3 attend each other.
  EXPECT_EQ(at(1, 0, 2), 0.0f);
  EXPECT_EQ(at(1, 1, 3), 0.0f);
  EXPECT_EQ(at(1, 0, 1), -100.0f);
  EXPECT_EQ(at(1, 2, 3), -100.0f);
  // Window 2 (rows 2-3, cols 0-1): labels 3, 3, 6, 6.
  EXPECT_EQ(at(2, 0, 1), 0.0f);
  EXPECT_EQ(at(2, 0, 2), -100.0f);
  EXPECT_EQ(at(2, 2, 3), 0.0f);
  // Window 3 (rows 2-3, cols 2-3): labels 4, 5, 7, 8, all different.
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) EXPECT_EQ(at(3, i, j), i == j ? 0.0f : -100.0f);
}

TEST(SwinWindow, RelativePositionIndex) {
  // index = (dy + w - 1) * (2w - 1) + (dx + w - 1) for window 2 (tokens (0,0) (0,1) (1,0) (1,1)).
  const std::vector<std::int64_t> idx = relative_position_index(2);
  ASSERT_EQ(idx.size(), 16u);
  EXPECT_EQ(idx[0 * 4 + 0], 4);  // same token: centre of the 3x3 table
  EXPECT_EQ(idx[0 * 4 + 3], 0);  // (0,0) vs (1,1): dy = dx = -1
  EXPECT_EQ(idx[3 * 4 + 0], 8);  // dy = dx = +1
  EXPECT_EQ(idx[1 * 4 + 2], 2);  // (0,1) vs (1,0): dy = -1, dx = +1
}

}  // namespace
}  // namespace hdc::model
