// SPDX-License-Identifier: Apache-2.0
// One ball-joint clamp: the seed clamp of SolveIk (respect_joint_limits) and ClampToLimits give
// the same configuration, bit for bit, on ball (and free-joint rotation) limits: inside the box,
// outside it in one or all components, on its boundary, and near pi where the clamped vector
// must be pulled back within kMaxLimitedRotation.

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include "gtest/gtest.h"
#include "ik_test_util.h"
#include "kinematics/configuration.h"
#include "kinematics/ik/ik.h"
#include "kinematics/rotation.h"
#include "kinematics/skeleton.h"

namespace kin {
namespace {

constexpr double kInfinity() { return std::numeric_limits<double>::infinity(); }

// world -> joint (ball or free, rotation limits [lower, upper]^3 per component) -> tip at 1 m.
Skeleton OneJoint(JointType type, const Eigen::Vector3d& lower, const Eigen::Vector3d& upper) {
  Skeleton s;
  s.name = "one_joint";
  FrameSpec world;
  world.name = "world";
  FrameSpec joint;
  joint.name = "joint";
  joint.parent = "world";
  joint.type = type;
  if (type == JointType::kFree) {
    joint.lower = {-1, -1, -1, lower.x(), lower.y(), lower.z()};
    joint.upper = {1, 1, 1, upper.x(), upper.y(), upper.z()};
  } else {
    joint.lower = {lower.x(), lower.y(), lower.z()};
    joint.upper = {upper.x(), upper.y(), upper.z()};
  }
  FrameSpec tip;
  tip.name = "tip";
  tip.parent = "joint";
  tip.type = JointType::kFixed;
  tip.position = Eigen::Vector3d(0, 0, 1);
  s.frames = {world, joint, tip};
  return s;
}

struct ClampCase {
  std::string name;
  Eigen::Vector3d lower, upper;
  Eigen::Vector3d seed_rotation;  // rotation vector of the seed's quaternion
};

std::vector<ClampCase> Cases() {
  const Eigen::Vector3d diag = Eigen::Vector3d::Ones().normalized();
  const double a = kPi - 1e-8;  // a rotation nearly of pi about the diagonal
  const double corner = a / std::sqrt(3.0) - 1e-10;
  return {
      {"inside", {-0.5, -0.2, -0.7}, {0.5, 0.3, 0.1}, {0.1, 0.1, -0.3}},
      {"outside_one", {-0.5, -0.2, -0.7}, {0.5, 0.3, 0.1}, {0.9, 0.1, -0.3}},
      {"outside_all", {-0.5, -0.2, -0.7}, {0.5, 0.3, 0.1}, {-1.2, 0.8, 0.9}},
      {"on_boundary", {-0.5, -0.2, -0.7}, {0.5, 0.3, 0.1}, {0.5, -0.2, 0.1}},
      {"one_sided",
       {-kInfinity(), 0.0, -kInfinity()},
       {kInfinity(), kInfinity(), 0.2},
       {0.4, -0.4, 0.6}},
      {"near_pi_inside", {-3, -3, -3}, {3, 3, 3}, (kPi - 1e-7) * diag},
      {"near_pi_clamped", {-3, -3, -3}, {3, 3, 3}, (kPi - 1e-9) * Eigen::Vector3d::UnitX()},
      // Clamped per component the vector stays beyond kMaxLimitedRotation: pulled back.
      {"near_pi_pull_back", {-corner, -corner, -corner}, {corner, corner, corner}, a * diag},
  };
}

// The configuration after SolveIk's seed clamp: no iteration runs (max_iterations = 0), so the
// returned q is the clamped seed.
Eigen::VectorXd IkClampedSeed(const Model& model, const Eigen::VectorXd& seed) {
  IkWorkspace ws(model);
  IkRequest request;
  IkTarget target;
  target.frame = "tip";
  target.position = Eigen::Vector3d(0.3, 0.2, 0.5);
  request.targets = {target};
  request.seed = seed;
  request.max_iterations = 0;
  request.respect_joint_limits = true;
  absl::StatusOr<IkResult> r = SolveIk(model, ws, request);
  EXPECT_TRUE(r.ok()) << r.status();
  return r.ok() ? r->q : Eigen::VectorXd();
}

TEST(BallClampTest, IkSeedClampEqualsClampToLimits) {
  for (JointType type : {JointType::kBall, JointType::kFree}) {
    for (const ClampCase& c : Cases()) {
      SCOPED_TRACE(c.name + (type == JointType::kFree ? " (free)" : " (ball)"));
      auto model = iktest::Compile(OneJoint(type, c.lower, c.upper));
      ASSERT_NE(model, nullptr);
      Eigen::VectorXd seed = NeutralConfiguration(*model);
      const int at = type == JointType::kFree ? 3 : 0;
      if (type == JointType::kFree) seed.head<3>() << 0.2, -0.3, 0.4;
      StoreQuaternion(QuatExp(c.seed_rotation), seed.data() + at);
      Eigen::VectorXd want = seed;
      ClampToLimits(*model, want);
      const Eigen::VectorXd got = IkClampedSeed(*model, seed);
      ASSERT_EQ(got.size(), want.size());
      for (int k = 0; k < want.size(); ++k) EXPECT_EQ(got[k], want[k]) << "q[" << k << "]";
      // And the result is within the limits; when clamped, within kMaxLimitedRotation of zero.
      EXPECT_TRUE(WithinLimits(*model, got, 1e-12));
      if (got != seed) {
        EXPECT_LE(QuatLog(LoadQuaternion(got.data() + at)).norm(), kMaxLimitedRotation);
      }
    }
  }
}

}  // namespace
}  // namespace kin
