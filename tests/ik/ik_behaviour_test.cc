// SPDX-License-Identifier: Apache-2.0
// IK behaviour: the lecture's 2-link closed form (both branches), unreachable targets, joint
// limits and the column-removal path, several targets on TALOS, determinism, the deadline,
// orientation-only / position-only targets, ball and prismatic joints, continuity, and bad
// requests with their exact status codes.

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "absl/time/clock.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "ik_test_util.h"
#include "kinematics/ik/ik.h"
#include "kinematics/samples.h"

namespace kin {
namespace {

using iktest::AngleBetween;
using iktest::ExpectReaches;
using iktest::TargetAt;
using iktest::WorldPose;
using testing::HasSubstr;

double Wrap(double a) { return std::remainder(a, 2.0 * M_PI); }

// ---------------------------------------------------------------------------------------------
// analytic_2link against the lecture's formulas.

struct Lecture2Link {
  double l1, l2;
  // The lecture: pi - theta2 = acos((l1^2 + l2^2 - r^2) / (2 l1 l2)),
  // theta1 = atan2(py, px) - atan2(l2 sin theta2, l1 + l2 cos theta2).
  void Solve(double px, double py, double sign, double* t1, double* t2) const {
    *t2 = sign * (M_PI - std::acos((l1 * l1 + l2 * l2 - (px * px + py * py)) / (2 * l1 * l2)));
    *t1 = std::atan2(py, px) - std::atan2(l2 * std::sin(*t2), l1 + l2 * std::cos(*t2));
  }
};

TEST(Analytic2LinkTest, MatchesLectureFormulasBothBranches) {
  const double l1 = 1.0, l2 = 0.7;
  auto model = iktest::Compile(samples::PlanarTwoLink(l1, l2));
  IkWorkspace ws(*model);
  const Lecture2Link lecture{l1, l2};
  Rng rng(7);
  for (int i = 0; i < 50; ++i) {
    // A reachable target from random angles.
    const double r = rng.Uniform(std::abs(l1 - l2) + 0.05, l1 + l2 - 0.05);
    const double angle = rng.Uniform(-M_PI, M_PI);
    const double px = r * std::cos(angle), py = r * std::sin(angle);
    double up1, up2, down1, down2;
    lecture.Solve(px, py, +1.0, &up1, &up2);
    lecture.Solve(px, py, -1.0, &down1, &down2);
    // The lecture's forward kinematics reproduces the target with both branches.
    for (auto [t1, t2] : {std::pair{up1, up2}, std::pair{down1, down2}}) {
      EXPECT_NEAR(l1 * std::cos(t1) + l2 * std::cos(t1 + t2), px, 1e-12);
      EXPECT_NEAR(l1 * std::sin(t1) + l2 * std::sin(t1 + t2), py, 1e-12);
    }
    IkRequest request;
    request.method = IkMethod::kAnalytic2Link;
    IkTarget t;
    t.frame = "tip";
    t.position = Eigen::Vector3d(px, py, 0.0);
    request.targets = {t};
    // Seed near the "+" branch, then near the "-" branch: the nearest one comes first.
    for (double sign : {+1.0, -1.0}) {
      const double want1 = sign > 0 ? up1 : down1, want2 = sign > 0 ? up2 : down2;
      const double other1 = sign > 0 ? down1 : up1, other2 = sign > 0 ? down2 : up2;
      request.seed = Eigen::Vector2d(want1 + 0.05, want2 - 0.05);
      absl::StatusOr<IkResult> res = SolveIk(*model, ws, request);
      ASSERT_TRUE(res.ok()) << res.status();
      EXPECT_TRUE(res->converged);
      EXPECT_EQ(res->stop_reason, StopReason::kConverged);
      EXPECT_LT(res->position_error, 1e-12);
      ASSERT_EQ(res->branches.size(), 2u);
      EXPECT_NEAR(Wrap(res->q[0] - want1), 0.0, 1e-9);
      EXPECT_NEAR(Wrap(res->q[1] - want2), 0.0, 1e-9);
      EXPECT_EQ(res->branches[0], res->q);
      EXPECT_NEAR(Wrap(res->branches[1][0] - other1), 0.0, 1e-9);
      EXPECT_NEAR(Wrap(res->branches[1][1] - other2), 0.0, 1e-9);
    }
  }
}

TEST(Analytic2LinkTest, UnreachableStretchesTowardTarget) {
  const double l1 = 1.0, l2 = 0.7;
  auto model = iktest::Compile(samples::PlanarTwoLink(l1, l2));
  IkWorkspace ws(*model);
  IkRequest request;
  request.method = IkMethod::kAnalytic2Link;
  IkTarget t;
  t.frame = "tip";
  t.position = Eigen::Vector3d(-2.0, 2.0, 0.0);  // r = 2.83 > 1.7
  request.targets = {t};
  request.seed = Eigen::Vector2d(0.3, 0.3);
  absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->converged);
  EXPECT_EQ(r->stop_reason, StopReason::kUnreachable);
  EXPECT_NEAR(Wrap(r->q[1]), 0.0, 1e-9);                          // stretched
  EXPECT_NEAR(Wrap(r->q[0] - std::atan2(2.0, -2.0)), 0.0, 1e-9);  // toward the target
  EXPECT_NEAR(r->position_error, std::sqrt(8.0) - (l1 + l2), 1e-9);
  // Too close for l1 != l2: folded, the error is the gap to the inner circle.
  t.position = Eigen::Vector3d(0.1, 0.0, 0.0);
  request.targets = {t};
  r = SolveIk(*model, ws, request);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->converged);
  EXPECT_EQ(r->stop_reason, StopReason::kUnreachable);
  EXPECT_NEAR(r->position_error, (l1 - l2) - 0.1, 1e-9);
}

