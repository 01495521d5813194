// SPDX-License-Identifier: Apache-2.0
// kinematics/rotation.h, the library's one home of rotation math: QuatExp / QuatLog against
// their closed forms (evaluated in long double) and round trips near 0 and near pi, RotationLog,
// WrapAngle, and RandomQuaternion (configuration.h), the one SO(3) sampler.

#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "kinematics/configuration.h"
#include "kinematics/rotation.h"

namespace kin {
namespace {

constexpr double kEps = 1e-15;  // relative accuracy asked of the maps

std::vector<Eigen::Vector3d> Axes() {
  return {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(),
          Eigen::Vector3d(1, 2, 3).normalized(), Eigen::Vector3d(-0.3, 0.9, -0.1).normalized()};
}

std::vector<double> Angles() { return {0.0, 1e-14, 1e-9, 1e-6, 1.0, kPi - 1e-9}; }

TEST(RotationTest, PiIsTheNearestDouble) {
  EXPECT_EQ(kPi, 3.141592653589793);
  EXPECT_EQ(kPi, static_cast<double>(3.14159265358979323846264338327950288L));
}

TEST(RotationTest, ExpMatchesClosedForm) {
  for (const Eigen::Vector3d& u : Axes()) {
    for (double angle : Angles()) {
      const Eigen::Vector3d w = angle * u;
      const Eigen::Quaterniond q = QuatExp(w);
      const long double half = 0.5L * static_cast<long double>(angle);
      const double want_w = static_cast<double>(std::cos(half));
      EXPECT_NEAR(q.w(), want_w, kEps) << angle;
      for (int k = 0; k < 3; ++k) {
        const double want = static_cast<double>(std::sin(half) * static_cast<long double>(u[k]));
        EXPECT_NEAR(q.vec()[k], want, kEps * std::max(std::abs(std::sin(half)), 1e-300L))
            << "angle " << angle << " k " << k;
      }
      EXPECT_NEAR(q.norm(), 1.0, 2e-16);
    }
  }
}

TEST(RotationTest, LogOfExpIsIdentityNearZeroAndNearPi) {
  for (const Eigen::Vector3d& u : Axes()) {
    for (double angle : Angles()) {
      const Eigen::Vector3d w = angle * u;
      const Eigen::Vector3d back = QuatLog(QuatExp(w));
      if (angle == 0.0) {
        EXPECT_EQ(back, Eigen::Vector3d::Zero());
        continue;
      }
      EXPECT_LE((back - w).norm(), 2 * kEps * angle)
          << "angle " << angle << " axis " << u.transpose();
    }
  }
}

TEST(RotationTest, LogMatchesClosedForm) {
  // q = (cos a/2, sin a/2 u) rounded from long double; log must give a u.
  for (const Eigen::Vector3d& u : Axes()) {
    for (double angle : Angles()) {
      const long double half = 0.5L * static_cast<long double>(angle);
      const Eigen::Quaterniond q(
          static_cast<double>(std::cos(half)), static_cast<double>(std::sin(half) * u.x()),
          static_cast<double>(std::sin(half) * u.y()), static_cast<double>(std::sin(half) * u.z()));
      const Eigen::Vector3d w = QuatLog(q);
      EXPECT_LE((w - angle * u).norm(), 2 * kEps * std::max(angle, 1e-300)) << angle;
      // -q is the same rotation: the same (shortest) rotation vector.
      const Eigen::Quaterniond minus(-q.w(), -q.x(), -q.y(), -q.z());
      EXPECT_LE((QuatLog(minus) - angle * u).norm(), 2 * kEps * std::max(angle, 1e-300));
    }
  }
}

TEST(RotationTest, LogTakesTheShortArcBeyondPi) {
  const Eigen::Vector3d u = Eigen::Vector3d(1, -2, 2).normalized();
  for (double beyond : {1e-9, 1e-6, 0.5}) {
    const Eigen::Vector3d back = QuatLog(QuatExp((kPi + beyond) * u));
    EXPECT_LE((back - (-(kPi - beyond)) * u).norm(), 4 * kEps * kPi) << beyond;
  }
}

TEST(RotationTest, RotationLogAgreesWithAngleAxis) {
  for (const Eigen::Vector3d& u : Axes()) {
    for (double angle : {1e-6, 0.3, 1.0, 2.5, kPi - 1e-6}) {
      const Eigen::Matrix3d r = Eigen::AngleAxisd(angle, u).toRotationMatrix();
      EXPECT_LE((RotationLog(r) - angle * u).norm(), 1e-13) << angle;
    }
  }
}

TEST(RotationTest, WrapAngleIntoMinusPiPi) {
  EXPECT_EQ(WrapAngle(0.0), 0.0);
  EXPECT_EQ(WrapAngle(1.0), 1.0);
  EXPECT_NEAR(WrapAngle(2 * kPi + 0.25), 0.25, 1e-15);
  EXPECT_NEAR(WrapAngle(-2 * kPi - 0.25), -0.25, 1e-15);
  EXPECT_NEAR(WrapAngle(3 * kPi - 0.1), kPi - 0.1, 1e-14);
  EXPECT_NEAR(WrapAngle(1e4 + 0.5), std::remainder(1e4 + 0.5, 2 * kPi), 0.0);
  for (double a = -50.0; a <= 50.0; a += 0.37) {
    const double w = WrapAngle(a);
    EXPECT_LE(std::abs(w), kPi);
    EXPECT_NEAR(std::remainder(a - w, 2 * kPi), 0.0, 1e-13) << a;
  }
}

TEST(RotationTest, RandomQuaternionIsUnitCanonicalAndSeeded) {
  Rng a(7), b(7);
  Eigen::Vector3d mean_axis_abs = Eigen::Vector3d::Zero();
  constexpr int kDraws = 20000;
  for (int i = 0; i < kDraws; ++i) {
    const Eigen::Quaterniond q = RandomQuaternion(a);
    const Eigen::Quaterniond r = RandomQuaternion(b);
    ASSERT_EQ(q.coeffs(), r.coeffs());
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    EXPECT_GE(q.w(), 0.0);
    mean_axis_abs += q.vec().cwiseAbs();
  }
  // Uniform on SO(3): E|x| = E|y| = E|z| = 4 / (3 pi) for a uniform unit quaternion.
  mean_axis_abs /= kDraws;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(mean_axis_abs[k], 4.0 / (3.0 * kPi), 0.01);
}

}  // namespace
}  // namespace kin
