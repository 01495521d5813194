// SPDX-License-Identifier: Apache-2.0
// File: tests/core/jacobian_fd_test.cc
//
// The Jacobian against central finite differences of forward kinematics on seeded random trees
// holding every joint type (fixed, revolute with axis-aligned and general axes, prismatic,
// ball, free, mimic). The perturbation is q (+) (+-h e_k) through kin::Integrate, so ball and
// free joints are differentiated along their tangent directions. Also J dq against the twist of
// a small FK difference along dq.

#include <cmath>
#include <limits>
#include <memory>
#include <ostream>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Core>

#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/jacobian.h"
#include "kinematics/model.h"
#include "kinematics/workspace.h"
#include "tests/core/random_skeleton.h"
#include "tests/core/test_support.h"

namespace kin {
namespace {

using ::kin::testing::RandomSkeleton;
using ::kin::testing::RandomSkeletonOptions;
using ::kin::testing::RotationLog;

// Central difference: error h^2/6 |f'''| + (rounding) eps |f| / h. With positions bounded by
// `scale` metres and joint rates bounded by `rate` (mimic multipliers), |f'''| <= rate^3 scale
// for the linear rows (rate^3 for the angular rows); we allow 8x the truncation bound and 16x
// the rounding bound.
constexpr double kStep = 1e-5;
double FdTolerance(double scale, double rate) {
  const double eps = std::numeric_limits<double>::epsilon();
  return 8.0 * kStep * kStep * std::pow(rate, 3) * scale + 16.0 * eps * scale / kStep;
}

double Scale(const Model& model, const Workspace& ws) {
  double s = 1.0;
  for (int i = 0; i < model.num_frames(); ++i) {
    s = std::max(s, ws.world_T_frame[i].translation.norm() + 1.0);
  }
  return s;
}

double MaxRate(const Model& model) {
  double r = 1.0;
  for (int i = 0; i < model.num_frames(); ++i) {
    if (model.mimic_leader[i] >= 0) r = std::max(r, 1.0 + std::abs(model.mimic_multiplier[i]));
  }
  return r;
}

struct TreeCase {
  uint64_t seed;
  int joints;
  bool limits;
};

void PrintTo(const TreeCase& c, std::ostream* os) {
  *os << "seed " << c.seed << ", " << c.joints << " joints" << (c.limits ? ", limits" : "");
}

class JacobianFdTest : public ::testing::TestWithParam<TreeCase> {};

TEST_P(JacobianFdTest, MatchesCentralDifferencesOfFk) {
  const TreeCase tc = GetParam();
  Rng rng(tc.seed);
  RandomSkeletonOptions opt;
  opt.with_limits = tc.limits;
  const Skeleton skeleton = RandomSkeleton(rng, tc.joints, opt);
  auto compiled = CompileSkeleton(skeleton);
  ASSERT_TRUE(compiled.ok()) << compiled.status();
  const Model& model = **compiled;
  // Every joint type is present in the sample trees (checked so that the test keeps its reach).
  int kinds[5] = {0, 0, 0, 0, 0}, mimics = 0, general = 0, aligned = 0;
  for (int i = 1; i < model.num_frames(); ++i) {
    kinds[static_cast<int>(model.joint_type[i])]++;
    if (model.mimic_leader[i] >= 0) ++mimics;
    if (model.joint_type[i] == JointType::kRevolute) {
      (model.axis_kind[i] == AxisKind::kGeneral ? general : aligned)++;
    }
  }
  for (int k = 0; k < 5; ++k) EXPECT_GT(kinds[k], 0) << "no joint of type " << k;
  EXPECT_GT(mimics, 0);
  EXPECT_GT(general, 0);
  EXPECT_GT(aligned, 0);

  Workspace ws(model);
  const int nv = model.nv, nf = model.num_frames();
  const double rate = MaxRate(model);
  Eigen::MatrixXd jac(6, nv), jac_internal(6, nv);
  Eigen::VectorXd q_plus(model.nq), q_minus(model.nq), dq(nv);
  for (int config = 0; config < 4; ++config) {
    const Eigen::VectorXd q = RandomConfiguration(model, rng);
    KIN_ASSERT_OK(ForwardKinematics(model, ws, q));
    const std::vector<Pose> at_q = ws.world_T_frame;
    const double tol = FdTolerance(Scale(model, ws), rate);
    // Poses at q (+) (+-h e_k) for every tangent direction k.
    std::vector<std::vector<Pose>> plus(nv), minus(nv);
    for (int k = 0; k < nv; ++k) {
      dq.setZero();
      dq[k] = kStep;
      Integrate(model, q, dq, q_plus);
      Integrate(model, q, -dq, q_minus);
      KIN_ASSERT_OK(ForwardKinematics(model, ws, q_plus));
      plus[k] = ws.world_T_frame;
      KIN_ASSERT_OK(ForwardKinematics(model, ws, q_minus));
      minus[k] = ws.world_T_frame;
    }
    for (int f = 0; f < nf; ++f) {
      const Eigen::Vector3d point(rng.Uniform(-0.5, 0.5), rng.Uniform(-0.5, 0.5),
                                  rng.Uniform(-0.5, 0.5));
      // World-frame finite-difference Jacobian of the point.
      Eigen::MatrixXd fd(6, nv);
      for (int k = 0; k < nv; ++k) {
        fd.block<3, 1>(0, k) = (plus[k][f].Act(point) - minus[k][f].Act(point)) / (2 * kStep);
        fd.block<3, 1>(3, k) =
            RotationLog(plus[k][f].rotation * minus[k][f].rotation.transpose()) / (2 * kStep);
      }
      KIN_ASSERT_OK(ComputeJacobian(model, ws, q, FrameIndex(f), point, kRootFrame, jac));
      EXPECT_LT(::kin::testing::MaxAbs(jac - fd), tol)
          << "seed " << tc.seed << " config " << config << " frame " << model.frame_names[f]
          << "\nours\n"
          << jac << "\nfd\n"
          << fd;
      // The internal hot path from the same poses gives the same matrix.
      KIN_ASSERT_OK(ForwardKinematics(model, ws, q));
      internal::JacobianFromPoses(model, ws, f, at_q[f].Act(point), jac_internal);
      EXPECT_LT(::kin::testing::MaxAbs(jac_internal - jac), 1e-12) << "frame " << f;

      // Expressed in another frame: velocities relative to the world, coordinates in the axes
      // of `e`: diag(R^T, R^T) J_world, R = world rotation of e at q.
      const int e = 1 + static_cast<int>(rng.Next() % static_cast<uint64_t>(nf - 1));
      KIN_ASSERT_OK(ComputeJacobian(model, ws, q, FrameIndex(f), point, FrameIndex(e), jac));
      Eigen::MatrixXd fd_e(6, nv);
      const Eigen::Matrix3d rt = at_q[e].rotation.transpose();
      fd_e.topRows<3>() = rt * fd.topRows<3>();
      fd_e.bottomRows<3>() = rt * fd.bottomRows<3>();
      EXPECT_LT(::kin::testing::MaxAbs(jac - fd_e), tol)
          << "seed " << tc.seed << " frame " << model.frame_names[f] << " expressed in "
          << model.frame_names[e];
    }
  }
}

TEST_P(JacobianFdTest, JacobianTimesDqIsTheTwistOfAnFkDifference) {
  const TreeCase tc = GetParam();
  Rng rng(tc.seed + 1000);
  RandomSkeletonOptions opt;
  opt.with_limits = tc.limits;
  auto compiled = CompileSkeleton(RandomSkeleton(rng, tc.joints, opt));
  ASSERT_TRUE(compiled.ok()) << compiled.status();
  const Model& model = **compiled;
  Workspace ws(model);
  Eigen::MatrixXd jac(6, model.nv);
  Eigen::VectorXd dq(model.nv), q_plus(model.nq), q_minus(model.nq);
  const double eps = 1e-5;  // size of each component of dq
  for (int config = 0; config < 4; ++config) {
    const Eigen::VectorXd q = RandomConfiguration(model, rng);
    for (int k = 0; k < model.nv; ++k) dq[k] = eps * rng.Uniform(-1, 1);
    Integrate(model, q, dq, q_plus);
    Integrate(model, q, -dq, q_minus);
    KIN_ASSERT_OK(ForwardKinematics(model, ws, q_plus));
    const std::vector<Pose> plus = ws.world_T_frame;
    KIN_ASSERT_OK(ForwardKinematics(model, ws, q_minus));
    const std::vector<Pose> minus = ws.world_T_frame;
    const double scale = Scale(model, ws);
    // Error O(|dq|^3): |dq|_1 <= nv eps.
    const double tol = 10.0 * std::pow(model.nv * eps * MaxRate(model), 3) * scale + 1e-12;
    for (int f = 0; f < model.num_frames(); ++f) {
      KIN_ASSERT_OK(
          ComputeJacobian(model, ws, q, FrameIndex(f), Eigen::Vector3d::Zero(), kRootFrame, jac));
      const Eigen::Matrix<double, 6, 1> twist = jac * dq;
      const Eigen::Vector3d dp = (plus[f].translation - minus[f].translation) / 2;
      const Eigen::Vector3d dw = RotationLog(plus[f].rotation * minus[f].rotation.transpose()) / 2;
      EXPECT_LT((twist.head<3>() - dp).norm(), tol) << "frame " << f;
      EXPECT_LT((twist.tail<3>() - dw).norm(), tol) << "frame " << f;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(RandomTrees, JacobianFdTest,
                         ::testing::Values(TreeCase{1, 30, true}, TreeCase{2, 30, false},
                                           TreeCase{3, 40, true}, TreeCase{4, 40, false},
                                           TreeCase{5, 60, true}, TreeCase{6, 25, true},
                                           TreeCase{7, 25, false}, TreeCase{8, 50, true}),
                         [](const ::testing::TestParamInfo<TreeCase>& info) {
                           return "seed" + std::to_string(info.param.seed) + "_joints" +
                                  std::to_string(info.param.joints);
                         });

}  // namespace
}  // namespace kin
