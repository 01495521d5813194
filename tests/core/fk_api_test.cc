// SPDX-License-Identifier: Apache-2.0
// File: tests/core/fk_api_test.cc
//
// The FK entry points agree with each other and with poses composed here with Eigen: a pose in
// a chosen reference frame is reference_T_world * world_T_frame ("changer l'origine de la
// chaîne"); the batch call equals one call per configuration, for all frames or a subset;
// internal::JointMotion is the joint's own motion. ComputeFramePose and ComputeJacobian, which
// run FK on the frames' ancestors only, read nothing else from the workspace.

#include <limits>
#include <memory>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/jacobian.h"
#include "kinematics/model.h"
#include "kinematics/samples.h"
#include "kinematics/workspace.h"
#include "tests/core/random_skeleton.h"
#include "tests/core/test_support.h"

namespace kin {
namespace {

Eigen::Isometry3d Iso(const Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = p.rotation;
  t.translation() = p.translation;
  return t;
}

double Distance(const Pose& a, const Eigen::Isometry3d& b) {
  return std::max((a.rotation - b.linear()).cwiseAbs().maxCoeff(),
                  (a.translation - b.translation()).cwiseAbs().maxCoeff());
}

class FkApiTest : public ::testing::Test {
 protected:
  void SetUp() override {
    Rng rng(31);
    auto m = CompileSkeleton(::kin::testing::RandomSkeleton(rng, 30));
    ASSERT_TRUE(m.ok()) << m.status();
    model_ = *m;
  }
  std::shared_ptr<const Model> model_;
};

TEST_F(FkApiTest, PoseInAReferenceFrame) {
  const Model& m = *model_;
  Workspace ws(m);
  Rng rng(1);
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd q = RandomConfiguration(m, rng);
    KIN_ASSERT_OK(ForwardKinematics(m, ws, q));
    const std::vector<Pose> world = ws.world_T_frame;
    EXPECT_LT(Distance(world[0], Eigen::Isometry3d::Identity()), 0.0 + 1e-300);
    for (int f = 0; f < m.num_frames(); ++f) {
      // Each pose is its parent's times the rest placement times the joint motion.
      if (f > 0) {
        const Eigen::Isometry3d expected = Iso(world[m.parent[f]]) * Iso(m.parent_T_joint[f]) *
                                           Iso(internal::JointMotion(m, f, q.data()));
        EXPECT_LT(Distance(world[f], expected), 1e-12) << f;
      }
      const int r = (f * 7 + k) % m.num_frames();
      auto pose = ComputeFramePose(m, ws, q, FrameIndex(f), FrameIndex(r));
      ASSERT_TRUE(pose.ok()) << pose.status();
      EXPECT_LT(Distance(*pose, Iso(world[r]).inverse() * Iso(world[f])), 1e-12);
      auto self = ComputeFramePose(m, ws, q, FrameIndex(f), FrameIndex(f));
      ASSERT_TRUE(self.ok());
      EXPECT_LT(Distance(*self, Eigen::Isometry3d::Identity()), 1e-12);
    }
  }
}

// A workspace whose poses are all NaN (as if left from another computation) must not leak into
// the answers: ComputeFramePose and ComputeJacobian equal the full-FK reference on a random tree
// (30 joints of every kind, so most frames are not ancestors of a given one).
TEST_F(FkApiTest, AncestorOnlyFkReadsNoStalePose) {
  const Model& m = *model_;
  Workspace full(m), stale(m);
  Rng rng(5);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Eigen::MatrixXd jac_full(6, m.nv), jac_stale(6, m.nv);
  int checked_pairs = 0;
  for (int k = 0; k < 10; ++k) {
    const Eigen::VectorXd q = RandomConfiguration(m, rng);
    KIN_ASSERT_OK(ForwardKinematics(m, full, q));
    for (int f = 0; f < m.num_frames(); ++f) {
      const int r = (f * 11 + 3 * k) % m.num_frames();
      for (Pose& p : stale.world_T_frame) {
        p.rotation.setConstant(nan);
        p.translation.setConstant(nan);
      }
      auto pose = ComputeFramePose(m, stale, q, FrameIndex(f), FrameIndex(r));
      ASSERT_TRUE(pose.ok()) << pose.status();
      EXPECT_LT(Distance(*pose, Iso(full.world_T_frame[r]).inverse() * Iso(full.world_T_frame[f])),
                1e-12)
          << "frame " << f << " reference " << r;
      for (Pose& p : stale.world_T_frame) p.translation.setConstant(nan);
      const Eigen::Vector3d point(0.1, -0.2, 0.3);
      KIN_ASSERT_OK(ComputeJacobian(m, stale, q, FrameIndex(f), point, FrameIndex(r), jac_stale));
      // The reference: the same call on a workspace that holds the full FK of q.
      KIN_ASSERT_OK(ComputeJacobian(m, full, q, FrameIndex(f), point, FrameIndex(r), jac_full));
      ASSERT_TRUE(jac_stale.allFinite()) << "frame " << f;
      EXPECT_LT((jac_stale - jac_full).cwiseAbs().maxCoeff(), 1e-12) << "frame " << f;
      ++checked_pairs;
    }
  }
  EXPECT_EQ(checked_pairs, 10 * m.num_frames());
}

TEST_F(FkApiTest, BatchEqualsSingleCalls) {
  const Model& m = *model_;
  Workspace ws(m), ws_single(m);
  Rng rng(2);
  const int count = 9;
  Eigen::MatrixXd configs(m.nq, count);
  for (int k = 0; k < count; ++k) configs.col(k) = RandomConfiguration(m, rng);
  for (const FrameIndex reference : {kRootFrame, FrameIndex(5)}) {
    std::vector<Pose> all;
    KIN_ASSERT_OK(ForwardKinematicsBatch(m, ws, configs, {}, reference, &all));
    ASSERT_EQ(static_cast<int>(all.size()), count * m.num_frames());
    const std::vector<FrameIndex> subset = {FrameIndex(3), FrameIndex(m.num_frames() - 1),
                                            FrameIndex(0), FrameIndex(3)};
    std::vector<Pose> some;
    KIN_ASSERT_OK(ForwardKinematicsBatch(m, ws, configs, subset, reference, &some));
    ASSERT_EQ(some.size(), count * subset.size());
    for (int k = 0; k < count; ++k) {
      const Eigen::VectorXd q = configs.col(k);
      for (int f = 0; f < m.num_frames(); ++f) {
        auto single = ComputeFramePose(m, ws_single, q, FrameIndex(f), reference);
        ASSERT_TRUE(single.ok());
        EXPECT_LT(Distance(all[k * m.num_frames() + f], Iso(*single)), 1e-13);
      }
      for (size_t j = 0; j < subset.size(); ++j) {
        auto single = ComputeFramePose(m, ws_single, q, subset[j], reference);
        ASSERT_TRUE(single.ok());
        EXPECT_LT(Distance(some[k * subset.size() + j], Iso(*single)), 1e-13);
      }
    }
  }
  // An empty batch is fine and gives no poses.
  std::vector<Pose> none(3);
  KIN_ASSERT_OK(ForwardKinematicsBatch(m, ws, Eigen::MatrixXd(m.nq, 0), {}, kRootFrame, &none));
  EXPECT_TRUE(none.empty());
}

TEST(FkSampleTest, Ur5DhMatchesTheStandardDhProduct) {
  // Standard DH: A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i), UR's published parameters.
  const double d[6] = {0.089159, 0, 0, 0.10915, 0.09465, 0.0823};
  const double a[6] = {0, -0.425, -0.39225, 0, 0, 0};
  const double alpha[6] = {M_PI / 2, 0, 0, M_PI / 2, -M_PI / 2, 0};
  auto compiled = CompileSkeleton(samples::Ur5Dh());
  ASSERT_TRUE(compiled.ok()) << compiled.status();
  const Model& m = **compiled;
  ASSERT_EQ(m.nv, 6);
  auto tool = m.FindFrame("tool0");
  ASSERT_TRUE(tool.ok()) << tool.status();
  Workspace ws(m);
  Rng rng(8);
  for (int k = 0; k < 100; ++k) {
    const Eigen::VectorXd q = RandomConfiguration(m, rng);
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    for (int i = 0; i < 6; ++i) {
      const double theta = q[m.idx_q[m.actuated_frames[i]]];
      t = t * Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()) *
          Eigen::Translation3d(a[i], 0, d[i]) *
          Eigen::AngleAxisd(alpha[i], Eigen::Vector3d::UnitX());
    }
    auto pose = ComputeFramePose(m, ws, q, *tool);
    ASSERT_TRUE(pose.ok());
    EXPECT_LT(Distance(*pose, t), 1e-12) << q.transpose();
  }
}

}  // namespace
}  // namespace kin