TEST(Analytic2LinkTest, OtherShapesAreInvalid) {
  auto model = iktest::Compile(samples::Ur5Dh());
  IkWorkspace ws(*model);
  IkRequest request;
  request.method = IkMethod::kAnalytic2Link;
  request.targets = {TargetAt(*model, NeutralConfiguration(*model), "tool0", true, false)};
  absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("analytic_2link"));
  auto three = iktest::Compile(samples::PlanarThreeLink());
  IkWorkspace ws3(*three);
  request.targets = {TargetAt(*three, NeutralConfiguration(*three), "tip", true, false)};
  EXPECT_EQ(SolveIk(*three, ws3, request).status().code(), absl::StatusCode::kInvalidArgument);
}

// ---------------------------------------------------------------------------------------------
// Unreachable targets with the iterative methods.

TEST(UnreachableTest, BestConfigurationAndSensibleErrors) {
  auto model = iktest::Compile(samples::Ur5Dh());
  IkWorkspace ws(*model);
  const Eigen::Vector3d far(3.0, 1.0, 0.5);  // the UR5 reaches ~1 m
  const Pose base = WorldPose(*model, NeutralConfiguration(*model), "link1");
  for (IkMethod m : {IkMethod::kDampedLeastSquares, IkMethod::kPseudoinverse,
                     IkMethod::kJacobianTranspose, IkMethod::kCcd, IkMethod::kFabrik}) {
    SCOPED_TRACE(IkMethodName(m));
    IkRequest request;
    request.method = m;
    IkTarget t;
    t.frame = "tool0";
    t.position = far;
    request.targets = {t};
    request.max_iterations = 3000;
    absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_FALSE(r->converged);
    EXPECT_EQ(r->stop_reason, StopReason::kUnreachable);
    EXPECT_TRUE(WithinLimits(*model, r->q));
    // The reported error is the real one, and the arm points at the target: the error is close
    // to the distance minus the arm's reach.
    const Pose tip = WorldPose(*model, r->q, "tool0");
    EXPECT_NEAR(r->position_error, (tip.translation - far).norm(), 1e-12);
    ASSERT_EQ(r->target_errors.size(), 1u);
    EXPECT_EQ(r->target_errors[0].position_error, r->position_error);
    EXPECT_EQ(r->orientation_error, 0.0);
    const double distance = (far - base.translation).norm();
    EXPECT_GT(r->position_error, distance - 1.3);
    EXPECT_LT(r->position_error, distance - 0.7);
  }
}

// ---------------------------------------------------------------------------------------------
// Joint limits.

// A planar 3-link arm whose elbow is limited to [-0.4, 0.4] rad.
Skeleton LimitedPlanar() {
  Skeleton s = samples::PlanarThreeLink();
  for (FrameSpec& f : s.frames) {
    if (f.type == JointType::kRevolute) {
      f.lower = {-0.4};
      f.upper = {0.4};
    }
  }
  return s;
}

