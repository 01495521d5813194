// SPDX-License-Identifier: Apache-2.0
// Interpolation of keyframed configurations: slerp keeps unit norm, hits the keys and turns at
// constant angular speed; the cubic passes through the keys with continuous velocity; squad is
// smooth at the keys; velocities agree with finite differences; limits are reported / clamped.

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "kinematics/configuration.h"
#include "kinematics/interpolation.h"
#include "kinematics/model.h"
#include "kinematics/rotation.h"

namespace kin {
namespace {

using ::testing::HasSubstr;

// A frame whose joint of `type` moves it relative to `parent`, with optional limits.
FrameSpec Joint(const char* name, const char* parent, JointType type,
                std::vector<double> lower = {}, std::vector<double> upper = {}) {
  FrameSpec f;
  f.name = name;
  f.parent = parent;
  f.type = type;
  f.lower = std::move(lower);
  f.upper = std::move(upper);
  return f;
}

// Root frame followed by `joints`.
Skeleton SkeletonOf(const char* name, std::vector<FrameSpec> joints) {
  Skeleton s;
  s.name = name;
  FrameSpec root;
  root.name = "root";
  s.frames.push_back(root);
  for (FrameSpec& f : joints) s.frames.push_back(std::move(f));
  return s;
}

// root -> revolute (limits +-1) -> prismatic -> ball -> free
std::shared_ptr<const Model> MixedModel() {
  FrameSpec pri = Joint("pri", "rev", JointType::kPrismatic);
  pri.axis = Eigen::Vector3d(1, 1, 0);
  return *CompileSkeleton(SkeletonOf(
      "mixed", {Joint("rev", "root", JointType::kRevolute, {-1.0}, {1.0}), pri,
                Joint("ball", "pri", JointType::kBall), Joint("free", "ball", JointType::kFree)}));
}

// Keys at random configurations; times uniformly spaced or random.
std::vector<Keyframe> RandomKeys(const Model& model, int n, uint64_t seed, bool uniform = false) {
  Rng rng(seed);
  std::vector<Keyframe> keys;
  double t = 0.0;
  for (int k = 0; k < n; ++k) {
    keys.push_back({t, RandomConfiguration(model, rng)});
    t += uniform ? 0.7 : 0.2 + rng.Uniform01();
  }
  return keys;
}

Eigen::Quaterniond QuatAt(const Eigen::VectorXd& q, int iq) {
  return Eigen::Quaterniond(q[iq], q[iq + 1], q[iq + 2], q[iq + 3]);
}

class InterpolationTest
    : public ::testing::TestWithParam<std::pair<ScalarInterpolation, RotationInterpolation>> {
 protected:
  std::shared_ptr<const Model> model_ = MixedModel();
};

TEST_P(InterpolationTest, HitsTheKeysWithUnitQuaternions) {
  const Model& m = *model_;
  const auto keys = RandomKeys(m, 5, 11);
  std::vector<double> times;
  for (const auto& k : keys) times.push_back(k.time);
  InterpolationOptions opt;
  opt.scalar = GetParam().first;
  opt.rotation = GetParam().second;
  auto traj = InterpolateKeyframes(m, keys, times, opt);
  ASSERT_TRUE(traj.ok()) << traj.status();
  for (size_t k = 0; k < keys.size(); ++k) {
    Eigen::VectorXd diff(m.nv);
    Difference(m, keys[k].q, traj->positions.col(k), diff);
    EXPECT_LT(diff.norm(), 1e-9) << "key " << k;
  }
  auto dense =
      InterpolateKeyframes(m, keys, *SampleTimes(keys.front().time, keys.back().time, 200.0), opt);
  ASSERT_TRUE(dense.ok());
  for (int i = 0; i < dense->positions.cols(); ++i) {
    EXPECT_NEAR(QuatAt(dense->positions.col(i), 2).norm(), 1.0, 1e-12);
    EXPECT_NEAR(QuatAt(dense->positions.col(i), 9).norm(), 1.0, 1e-12);
  }
}

TEST_P(InterpolationTest, VelocitiesMatchFiniteDifferencesAndAreContinuousAtKeys) {
  const Model& m = *model_;
  // Squad is C1 only for evenly spaced keys (Shoemake's control points assume it).
  const auto keys = RandomKeys(m, 4, 12, GetParam().second == RotationInterpolation::kSquad);
  InterpolationOptions opt;
  opt.scalar = GetParam().first;
  opt.rotation = GetParam().second;
  const double h = 1e-6;
  // Finite differences inside segments.
  std::vector<double> times;
  for (size_t k = 0; k + 1 < keys.size(); ++k) {
    const double mid = 0.37 * keys[k].time + 0.63 * keys[k + 1].time;
    times.insert(times.end(), {mid - h, mid, mid + h});
  }
  auto traj = InterpolateKeyframes(m, keys, times, opt);
  ASSERT_TRUE(traj.ok()) << traj.status();
  for (size_t i = 0; i < times.size(); i += 3) {
    Eigen::VectorXd dq(m.nv);
    Difference(m, traj->positions.col(i), traj->positions.col(i + 2), dq);
    const Eigen::VectorXd fd = dq / (2 * h);
    EXPECT_LT((fd - traj->velocities.col(i + 1)).norm(), 1e-4 * (1 + fd.norm())) << "sample " << i;
  }
  // Continuity at interior keys: velocity on each side of the key.
  const bool c1_scalar = opt.scalar == ScalarInterpolation::kCubic;
  const bool c1_rotation = opt.rotation == RotationInterpolation::kSquad;
  for (size_t k = 1; k + 1 < keys.size(); ++k) {
    const double e = 1e-7;
    auto around =
        InterpolateKeyframes(m, keys, std::vector<double>{keys[k].time - e, keys[k].time + e}, opt);
    ASSERT_TRUE(around.ok());
    const Eigen::VectorXd vl = around->velocities.col(0), vr = around->velocities.col(1);
    // Scalar DOFs: rev (0), pri (1), free position (5..7). Rotations: ball (2..4), free (8..10).
    for (int d : {0, 1, 5, 6, 7}) {
      if (c1_scalar) {
        EXPECT_NEAR(vl[d], vr[d], 1e-5) << "dof " << d << " key " << k;
      }
    }
    if (c1_rotation) {
      // Squad is C1 in the angular velocity expressed in the world: local velocities at the
      // same point coincide since the rotation is continuous.
      EXPECT_LT((vl.segment<3>(2) - vr.segment<3>(2)).norm(), 1e-3 * (1 + vl.segment<3>(2).norm()));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Modes, InterpolationTest,
    ::testing::Values(std::make_pair(ScalarInterpolation::kLinear, RotationInterpolation::kSlerp),
                      std::make_pair(ScalarInterpolation::kCubic, RotationInterpolation::kSlerp),
                      std::make_pair(ScalarInterpolation::kCubic, RotationInterpolation::kSquad)));

TEST(SlerpTest, ConstantAngularSpeedAlongTheShortestArc) {
  auto model = MixedModel();
  const Model& m = *model;
  Eigen::VectorXd q0 = NeutralConfiguration(m), q1 = q0;
  // A key pair whose quaternions sit in opposite hemispheres: slerp must take the short way.
  const Eigen::Quaterniond r1 = QuatExp(Eigen::Vector3d(0.3, -1.2, 0.5));
  q1.segment<4>(2) << -r1.w(), -r1.x(), -r1.y(), -r1.z();
  auto traj = InterpolateKeyframes(m, {{0.0, q0}, {2.0, q1}}, *SampleTimes(0.0, 2.0, 50.0), {});
  ASSERT_TRUE(traj.ok()) << traj.status();
  const double total = QuatLog(r1).norm();
  for (int i = 0; i < traj->positions.cols(); ++i) {
    const double t = traj->times[i];
    const Eigen::Quaterniond qi = QuatAt(traj->positions.col(i), 2);
    EXPECT_NEAR(qi.angularDistance(Eigen::Quaterniond::Identity()), total * t / 2.0, 1e-9);
    EXPECT_NEAR(traj->velocities.col(i).segment<3>(2).norm(), total / 2.0, 1e-9);
  }
}

TEST(CubicTest, NaturalSplineOvershootIsReportedAndClamped) {
  auto model = MixedModel();
  const Model& m = *model;
  std::vector<Keyframe> keys;
  for (double v : {0.0, 0.95, 0.95, 0.0}) {
    Eigen::VectorXd q = NeutralConfiguration(m);
    q[0] = v;
    keys.push_back({static_cast<double>(keys.size()), q});
  }
  InterpolationOptions opt;
  opt.scalar = ScalarInterpolation::kCubic;
  auto times = *SampleTimes(0, 3, 100);
  auto traj = InterpolateKeyframes(m, keys, times, opt);
  ASSERT_TRUE(traj.ok());
  EXPECT_GT(traj->limit_violations, 0);
  EXPECT_THAT(traj->first_violation, HasSubstr("rev"));
  EXPECT_GT(traj->positions.row(0).maxCoeff(), 1.0);
  opt.clamp_to_limits = true;
  auto clamped = InterpolateKeyframes(m, keys, times, opt);
  ASSERT_TRUE(clamped.ok());
  EXPECT_EQ(clamped->limit_violations, traj->limit_violations);
  EXPECT_LE(clamped->positions.row(0).maxCoeff(), 1.0);
}

// Ball and free limits are boxes on the rotation vector (and, for free joints, on the position):
// a slerp from identity to a 1 rad turn about z leaves the box [-0.5, 0.5]^3 once its angle
// (t rad, closed form) passes 0.5; a free joint's x sliding from 0 to 2 leaves [-1, 1] past 1.
TEST(LimitsTest, BallAndFreeViolationsAreCountedNamedAndClamped) {
  auto compiled = CompileSkeleton(SkeletonOf(
      "ball_free",
      {Joint("ball", "root", JointType::kBall, {-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}),
       Joint("free", "ball", JointType::kFree, {-1, -1, -1, -3, -3, -3}, {1, 1, 1, 3, 3, 3})}));
  ASSERT_TRUE(compiled.ok()) << compiled.status();
  const Model& m = **compiled;
  Eigen::VectorXd q0 = NeutralConfiguration(m), q1 = q0;
  const Eigen::Quaterniond turn = QuatExp(Eigen::Vector3d(0, 0, 1.0));
  q1.segment<4>(0) << turn.w(), turn.x(), turn.y(), turn.z();
  q1[4] = 2.0;  // free position x
  const std::vector<double> times = {0.0, 0.25, 0.45, 0.55, 0.75, 1.0};
  auto traj = InterpolateKeyframes(m, {{0.0, q0}, {1.0, q1}}, times, {});
  ASSERT_TRUE(traj.ok()) << traj.status();
  // Rotation vector z = t: outside at 0.55, 0.75, 1.0. Position x = 2 t: outside at the same.
  EXPECT_EQ(traj->limit_violations, 6);
  EXPECT_THAT(traj->first_violation, HasSubstr("joint 'ball' rotation vector[2] = 0.55"));
  EXPECT_THAT(traj->first_violation, HasSubstr("at t = 0.55 s is outside [-0.5, 0.5]"));
  for (size_t i = 0; i < times.size(); ++i) {
    EXPECT_EQ(WithinLimits(m, traj->positions.col(i)), times[i] < 0.5) << times[i];
  }
  InterpolationOptions clamp;
  clamp.clamp_to_limits = true;
  auto clamped = InterpolateKeyframes(m, {{0.0, q0}, {1.0, q1}}, times, clamp);
  ASSERT_TRUE(clamped.ok());
  EXPECT_EQ(clamped->limit_violations, 6);
  for (size_t i = 0; i < times.size(); ++i) {
    EXPECT_TRUE(WithinLimits(m, clamped->positions.col(i), 1e-9)) << times[i];
    const Eigen::Vector3d w = QuatLog(QuatAt(clamped->positions.col(i), 0));
    EXPECT_NEAR(w.z(), std::min(times[i], 0.5), 1e-9) << times[i];
    EXPECT_NEAR(clamped->positions(4, i), std::min(2.0 * times[i], 1.0), 1e-12) << times[i];
  }
  // The free joint alone: its position is named as such.
  Eigen::VectorXd q2 = q0;
  q2[4] = 2.0;
  auto free_only = InterpolateKeyframes(m, {{0.0, q0}, {1.0, q2}}, {1.0}, {});
  ASSERT_TRUE(free_only.ok());
  EXPECT_EQ(free_only->limit_violations, 1);
  EXPECT_THAT(free_only->first_violation, HasSubstr("joint 'free' position[0] = 2 at t = 1 s"));
}

TEST(InterpolationErrorsTest, NameTheField) {
  auto model = MixedModel();
  const Model& m = *model;
  const Eigen::VectorXd q = NeutralConfiguration(m);
  auto s = InterpolateKeyframes(m, {{0.0, q}, {0.0, q}}, {0.0}, {});
  EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.status().message()), HasSubstr("keyframes[1].time"));
  s = InterpolateKeyframes(m, {{0.0, q}, {1.0, q}}, {1.5}, {});
  EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.status().message()), HasSubstr("times[0]"));
  Eigen::VectorXd bad = q;
  bad[2] = 2.0;
  s = InterpolateKeyframes(m, {{0.0, q}, {1.0, bad}}, {0.5}, {});
  EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.status().message()), HasSubstr("keyframes[1]"));
  EXPECT_EQ(SampleTimes(0, 1, -5).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(SampleTimes(0, 1e6, 1e6).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace kin
