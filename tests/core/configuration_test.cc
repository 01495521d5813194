// SPDX-License-Identifier: Apache-2.0
// File: tests/core/configuration_test.cc
//
// Configuration utilities: neutral and mid-range configurations, seeded random configurations
// within limits, Integrate (checked against the exponential map written out with Eigen's
// AngleAxis) and Difference, clamping, limit checks and quaternion normalization.

#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/model.h"
#include "kinematics/skeleton.h"
#include "kinematics/workspace.h"
#include "tests/core/random_skeleton.h"
#include "tests/core/test_support.h"

namespace kin {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

FrameSpec Frame(const char* name, const char* parent, JointType type,
                std::vector<double> lower = {}, std::vector<double> upper = {}) {
  FrameSpec f;
  f.name = name;
  f.parent = parent;
  f.type = type;
  f.position = Eigen::Vector3d(0.2, -0.1, 0.3);
  f.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()));
  f.axis = Eigen::Vector3d(1, -1, 2);
  f.lower = std::move(lower);
  f.upper = std::move(upper);
  return f;
}

Skeleton LimitsSkeleton() {
  Skeleton s;
  s.name = "limits";
  FrameSpec world;
  world.name = "world";
  s.frames = {world,
              Frame("free_b", "world", JointType::kFree, {-2, 0, 3, -0.4, -0.4, -0.4},
                    {-1, 1, 4, 0.4, 0.4, 0.4}),
              Frame("rev_b", "free_b", JointType::kRevolute, {-0.5}, {1.0}),
              Frame("rev_u", "rev_b", JointType::kRevolute),
              Frame("rev_wide", "rev_u", JointType::kRevolute, {-10}, {10}),
              Frame("pri_b", "rev_wide", JointType::kPrismatic, {0.1}, {0.3}),
              Frame("pri_u", "pri_b", JointType::kPrismatic),
              Frame("ball_b", "pri_u", JointType::kBall, {-0.5, -0.2, -0.7}, {0.5, 0.3, 0.1}),
              Frame("ball_u", "ball_b", JointType::kBall),
              Frame("free_u", "world", JointType::kFree),
              Frame("mim", "ball_u", JointType::kRevolute),
              Frame("fix", "mim", JointType::kFixed)};
  s.frames[10].mimic = Mimic{"rev_b", 1.5, 0.2};
  return s;
}

class ConfigurationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto m = CompileSkeleton(LimitsSkeleton());
    ASSERT_TRUE(m.ok()) << m.status();
    model_ = *m;
  }
  int F(const char* name) const { return model_->FindFrame(name)->value; }
  int Q(const char* name) const { return model_->idx_q[F(name)]; }
  int V(const char* name) const { return model_->idx_v[F(name)]; }
  Eigen::Quaterniond Quat(const Eigen::VectorXd& q, const char* name) const {
    const int i = Q(name) + (model_->joint_type[F(name)] == JointType::kFree ? 3 : 0);
    return Eigen::Quaterniond(q[i], q[i + 1], q[i + 2], q[i + 3]);
  }
  std::shared_ptr<const Model> model_;
};

TEST_F(ConfigurationTest, Layout) {
  EXPECT_EQ(model_->nq, 7 + 1 + 1 + 1 + 1 + 1 + 4 + 4 + 7);
  EXPECT_EQ(model_->nv, 6 + 1 + 1 + 1 + 1 + 1 + 3 + 3 + 6);
  EXPECT_EQ(model_->idx_q[F("mim")], Q("rev_b"));
  EXPECT_EQ(model_->idx_q[F("fix")], -1);
  EXPECT_EQ(model_->lower[V("rev_b")], -0.5);
  EXPECT_EQ(model_->upper[V("rev_u")], kInf);
  EXPECT_EQ(model_->lower[V("free_b") + 2], 3);
  EXPECT_EQ(model_->upper[V("ball_b") + 1], 0.3);
}