TEST(LimitsTest, ColumnRemovalHoldsJointsAtLimits) {
  auto model = iktest::Compile(LimitedPlanar());
  IkWorkspace ws(*model);
  // A target reachable within the limits only with a joint exactly at a limit: FK of a
  // configuration with joints 2 and 3 at their upper limit.
  Eigen::VectorXd q_goal(3);
  q_goal << 0.2, 0.4, 0.4;
  for (IkMethod m : {IkMethod::kDampedLeastSquares, IkMethod::kPseudoinverse}) {
    SCOPED_TRACE(IkMethodName(m));
    IkRequest request;
    request.method = m;
    request.targets = {TargetAt(*model, q_goal, "tip", true, false)};
    request.seed = Eigen::Vector3d(0.0, 0.35, 0.35);
    request.restarts = false;
    request.max_iterations = 5000;
    request.max_attempt_iterations = 5000;
    absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_TRUE(r->converged) << StopReasonName(r->stop_reason) << " " << r->position_error;
    EXPECT_GT(r->limit_holds, 0) << "the column-removal path was not exercised";
    EXPECT_TRUE(WithinLimits(*model, r->q));
    ExpectReaches(*model, request, *r);
  }
}

TEST(LimitsTest, NeverViolatedAndIgnoredWhenAsked) {
  auto model = iktest::Compile(LimitedPlanar());
  IkWorkspace ws(*model);
  Rng rng(3);
  int outside_when_ignored = 0;
  for (int i = 0; i < 20; ++i) {
    IkTarget t;
    t.frame = "tip";
    const double a = rng.Uniform(-M_PI, M_PI), r = rng.Uniform(0.3, 2.3);
    t.position = Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0.0);  // often out of limits
    for (IkMethod m : {IkMethod::kDampedLeastSquares, IkMethod::kPseudoinverse,
                       IkMethod::kJacobianTranspose, IkMethod::kCcd, IkMethod::kFabrik}) {
      SCOPED_TRACE(IkMethodName(m));
      IkRequest request;
      request.method = m;
      request.targets = {t};
      request.max_iterations = 2000;
      request.random_seed = i;
      absl::StatusOr<IkResult> res = SolveIk(*model, ws, request);
      ASSERT_TRUE(res.ok()) << res.status();
      EXPECT_TRUE(WithinLimits(*model, res->q)) << res->q.transpose();
      if (m == IkMethod::kDampedLeastSquares) {
        request.respect_joint_limits = false;
        res = SolveIk(*model, ws, request);
        ASSERT_TRUE(res.ok());
        if (!WithinLimits(*model, res->q)) ++outside_when_ignored;
      }
    }
  }
  EXPECT_GT(outside_when_ignored, 0);
}

TEST(LimitsTest, SeedOutsideLimitsIsClamped) {
  auto model = iktest::Compile(LimitedPlanar());
  IkWorkspace ws(*model);
  IkRequest request;
  request.targets = {TargetAt(*model, Eigen::Vector3d(0.1, 0.1, 0.1), "tip", true, false)};
  request.seed = Eigen::Vector3d(2.0, -2.0, 2.0);
  absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->converged);
  EXPECT_TRUE(WithinLimits(*model, r->q));
}

// ---------------------------------------------------------------------------------------------
// Several targets on a tree: TALOS, both hands and a foot.

