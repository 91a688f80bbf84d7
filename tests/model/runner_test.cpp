// The runner's contract beyond parity: FLOP counted by the layers, bit-identical results for
// the same thread count, concurrent forward() calls from several threads, and the kernels'
// fused epilogues and special paths against plain loops.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <thread>

#include "engine/attention.h"
#include "engine/conv.h"
#include "engine/linear.h"
#include "model/forward_stats.h"
#include "model/model.h"
#include "model/weights_file.h"
#include "model_test_support.h"
#include "support/test_support.h"

namespace hdc::model {
namespace {

Tensor random_tensor(std::vector<std::int64_t> shape, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  Tensor t(std::move(shape));
  for (std::int64_t i = 0; i < t.size(); ++i) t[i] = u(rng);
  return t;
}

// Plain zero-padded convolution (groups = 1) for reference.
Tensor reference_conv(const Tensor& x, const Tensor& wt, const std::vector<float>& b,
                      std::int64_t stride, std::int64_t pad) {
  const std::int64_t out = wt.dim(0), in = wt.dim(1), k = wt.dim(2);
  const std::int64_t ho = (x.height() + 2 * pad - k) / stride + 1;
  const std::int64_t wo = (x.width() + 2 * pad - k) / stride + 1;
  Tensor y = Tensor::map(out, ho, wo);
  for (std::int64_t o = 0; o < out; ++o)
    for (std::int64_t oy = 0; oy < ho; ++oy)
      for (std::int64_t ox = 0; ox < wo; ++ox) {
        double acc = b[static_cast<std::size_t>(o)];
        for (std::int64_t c = 0; c < in; ++c)
          for (std::int64_t ky = 0; ky < k; ++ky)
            for (std::int64_t kx = 0; kx < k; ++kx) {
              const std::int64_t iy = oy * stride - pad + ky, ix = ox * stride - pad + kx;
              if (iy < 0 || iy >= x.height() || ix < 0 || ix >= x.width()) continue;
              acc += static_cast<double>(wt[((o * in + c) * k + ky) * k + kx]) * x.at(c, iy, ix);
            }
        y.at(o, oy, ox) = static_cast<float>(acc);
      }
  return y;
}

using model_tests::max_abs_diff;

TEST(RunnerConv, WinogradSizedLayerWithResidualAndReluMatchesPlainLoops) {
  // 48 channels on 40x40 takes the Winograd path where the CPU has one; residual before ReLU
  // as in a ResNet block.
  const Tensor x = random_tensor({1, 48, 40, 40}, 1), wt = random_tensor({48, 48, 3, 3}, 2);
  const Tensor res = random_tensor({1, 48, 40, 40}, 3);
  std::vector<float> b(48);
  for (std::size_t i = 0; i < b.size(); ++i) b[i] = 0.01f * static_cast<float>(i);
  Conv2d conv({48, 48, 3, 1, 1, 1, PadMode::Zeros, true}, wt, b);
  const Tensor y = conv.forward(x, Activation::ReLU, &res);
  Tensor want = reference_conv(x, wt, b, 1, 1);
  for (std::int64_t i = 0; i < want.size(); ++i) want[i] = std::max(0.0f, want[i] + res[i]);
  EXPECT_LE(max_abs_diff(y, want), 1e-4);
}

TEST(RunnerConv, WinogradSizedLeakyReluEpilogueAppliedAfterTheKernel) {
  // oneDNN's Winograd kernels take no LeakyReLU post-op: the runner applies it (and the
  // residual) in a pass of its own; both orders of activation and residual.
  const Tensor x = random_tensor({1, 48, 36, 40}, 20), wt = random_tensor({48, 48, 3, 3}, 21);
  const Tensor res = random_tensor({1, 48, 36, 40}, 22);
  std::vector<float> b(48, -0.05f);
  Conv2d conv({48, 48, 3, 1, 1, 1, PadMode::Zeros, true}, wt, b);
  const Tensor plain = reference_conv(x, wt, b, 1, 1);
  auto leaky = [](float v) { return v > 0 ? v : 0.01f * v; };
  Tensor after = plain, before = plain, act_only = plain;
  for (std::int64_t i = 0; i < plain.size(); ++i) {
    after[i] = leaky(plain[i]) + res[i];
    before[i] = leaky(plain[i] + res[i]);
    act_only[i] = leaky(plain[i]);
  }
  EXPECT_LE(max_abs_diff(conv.forward(x, Activation::LeakyReLU, &res, true), after), 1e-4);
  EXPECT_LE(max_abs_diff(conv.forward(x, Activation::LeakyReLU, &res, false), before), 1e-4);
  EXPECT_LE(max_abs_diff(conv.forward(x, Activation::LeakyReLU), act_only), 1e-4);
}

TEST(RunnerConv, InputNoLongerNeededTakesTheOutput) {
  // Conv2d::forward(Tensor&&): same values as the copying call, written over the input's
  // buffer (the kernel reads a blocked copy of its input first); with a residual after the
  // activation, as UpSampleBn's second convolution.
  const Tensor x = random_tensor({1, 48, 36, 40}, 25), wt = random_tensor({48, 48, 3, 3}, 26);
  const Tensor res = random_tensor({1, 48, 36, 40}, 27);
  Conv2d conv({48, 48, 3, 1, 1, 1, PadMode::Zeros, true}, wt, std::vector<float>(48, 0.1f));
  const Tensor want = conv.forward(x, Activation::LeakyReLU, &res, true);
  Tensor input = x;
  const float* buffer = input.data();
  const Tensor got = conv.forward(std::move(input), Activation::LeakyReLU, &res, true);
  EXPECT_EQ(got.data(), buffer);
  EXPECT_EQ(max_abs_diff(got, want), 0.0);
  // A shape change (48 -> 24 channels) cannot write over the input: the copying path runs.
  Conv2d narrow({48, 24, 3, 1, 1, 1, PadMode::Zeros, true}, random_tensor({24, 48, 3, 3}, 28), {});
  Tensor kept = x;
  const Tensor y = narrow.forward(std::move(kept));
  EXPECT_EQ(y.channels(), 24);
  EXPECT_LE(max_abs_diff(y, narrow.forward(x)), 0.0);
}

TEST(RunnerConv, FewOutputChannelsDirectPathMatchesPlainLoops) {
  // The depth head's 64 -> 1 3x3 shape (direct loop, not oneDNN), also with 2 outputs and
  // a 5x5 kernel with padding 2, with ReLU.
  for (const auto& [out, k] : {std::pair<std::int64_t, std::int64_t>{1, 3}, {2, 5}}) {
    const Tensor x = random_tensor({1, 7, 13, 17}, 23), wt = random_tensor({out, 7, k, k}, 24);
    std::vector<float> b(static_cast<std::size_t>(out), 0.1f);
    Conv2d conv({7, out, k, 1, k / 2, 1, PadMode::Zeros, true}, wt, b);
    Tensor want = reference_conv(x, wt, b, 1, k / 2);
    EXPECT_LE(max_abs_diff(conv.forward(x), want), 1e-5) << out << " outputs, " << k << "x" << k;
    for (std::int64_t i = 0; i < want.size(); ++i) want[i] = std::max(0.0f, want[i]);
    EXPECT_LE(max_abs_diff(conv.forward(x, Activation::ReLU), want), 1e-5);
  }
}

TEST(RunnerConv, BlockedMapsChainBetweenConvolutionsAndKeepTheirPaddingZero) {
  // 20 -> 12 channels (padded to a whole block) -> 24 with a residual, blocked from end to end:
  // the same values as the plain calls, and the padding channels written as zeros over NaN.
  using onednn::MapLayout;
  const std::int64_t h = 9, w = 11, hw = h * w, b = onednn::channel_block();
  ASSERT_TRUE(b == 8 || b == 16) << b;
  const Tensor x = random_tensor({1, 20, h, w}, 30), r = random_tensor({1, 24, h, w}, 31);
  Conv2d a({20, 12, 3, 1, 1, 1, PadMode::Zeros, true}, random_tensor({12, 20, 3, 3}, 32),
           std::vector<float>(12, 0.05f));
  Conv2d c({12, 24, 1, 1, 0, 1, PadMode::Zeros, true}, random_tensor({24, 12, 1, 1}, 33), {});
  const Tensor ya = a.forward(x, Activation::ReLU), yc = c.forward(ya, Activation::ReLU, &r);

  auto blocked = [&](std::int64_t ch) {
    return Tensor({1, onednn::blocked_channels(ch), h, w}, std::nanf(""));
  };
  Tensor xb = blocked(20), rb = blocked(24), ab = blocked(12), cb = blocked(24);
  onednn::reorder_map(x.data(), MapLayout::Plain, xb.data(), MapLayout::Blocked, 20, h, w);
  onednn::reorder_map(r.data(), MapLayout::Plain, rb.data(), MapLayout::Blocked, 24, h, w);
  a.run(xb.data(), MapLayout::Blocked, h, w, ab.data(), MapLayout::Blocked, Activation::ReLU);
  for (std::int64_t ch = 12; ch < onednn::blocked_channels(12); ++ch)
    for (std::int64_t p = 0; p < hw; ++p)
      ASSERT_EQ(ab[((ch / b) * hw + p) * b + ch % b], 0.0f) << "padding channel " << ch;
  c.run(ab.data(), MapLayout::Blocked, h, w, cb.data(), MapLayout::Blocked, Activation::ReLU,
        rb.data());
  Tensor back = Tensor::map(24, h, w);
  onednn::reorder_map(cb.data(), MapLayout::Blocked, back.data(), MapLayout::Plain, 24, h, w);
  EXPECT_LE(max_abs_diff(back, yc), 1e-4);  // another kernel, another summation order
  // Plain in, blocked out.
  Tensor ab2 = blocked(12), a_plain = Tensor::map(12, h, w);
  a.run(x.data(), MapLayout::Plain, h, w, ab2.data(), MapLayout::Blocked, Activation::ReLU);
  onednn::reorder_map(ab2.data(), MapLayout::Blocked, a_plain.data(), MapLayout::Plain, 12, h, w);
  EXPECT_LE(max_abs_diff(a_plain, ya), 1e-5);
}

TEST(RunnerConv, LeakyReluThenResidualAndStridedConv) {
  const Tensor x = random_tensor({1, 5, 9, 11}, 4), wt = random_tensor({6, 5, 3, 3}, 5);
  std::vector<float> b(6, 0.25f);
  Conv2d strided({5, 6, 3, 2, 1, 1, PadMode::Zeros, true}, wt, b);
  EXPECT_LE(max_abs_diff(strided.forward(x), reference_conv(x, wt, b, 2, 1)), 1e-5);

  Conv2d same({5, 6, 3, 1, 1, 1, PadMode::Zeros, true}, wt, b);
  const Tensor res = random_tensor({1, 6, 9, 11}, 6);
  const Tensor y = same.forward(x, Activation::LeakyReLU, &res, true);
  Tensor want = reference_conv(x, wt, b, 1, 1);
  for (std::int64_t i = 0; i < want.size(); ++i)
    want[i] = (want[i] > 0 ? want[i] : 0.01f * want[i]) + res[i];
  EXPECT_LE(max_abs_diff(y, want), 1e-5);

  const Tensor wrong = random_tensor({1, 6, 9, 10}, 7);
  EXPECT_THROW(same.forward(x, Activation::None, &wrong), ModelError);
}

TEST(RunnerConv, GroupedDirectPathMatchesPerGroupConvolutions) {
  // PixelAttention's shape: 2 inputs per group, 7x7, reflect padding 3, sigmoid.
  const std::int64_t groups = 4;
  const Tensor x = random_tensor({1, 2 * groups, 12, 13}, 8);
  const Tensor wt = random_tensor({groups, 2, 7, 7}, 9);
  std::vector<float> b{0.1f, -0.2f, 0.3f, 0.0f};
  Conv2d conv({2 * groups, groups, 7, 1, 3, groups, PadMode::Reflect, true}, wt, b);
  const Tensor y = conv.forward(x, Activation::Sigmoid);
  for (std::int64_t g = 0; g < groups; ++g) {
    Tensor xg = Tensor::map(2, 12, 13), wg({1, 2, 7, 7});
    std::copy_n(x.plane(2 * g), 2 * 12 * 13, xg.data());
    std::copy_n(wt.data() + g * 2 * 49, 2 * 49, wg.data());
    Conv2d single({2, 1, 7, 1, 3, 1, PadMode::Reflect, true}, wg, {b[static_cast<std::size_t>(g)]});
    const Tensor want = single.forward(xg, Activation::Sigmoid);
    for (std::int64_t i = 0; i < 12 * 13; ++i) EXPECT_NEAR(y.plane(g)[i], want[i], 1e-5);
  }
}

TEST(RunnerConv, TransposedConvMatchesScatteredTaps) {
  const Tensor x = random_tensor({1, 3, 4, 5}, 10), wt = random_tensor({3, 2, 2, 2}, 11);
  ConvTranspose2d up(2, wt, {0.5f, -0.5f});
  const Tensor y = up.forward(x, Activation::ReLU);
  ASSERT_EQ(y.shape(), (std::vector<std::int64_t>{1, 2, 8, 10}));
  for (std::int64_t o = 0; o < 2; ++o)
    for (std::int64_t yy = 0; yy < 8; ++yy)
      for (std::int64_t xx = 0; xx < 10; ++xx) {
        float acc = o == 0 ? 0.5f : -0.5f;
        for (std::int64_t c = 0; c < 3; ++c)
          acc += x.at(c, yy / 2, xx / 2) * wt[((c * 2 + o) * 2 + yy % 2) * 2 + xx % 2];
        EXPECT_NEAR(y.at(o, yy, xx), std::max(0.0f, acc), 1e-5);
      }
}

// attend() against a double-precision softmax, with a relative position bias and a mask that
// hides token 1 from token 0 in window 1 (the shifted-window mask's -100).
void check_attention(std::int64_t heads, std::int64_t group, std::int64_t windows, std::int64_t c,
                     bool with_bias, std::uint32_t seed) {
  SCOPED_TRACE(::testing::Message()
               << heads << " heads, groups of " << group << ", " << c << " channels");
  const std::int64_t d = c / heads;
  const Tensor qkv_t = random_tensor({windows * group, 3 * c}, seed);
  const Matrix qkv = ConstMatrixMap(qkv_t.data(), windows * group, 3 * c);
  const Tensor bias_t = random_tensor({heads, group, group}, seed + 1);
  std::vector<float> bias = with_bias ? bias_t.to_vector() : std::vector<float>{};
  std::vector<float> mask(static_cast<std::size_t>(windows * group * group), 0.0f);
  if (windows > 1) mask[static_cast<std::size_t>(group * group + 1)] = -100.0f;
  const Matrix out = attend(qkv, heads, group, bias, mask);
  double worst = 0.0;
  for (std::int64_t g = 0; g < windows; ++g)
    for (std::int64_t h = 0; h < heads; ++h)
      for (std::int64_t i = 0; i < group; ++i) {
        std::vector<double> s(static_cast<std::size_t>(group));
        double mx = -1e30, sum = 0.0;
        for (std::int64_t j = 0; j < group; ++j) {
          double dot = 0.0;
          for (std::int64_t t = 0; t < d; ++t)
            dot += qkv(g * group + i, h * d + t) * qkv(g * group + j, c + h * d + t);
          s[static_cast<std::size_t>(j)] =
              dot / std::sqrt(static_cast<double>(d)) +
              (with_bias ? bias[static_cast<std::size_t>((h * group + i) * group + j)] : 0.0) +
              mask[static_cast<std::size_t>((g * group + i) * group + j)];
          mx = std::max(mx, s[static_cast<std::size_t>(j)]);
        }
        for (double& v : s) sum += (v = std::exp(v - mx));
        for (std::int64_t t = 0; t < d; ++t) {
          double acc = 0.0;
          for (std::int64_t j = 0; j < group; ++j)
            acc += s[static_cast<std::size_t>(j)] / sum * qkv(g * group + j, 2 * c + h * d + t);
          worst = std::max(worst, std::fabs(out(g * group + i, h * d + t) - acc));
        }
      }
  EXPECT_LE(worst, 1e-5);
}

TEST(RunnerAttention, MaskedWindowsMatchPlainSoftmax) {
  check_attention(2, 4, 3, 8, true, 12);      // head width 4: batched oneDNN kernel
  check_attention(3, 49, 4, 24, true, 30);    // Swin's 7x7 windows, head width 8: fused kernel
  check_attention(2, 20, 3, 32, true, 40);    // width 16, groups not a multiple of 16
  check_attention(2, 7, 5, 64, false, 50);    // width 32, no bias
  check_attention(1, 33, 2, 64, true, 60);    // width 64
  check_attention(1, 1100, 1, 8, false, 70);  // one group beyond the fused kernel's limit
}

// The direct few-channel matmul (kernels/small_matmul.h) and oneDNN's path (the same Linear shapes
// with more channels) against a double-precision loop: the Swin stage-1 shapes (24 -> 72, 96 ->
// 24), odd sizes, row counts that leave partial row blocks, with and without bias, with GELU.
TEST(RunnerLinear, FewChannelLayersMatchPlainProducts) {
  struct Shape {
    std::int64_t rows, in, out;
    bool bias;
    Activation act;
  };
  for (const Shape& s :
       {Shape{20286, 24, 72, true, Activation::None}, Shape{1001, 96, 24, true, Activation::None},
        Shape{7, 5, 3, false, Activation::None}, Shape{517, 24, 96, true, Activation::GELU},
        Shape{130, 33, 40, true, Activation::ReLU},  // oneDNN
        Shape{3, 1, 1, true, Activation::None}}) {
    SCOPED_TRACE(::testing::Message() << s.rows << "x" << s.in << " -> " << s.out);
    const Tensor w = random_tensor({s.out, s.in}, 11);
    const Tensor b = random_tensor({s.out}, 12);
    const Tensor xt = random_tensor({s.rows, s.in}, 13);
    const Linear fc(w, s.bias ? b.to_vector() : std::vector<float>{});
    const Matrix x = ConstMatrixMap(xt.data(), s.rows, s.in);
    const Matrix y = fc.forward(x, s.act);
    ASSERT_EQ(y.rows(), s.rows);
    ASSERT_EQ(y.cols(), s.out);
    double worst = 0.0;
    for (std::int64_t r = 0; r < s.rows; ++r)
      for (std::int64_t o = 0; o < s.out; ++o) {
        double acc = s.bias ? b[o] : 0.0;
        for (std::int64_t k = 0; k < s.in; ++k)
          acc += static_cast<double>(xt[r * s.in + k]) * w[o * s.in + k];
        const double want = activate(s.act, static_cast<float>(acc));
        worst = std::max(worst, std::fabs(want - y(r, o)));
      }
    EXPECT_LT(worst, 1e-5);
  }
}

TEST(RunnerStats, ConvFlopAndCallsAreCounted) {
  Conv2d conv({4, 6, 3, 1, 1, 1, PadMode::Zeros, true}, random_tensor({6, 4, 3, 3}, 14), {});
  ForwardStats stats;
  {
    const ForwardStatsScope scope(&stats);
    conv.forward(random_tensor({1, 4, 10, 12}, 15));
    conv.forward(random_tensor({1, 4, 10, 12}, 16));
  }
  conv.forward(random_tensor({1, 4, 10, 12}, 17));  // outside the scope: not counted
  ASSERT_EQ(stats.kinds.count("conv3x3"), 1u);
  EXPECT_EQ(stats.kinds.at("conv3x3").calls, 2);
  EXPECT_DOUBLE_EQ(stats.total_flop(), 2 * (2.0 * 6 * 4 * 9 * 10 * 12));
  EXPECT_GE(stats.total_seconds(), 0.0);
}

using model_tests::golden;

bool bit_identical(const Tensor& a, const Tensor& b) {
  return a.shape() == b.shape() &&
         std::equal(a.data(), a.data() + a.size(), b.data(),
                    [](float x, float y) { return std::memcmp(&x, &y, sizeof(float)) == 0; });
}

TEST(RunnerModel, SameThreadCountGivesBitIdenticalOutputAcrossCallsAndThreads) {
  const std::filesystem::path path = golden("hdcnet-smfm1-btmfm1-240x320.h5");
  ASSERT_TRUE(std::filesystem::exists(path)) << path;
  Model m = Model::load(path);
  m.set_threads(2);
  const auto g = read_tensor_group(path, "/golden");
  ForwardStats stats;
  const Tensor first = m.forward(g.at("rgb"), g.at("depth"), &stats);
  EXPECT_GT(stats.total_flop(), 0.0);
  for (const char* kind : {"conv3x3", "linear", "attention", "conv_transpose"})
    EXPECT_EQ(stats.kinds.count(kind), 1u) << kind;
  EXPECT_TRUE(bit_identical(m.forward(g.at("rgb"), g.at("depth")), first));

  // forward() is const and may run on several threads at once.
  std::vector<Tensor> results(3);
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < results.size(); ++i)
    threads.emplace_back([&, i] { results[i] = m.forward(g.at("rgb"), g.at("depth")); });
  for (std::thread& t : threads) t.join();
  for (const Tensor& r : results) EXPECT_TRUE(bit_identical(r, first));
}

}  // namespace
}  // namespace hdc::model
