// SPDX-License-Identifier: Apache-2.0
// File: tests/core/lecture_test.cc
//
// The lecture's closed forms (reference/lecture-kinematics-fr.txt): the planar 2-link and
// 3-link arms ("Bras 2D – calcul de J"), and the two "Calcul de J – Exercice" arms, written
// literally. Every expected value is computed here from the lecture's formulas, independently
// of the library.

#include <cmath>
#include <memory>

#include <gtest/gtest.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/jacobian.h"
#include "kinematics/model.h"
#include "kinematics/samples.h"
#include "kinematics/skeleton.h"
#include "kinematics/workspace.h"
#include "tests/core/test_support.h"

namespace kin {
namespace {

using ::kin::testing::MaxAbs;
using ::kin::testing::Rx;
using ::kin::testing::Ry;
using ::kin::testing::Rz;
using Vec3 = Eigen::Vector3d;

constexpr double kTol = 1e-12;

std::shared_ptr<const Model> Compile(const Skeleton& s) {
  auto model = CompileSkeleton(s);
  EXPECT_TRUE(model.ok()) << model.status();
  return model.ok() ? *model : nullptr;
}

int Q(const Model& m, const char* joint) {
  auto f = m.FindJoint(joint);
  EXPECT_TRUE(f.ok()) << f.status();
  return m.idx_q[f->value];
}
int V(const Model& m, const char* joint) {
  auto f = m.FindJoint(joint);
  EXPECT_TRUE(f.ok()) << f.status();
  return m.idx_v[f->value];
}
FrameIndex F(const Model& m, const char* frame) {
  auto f = m.FindFrame(frame);
  EXPECT_TRUE(f.ok()) << f.status();
  return *f;
}

// ---------------------------------------------------------------------------------------------
// Bras 2D: p_x = l1 cos t1 + l2 cos(t1 + t2), p_y = l1 sin t1 + l2 sin(t1 + t2), and
// J = [-l1 s1 - l2 s12, -l2 s12; l1 c1 + l2 c12, l2 c12].

TEST(PlanarTwoLinkTest, ForwardKinematicsAndJacobianMatchLectureOverAGrid) {
  const double l1 = 1.3, l2 = 0.7;
  auto model = Compile(samples::PlanarTwoLink(l1, l2));
  ASSERT_NE(model, nullptr);
  ASSERT_EQ(model->nq, 2);
  ASSERT_EQ(model->nv, 2);
  Workspace ws(*model);
  const int q1 = Q(*model, "theta1"), q2 = Q(*model, "theta2");
  const int v1 = V(*model, "theta1"), v2 = V(*model, "theta2");
  const FrameIndex tip = F(*model, "tip");
  Eigen::MatrixXd jac(6, 2);
  int count = 0;
  for (int i = -12; i <= 12; ++i) {
    for (int k = -12; k <= 12; ++k) {
      const double t1 = i * M_PI / 12, t2 = k * M_PI / 12;
      Eigen::VectorXd q(2);
      q[q1] = t1;
      q[q2] = t2;
      const double px = l1 * std::cos(t1) + l2 * std::cos(t1 + t2);
      const double py = l1 * std::sin(t1) + l2 * std::sin(t1 + t2);
      auto pose = ComputeFramePose(*model, ws, q, tip);
      ASSERT_TRUE(pose.ok()) << pose.status();
      EXPECT_NEAR(pose->translation.x(), px, kTol) << t1 << " " << t2;
      EXPECT_NEAR(pose->translation.y(), py, kTol) << t1 << " " << t2;
      EXPECT_NEAR(pose->translation.z(), 0.0, kTol);
      // Planar: the tip turns about z by t1 + t2.
      EXPECT_LT(MaxAbs(pose->rotation - Rz(t1 + t2)), kTol) << t1 << " " << t2;

      KIN_ASSERT_OK(ComputeJacobian(*model, ws, q, tip, Vec3::Zero(), kRootFrame, jac));
      Eigen::Matrix2d expected;
      expected << -l1 * std::sin(t1) - l2 * std::sin(t1 + t2), -l2 * std::sin(t1 + t2),
          l1 * std::cos(t1) + l2 * std::cos(t1 + t2), l2 * std::cos(t1 + t2);
      Eigen::Matrix2d got;
      got << jac(0, v1), jac(0, v2), jac(1, v1), jac(1, v2);
      EXPECT_LT(MaxAbs(got - expected), kTol) << t1 << " " << t2 << "\n" << got;
      // No motion out of the plane; angular velocity z per joint.
      EXPECT_NEAR(jac(2, v1), 0.0, kTol);
      EXPECT_NEAR(jac(2, v2), 0.0, kTol);
      Eigen::Matrix<double, 3, 2> ang;
      ang << jac.block<3, 1>(3, v1), jac.block<3, 1>(3, v2);
      Eigen::Matrix<double, 3, 2> expected_ang;
      expected_ang << 0, 0, 0, 0, 1, 1;
      EXPECT_LT(MaxAbs(ang - expected_ang), kTol);
      // The lecture's inverse: J^-1 = 1/(l1 l2 sin t2) [l2 c12, l2 s12; -l1 c1 - l2 c12,
      // -l1 s1 - l2 s12], away from the singular t2 = 0, pi.
      if (std::abs(std::sin(t2)) > 0.1) {
        Eigen::Matrix2d inv;
        inv << l2 * std::cos(t1 + t2), l2 * std::sin(t1 + t2),
            -l1 * std::cos(t1) - l2 * std::cos(t1 + t2),
            -l1 * std::sin(t1) - l2 * std::sin(t1 + t2);
        inv /= l1 * l2 * std::sin(t2);
        EXPECT_LT(MaxAbs(inv * got - Eigen::Matrix2d::Identity()), 1e-10);
      }
      ++count;
    }
  }
  EXPECT_EQ(count, 625);
}

TEST(PlanarThreeLinkTest, ForwardKinematicsAndJacobianMatchClosedForm) {
  const double l[3] = {1.0, 0.8, 0.5};
  auto model = Compile(samples::PlanarThreeLink(l[0], l[1], l[2]));
  ASSERT_NE(model, nullptr);
  ASSERT_EQ(model->nv, 3);
  Workspace ws(*model);
  const char* names[3] = {"theta1", "theta2", "theta3"};
  const FrameIndex tip = F(*model, "tip");
  Eigen::MatrixXd jac(6, 3);
  for (int a = -6; a <= 6; ++a) {
    for (int b = -6; b <= 6; ++b) {
      for (int c = -6; c <= 6; ++c) {
        const double t[3] = {a * M_PI / 6, b * M_PI / 6 + 0.1, c * M_PI / 6 - 0.2};
        Eigen::VectorXd q(3);
        for (int j = 0; j < 3; ++j) q[Q(*model, names[j])] = t[j];
        // cumulative angles s_j = t1 + ... + tj
        const double s[3] = {t[0], t[0] + t[1], t[0] + t[1] + t[2]};
        double px = 0, py = 0;
        for (int j = 0; j < 3; ++j) {
          px += l[j] * std::cos(s[j]);
          py += l[j] * std::sin(s[j]);
        }
        auto pose = ComputeFramePose(*model, ws, q, tip);
        ASSERT_TRUE(pose.ok()) << pose.status();
        EXPECT_NEAR(pose->translation.x(), px, kTol);
        EXPECT_NEAR(pose->translation.y(), py, kTol);
        EXPECT_NEAR(pose->translation.z(), 0.0, kTol);
        EXPECT_LT(MaxAbs(pose->rotation - Rz(s[2])), kTol);
        KIN_ASSERT_OK(ComputeJacobian(*model, ws, q, tip, Vec3::Zero(), kRootFrame, jac));
        for (int k = 0; k < 3; ++k) {
          // d p / d t_k = sum_{j >= k} l_j (-sin s_j, cos s_j)
          double dx = 0, dy = 0;
          for (int j = k; j < 3; ++j) {
            dx -= l[j] * std::sin(s[j]);
            dy += l[j] * std::cos(s[j]);
          }
          const int v = V(*model, names[k]);
          EXPECT_NEAR(jac(0, v), dx, kTol);
          EXPECT_NEAR(jac(1, v), dy, kTol);
          EXPECT_NEAR(jac(2, v), 0.0, kTol);
          EXPECT_LT(MaxAbs(jac.block<3, 1>(3, v) - Vec3::UnitZ()), kTol);
        }
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Exercice 1: A1, A2, A4, A5 pins about z, A3 prismatic of axis a3; P1 = 0, E the target.
// J = [z x E, z x (E - P2), a3/|a3|, z x (E - P4), z x (E - P5); z, z, 0, z, z].

FrameSpec Joint(const char* name, const char* parent, JointType type, const Vec3& position,
                const Vec3& axis = Vec3::UnitZ(),
                const Eigen::Quaterniond& orientation = Eigen::Quaterniond::Identity()) {
  FrameSpec f;
  f.name = name;
  f.parent = parent;
  f.type = type;
  f.position = position;
  f.axis = axis;
  f.orientation = orientation;
  return f;
}

TEST(LectureExerciseTest, FivePinsAndPrismaticJacobianIsTheLecturesFormula) {
  // Rest offsets (parent frame) and the prismatic axis; A4 also turned about z at rest, which
  // keeps its axis z.
  const Vec3 o2(0.5, 0.1, 0.0), o3(0.4, -0.2, 0.3), o4(0.3, 0.2, -0.1), o5(0.2, 0.0, 0.15),
      oe(0.25, 0.05, 0.1);
  const Vec3 a3(1.0, 2.0, 0.5);  // not unit on purpose
  const double rest4 = 0.3;
  Skeleton s;
  s.name = "exercise1";
  FrameSpec world;
  world.name = "world";
  s.frames = {world,
              Joint("A1", "world", JointType::kRevolute, Vec3::Zero()),
              Joint("A2", "A1", JointType::kRevolute, o2),
              Joint("A3", "A2", JointType::kPrismatic, o3, a3),
              Joint("A4", "A3", JointType::kRevolute, o4, Vec3::UnitZ(),
                    Eigen::Quaterniond(Eigen::AngleAxisd(rest4, Vec3::UnitZ()))),
              Joint("A5", "A4", JointType::kRevolute, o5),
              Joint("E", "A5", JointType::kFixed, oe)};
  auto model = Compile(s);
  ASSERT_NE(model, nullptr);
  ASSERT_EQ(model->nv, 5);
  Workspace ws(*model);
  const char* names[5] = {"A1", "A2", "A3", "A4", "A5"};
  const FrameIndex e_frame = F(*model, "E");
  Rng rng(20261212);
  Eigen::MatrixXd jac(6, 5);
  const Vec3 z = Vec3::UnitZ();
  for (int trial = 0; trial < 200; ++trial) {
    const double t1 = rng.Uniform(-M_PI, M_PI), t2 = rng.Uniform(-M_PI, M_PI),
                 d3 = rng.Uniform(-0.5, 0.5), t4 = rng.Uniform(-M_PI, M_PI),
                 t5 = rng.Uniform(-M_PI, M_PI);
    const double vals[5] = {t1, t2, d3, t4, t5};
    Eigen::VectorXd q(5);
    for (int j = 0; j < 5; ++j) q[Q(*model, names[j])] = vals[j];
    // Independent geometry: all rotations are about z, so they add up.
    const Vec3 p1 = Vec3::Zero();
    const Vec3 p2 = p1 + Rz(t1) * o2;
    const Vec3 p3 = p2 + Rz(t1 + t2) * o3;  // where the slide starts
    const Vec3 a3_world = Rz(t1 + t2) * a3.normalized();
    const Vec3 p4 = p3 + a3_world * d3 + Rz(t1 + t2) * o4;
    const Vec3 p5 = p4 + Rz(t1 + t2 + rest4 + t4) * o5;
    const Vec3 e = p5 + Rz(t1 + t2 + rest4 + t4 + t5) * oe;

    auto pose = ComputeFramePose(*model, ws, q, e_frame);
    ASSERT_TRUE(pose.ok()) << pose.status();
    EXPECT_LT((pose->translation - e).norm(), kTol);
    EXPECT_LT(MaxAbs(pose->rotation - Rz(t1 + t2 + rest4 + t4 + t5)), kTol);

    Eigen::Matrix<double, 6, 5> expected;
    expected.col(0) << z.cross(e - p1), z;  // z x E since P1 = 0
    expected.col(1) << z.cross(e - p2), z;
    expected.col(2) << a3_world, Vec3::Zero();
    expected.col(3) << z.cross(e - p4), z;
    expected.col(4) << z.cross(e - p5), z;
    KIN_ASSERT_OK(ComputeJacobian(*model, ws, q, e_frame, Vec3::Zero(), kRootFrame, jac));
    Eigen::Matrix<double, 6, 5> got;
    for (int j = 0; j < 5; ++j) got.col(j) = jac.col(V(*model, names[j]));
    EXPECT_LT(MaxAbs(got - expected), kTol) << "trial " << trial << "\n"
                                            << got << "\n\n"
                                            << expected;
  }
}

// ---------------------------------------------------------------------------------------------
// Exercice 2: A1 prismatic of axis a1, then A2 a 3-DOF ball at P2, E the target. The lecture's
// ball is three pins X, Y, Z:
// J = [a1/|a1|, x x (E-P2), R(tx) y x (E-P2), R(tx) R(ty) z x (E-P2); 0, x, R(tx) y, R(tx)R(ty) z]
// and ours is a quaternion ball. Both give the same end-effector poses, and the same velocities
// when the ball's local angular velocity is w_local = R^T (x dtx + R(tx) y dty + R(tx)R(ty) z dtz),
// R = R(tx) R(ty) R(tz) (the world angular velocity of the pins, brought into the moving frame,
// which is how our ball's tangent is defined).

struct Exercise2 {
  const Vec3 a1{0.3, -1.0, 2.0};
  const Vec3 o2{0.2, 0.4, -0.1};  // P2 at rest, in the prismatic's frame
  const Vec3 oe{0.5, -0.3, 0.7};  // E in the ball's moving frame
  std::shared_ptr<const Model> pins, ball;

  Exercise2() {
    FrameSpec world;
    world.name = "world";
    Skeleton sp;
    sp.name = "exercise2_pins";
    sp.frames = {world,
                 Joint("A1", "world", JointType::kPrismatic, Vec3::Zero(), a1),
                 Joint("A2x", "A1", JointType::kRevolute, o2, Vec3::UnitX()),
                 Joint("A2y", "A2x", JointType::kRevolute, Vec3::Zero(), Vec3::UnitY()),
                 Joint("A2z", "A2y", JointType::kRevolute, Vec3::Zero(), Vec3::UnitZ()),
                 Joint("E", "A2z", JointType::kFixed, oe)};
    Skeleton sb;
    sb.name = "exercise2_ball";
    sb.frames = {world, Joint("A1", "world", JointType::kPrismatic, Vec3::Zero(), a1),
                 Joint("A2", "A1", JointType::kBall, o2), Joint("E", "A2", JointType::kFixed, oe)};
    pins = Compile(sp);
    ball = Compile(sb);
  }
};

TEST(LectureExerciseTest, PrismaticAndBallAsThreePinsAndAsQuaternionAgree) {
  Exercise2 ex;
  ASSERT_NE(ex.pins, nullptr);
  ASSERT_NE(ex.ball, nullptr);
  const Model& pins = *ex.pins;
  const Model& ball = *ex.ball;
  ASSERT_EQ(pins.nq, 4);
  ASSERT_EQ(pins.nv, 4);
  ASSERT_EQ(ball.nq, 5);
  ASSERT_EQ(ball.nv, 4);
  Workspace ws_pins(pins), ws_ball(ball);
  const FrameIndex e_pins = F(pins, "E"), e_ball = F(ball, "E");
  const int ball_q = Q(ball, "A2"), ball_v = V(ball, "A2");
  const Vec3 y = Vec3::UnitY(), z = Vec3::UnitZ();
  Rng rng(42);
  Eigen::MatrixXd jp(6, 4), jb(6, 4);
  for (int trial = 0; trial < 200; ++trial) {
    const double d = rng.Uniform(-1, 1), tx = rng.Uniform(-M_PI, M_PI),
                 ty = rng.Uniform(-M_PI, M_PI), tz = rng.Uniform(-M_PI, M_PI);
    const Eigen::Matrix3d r = Rx(tx) * Ry(ty) * Rz(tz);
    const Vec3 p2 = ex.a1.normalized() * d + ex.o2;
    const Vec3 e = p2 + r * ex.oe;

    Eigen::VectorXd qp(4);
    qp[Q(pins, "A1")] = d;
    qp[Q(pins, "A2x")] = tx;
    qp[Q(pins, "A2y")] = ty;
    qp[Q(pins, "A2z")] = tz;
    Eigen::VectorXd qb(5);
    qb[Q(ball, "A1")] = d;
    const Eigen::Quaterniond quat(r);
    qb.segment<4>(ball_q) << quat.w(), quat.x(), quat.y(), quat.z();

    // Same end-effector pose, equal to the independent one.
    auto pose_p = ComputeFramePose(pins, ws_pins, qp, e_pins);
    auto pose_b = ComputeFramePose(ball, ws_ball, qb, e_ball);
    ASSERT_TRUE(pose_p.ok()) << pose_p.status();
    ASSERT_TRUE(pose_b.ok()) << pose_b.status();
    EXPECT_LT((pose_p->translation - e).norm(), kTol);
    EXPECT_LT((pose_b->translation - e).norm(), kTol);
    EXPECT_LT(MaxAbs(pose_p->rotation - r), kTol);
    EXPECT_LT(MaxAbs(pose_b->rotation - r), kTol);

    // The lecture's Jacobian for the pins.
    const Vec3 ay = Rx(tx) * y, az = Rx(tx) * Ry(ty) * z;
    Eigen::Matrix<double, 6, 4> expected;
    expected.col(0) << ex.a1.normalized(), Vec3::Zero();
    expected.col(1) << Vec3::UnitX().cross(e - p2), Vec3::UnitX();
    expected.col(2) << ay.cross(e - p2), ay;
    expected.col(3) << az.cross(e - p2), az;
    KIN_ASSERT_OK(ComputeJacobian(pins, ws_pins, qp, e_pins, Vec3::Zero(), kRootFrame, jp));
    Eigen::Matrix<double, 6, 4> got_p;
    got_p << jp.col(V(pins, "A1")), jp.col(V(pins, "A2x")), jp.col(V(pins, "A2y")),
        jp.col(V(pins, "A2z"));
    EXPECT_LT(MaxAbs(got_p - expected), kTol) << got_p << "\n\n" << expected;

    // Our ball: three columns [e_k x (E - P2); e_k], e_k the moving frame's axes in world.
    KIN_ASSERT_OK(ComputeJacobian(ball, ws_ball, qb, e_ball, Vec3::Zero(), kRootFrame, jb));
    for (int k = 0; k < 3; ++k) {
      Eigen::Matrix<double, 6, 1> col;
      col << r.col(k).cross(e - p2), r.col(k);
      EXPECT_LT(MaxAbs(jb.col(ball_v + k) - col), kTol) << "ball column " << k;
    }
    EXPECT_LT(MaxAbs(jb.col(V(ball, "A1")) - expected.col(0)), kTol);

    // Same velocities: Euler rates (dtx, dty, dtz) <-> local angular velocity of the ball.
    const double dd = rng.Uniform(-1, 1);
    const Vec3 rates(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    Eigen::Vector4d dqp;
    dqp[V(pins, "A1")] = dd;
    dqp[V(pins, "A2x")] = rates[0];
    dqp[V(pins, "A2y")] = rates[1];
    dqp[V(pins, "A2z")] = rates[2];
    const Vec3 omega_world = Vec3::UnitX() * rates[0] + ay * rates[1] + az * rates[2];
    Eigen::Vector4d dqb;
    dqb[V(ball, "A1")] = dd;
    dqb.segment<3>(ball_v) = r.transpose() * omega_world;
    const Eigen::Matrix<double, 6, 1> twist_p = jp * dqp;
    const Eigen::Matrix<double, 6, 1> twist_b = jb * dqb;
    EXPECT_LT(MaxAbs(twist_p - twist_b), 1e-11) << twist_p.transpose() << "\n"
                                                << twist_b.transpose();
    // And that twist is the motion of E: a small step along either parameterization moves E
    // the same way, to second order.
    const double h = 1e-6;
    Eigen::VectorXd qp_step = qp + h * dqp;
    Eigen::VectorXd qb_step(5);
    Integrate(ball, qb, h * dqb, qb_step);
    auto step_p = ComputeFramePose(pins, ws_pins, qp_step, e_pins);
    auto step_b = ComputeFramePose(ball, ws_ball, qb_step, e_ball);
    ASSERT_TRUE(step_p.ok() && step_b.ok());
    EXPECT_LT((step_p->translation - step_b->translation).norm(), 1e-10);
    EXPECT_LT(MaxAbs(step_p->rotation - step_b->rotation), 1e-10);
    EXPECT_LT(((step_p->translation - e) / h - twist_p.head<3>()).norm(), 1e-5);
  }
}

}  // namespace
}  // namespace kin