TEST(MultiTargetTest, TalosBothHandsAndFoot) {
  auto model = iktest::LoadShared("talos_full_v2.urdf");
  if (model == nullptr) {
    GTEST_SKIP() << "talos_full_v2.urdf not found under " << iktest::ModelsDir();
  }
  IkWorkspace ws(*model);
  const std::vector<std::string> frames = {"gripper_left_base_link", "gripper_right_base_link",
                                           "left_sole_link"};
  Rng rng(11);
  for (IkMethod m : {IkMethod::kDampedLeastSquares, IkMethod::kPseudoinverse, IkMethod::kCcd,
                     IkMethod::kFabrik, IkMethod::kJacobianTranspose}) {
    SCOPED_TRACE(IkMethodName(m));
    const bool pose = m == IkMethod::kDampedLeastSquares || m == IkMethod::kPseudoinverse;
    for (int i = 0; i < (pose ? 5 : 2); ++i) {
      const Eigen::VectorXd q = RandomConfiguration(*model, rng);
      IkRequest request;
      request.method = m;
      request.max_iterations = 200000;
      for (size_t k = 0; k < frames.size(); ++k) {
        request.targets.push_back(TargetAt(*model, q, frames[k], true, pose));
        request.targets.back().position_weight = k == 2 ? 2.0 : 1.0;  // the foot matters more
      }
      absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
      ASSERT_TRUE(r.ok()) << r.status();
      ASSERT_TRUE(r->converged) << StopReasonName(r->stop_reason) << " pos " << r->position_error
                                << " rot " << r->orientation_error;
      ASSERT_EQ(r->target_errors.size(), 3u);
      ExpectReaches(*model, request, *r);
      EXPECT_TRUE(WithinLimits(*model, r->q));
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Determinism: the same request gives the same answer, bit for bit (restarts included).

TEST(DeterminismTest, SameRequestSameBits) {
  auto model = iktest::Compile(samples::Iiwa14Dh());
  Rng rng(5);
  for (IkMethod m : {IkMethod::kDampedLeastSquares, IkMethod::kPseudoinverse, IkMethod::kCcd,
                     IkMethod::kFabrik, IkMethod::kJacobianTranspose}) {
    SCOPED_TRACE(IkMethodName(m));
    for (int i = 0; i < 5; ++i) {
      const Eigen::VectorXd q = RandomConfiguration(*model, rng);
      IkRequest request;
      request.method = m;
      request.random_seed = 99 + i;
      request.max_iterations = 3000;
      request.max_attempt_iterations = m == IkMethod::kJacobianTranspose ? 200 : 20;  // restarts
      const bool pose = m == IkMethod::kDampedLeastSquares || m == IkMethod::kPseudoinverse;
      request.targets = {TargetAt(*model, q, "flange", true, pose)};
      IkWorkspace ws1(*model);
      IkWorkspace ws2(*model);
      absl::StatusOr<IkResult> a = SolveIk(*model, ws1, request);
      absl::StatusOr<IkResult> b = SolveIk(*model, ws2, request);
      absl::StatusOr<IkResult> c = SolveIk(*model, ws1, request);  // reused workspace
      ASSERT_TRUE(a.ok() && b.ok() && c.ok());
      for (const IkResult* x : {&*b, &*c}) {
        ASSERT_EQ(x->q.size(), a->q.size());
        EXPECT_EQ(std::memcmp(x->q.data(), a->q.data(), sizeof(double) * a->q.size()), 0);
        EXPECT_EQ(x->iterations, a->iterations);
        EXPECT_EQ(x->restarts, a->restarts);
        EXPECT_EQ(x->converged, a->converged);
        EXPECT_EQ(x->position_error, a->position_error);
      }
    }
  }
}

TEST(DeterminismTest, DifferentRandomSeedsExploreDifferently) {
  auto model = iktest::Compile(samples::Ur5Dh());
  IkWorkspace ws(*model);
  IkRequest request;
  request.closed_form = false;  // restarts of the iterative method
  IkTarget t;
  t.frame = "tool0";
  t.position = Eigen::Vector3d(0.3, 0.2, 0.4);
  t.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(2.0, Eigen::Vector3d::UnitX()));
  request.targets = {t};
  request.continuity = Continuity::kFirstSolution;
  request.seed = Eigen::VectorXd::Constant(6, 2.0);
  request.max_attempt_iterations = 1;  // every attempt ends after one iteration
  request.max_restarts = 3;
  request.random_seed = 1;
  absl::StatusOr<IkResult> a = SolveIk(*model, ws, request);
  request.random_seed = 2;
  absl::StatusOr<IkResult> b = SolveIk(*model, ws, request);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->restarts, 3);
  EXPECT_NE(a->q, b->q);
}

// One Model shared by several threads, each with its own IkWorkspace: the same answers as alone.
TEST(DeterminismTest, SharedModelAcrossThreads) {
  auto model = iktest::Compile(samples::Ur5Dh());
  Rng rng(8);
  std::vector<IkRequest> requests;
  for (int i = 0; i < 16; ++i) {
    IkRequest r;
    r.targets = {TargetAt(*model, RandomConfiguration(*model, rng), "tool0", true, true)};
    r.random_seed = i;
    requests.push_back(r);
  }
  std::vector<Eigen::VectorXd> alone;
  IkWorkspace ws(*model);
  for (const IkRequest& r : requests) alone.push_back(SolveIk(*model, ws, r)->q);
  std::vector<std::vector<Eigen::VectorXd>> got(4);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      IkWorkspace own(*model);
      for (int rep = 0; rep < 3; ++rep) {
        for (const IkRequest& r : requests) got[t].push_back(SolveIk(*model, own, r)->q);
      }
    });
  }
  for (std::thread& th : threads) th.join();
  for (int t = 0; t < 4; ++t) {
    ASSERT_EQ(got[t].size(), 3 * requests.size());
    for (size_t k = 0; k < got[t].size(); ++k) EXPECT_EQ(got[t][k], alone[k % requests.size()]);
  }
}

// ---------------------------------------------------------------------------------------------
// Deadline: behaviour, with generous margins.