TEST_F(ConfigurationTest, NeutralIsTheRestPose) {
  const Eigen::VectorXd q = NeutralConfiguration(*model_);
  ASSERT_EQ(q.size(), model_->nq);
  Eigen::VectorXd expected = Eigen::VectorXd::Zero(model_->nq);
  expected[Q("ball_b")] = 1;
  expected[Q("ball_u")] = 1;
  expected[Q("free_b") + 3] = 1;
  expected[Q("free_u") + 3] = 1;
  EXPECT_EQ(q, expected);
  // FK at rest is the product of rest placements, walked here from the skeleton by name.
  Workspace ws(*model_);
  KIN_ASSERT_OK(ForwardKinematics(*model_, ws, q));
  // A mimic at rest sits at its offset (its leader is at 0).
  const Skeleton s = LimitsSkeleton();
  for (const FrameSpec& f : s.frames) {
    Eigen::Isometry3d world_T_f = Eigen::Isometry3d::Identity();
    for (const FrameSpec* g = &f; !g->parent.empty();) {
      Eigen::Isometry3d placement = Eigen::Isometry3d::Identity();
      placement.translate(g->position);
      placement.rotate(g->orientation);
      if (g->mimic) placement.rotate(Eigen::AngleAxisd(g->mimic->offset, g->axis.normalized()));
      world_T_f = placement * world_T_f;
      const FrameSpec* parent = nullptr;
      for (const FrameSpec& h : s.frames) {
        if (h.name == g->parent) parent = &h;
      }
      g = parent;
    }
    const Pose& pose = ws.world_T_frame[F(f.name.c_str())];
    EXPECT_LT((pose.rotation - world_T_f.rotation()).cwiseAbs().maxCoeff(), 1e-14) << f.name;
    EXPECT_LT((pose.translation - world_T_f.translation()).norm(), 1e-14) << f.name;
  }
}

TEST_F(ConfigurationTest, MidRange) {
  const Eigen::VectorXd q = MidRangeConfiguration(*model_);
  EXPECT_DOUBLE_EQ(q[Q("rev_b")], 0.25);
  EXPECT_DOUBLE_EQ(q[Q("pri_b")], 0.2);
  EXPECT_EQ(q[Q("rev_u")], 0.0);
  EXPECT_EQ(q[Q("pri_u")], 0.0);
  EXPECT_EQ(Quat(q, "ball_b").coeffs(), Eigen::Quaterniond::Identity().coeffs());
  KIN_ASSERT_OK(CheckConfiguration(*model_, q));
}

TEST_F(ConfigurationTest, RandomIsWithinLimitsSeededAndSpread) {
  Rng rng(123);
  double rev_u_min = 10, rev_u_max = -10, pri_u_min = 10, pri_u_max = -10;
  Eigen::Matrix3d mean_rotation = Eigen::Matrix3d::Zero();
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    const Eigen::VectorXd q = RandomConfiguration(*model_, rng);
    ASSERT_EQ(q.size(), model_->nq);
    KIN_ASSERT_OK(CheckConfiguration(*model_, q, 1e-12));
    EXPECT_TRUE(WithinLimits(*model_, q, 1e-12)) << q.transpose();
    // Independent checks, value by value.
    EXPECT_GE(q[Q("rev_b")], -0.5);
    EXPECT_LE(q[Q("rev_b")], 1.0);
    EXPECT_GE(q[Q("pri_b")], 0.1);
    EXPECT_LE(q[Q("pri_b")], 0.3);
    EXPECT_GE(q[Q("rev_wide")], -10);
    EXPECT_LE(q[Q("rev_wide")], 10);
    EXPECT_GE(q[Q("rev_u")], -M_PI);
    EXPECT_LE(q[Q("rev_u")], M_PI);
    EXPECT_GE(q[Q("pri_u")], -1);
    EXPECT_LE(q[Q("pri_u")], 1);
    const double lo[3] = {-2, 0, 3}, hi[3] = {-1, 1, 4};
    for (int c = 0; c < 3; ++c) {
      EXPECT_GE(q[Q("free_b") + c], lo[c]);
      EXPECT_LE(q[Q("free_b") + c], hi[c]);
      EXPECT_GE(q[Q("free_u") + c], -1);
      EXPECT_LE(q[Q("free_u") + c], 1);
    }
    const Eigen::AngleAxisd ball_b(Quat(q, "ball_b"));
    const Eigen::Vector3d w = ball_b.angle() * ball_b.axis();
    const double blo[3] = {-0.5, -0.2, -0.7}, bhi[3] = {0.5, 0.3, 0.1};
    for (int c = 0; c < 3; ++c) {
      EXPECT_GE(w[c], blo[c] - 1e-9);
      EXPECT_LE(w[c], bhi[c] + 1e-9);
    }
    const Eigen::AngleAxisd free_b(Quat(q, "free_b"));
    EXPECT_LE((free_b.angle() * free_b.axis()).cwiseAbs().maxCoeff(), 0.4 + 1e-9);
    rev_u_min = std::min(rev_u_min, q[Q("rev_u")]);
    rev_u_max = std::max(rev_u_max, q[Q("rev_u")]);
    pri_u_min = std::min(pri_u_min, q[Q("pri_u")]);
    pri_u_max = std::max(pri_u_max, q[Q("pri_u")]);
    mean_rotation += Quat(q, "ball_u").toRotationMatrix() / n;
  }
  EXPECT_LT(rev_u_min, -3.0);
  EXPECT_GT(rev_u_max, 3.0);
  EXPECT_LT(pri_u_min, -0.95);
  EXPECT_GT(pri_u_max, 0.95);
  // Uniform on SO(3): E[R] = 0 (each entry has standard deviation 1/sqrt(3n) ~ 0.009).
  EXPECT_LT(mean_rotation.cwiseAbs().maxCoeff(), 0.05) << mean_rotation;

  // Same seed, same sequence; another seed, another one.
  Rng a(99), b(99), c(100);
  const Eigen::VectorXd qa = RandomConfiguration(*model_, a);
  EXPECT_EQ(qa, RandomConfiguration(*model_, b));
  EXPECT_NE(qa, RandomConfiguration(*model_, c));
  // The in-place overload draws the same values.
  Rng d(99);
  Eigen::VectorXd qd = NeutralConfiguration(*model_);
  RandomConfiguration(*model_, d, qd);
  EXPECT_EQ(qa, qd);
}

