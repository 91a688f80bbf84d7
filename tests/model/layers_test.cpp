// Every layer against values worked out by hand on tiny inputs.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/activations.h"
#include "engine/attention.h"
#include "engine/batch_norm.h"
#include "engine/conv.h"
#include "engine/decoder.h"
#include "engine/dfnet.h"
#include "engine/layout.h"
#include "engine/linear.h"
#include "engine/pooling.h"
#include "engine/swin.h"
#include "model/error.h"

namespace hdc::model {
namespace {

// (1, c, h, w) holding 1, 2, 3, ... in memory order.
Tensor counting(std::int64_t c, std::int64_t h, std::int64_t w) {
  Tensor t = Tensor::map(c, h, w);
  for (std::int64_t i = 0; i < t.size(); ++i) t[i] = static_cast<float>(i + 1);
  return t;
}

TEST(Conv2d, ThreeByThreeZeroPaddingWithBias) {
  // Input 1..9 in a 3x3 grid, all-ones kernel: each output is the sum of the in-bounds
  // neighbourhood plus the bias.
  Conv2d conv({1, 1, 3, 1, 1, 1, PadMode::Zeros, true}, Tensor({1, 1, 3, 3}, 1.0f), {1.0f});
  Tensor y = conv.forward(counting(1, 3, 3));
  ASSERT_EQ(y.shape(), (std::vector<std::int64_t>{1, 1, 3, 3}));
  EXPECT_FLOAT_EQ(y.at(0, 0, 0), 1 + 2 + 4 + 5 + 1.0f);
  EXPECT_FLOAT_EQ(y.at(0, 1, 1), 45 + 1.0f);
  EXPECT_FLOAT_EQ(y.at(0, 2, 1), 4 + 5 + 6 + 7 + 8 + 9 + 1.0f);
}

TEST(Conv2d, StridedPicksEveryOtherPixel) {
  // 2x2 kernel [[1, 0], [0, 0]] with stride 2 on a 4x4 ramp picks the top-left of each block.
  Conv2d conv({1, 1, 2, 2, 0, 1, PadMode::Zeros, false}, Tensor({1, 1, 2, 2}, {1, 0, 0, 0}), {});
  Tensor y = conv.forward(counting(1, 4, 4));
  ASSERT_EQ(y.shape(), (std::vector<std::int64_t>{1, 1, 2, 2}));
  EXPECT_EQ(y.to_vector(), (std::vector<float>{1, 3, 9, 11}));
}

TEST(Conv2d, StridedThreeByThreeOutputSize) {
  // ResNet-style 3x3 stride 2 pad 1 on 5x5: output ceil(5/2) = 3; centre tap only.
  Tensor k({1, 1, 3, 3}, 0.0f);
  k[4] = 1.0f;
  Conv2d conv({1, 1, 3, 2, 1, 1, PadMode::Zeros, false}, k, {});
  Tensor y = conv.forward(counting(1, 5, 5));
  ASSERT_EQ(y.shape(), (std::vector<std::int64_t>{1, 1, 3, 3}));
  EXPECT_EQ(y.to_vector(), (std::vector<float>{1, 3, 5, 11, 13, 15, 21, 23, 25}));
}

TEST(Conv2d, DepthwiseScalesEachChannel) {
  Conv2d conv({2, 2, 1, 1, 0, 2, PadMode::Zeros, true}, Tensor({2, 1, 1, 1}, {2, 3}),
              {0.5f, -1.0f});
  Tensor y = conv.forward(counting(2, 1, 2));  // channel 0: 1 2, channel 1: 3 4
  EXPECT_EQ(y.to_vector(), (std::vector<float>{2.5f, 4.5f, 8.0f, 11.0f}));
}

TEST(Conv2d, GroupsOfTwoInputsEach) {
  // groups = out = 2, two input channels per group (TDCNet's PixelAttention layout).
  Conv2d conv({4, 2, 1, 1, 0, 2, PadMode::Zeros, false}, Tensor({2, 2, 1, 1}, {1, 10, 100, 1000}),
              {});
  Tensor x = Tensor::map(4, 1, 1);
  x.values() = {1, 2, 3, 4};
  Tensor y = conv.forward(x);
  EXPECT_EQ(y.to_vector(), (std::vector<float>{1 + 20, 300 + 4000}));
}

TEST(Conv2d, ReflectPadding) {
  // Reflect-padded neighbourhood of (0, 0) in 1..9: rows (1, 0, 1) x cols (1, 0, 1).
  Conv2d conv({1, 1, 3, 1, 1, 1, PadMode::Reflect, false}, Tensor({1, 1, 3, 3}, 1.0f), {});
  Tensor y = conv.forward(counting(1, 3, 3));
  EXPECT_FLOAT_EQ(y.at(0, 0, 0), 5 + 4 + 5 + 2 + 1 + 2 + 5 + 4 + 5);
  EXPECT_FLOAT_EQ(y.at(0, 1, 1), 45);
}

TEST(Layout, ReflectPad) {
  Tensor y = reflect_pad(counting(1, 2, 3), 1);  // [[1 2 3] [4 5 6]]
  ASSERT_EQ(y.shape(), (std::vector<std::int64_t>{1, 1, 4, 5}));
  EXPECT_EQ(y.to_vector(),
            (std::vector<float>{5, 4, 5, 6, 5, 2, 1, 2, 3, 2, 5, 4, 5, 6, 5, 2, 1, 2, 3, 2}));
  EXPECT_THROW(reflect_pad(counting(1, 2, 3), 2), ModelError);  // pad must be < size
}

TEST(ConvTranspose2d, TwoByTwoStrideTwo) {
  // One input channel [1, 2], kernel [[1, 2], [3, 4]], bias 0.5: each input pixel becomes a
  // 2x2 block of value * kernel.
  ConvTranspose2d up(2, Tensor({1, 1, 2, 2}, {1, 2, 3, 4}), {0.5f});
  Tensor x = Tensor::map(1, 1, 2);
  x.values() = {1, 2};
  Tensor y = up.forward(x);
  ASSERT_EQ(y.shape(), (std::vector<std::int64_t>{1, 1, 2, 4}));
  EXPECT_EQ(y.to_vector(), (std::vector<float>{1.5f, 2.5f, 2.5f, 4.5f, 3.5f, 4.5f, 6.5f, 8.5f}));
}

TEST(ConvTranspose2d, SumsOverInputChannels) {
  // weight (in 2, out 1, 2, 2): channel 0 all 1, channel 1 all 10.
  ConvTranspose2d up(2, Tensor({2, 1, 2, 2}, {1, 1, 1, 1, 10, 10, 10, 10}), {});
  Tensor x = Tensor::map(2, 1, 1);
  x.values() = {3, 4};
  EXPECT_EQ(up.forward(x).to_vector(), (std::vector<float>{43, 43, 43, 43}));
}

TEST(BatchNorm, FoldsIntoConvolution) {
  // conv 1x1 weight 2 bias 1 on x = 4 -> 9; BN gamma 3, beta 0.5, mean 1, var 3, eps 1:
  // (9 - 1) * 3 / sqrt(4) + 0.5 = 12.5.
  BatchNorm bn = BatchNorm::from_statistics({3}, {0.5f}, {1}, {3}, 1.0);
  EXPECT_FLOAT_EQ(bn.scale[0], 1.5f);
  EXPECT_FLOAT_EQ(bn.shift[0], -1.0f);
  Conv2d conv({1, 1, 1, 1, 0, 1, PadMode::Zeros, true}, Tensor({1, 1, 1, 1}, {2}), {1});
  conv.fold(bn);
  Tensor x = Tensor::map(1, 1, 1);
  x[0] = 4;
  EXPECT_FLOAT_EQ(conv.forward(x)[0], 12.5f);
  // The same BN after a transposed conv (weight 2, bias 1): every output 12.5.
  ConvTranspose2d up(2, Tensor({1, 1, 2, 2}, 2.0f), {1.0f});
  up.fold(bn);
  EXPECT_EQ(up.forward(x).to_vector(), (std::vector<float>{12.5f, 12.5f, 12.5f, 12.5f}));
}

TEST(BatchNorm, LargeEpsAsTdcnetUses) {
  // eps 128 (TDCNet passes the channel count as eps): scale = 1 / sqrt(0 + 128).
  BatchNorm bn = BatchNorm::from_statistics({1}, {0}, {0}, {0}, 128.0);
  EXPECT_NEAR(bn.scale[0], 1.0 / std::sqrt(128.0), 1e-7);
}

TEST(Linear, MatrixTimesTransposedWeightPlusBias) {
  Linear fc(Tensor({2, 3}, {1, 2, 3, 4, 5, 6}), {10, 20});
  Matrix x(1, 3);
  x << 1, 0, -1;
  Matrix y = fc.forward(x);
  EXPECT_FLOAT_EQ(y(0, 0), 1 - 3 + 10);
  EXPECT_FLOAT_EQ(y(0, 1), 4 - 6 + 20);
}

TEST(LayerNorm, NormalisesEachToken) {
  // [1 2 3 4]: mean 2.5, biased variance 1.25.
  LayerNorm ln({2, 2, 2, 2}, {1, 1, 1, 1});
  Matrix x(1, 4);
  x << 1, 2, 3, 4;
  Matrix y = ln.forward(x);
  const double inv = 1.0 / std::sqrt(1.25 + 1e-5);
  EXPECT_NEAR(y(0, 0), 2 * (-1.5 * inv) + 1, 1e-5);
  EXPECT_NEAR(y(0, 3), 2 * (1.5 * inv) + 1, 1e-5);
  EXPECT_NEAR(y(0, 1), 2 * (-0.5 * inv) + 1, 1e-5);
}

TEST(Activations, PyTorchDefinitions) {
  EXPECT_EQ(activate(Activation::ReLU, -1.0f), 0.0f);
  EXPECT_EQ(activate(Activation::ReLU, 2.0f), 2.0f);
  EXPECT_FLOAT_EQ(activate(Activation::LeakyReLU, -1.0f), -0.01f);
  EXPECT_NEAR(activate(Activation::GELU, 1.0f), 0.8413447461, 1e-6);  // x * Phi(x)
  EXPECT_NEAR(activate(Activation::GELU, -1.0f), -0.1586552539, 1e-6);
  EXPECT_NEAR(activate(Activation::SiLU, 1.0f), 0.7310585786, 1e-6);  // x * sigmoid(x)
  EXPECT_FLOAT_EQ(activate(Activation::Sigmoid, 0.0f), 0.5f);
  EXPECT_NEAR(activate(Activation::Softplus, 0.0f), std::log(2.0), 1e-7);
  EXPECT_FLOAT_EQ(activate(Activation::Softplus, 30.0f), 30.0f);  // PyTorch threshold 20
}

TEST(Pooling, AveragesAndMaxima) {
  const Tensor x = counting(1, 3, 3);  // 1..9
  // 2x2 ceil mode: cut windows average their valid elements.
  EXPECT_EQ(avg_pool2_ceil(x).to_vector(), (std::vector<float>{3, 4.5f, 7.5f, 9}));
  EXPECT_EQ(adaptive_avg_pool(x, 1, 1).to_vector(), (std::vector<float>{5}));
  // Adaptive 3 -> 2 bins overlap: rows [0, 2) and [1, 3).
  EXPECT_EQ(adaptive_avg_pool(x, 2, 2).to_vector(), (std::vector<float>{3, 4, 6, 7}));
  EXPECT_EQ(avg_pool(counting(1, 2, 2), 2).to_vector(), (std::vector<float>{2.5f}));
  // MaxPool 3x3 stride 2 pad 1 on 4x4 1..16.
  EXPECT_EQ(max_pool(counting(1, 4, 4), 3, 2, 1).to_vector(), (std::vector<float>{6, 8, 14, 16}));
  EXPECT_EQ(global_avg_pool(counting(2, 1, 2)), (std::vector<float>{1.5f, 3.5f}));
  const Tensor two = counting(2, 1, 2);  // [1 2], [3 4]
  EXPECT_EQ(channel_mean(two).to_vector(), (std::vector<float>{2, 3}));
  EXPECT_EQ(channel_max(two).to_vector(), (std::vector<float>{3, 4}));
}

TEST(Layout, InterleaveRepeatShuffleConcat) {
  const Tensor a = counting(2, 1, 1);  // 1, 2
  Tensor b = Tensor::map(2, 1, 1);
  b.values() = {10, 20};
  EXPECT_EQ(interleave_channels(a, b).to_vector(), (std::vector<float>{1, 10, 2, 20}));
  EXPECT_EQ(repeat_channels(a, 2).to_vector(), (std::vector<float>{1, 2, 1, 2}));
  EXPECT_EQ(concat_channels({&a, &b}).to_vector(), (std::vector<float>{1, 2, 10, 20}));
  const Tensor shuffled = pixel_shuffle(counting(4, 1, 1), 2);
  ASSERT_EQ(shuffled.shape(), (std::vector<std::int64_t>{1, 1, 2, 2}));
  EXPECT_EQ(shuffled.to_vector(), (std::vector<float>{1, 2, 3, 4}));
  EXPECT_EQ(nearest_half(counting(1, 4, 4)).to_vector(), (std::vector<float>{1, 3, 9, 11}));
  const Tensor padded = zero_pad_to(counting(1, 1, 2), 2, 3);
  EXPECT_EQ(padded.to_vector(), (std::vector<float>{1, 2, 0, 0, 0, 0}));
  EXPECT_EQ(crop(padded, 1, 2).to_vector(), (std::vector<float>{1, 2}));
  const Tensor round_trip = from_tokens(to_tokens(counting(2, 2, 3)), 2, 3);
  EXPECT_EQ(round_trip.to_vector(), counting(2, 2, 3).to_vector());
}

TEST(PatchMerging, GatherOrderAndOddPadding) {
  // One channel, token value = grid index y * w + x.
  Matrix grid(4, 1);
  grid << 0, 1, 2, 3;  // 2x2
  Matrix g = PatchMerging::gather(grid, 2, 2);
  ASSERT_EQ(g.rows(), 1);
  // [0::2, 0::2], [1::2, 0::2], [0::2, 1::2], [1::2, 1::2]
  EXPECT_EQ(std::vector<float>(g.data(), g.data() + 4), (std::vector<float>{0, 2, 1, 3}));
  Matrix odd(9, 1);
  for (int i = 0; i < 9; ++i) odd(i, 0) = static_cast<float>(i + 1);  // 3x3, 1..9
  Matrix m = PatchMerging::gather(odd, 3, 3);
  ASSERT_EQ(m.rows(), 4);
  EXPECT_EQ(std::vector<float>(m.row(1).data(), m.row(1).data() + 4),
            (std::vector<float>{3, 6, 0, 0}));
  EXPECT_EQ(std::vector<float>(m.row(3).data(), m.row(3).data() + 4),
            (std::vector<float>{9, 0, 0, 0}));
}

TEST(Attention, SoftmaxWeightedValues) {
  // One head, d = 1 (scale 1): q = [1, 0], k = [1, 2], v = [10, 20].
  Matrix qkv(2, 3);
  qkv << 1, 1, 10, 0, 2, 20;
  Matrix out = attend(qkv, 1, 2, {}, {});
  const double p = std::exp(1.0) / (std::exp(1.0) + std::exp(2.0));
  EXPECT_NEAR(out(0, 0), 10 * p + 20 * (1 - p), 1e-5);
  EXPECT_NEAR(out(1, 0), 15, 1e-5);
  // A -100 mask entry removes key 1 for query 0; a bias shifts the scores.
  const std::vector<float> hide_key_1{0, -100, 0, 0}, bias_query_0{1, 0, 0, 0};
  Matrix masked = attend(qkv, 1, 2, {}, hide_key_1);
  EXPECT_NEAR(masked(0, 0), 10, 1e-4);
  Matrix biased = attend(qkv, 1, 2, bias_query_0, {});  // query 0 scores [2, 2]
  EXPECT_NEAR(biased(0, 0), 15, 1e-5);
}

}  // namespace
}  // namespace hdc::model