TEST(DeadlineTest, RespectedWhenNoSolutionExists) {
  auto model = iktest::Compile(samples::PlanarThreeLink());
  IkWorkspace ws(*model);
  IkRequest request;
  IkTarget t;
  t.frame = "tip";
  t.position = Eigen::Vector3d(1.0, 0.5, 0.0);
  // A planar arm cannot tilt out of its plane: never converges, and is not provably out of
  // reach, so restarts go on until the deadline.
  t.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitX()));
  request.targets = {t};
  request.max_restarts = 1 << 30;
  // Only the deadline may stop it: on a fast idle machine the default iteration cap (100000)
  // was reached first by the cheap transpose iterations.
  request.max_iterations = std::numeric_limits<int>::max();
  for (IkMethod m : {IkMethod::kDampedLeastSquares, IkMethod::kCcd, IkMethod::kFabrik,
                     IkMethod::kJacobianTranspose, IkMethod::kPseudoinverse}) {
    SCOPED_TRACE(IkMethodName(m));
    request.method = m;
    const absl::Duration budget = absl::Milliseconds(30);
    const absl::Time start = absl::Now();
    request.deadline = start + budget;
    absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
    const absl::Duration took = absl::Now() - start;
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_FALSE(r->converged);
    EXPECT_EQ(r->stop_reason, StopReason::kDeadline);
    EXPECT_GE(took, budget - absl::Milliseconds(1)) << "restarts " << r->restarts;
    EXPECT_LT(took, budget + absl::Milliseconds(250));  // generous: sanitizers, loaded machines
    EXPECT_LE(r->elapsed, took);
    EXPECT_GT(r->restarts, 0);
  }
}

TEST(DeadlineTest, PastDeadlineReturnsSeed) {
  auto model = iktest::Compile(samples::PlanarThreeLink());
  IkWorkspace ws(*model);
  IkRequest request;
  request.targets = {TargetAt(*model, Eigen::Vector3d(0.5, 0.5, 0.5), "tip", true, false)};
  request.seed = Eigen::Vector3d(0.1, 0.2, 0.3);
  request.deadline = absl::Now() - absl::Seconds(1);
  absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->converged);
  EXPECT_EQ(r->stop_reason, StopReason::kDeadline);
  EXPECT_EQ(r->iterations, 0);
  EXPECT_EQ(r->q, request.seed);
}

TEST(IterationLimitTest, ZeroIterationsEvaluatesSeed) {
  auto model = iktest::Compile(samples::PlanarThreeLink());
  IkWorkspace ws(*model);
  IkRequest request;
  request.targets = {TargetAt(*model, Eigen::Vector3d(0.5, 0.5, 0.5), "tip", true, false)};
  request.seed = Eigen::Vector3d(0.5, 0.5, 0.5);
  request.max_iterations = 0;
  absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->converged);  // the seed already solves it
  request.seed = Eigen::Vector3d(0.0, 0.0, 0.0);
  r = SolveIk(*model, ws, request);
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->converged);
  EXPECT_EQ(r->stop_reason, StopReason::kIterationLimit);
  EXPECT_EQ(r->iterations, 0);
}

// ---------------------------------------------------------------------------------------------
// Orientation-only and position-only targets.

TEST(PartialTargetTest, OrientationOnly) {
  auto model = iktest::Compile(samples::Ur5Dh());
  IkWorkspace ws(*model);
  Rng rng(21);
  for (IkMethod m : {IkMethod::kDampedLeastSquares, IkMethod::kPseudoinverse, IkMethod::kCcd}) {
    SCOPED_TRACE(IkMethodName(m));
    for (int i = 0; i < 5; ++i) {
      const Eigen::VectorXd q = RandomConfiguration(*model, rng);
      IkRequest request;
      request.method = m;
      request.max_iterations = 100000;
      request.targets = {TargetAt(*model, q, "tool0", false, true)};
      absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
      ASSERT_TRUE(r.ok()) << r.status();
      ASSERT_TRUE(r->converged);
      EXPECT_EQ(r->position_error, 0.0);
      EXPECT_LE(r->orientation_error, 1e-5);
      ExpectReaches(*model, request, *r);
    }
  }
}

TEST(PartialTargetTest, PositionOnlyWithPointInFrame) {
  auto model = iktest::Compile(samples::Iiwa14Dh());
  IkWorkspace ws(*model);
  Rng rng(22);
  const Eigen::Vector3d point(0.05, -0.02, 0.1);  // a tool point off the flange
  for (int i = 0; i < 10; ++i) {
    const Eigen::VectorXd q = RandomConfiguration(*model, rng);
    const Pose p = WorldPose(*model, q, "flange");
    IkRequest request;
    IkTarget t;
    t.frame = "flange";
    t.point_in_frame = point;
    t.position = p.rotation * point + p.translation;
    request.targets = {t};
    absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_TRUE(r->converged);
    EXPECT_EQ(r->orientation_error, 0.0);
    ExpectReaches(*model, request, *r);
  }
}