// RandomConfiguration promises values within limits, and WithinLimits' default tolerance is 0:
// the library's own random configurations must pass its own check as is. (Ball / free rotations
// clamped in rotation-vector space and stored as quaternions come back from log() a few ulps
// outside the bound.)
TEST_F(ConfigurationTest, RandomConfigurationPassesWithinLimitsAtDefaultTolerance) {
  Rng rng(123);
  int outside = 0;
  for (int k = 0; k < 1000; ++k) {
    if (!WithinLimits(*model_, RandomConfiguration(*model_, rng))) ++outside;
  }
  EXPECT_EQ(outside, 0) << "of 1000 random configurations";
}

TEST(RngTest, DeterministicAndInRange) {
  Rng a(5), b(5);
  double sum = 0, sum2 = 0;
  for (int k = 0; k < 20000; ++k) {
    const double u = a.Uniform01();
    EXPECT_EQ(u, b.Uniform01());
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
    const double x = a.Normal();
    b.Normal();
    sum += x;
    sum2 += x * x;
    const double r = a.Uniform(-3, 2);
    b.Uniform(-3, 2);
    EXPECT_GE(r, -3);
    EXPECT_LT(r, 2);
  }
  EXPECT_NEAR(sum / 20000, 0.0, 0.05);
  EXPECT_NEAR(sum2 / 20000, 1.0, 0.05);
  // mt19937_64's 10000th output for the default seed is specified by the C++ standard.
  Rng s(5489u);
  uint64_t v = 0;
  for (int k = 0; k < 10000; ++k) v = s.Next();
  EXPECT_EQ(v, 9981545732273789042ull);
}

Eigen::Quaterniond Exp(const Eigen::Vector3d& w) {
  if (w.norm() == 0) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(w.norm(), w.normalized()));
}

bool SameRotation(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b, double tol) {
  return std::abs(std::abs(a.normalized().dot(b.normalized())) - 1.0) < tol &&
         (a.toRotationMatrix() - b.toRotationMatrix()).cwiseAbs().maxCoeff() < tol;
}

