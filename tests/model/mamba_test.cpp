// The selective-scan recurrence and the causal depthwise conv1d of the Mamba block on tiny
// sequences worked out by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/mamba.h"

namespace hdc::model {
namespace {

TEST(SelectiveScan, TwoStepsOneState) {
  // A = -1, D = 0.5; dt = (1, 0.5), B = (1, 2), C = (1, 3), x = (2, 4).
  // t0: h = 0 * e^-1 + 1 * 1 * 2 = 2;            y = 1 * 2 + 0.5 * 2 = 3
  // t1: h = 2 * e^-0.5 + 0.5 * 2 * 4 = 5.21306;  y = 3 * h + 0.5 * 4 = 17.63918
  Matrix x(2, 1), dt(2, 1), a(1, 1), b(2, 1), c(2, 1);
  x << 2, 4;
  dt << 1, 0.5;
  a << -1;
  b << 1, 2;
  c << 1, 3;
  Vector d(1);
  d << 0.5;
  Matrix y = selective_scan(x, dt, a, b, c, d);
  EXPECT_NEAR(y(0, 0), 3.0, 1e-6);
  EXPECT_NEAR(y(1, 0), 3 * (2 * std::exp(-0.5) + 4) + 2, 1e-5);
  EXPECT_NEAR(y(1, 0), 17.63918, 1e-4);
}

TEST(SelectiveScan, ChannelsAndStatesAreIndependent) {
  // Two channels with their own A rows, two states sharing B and C; D = 0.
  // Channel 0 (A = [0, -inf-ish]): state 0 accumulates dt * B0 * x, state 1 forgets.
  Matrix x(2, 2), dt(2, 2), a(2, 2), b(2, 2), c(2, 2);
  x << 1, 10, 1, 10;
  dt << 1, 1, 1, 1;
  a << 0, -50, -50, 0;
  b << 1, 1, 1, 1;
  c << 1, 0, 1, 0;  // read state 0 only
  Vector d = Vector::Zero(2);
  Matrix y = selective_scan(x, dt, a, b, c, d);
  EXPECT_NEAR(y(0, 0), 1, 1e-6);   // h0 = 1
  EXPECT_NEAR(y(1, 0), 2, 1e-6);   // h0 = e^0 * 1 + 1
  EXPECT_NEAR(y(0, 1), 10, 1e-6);  // channel 1, state 0: h = 10
  EXPECT_NEAR(y(1, 1), 10, 1e-4);  // e^-50 * 10 + 10
}

TEST(CausalConv1d, OnlyLooksBack) {
  // Kernel (1, 10, 100) over x = (1, 2, 3), bias 0.5: y_t = sum_k w_k x_{t-2+k}.
  Matrix x(3, 1), w(1, 3);
  x << 1, 2, 3;
  w << 1, 10, 100;
  Vector bias(1);
  bias << 0.5;
  Matrix y = causal_depthwise_conv1d(x, w, bias);
  EXPECT_FLOAT_EQ(y(0, 0), 100.5f);
  EXPECT_FLOAT_EQ(y(1, 0), 10 + 200 + 0.5f);
  EXPECT_FLOAT_EQ(y(2, 0), 1 + 20 + 300 + 0.5f);
}

}  // namespace
}  // namespace hdc::model
