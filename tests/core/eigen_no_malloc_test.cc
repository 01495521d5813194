// SPDX-License-Identifier: Apache-2.0
// File: tests/core/eigen_no_malloc_test.cc
//
// Eigen's own allocation check: this executable and the library sources it runs are compiled
// with EIGEN_RUNTIME_NO_MALLOC (see tests/core/CMakeLists.txt), and every eigen_assert is routed
// to a counter (eigen_malloc_hook.h). With Eigen::internal::set_is_malloc_allowed(false) around
// FK and Jacobian calls, any Eigen heap allocation inside them trips the assertion.

#include <atomic>
#include <cstdio>

#include <gtest/gtest.h>
#include <Eigen/Core>

#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/jacobian.h"
#include "kinematics/model.h"
#include "kinematics/samples.h"
#include "kinematics/workspace.h"
#include "tests/core/random_skeleton.h"

#ifndef EIGEN_RUNTIME_NO_MALLOC
#error "this test must be compiled with EIGEN_RUNTIME_NO_MALLOC"
#endif

namespace kin_test {
std::atomic<int> g_eigen_failures{0};
const char* g_last_expression = nullptr;
const char* g_last_file = nullptr;
int g_last_line = 0;
void EigenAssertFailed(const char* expression, const char* file, int line) {
  g_eigen_failures.fetch_add(1);
  g_last_expression = expression;
  g_last_file = file;
  g_last_line = line;
}
}  // namespace kin_test

namespace kin {
namespace {

struct NoMalloc {
  NoMalloc() { Eigen::internal::set_is_malloc_allowed(false); }
  ~NoMalloc() { Eigen::internal::set_is_malloc_allowed(true); }
};

void Check(const Model& model, uint64_t seed) {
  Workspace ws(model);
  Rng rng(seed);
  const Eigen::VectorXd q = RandomConfiguration(model, rng);
  const Eigen::VectorXd q2 = RandomConfiguration(model, rng);
  const Eigen::VectorXd dq = Eigen::VectorXd::Constant(model.nv, 0.01);
  Eigen::VectorXd q_out(model.nq), dq_out(model.nv);
  Eigen::MatrixXd jac(6, model.nv);
  Eigen::Matrix<double, 6, Eigen::Dynamic> jac6(6, model.nv);  // fixed-row storage
  const FrameIndex tip(model.num_frames() - 1), mid(model.num_frames() / 2);
  kin_test::g_eigen_failures.store(0);
  bool ok = true;
  {
    NoMalloc guard;
    ok &= ForwardKinematics(model, ws, q).ok();
    ok &= ComputeFramePose(model, ws, q2, tip, mid).ok();
    ok &= ComputeJacobian(model, ws, q, tip, Eigen::Vector3d(0.1, 0, 0), kRootFrame, jac).ok();
    ok &= ComputeJacobian(model, ws, q2, tip, Eigen::Vector3d::Zero(), mid, jac).ok();
    ok &= ComputeJacobian(model, ws, q2, mid, Eigen::Vector3d::Zero(), tip, jac6).ok();
    internal::ForwardKinematicsUnchecked(model, ws, q2.data());
    internal::JacobianFromPoses(model, ws, tip.value, Eigen::Vector3d(1, 2, 3), jac);
    Integrate(model, q, dq, q_out);
    Difference(model, q, q2, dq_out);
  }
  EXPECT_TRUE(ok);
  EXPECT_EQ(kin_test::g_eigen_failures.load(), 0)
      << model.skeleton.name << ": " << kin_test::g_last_expression << " at "
      << kin_test::g_last_file << ":" << kin_test::g_last_line;
}

TEST(EigenNoMallocTest, TheCheckIsActive) {
  kin_test::g_eigen_failures.store(0);
  {
    NoMalloc guard;
    Eigen::VectorXd v(100);  // a dynamic allocation: must trip the check
    v.setZero();
  }
  EXPECT_GT(kin_test::g_eigen_failures.load(), 0);
  kin_test::g_eigen_failures.store(0);
}

TEST(EigenNoMallocTest, SampleArms) {
  for (const Skeleton& s : {samples::PlanarTwoLink(), samples::Ur5Dh(), samples::Iiwa14Dh()}) {
    auto m = CompileSkeleton(s);
    ASSERT_TRUE(m.ok()) << m.status();
    Check(**m, 2);
  }
}

TEST(EigenNoMallocTest, RandomTreesWithEveryJointType) {
  for (uint64_t seed = 10; seed <= 13; ++seed) {
    Rng rng(seed);
    auto m = CompileSkeleton(::kin::testing::RandomSkeleton(rng, 100));
    ASSERT_TRUE(m.ok()) << m.status();
    Check(**m, seed);
  }
}

}  // namespace
}  // namespace kin