// ---------------------------------------------------------------------------------------------
// Ball and prismatic joints (the lecture's joint set).

Skeleton BallChain() {
  Skeleton s;
  s.name = "ball_chain";
  FrameSpec root;
  root.name = "root";
  s.frames.push_back(root);
  FrameSpec shoulder;
  shoulder.name = "upper";
  shoulder.parent = "root";
  shoulder.type = JointType::kBall;
  s.frames.push_back(shoulder);
  FrameSpec elbow;
  elbow.name = "lower";
  elbow.parent = "upper";
  elbow.type = JointType::kBall;
  elbow.position = Eigen::Vector3d(0.0, 0.0, 1.0);
  s.frames.push_back(elbow);
  FrameSpec hand;
  hand.name = "hand";
  hand.parent = "lower";
  hand.position = Eigen::Vector3d(0.0, 0.0, 0.8);
  s.frames.push_back(hand);
  return s;
}

TEST(JointTypesTest, BallJoints) {
  auto model = iktest::Compile(BallChain());
  IkWorkspace ws(*model);
  Rng rng(31);
  for (IkMethod m : {IkMethod::kDampedLeastSquares, IkMethod::kPseudoinverse, IkMethod::kCcd,
                     IkMethod::kFabrik, IkMethod::kJacobianTranspose}) {
    SCOPED_TRACE(IkMethodName(m));
    const bool pose = m == IkMethod::kDampedLeastSquares || m == IkMethod::kPseudoinverse;
    for (int i = 0; i < 5; ++i) {
      const Eigen::VectorXd q = RandomConfiguration(*model, rng);
      IkRequest request;
      request.method = m;
      request.max_iterations = 100000;
      request.targets = {TargetAt(*model, q, "hand", true, pose)};
      absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
      ASSERT_TRUE(r.ok()) << r.status();
      ASSERT_TRUE(r->converged) << StopReasonName(r->stop_reason) << " " << r->position_error;
      ExpectReaches(*model, request, *r);
      EXPECT_NEAR(r->q.segment<4>(0).norm(), 1.0, 1e-12);
      EXPECT_NEAR(r->q.segment<4>(4).norm(), 1.0, 1e-12);
    }
  }
}

// The lecture's exercise: a prismatic joint then pins.
Skeleton PrismaticArm() {
  Skeleton s;
  s.name = "prismatic_arm";
  FrameSpec root;
  root.name = "root";
  s.frames.push_back(root);
  FrameSpec slide;
  slide.name = "slide";
  slide.parent = "root";
  slide.type = JointType::kPrismatic;
  slide.axis = Eigen::Vector3d(1.0, 1.0, 0.0);
  slide.lower = {-0.5};
  slide.upper = {0.5};
  s.frames.push_back(slide);
  FrameSpec a;
  a.name = "a";
  a.parent = "slide";
  a.type = JointType::kRevolute;
  a.position = Eigen::Vector3d(0.2, 0.0, 0.0);
  a.lower = {-2.5};
  a.upper = {2.5};
  s.frames.push_back(a);
  FrameSpec b = a;
  b.name = "b";
  b.parent = "a";
  b.position = Eigen::Vector3d(0.6, 0.0, 0.0);
  s.frames.push_back(b);
  FrameSpec tip;
  tip.name = "tip";
  tip.parent = "b";
  tip.position = Eigen::Vector3d(0.4, 0.0, 0.0);
  s.frames.push_back(tip);
  return s;
}

