// SPDX-License-Identifier: Apache-2.0
// kin::SinCos (the FK hot loop's sine and cosine) against libm's std::sin / std::cos.

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "kinematics/sincos.h"

namespace kin {
namespace {

TEST(SinCosTest, MatchesLibmWithinTwoUlpsOfOneOnJointRanges) {
  std::mt19937_64 rng(20261212);
  std::uniform_real_distribution<double> wide(-1000.0, 1000.0), narrow(-7.0, 7.0);
  double worst = 0.0;
  for (int i = 0; i < 2000000; ++i) {
    const double x = i % 2 ? narrow(rng) : wide(rng);
    double s, c;
    SinCos(x, &s, &c);
    worst = std::max({worst, std::abs(s - std::sin(x)), std::abs(c - std::cos(x))});
  }
  EXPECT_LE(worst, 2.3e-16);
}

TEST(SinCosTest, QuadrantBoundariesAndSpecialValues) {
  for (int k = -64; k <= 64; ++k) {
    for (double eps : {-1e-12, 0.0, 1e-12}) {
      const double x = k * M_PI / 4 + eps;
      double s, c;
      SinCos(x, &s, &c);
      EXPECT_NEAR(s, std::sin(x), 2.3e-16) << x;
      EXPECT_NEAR(c, std::cos(x), 2.3e-16) << x;
    }
  }
  double s, c;
  SinCos(0.0, &s, &c);
  EXPECT_EQ(s, 0.0);
  EXPECT_EQ(c, 1.0);
  SinCos(1e7, &s, &c);  // beyond the reduction's range: libm
  EXPECT_EQ(s, std::sin(1e7));
  EXPECT_EQ(c, std::cos(1e7));
  SinCos(std::numeric_limits<double>::quiet_NaN(), &s, &c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
  SinCos(std::numeric_limits<double>::infinity(), &s, &c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
}

}  // namespace
}  // namespace kin