TEST_F(ConfigurationTest, IntegrateIsTheExponentialMap) {
  Rng rng(77);
  for (int k = 0; k < 200; ++k) {
    const Eigen::VectorXd q = RandomConfiguration(*model_, rng);
    Eigen::VectorXd dq(model_->nv);
    for (int i = 0; i < model_->nv; ++i) dq[i] = rng.Uniform(-2, 2);
    Eigen::VectorXd out(model_->nq);
    Integrate(*model_, q, dq, out);
    for (const char* s : {"rev_b", "rev_u", "rev_wide", "pri_b", "pri_u"}) {
      EXPECT_DOUBLE_EQ(out[Q(s)], q[Q(s)] + dq[V(s)]) << s;
    }
    for (const char* s : {"free_b", "free_u"}) {
      for (int c = 0; c < 3; ++c) EXPECT_DOUBLE_EQ(out[Q(s) + c], q[Q(s) + c] + dq[V(s) + c]);
      const Eigen::Quaterniond expected = Quat(q, s) * Exp(dq.segment<3>(V(s) + 3));
      EXPECT_TRUE(SameRotation(Quat(out, s), expected, 1e-12)) << s;
      EXPECT_NEAR(Quat(out, s).norm(), 1.0, 1e-14);
    }
    for (const char* s : {"ball_b", "ball_u"}) {
      const Eigen::Quaterniond expected = Quat(q, s) * Exp(dq.segment<3>(V(s)));
      EXPECT_TRUE(SameRotation(Quat(out, s), expected, 1e-12)) << s;
      EXPECT_NEAR(Quat(out, s).norm(), 1.0, 1e-14);
    }
    // Aliasing q_out = q.
    Eigen::VectorXd in_place = q;
    Integrate(*model_, in_place, dq, in_place);
    EXPECT_LT((in_place - out).cwiseAbs().maxCoeff(), 1e-15);
    // dq = 0 changes nothing; tiny rotations stay accurate.
    Integrate(*model_, q, Eigen::VectorXd::Zero(model_->nv), out);
    EXPECT_LT((out - q).cwiseAbs().maxCoeff(), 1e-15);
    Eigen::VectorXd tiny = Eigen::VectorXd::Zero(model_->nv);
    tiny.segment<3>(V("ball_u")) = Eigen::Vector3d(1e-10, -2e-10, 3e-10);
    Integrate(*model_, q, tiny, out);
    EXPECT_TRUE(SameRotation(Quat(out, "ball_u"),
                             Quat(q, "ball_u") * Exp(tiny.segment<3>(V("ball_u"))), 1e-15));
  }
}

TEST_F(ConfigurationTest, DifferenceInvertsIntegrate) {
  Rng rng(78);
  Eigen::VectorXd dq(model_->nv), back(model_->nv), q1(model_->nq), q2(model_->nq);
  for (int k = 0; k < 200; ++k) {
    const Eigen::VectorXd q0 = RandomConfiguration(*model_, rng);
    // Difference(q0, q0 (+) dq) = dq while rotations stay below pi and angles below pi.
    for (int i = 0; i < model_->nv; ++i) dq[i] = rng.Uniform(-1, 1);
    Integrate(*model_, q0, dq, q1);
    Difference(*model_, q0, q1, back);
    EXPECT_LT((back - dq).cwiseAbs().maxCoeff(), 1e-12) << back.transpose() << "\n"
                                                        << dq.transpose();
    // q0 (+) Difference(q0, q1) = q1 for any two configurations (quaternions up to sign).
    const Eigen::VectorXd q_other = RandomConfiguration(*model_, rng);
    Difference(*model_, q0, q_other, back);
    Integrate(*model_, q0, back, q2);
    for (const char* s : {"rev_b", "rev_wide", "pri_b", "pri_u"}) {
      EXPECT_NEAR(q2[Q(s)], q_other[Q(s)], 1e-12) << s;
    }
    // Unbounded revolute: equal modulo 2 pi, with the difference wrapped to [-pi, pi].
    EXPECT_NEAR(std::remainder(q2[Q("rev_u")] - q_other[Q("rev_u")], 2 * M_PI), 0.0, 1e-12);
    EXPECT_LE(std::abs(back[V("rev_u")]), M_PI + 1e-12);
    for (const char* s : {"ball_b", "ball_u", "free_b", "free_u"}) {
      EXPECT_TRUE(SameRotation(Quat(q2, s), Quat(q_other, s), 1e-12)) << s;
    }
    // Shortest rotation: the angle of a ball difference is at most pi.
    EXPECT_LE(back.segment<3>(V("ball_u")).norm(), M_PI + 1e-12);
    Difference(*model_, q0, q0, back);
    EXPECT_LT(back.cwiseAbs().maxCoeff(), 1e-15);
  }
}

TEST_F(ConfigurationTest, DifferenceWrapsOnlyUnboundedRevolutes) {
  Eigen::VectorXd q0 = NeutralConfiguration(*model_), q1 = q0, dq(model_->nv);
  q1[Q("rev_u")] = 2 * M_PI + 0.1;
  q1[Q("rev_wide")] = 6.5;  // bounded: the plain difference
  // A quaternion and its negation are the same rotation: zero difference.
  q1.segment<4>(Q("ball_u")) = -q0.segment<4>(Q("ball_u"));
  Difference(*model_, q0, q1, dq);
  EXPECT_NEAR(dq[V("rev_u")], 0.1, 1e-12);
  EXPECT_DOUBLE_EQ(dq[V("rev_wide")], 6.5);
  EXPECT_LT(dq.segment<3>(V("ball_u")).norm(), 1e-15);
}