TEST(JointTypesTest, PrismaticJoint) {
  auto model = iktest::Compile(PrismaticArm());
  IkWorkspace ws(*model);
  Rng rng(41);
  for (IkMethod m : {IkMethod::kDampedLeastSquares, IkMethod::kPseudoinverse, IkMethod::kCcd,
                     IkMethod::kFabrik, IkMethod::kJacobianTranspose}) {
    SCOPED_TRACE(IkMethodName(m));
    for (int i = 0; i < 5; ++i) {
      const Eigen::VectorXd q = RandomConfiguration(*model, rng);
      IkRequest request;
      request.method = m;
      request.max_iterations = 100000;
      request.targets = {TargetAt(*model, q, "tip", true, false)};
      absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
      ASSERT_TRUE(r.ok()) << r.status();
      ASSERT_TRUE(r->converged) << StopReasonName(r->stop_reason) << " " << r->position_error;
      ExpectReaches(*model, request, *r);
      EXPECT_TRUE(WithinLimits(*model, r->q));
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Continuity: nearest-to-seed is never farther than first-found.

TEST(ContinuityTest, NearestToSeedIsNearer) {
  auto model = iktest::Compile(samples::Ur5Dh());
  IkWorkspace ws(*model);
  Rng rng(51);
  for (int i = 0; i < 5; ++i) {
    const Eigen::VectorXd q = RandomConfiguration(*model, rng);
    IkRequest request;
    request.closed_form = false;  // restarts of the iterative method
    request.targets = {TargetAt(*model, q, "tool0", true, true)};
    request.seed = RandomConfiguration(*model, rng);
    request.random_seed = i;
    absl::StatusOr<IkResult> first = SolveIk(*model, ws, request);
    request.continuity = Continuity::kNearestToSeed;
    request.max_restarts = 30;
    absl::StatusOr<IkResult> nearest = SolveIk(*model, ws, request);
    ASSERT_TRUE(first.ok() && nearest.ok());
    ASSERT_TRUE(first->converged && nearest->converged);
    ExpectReaches(*model, request, *nearest);
    EXPECT_EQ(nearest->restarts, 30);
    EXPECT_LE((nearest->q - request.seed).norm(), (first->q - request.seed).norm() + 1e-9);
  }
}

// ---------------------------------------------------------------------------------------------
// Bad requests: exact codes, messages naming the field.

class BadRequestTest : public testing::Test {
 protected:
  void SetUp() override {
    model_ = iktest::Compile(samples::Ur5Dh());
    ws_ = std::make_unique<IkWorkspace>(*model_);
    good_.targets = {TargetAt(*model_, NeutralConfiguration(*model_), "tool0", true, true)};
  }
  void Expect(const IkRequest& r, absl::StatusCode code, const std::string& field) {
    absl::StatusOr<IkResult> res = SolveIk(*model_, *ws_, r);
    EXPECT_EQ(res.status().code(), code) << res.status();
    EXPECT_THAT(std::string(res.status().message()), HasSubstr(field));
  }
  std::shared_ptr<const Model> model_;
  std::unique_ptr<IkWorkspace> ws_;
  IkRequest good_;
};

TEST_F(BadRequestTest, GoodRequestIsOk) { EXPECT_TRUE(SolveIk(*model_, *ws_, good_).ok()); }

TEST_F(BadRequestTest, Codes) {
  using C = absl::StatusCode;
  IkRequest r = good_;
  r.targets[0].frame = "no_such_frame";
  Expect(r, C::kNotFound, "targets[0].frame");
  r = good_;
  r.seed = Eigen::VectorXd::Zero(5);
  Expect(r, C::kInvalidArgument, "seed has size 5");
  r = good_;
  r.seed = Eigen::VectorXd::Zero(6);
  r.seed[2] = std::nan("");
  Expect(r, C::kInvalidArgument, "seed[2]");
  r = good_;
  r.targets[0].position = Eigen::Vector3d(0, std::nan(""), 0);
  Expect(r, C::kInvalidArgument, "targets[0].position");
  r = good_;
  r.targets[0].orientation = Eigen::Quaterniond(1.0, 0.1, 0.0, 0.0);
  Expect(r, C::kInvalidArgument, "targets[0].orientation");
  r = good_;
  r.targets[0].position.reset();
  r.targets[0].orientation.reset();
  Expect(r, C::kInvalidArgument, "neither position nor orientation");
  r = good_;
  r.targets.clear();
  Expect(r, C::kInvalidArgument, "targets");
  r = good_;
  r.position_tolerance = 0.0;
  Expect(r, C::kInvalidArgument, "position_tolerance");
  r = good_;
  r.orientation_tolerance = -1e-3;
  Expect(r, C::kInvalidArgument, "orientation_tolerance");
  r = good_;
  r.position_tolerance = std::nan("");
  Expect(r, C::kInvalidArgument, "position_tolerance");
  r = good_;
  r.max_iterations = -1;
  Expect(r, C::kInvalidArgument, "max_iterations");
  r = good_;
  r.max_attempt_iterations = -5;
  Expect(r, C::kInvalidArgument, "max_attempt_iterations");
  r = good_;
  r.max_restarts = -1;
  Expect(r, C::kInvalidArgument, "max_restarts");
  r = good_;
  r.step_length = 0.0;
  Expect(r, C::kInvalidArgument, "step_length");
  r = good_;
  r.step_length = 3.0;
  Expect(r, C::kInvalidArgument, "step_length");
  r = good_;
  r.initial_damping = -1.0;
  Expect(r, C::kInvalidArgument, "initial_damping");
  r = good_;
  r.targets[0].position_weight = -1.0;
  Expect(r, C::kInvalidArgument, "targets[0].position_weight");
  r = good_;
  r.targets[0].orientation_weight = std::nan("");
  Expect(r, C::kInvalidArgument, "targets[0].orientation_weight");
  r = good_;
  r.targets[0].point_in_frame = Eigen::Vector3d(INFINITY, 0, 0);
  Expect(r, C::kInvalidArgument, "targets[0].point_in_frame");
  r = good_;
  r.locked_joints = {"joint1", "nope"};
  Expect(r, C::kNotFound, "locked_joints[1]");
  r = good_;
  r.method = static_cast<IkMethod>(42);
  Expect(r, C::kInvalidArgument, "method");
  // A workspace built for another model.
  auto other = iktest::Compile(samples::Iiwa14Dh());
  IkWorkspace other_ws(*other);
  absl::StatusOr<IkResult> res = SolveIk(*model_, other_ws, good_);
  EXPECT_EQ(res.status().code(), C::kInvalidArgument);
  EXPECT_THAT(std::string(res.status().message()), HasSubstr("workspace"));
}

TEST_F(BadRequestTest, FixedJointCannotBeLocked) {
  IkRequest r = good_;
  r.locked_joints = {"tool0"};  // the fixed tip frame's joint
  Expect(r, absl::StatusCode::kInvalidArgument, "locked_joints[0]");
}

TEST(MethodNamesTest, RoundTrip) {
  for (IkMethod m :
       {IkMethod::kAnalytic2Link, IkMethod::kPseudoinverse, IkMethod::kDampedLeastSquares,
        IkMethod::kJacobianTranspose, IkMethod::kCcd, IkMethod::kFabrik}) {
    absl::StatusOr<IkMethod> back = IkMethodFromName(IkMethodName(m));
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(*back, m);
  }
  EXPECT_EQ(std::string(IkMethodName(IkMethod::kDampedLeastSquares)), "damped_least_squares");
  EXPECT_EQ(IkMethodFromName("newton").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(std::string(StopReasonName(StopReason::kUnreachable)), "unreachable");
}

// A locked joint keeps its seed value; the others solve around it.
TEST(LockedJointsTest, LockedJointKeepsSeed) {
  auto model = iktest::Compile(samples::PlanarThreeLink());
  IkWorkspace ws(*model);
  IkRequest request;
  request.targets = {TargetAt(*model, Eigen::Vector3d(0.3, 0.5, 0.7), "tip", true, false)};
  request.seed = Eigen::Vector3d(0.3, 0.0, 0.0);
  request.locked_joints = {"theta1"};
  absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->converged);
  EXPECT_EQ(r->q[0], 0.3);
  ExpectReaches(*model, request, *r);
}

}  // namespace
}  // namespace kin

namespace kin {
namespace {

// A quaternion printed with 4 digits and pasted back (norm off by ~1e-4) is accepted and
// normalized; one farther from unit than kUnitQuaternionTolerance is refused with its norm.
TEST(QuaternionTolerance, RoundedQuaternionsAreAcceptedAndNormalized) {
  const auto model = iktest::Compile(samples::Ur5Dh());
  ASSERT_NE(model, nullptr);
  Eigen::VectorXd q(6);
  q << 0.2, -1.0, 1.2, -0.8, 0.9, 0.3;
  IkTarget exact = iktest::TargetAt(*model, q, "tool0", true, true);
  IkTarget rounded = exact;
  Eigen::Vector4d c = exact.orientation->coeffs();
  for (int i = 0; i < 4; ++i) c[i] = std::round(c[i] * 1e4) / 1e4;
  rounded.orientation = Eigen::Quaterniond(c[3], c[0], c[1], c[2]);
  ASSERT_NE(rounded.orientation->norm(), 1.0);
  IkWorkspace ws(*model);
  IkRequest request;
  request.targets = {rounded};
  request.closed_form = false;
  absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->converged);
  // It reached the normalized rotation.
  const Pose p = iktest::WorldPose(*model, r->q, "tool0");
  EXPECT_LE(iktest::AngleBetween(p.rotation, rounded.orientation->normalized().toRotationMatrix()),
            request.orientation_tolerance * (1 + 1e-9));
  IkTarget far = exact;
  far.orientation->coeffs() *= 1.002;
  request.targets = {far};
  r = SolveIk(*model, ws, request);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("targets[0].orientation"), std::string::npos) << r.status();
  EXPECT_NE(r.status().message().find("norm 1.002"), std::string::npos) << r.status();
  EXPECT_NE(r.status().message().find("0.001"), std::string::npos) << r.status();
}

}  // namespace
}  // namespace kin
