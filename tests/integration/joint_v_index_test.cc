// SPDX-License-Identifier: Apache-2.0
// File: tests/integration/joint_v_index_test.cc
//
// SkeletonInfo.joint_v_index through the client against the real server, on a skeleton with a
// ball joint (nq = 7 != nv = 6): each joint's v index is its column in the Jacobian. Checked
// against an independent reference: the tip's velocity from central finite differences of FK
// in the joint's q value (scalar joints), and the ball frame's world axes (the ball's three
// columns carry local angular velocities).

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "kinematics/client.h"
#include "tests/support/server_process.h"

namespace kin {
namespace {

namespace v1 = ::kinematics::v1;

v1::Frame* AddFrame(v1::Skeleton* s, const std::string& name, const std::string& parent,
                    v1::JointType type, double x, double y, double z) {
  v1::Frame* f = s->add_frames();
  f->set_name(name);
  f->set_parent(parent);
  f->set_type(type);
  f->mutable_position()->set_x(x);
  f->mutable_position()->set_y(y);
  f->mutable_position()->set_z(z);
  return f;
}

// base -(hip, revolute z)- thigh -(knee, ball)- shin -(slide, prismatic x)- foot
//   -(ankle, revolute y)- toe -(fixed)- tip
v1::Skeleton BallSkeleton() {
  v1::Skeleton s;
  s.set_name("ball_chain");
  AddFrame(&s, "base", "", v1::JOINT_TYPE_FIXED, 0, 0, 0);
  AddFrame(&s, "thigh", "base", v1::JOINT_TYPE_REVOLUTE, 0, 0, 0.1);
  AddFrame(&s, "shin", "thigh", v1::JOINT_TYPE_BALL, 0.3, 0, 0);
  AddFrame(&s, "foot", "shin", v1::JOINT_TYPE_PRISMATIC, 0.2, 0.1, 0)->mutable_axis()->set_x(1);
  AddFrame(&s, "toe", "foot", v1::JOINT_TYPE_REVOLUTE, 0, 0, -0.25)->mutable_axis()->set_y(1);
  AddFrame(&s, "tip", "toe", v1::JOINT_TYPE_FIXED, 0.1, 0, 0);
  return s;
}

class JointVIndexTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(server_.ok()) << "kinematics-server did not start";
    client_ = std::make_unique<client::KinematicsClient>(server_.address());
  }
  // World position (x, y, z) of `frame` at q.
  std::vector<double> Position(const std::string& id, const std::vector<double>& q,
                               const std::string& frame) {
    auto r = client_->ForwardKinematics(id, q, {frame});
    EXPECT_TRUE(r.ok()) << r.status();
    if (!r.ok()) return {0, 0, 0};
    return {r->poses(0), r->poses(1), r->poses(2)};
  }
  testing::ServerProcess server_{std::vector<std::string>{"--log_errors=false"}};
  std::unique_ptr<client::KinematicsClient> client_;
};

TEST_F(JointVIndexTest, VIndexIsTheJacobianColumnAfterABallJoint) {
  auto reg = client_->RegisterSkeleton(BallSkeleton());
  ASSERT_TRUE(reg.ok()) << reg.status();
  const v1::SkeletonInfo& info = reg->info();
  ASSERT_EQ(info.nq(), 7);
  ASSERT_EQ(info.nv(), 6);
  ASSERT_EQ(info.joint_names_size(), 4);
  ASSERT_EQ(info.joint_v_index_size(), info.joint_names_size());
  std::map<std::string, int> qi, vi;
  for (int j = 0; j < info.joint_names_size(); ++j) {
    qi[info.joint_names(j)] = info.joint_q_index(j);
    vi[info.joint_names(j)] = info.joint_v_index(j);
  }
  // Configuration order: thigh 1 value, shin 4 (quaternion), foot 1, toe 1; tangent order:
  // 1, 3, 1, 1.
  EXPECT_EQ(qi["thigh"], 0);
  EXPECT_EQ(vi["thigh"], 0);
  EXPECT_EQ(qi["shin"], 1);
  EXPECT_EQ(vi["shin"], 1);
  EXPECT_EQ(qi["foot"], 5);
  EXPECT_EQ(vi["foot"], 4);
  EXPECT_EQ(qi["toe"], 6);
  EXPECT_EQ(vi["toe"], 5);

  // A general configuration: the ball rotated about a skew axis.
  const double h = std::sin(0.35), n = std::sqrt(3.0);
  std::vector<double> q = {0.4, std::cos(0.35), h / n, -h / n, h / n, 0.07, -0.6};
  const std::string& id = info.skeleton_id();
  auto jac = client_->ComputeJacobian(id, q, "tip");
  ASSERT_TRUE(jac.ok()) << jac.status();
  ASSERT_EQ(jac->rows(), 6);
  ASSERT_EQ(jac->cols(), info.nv());
  auto J = [&](int row, int col) { return jac->jacobian(row * jac->cols() + col); };

  // Scalar joints: the linear rows of column v = d(tip position) / d q[q index].
  constexpr double kStep = 1e-6;
  for (const std::string name : {"thigh", "foot", "toe"}) {
    std::vector<double> plus = q, minus = q;
    plus[qi[name]] += kStep;
    minus[qi[name]] -= kStep;
    const std::vector<double> a = Position(id, plus, "tip"), b = Position(id, minus, "tip");
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(J(k, vi[name]), (a[k] - b[k]) / (2 * kStep), 1e-7)
          << name << " row " << k << " column " << vi[name];
    }
  }
  // The ball's 3 columns: angular rows = the shin frame's world axes (local angular velocity).
  v1::ForwardKinematicsRequest matrix_request;
  matrix_request.set_skeleton_id(id);
  matrix_request.mutable_configurations()->Assign(q.begin(), q.end());
  matrix_request.add_frames("shin");
  matrix_request.set_layout(v1::POSE_LAYOUT_MATRIX_4X4);
  auto m = client_->ForwardKinematics(matrix_request);
  ASSERT_TRUE(m.ok()) << m.status();
  ASSERT_EQ(m->pose_size(), 16);
  for (int axis = 0; axis < 3; ++axis) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(J(3 + k, vi["shin"] + axis), m->poses(4 * k + axis), 1e-12)
          << "ball axis " << axis << " row " << k;
    }
  }
}

TEST_F(JointVIndexTest, VIndexEqualsQIndexWithoutBallOrFreeJoints) {
  v1::Skeleton s = BallSkeleton();
  s.mutable_frames(2)->set_type(v1::JOINT_TYPE_REVOLUTE);
  auto reg = client_->RegisterSkeleton(s);
  ASSERT_TRUE(reg.ok()) << reg.status();
  ASSERT_EQ(reg->info().nq(), reg->info().nv());
  ASSERT_EQ(reg->info().joint_v_index_size(), reg->info().joint_q_index_size());
  for (int j = 0; j < reg->info().joint_q_index_size(); ++j) {
    EXPECT_EQ(reg->info().joint_v_index(j), reg->info().joint_q_index(j));
  }
}

}  // namespace
}  // namespace kin