TEST_F(ConfigurationTest, ClampToLimits) {
  // Mid-range scalars; free_b's position (neutral 0 in MidRange) moved inside its box.
  Eigen::VectorXd q = MidRangeConfiguration(*model_);
  q.segment<3>(Q("free_b")) = Eigen::Vector3d(-1.5, 0.5, 3.5);
  const Eigen::VectorXd inside = q;
  EXPECT_FALSE(ClampToLimits(*model_, q));
  EXPECT_EQ(q, inside);
  q[Q("rev_b")] = 3.0;
  q[Q("pri_b")] = -1.0;
  q[Q("rev_u")] = 100.0;  // unbounded: untouched
  q[Q("free_b")] = 5.0;
  q[Q("free_b") + 2] = 0.0;
  const Eigen::Quaterniond big(Eigen::AngleAxisd(2.0, Eigen::Vector3d::UnitX()));
  q.segment<4>(Q("ball_b")) << big.w(), big.x(), big.y(), big.z();
  EXPECT_FALSE(WithinLimits(*model_, q));
  EXPECT_TRUE(ClampToLimits(*model_, q));
  EXPECT_EQ(q[Q("rev_b")], 1.0);
  EXPECT_EQ(q[Q("pri_b")], 0.1);
  EXPECT_EQ(q[Q("rev_u")], 100.0);
  EXPECT_EQ(q[Q("free_b")], -1.0);
  EXPECT_EQ(q[Q("free_b") + 2], 3.0);
  // Rotation vector (2, 0, 0) clamped per component to (0.5, 0, 0).
  const Eigen::AngleAxisd clamped(Quat(q, "ball_b"));
  EXPECT_LT((clamped.angle() * clamped.axis() - Eigen::Vector3d(0.5, 0, 0)).norm(), 1e-12);
  EXPECT_TRUE(WithinLimits(*model_, q, 1e-12));
  EXPECT_FALSE(ClampToLimits(*model_, q));
  // WithinLimits' tolerance.
  q[Q("rev_b")] = 1.0 + 1e-7;
  EXPECT_FALSE(WithinLimits(*model_, q));
  EXPECT_TRUE(WithinLimits(*model_, q, 1e-6));
}

TEST_F(ConfigurationTest, NormalizeQuaternions) {
  Rng rng(3);
  Eigen::VectorXd q = RandomConfiguration(*model_, rng);
  const Eigen::VectorXd original = q;
  q.segment<4>(Q("ball_u")) *= -3.0;
  q.segment<4>(Q("free_u") + 3) *= 0.25;
  q.segment<4>(Q("ball_b")) *= -1.0;
  NormalizeQuaternions(*model_, q);
  for (const char* s : {"ball_b", "ball_u", "free_b", "free_u"}) {
    EXPECT_NEAR(Quat(q, s).norm(), 1.0, 1e-15) << s;
    EXPECT_GE(Quat(q, s).w(), 0.0) << s;
    EXPECT_TRUE(SameRotation(Quat(q, s), Quat(original, s), 1e-14)) << s;
  }
  EXPECT_EQ(q[Q("rev_u")], original[Q("rev_u")]);
  EXPECT_EQ(q.segment<3>(Q("free_u")), original.segment<3>(Q("free_u")));
  KIN_ASSERT_OK(CheckConfiguration(*model_, q, 1e-14));
}

// The same round trips on random trees with every joint type.
TEST(ConfigurationRandomTreeTest, RoundTrips) {
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    Rng rng(seed);
    auto m = CompileSkeleton(::kin::testing::RandomSkeleton(rng, 40));
    ASSERT_TRUE(m.ok()) << m.status();
    const Model& model = **m;
    Workspace ws(model);
    Eigen::VectorXd dq(model.nv), back(model.nv), q1(model.nq);
    for (int k = 0; k < 20; ++k) {
      const Eigen::VectorXd q0 = RandomConfiguration(model, rng);
      EXPECT_TRUE(WithinLimits(model, q0, 1e-12));
      for (int i = 0; i < model.nv; ++i) dq[i] = rng.Uniform(-0.5, 0.5);
      Integrate(model, q0, dq, q1);
      KIN_ASSERT_OK(CheckConfiguration(model, q1, 1e-12));
      Difference(model, q0, q1, back);
      EXPECT_LT((back - dq).cwiseAbs().maxCoeff(), 1e-12);
    }
  }
}

}  // namespace
}  // namespace kin
