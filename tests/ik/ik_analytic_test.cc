// SPDX-License-Identifier: Apache-2.0
// Closed-form IK (method analytic, analytic.h): the subproblems against constructed problems,
// then every solution on the UR5 (three parallel axes), the PUMA 560 (spherical wrist), the
// shared UR5 URDF and 7-joint arms, each checked by the core library's forward kinematics
// (ComputeFramePose, independent of the solver), the generating configuration found among them,
// the numeric solver's solutions from many seeds all in the closed-form set, singular poses,
// refused geometries and DescribeChain.

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "ik_test_util.h"
#include "kinematics/ik/analytic.h"
#include "kinematics/ik/ik.h"
#include "kinematics/ik/subproblems.h"
#include "kinematics/rotation.h"
#include "kinematics/samples.h"

namespace kin {
namespace {

using ik_internal::AxisRotation;
using iktest::AngleBetween;
using iktest::WorldPose;
using ::testing::HasSubstr;

Eigen::Vector3d RandomUnit(Rng& rng) {
  Eigen::Vector3d v(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
  return v.normalized();
}
Eigen::Vector3d RandomVector(Rng& rng) {
  return Eigen::Vector3d(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
}
// Angular distance modulo 2 pi.
double AngleGap(double a, double b) { return std::abs(std::remainder(a - b, 2 * kPi)); }

TEST(Subproblems, OneRecoversTheAngle) {
  Rng rng(11);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d k = RandomUnit(rng);
    const Eigen::Vector3d p1 = RandomVector(rng);
    const double theta = rng.Uniform(-kPi, kPi);
    bool degenerate = false;
    const double t = ik_internal::Subproblem1(k, p1, AxisRotation(k, theta) * p1, 0.0, &degenerate);
    EXPECT_FALSE(degenerate);
    EXPECT_LT(AngleGap(t, theta), 1e-9);
  }
  bool degenerate = false;
  const Eigen::Vector3d k = Eigen::Vector3d::UnitZ();
  EXPECT_EQ(ik_internal::Subproblem1(k, 2 * k, 2 * k, 0.25, &degenerate), 0.25);
  EXPECT_TRUE(degenerate);
}

TEST(Subproblems, ThreeAndFourFindTheAngleAndOnlySolutions) {
  Rng rng(12);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d k = RandomUnit(rng);
    const Eigen::Vector3d h = RandomUnit(rng);
    const Eigen::Vector3d p1 = RandomVector(rng);
    const Eigen::Vector3d p2 = RandomVector(rng);
    const double theta = rng.Uniform(-kPi, kPi);
    double out[2];
    bool degenerate = false;
    const double d = (AxisRotation(k, theta) * p1 - p2).norm();
    const int n3 = ik_internal::Subproblem3(k, p1, p2, d, 0.0, out, &degenerate);
    ASSERT_GE(n3, 1);
    bool found = false;
    for (int j = 0; j < n3; ++j) {
      EXPECT_NEAR((AxisRotation(k, out[j]) * p1 - p2).norm(), d, 1e-9);
      found = found || AngleGap(out[j], theta) < 1e-7;
    }
    EXPECT_TRUE(found) << "subproblem 3 missed theta " << theta;
    const double d4 = h.dot(AxisRotation(k, theta) * p1);
    const int n4 = ik_internal::Subproblem4(h, k, p1, d4, 0.0, out, &degenerate);
    ASSERT_GE(n4, 1);
    found = false;
    for (int j = 0; j < n4; ++j) {
      EXPECT_NEAR(h.dot(AxisRotation(k, out[j]) * p1), d4, 1e-9);
      found = found || AngleGap(out[j], theta) < 1e-7;
    }
    EXPECT_TRUE(found) << "subproblem 4 missed theta " << theta;
    // Beyond reach: no solution.
    EXPECT_EQ(
        ik_internal::Subproblem3(k, p1, p2, p1.norm() + p2.norm() + 0.1, 0.0, out, &degenerate), 0);
  }
}

TEST(Subproblems, TwoFindsBothAngles) {
  Rng rng(13);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d k1 = RandomUnit(rng);
    const Eigen::Vector3d k2 = RandomUnit(rng);
    const Eigen::Vector3d p1 = RandomVector(rng);
    const double t1 = rng.Uniform(-kPi, kPi);
    const double t2 = rng.Uniform(-kPi, kPi);
    // rot(k1, t1) p1 = rot(k2, t2) p2
    const Eigen::Vector3d p2 = AxisRotation(k2, -t2) * AxisRotation(k1, t1) * p1;
    double a[2];
    double b[2];
    bool degenerate = false;
    const int n = ik_internal::Subproblem2(k1, p1, k2, p2, 0.0, 0.0, a, b, &degenerate);
    ASSERT_GE(n, 1);
    bool found = false;
    for (int j = 0; j < n; ++j) {
      EXPECT_LT((AxisRotation(k1, a[j]) * p1 - AxisRotation(k2, b[j]) * p2).norm(), 1e-9);
      found = found || (AngleGap(a[j], t1) < 1e-7 && AngleGap(b[j], t2) < 1e-7);
    }
    EXPECT_TRUE(found);
  }
}

// A full-pose analytic request for `tip` at q.
IkRequest PoseRequest(const Model& model, const Eigen::VectorXd& q, const std::string& tip,
                      const Eigen::VectorXd& seed) {
  IkRequest r;
  r.method = IkMethod::kAnalytic;
  r.targets = {iktest::TargetAt(model, q, tip, true, true)};
  r.seed = seed;
  r.position_tolerance = 1e-10;
  r.orientation_tolerance = 1e-10;
  return r;
}

// Largest per-joint gap modulo 2 pi over `frames`.
double JointGap(const Model& model, const std::vector<int>& frames, const Eigen::VectorXd& a,
                const Eigen::VectorXd& b) {
  double gap = 0.0;
  for (int f : frames) gap = std::max(gap, AngleGap(a[model.idx_q[f]], b[model.idx_q[f]]));
  return gap;
}

// Every solution reaches the target (independent FK), lies within the limits, solutions are
// distinct, sorted by distance to the seed, and the generating configuration is among them.
// Returns the number of solutions.
int CheckAllSolutions(const Model& model, const std::string& tip, const Eigen::VectorXd& q,
                      const Eigen::VectorXd& seed, int expected_total, IkResult* out = nullptr,
                      bool expect_generating = true) {
  IkWorkspace ws(model);
  const IkRequest request = PoseRequest(model, q, tip, seed);
  absl::StatusOr<IkResult> r = SolveIk(model, ws, request);
  EXPECT_TRUE(r.ok()) << r.status();
  if (!r.ok()) return 0;
  const Pose goal = WorldPose(model, q, tip);
  const std::vector<int> frames = iktest::ChainFrames(model, "world", tip);
  bool generating = false;
  double previous = -1.0;
  for (size_t i = 0; i < r->solutions.size(); ++i) {
    const Eigen::VectorXd& s = r->solutions[i];
    const Pose p = WorldPose(model, s, tip);
    EXPECT_LE((p.translation - goal.translation).norm(), 1e-10) << "solution " << i;
    EXPECT_LE(AngleBetween(p.rotation, goal.rotation), 1e-10) << "solution " << i;
    EXPECT_TRUE(WithinLimits(model, s)) << "solution " << i;
    for (size_t j = 0; j < i; ++j) {
      EXPECT_GT(JointGap(model, frames, s, r->solutions[j]), 1e-6) << i << " repeats " << j;
    }
    double distance = 0.0;
    for (int f : frames) {
      const double d = s[model.idx_q[f]] - seed[model.idx_q[f]];
      distance += d * d;
    }
    EXPECT_GE(distance, previous - 1e-12) << "solutions not sorted by distance to the seed";
    previous = distance;
    generating = generating || JointGap(model, frames, s, q) < 1e-6;
  }
  EXPECT_TRUE(generating || !expect_generating)
      << "the generating configuration is not among the " << r->solutions.size() << " solutions";
  if (expected_total > 0) {
    EXPECT_EQ(static_cast<int>(r->solutions.size()) + r->solutions_outside_limits, expected_total);
  }
  if (!r->solutions.empty()) {
    EXPECT_TRUE(r->converged);
    EXPECT_EQ(r->q, r->solutions[0]);
  }
  EXPECT_EQ(r->method, IkMethod::kAnalytic);
  if (out != nullptr) *out = *r;
  return static_cast<int>(r->solutions.size());
}

TEST(Analytic, Ur5DhHasEightSolutionsEveryOneReachingThePose) {
  const auto model = iktest::Compile(samples::Ur5Dh());
  ASSERT_NE(model, nullptr);
  const std::vector<int> frames = iktest::ChainFrames(*model, "world", "tool0");
  Rng rng(21);
  int eight = 0;
  for (int i = 0; i < 300; ++i) {
    const Eigen::VectorXd q = iktest::RandomOn(*model, frames, NeutralConfiguration(*model), rng);
    const Eigen::VectorXd seed =
        iktest::RandomOn(*model, frames, NeutralConfiguration(*model), rng);
    IkResult r;
    // Limits of +-2 pi keep every solution: fewer than 8 are poses where a branch has no real
    // root (the other shoulder or wrist branch out of reach; NumericSolutionsFromManySeeds...
    // checks that those are truly absent).
    const int n = CheckAllSolutions(*model, "tool0", q, seed, 0, &r);
    EXPECT_GE(n, 1) << "sample " << i;
    EXPECT_LE(n, 8) << "sample " << i;
    EXPECT_EQ(r.solutions_outside_limits, 0);
    EXPECT_EQ(r.geometry, ChainGeometry::kThreeParallel);
    eight += n == 8 ? 1 : 0;
  }
  EXPECT_GT(eight, 150) << "most random poses of the UR5 have 8 solutions";
}

TEST(Analytic, Puma560SphericalWristEightSolutionsLimitsApplied) {
  const auto model = iktest::Compile(samples::Puma560Dh());
  ASSERT_NE(model, nullptr);
  const std::vector<int> frames = iktest::ChainFrames(*model, "world", "flange");
  Rng rng(22);
  int dropped = 0;
  for (int i = 0; i < 300; ++i) {
    const Eigen::VectorXd q = iktest::RandomOn(*model, frames, NeutralConfiguration(*model), rng);
    IkResult r;
    CheckAllSolutions(*model, "flange", q, NeutralConfiguration(*model), 8, &r);
    EXPECT_EQ(r.geometry, ChainGeometry::kSphericalWristParallel);
    EXPECT_FALSE(r.geometry_reversed);
    dropped += r.solutions_outside_limits;
  }
  EXPECT_GT(dropped, 0) << "PUMA's limits should exclude some solutions";
}

TEST(Analytic, SharedUr5UrdfEightSolutions) {
  const auto model = iktest::LoadShared("ur5.urdf");
  if (model == nullptr) GTEST_SKIP() << "shared models not found at " << iktest::ModelsDir();
  const std::vector<int> frames = iktest::ChainFrames(*model, "world", "tool0");
  Rng rng(23);
  for (int i = 0; i < 200; ++i) {
    const Eigen::VectorXd q = iktest::RandomOn(*model, frames, NeutralConfiguration(*model), rng);
    const Eigen::VectorXd seed =
        iktest::RandomOn(*model, frames, NeutralConfiguration(*model), rng);
    IkResult r;
    const int n = CheckAllSolutions(*model, "tool0", q, seed, 0, &r);
    EXPECT_GE(n, 1);
    EXPECT_LE(n + r.solutions_outside_limits, 8);
    EXPECT_EQ(r.geometry, ChainGeometry::kThreeParallel);
  }
}

// The numeric solver from many seeds never finds a solution the closed form misses, and the
// closed form's set is what the numeric solver converges to.
TEST(Analytic, NumericSolutionsFromManySeedsAreInTheClosedFormSet) {
  const auto model = iktest::Compile(samples::Ur5Dh());
  ASSERT_NE(model, nullptr);
  const std::vector<int> frames = iktest::ChainFrames(*model, "world", "tool0");
  Rng rng(24);
  IkWorkspace ws(*model);
  // Poses with fewer than 8 solutions first (are the missing branches really absent?), then
  // generic ones.
  int fewer = 0;
  int eight = 0;
  while (fewer + eight < 8) {
    const Eigen::VectorXd q = iktest::RandomOn(*model, frames, NeutralConfiguration(*model), rng);
    IkRequest request = PoseRequest(*model, q, "tool0", NeutralConfiguration(*model));
    absl::StatusOr<IkResult> closed = SolveIk(*model, ws, request);
    ASSERT_TRUE(closed.ok()) << closed.status();
    const bool full = closed->solutions.size() == 8;
    if (full ? eight >= 3 : fewer >= 5) continue;
    (full ? eight : fewer) += 1;
    const int pose = fewer + eight;
    std::vector<bool> hit(closed->solutions.size(), false);
    request.method = IkMethod::kDampedLeastSquares;
    request.closed_form = false;
    for (int s = 0; s < 200; ++s) {
      request.seed = iktest::RandomOn(*model, frames, NeutralConfiguration(*model), rng);
      request.random_seed = s;
      absl::StatusOr<IkResult> numeric = SolveIk(*model, ws, request);
      ASSERT_TRUE(numeric.ok()) << numeric.status();
      if (!numeric->converged) continue;
      double nearest = 1e9;
      size_t which = 0;
      for (size_t k = 0; k < closed->solutions.size(); ++k) {
        const double gap = JointGap(*model, frames, numeric->q, closed->solutions[k]);
        if (gap < nearest) {
          nearest = gap;
          which = k;
        }
      }
      EXPECT_LT(nearest, 1e-6) << "numeric solution outside the closed-form set (pose " << pose
                               << ", seed " << s << ")";
      if (nearest < 1e-6) hit[which] = true;
    }
    int found = 0;
    for (bool h : hit) found += h ? 1 : 0;
    EXPECT_GE(found, std::min<int>(4, closed->solutions.size()))
        << "200 numeric solves found few of the closed-form solutions";
  }
}

TEST(Analytic, WristSingularPoseGivesARepresentativeAndTheContinuumFlag) {
  const auto model = iktest::Compile(samples::Ur5Dh());
  ASSERT_NE(model, nullptr);
  Eigen::VectorXd q(6);
  q << 0.3, -1.1, 1.4, -0.5, 0.0, 0.7;  // joint 5 at 0: axes 4 and 6 aligned
  IkWorkspace ws(*model);
  const IkRequest request = PoseRequest(*model, q, "tool0", q);
  absl::StatusOr<IkResult> result = SolveIk(*model, ws, request);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_TRUE(result->solution_continuum);
  ASSERT_FALSE(result->solutions.empty());
  const Pose goal = WorldPose(*model, q, "tool0");
  for (const Eigen::VectorXd& s : result->solutions) {
    const Pose p = WorldPose(*model, s, "tool0");
    EXPECT_LE((p.translation - goal.translation).norm(), 1e-10);
    EXPECT_LE(AngleBetween(p.rotation, goal.rotation), 1e-10);
  }
  // From the singular configuration itself, the nearest solution is the seed.
  EXPECT_LT((result->q - q).norm(), 1e-6);
}

TEST(Analytic, NearSingularPosesStillGiveVerifiedSolutions) {
  const auto model = iktest::Compile(samples::Ur5Dh());
  ASSERT_NE(model, nullptr);
  // Within 1e-10 of a singular pose the solutions are no longer isolated at the 1e-6 scale
  // (q4 + d, q6 - d reaches the pose within the tolerance for small d): every solution must
  // still reach it; the generating one is looked for only where the branches are apart.
  for (double q5 : {1e-4, 1e-6, 1e-8}) {
    Eigen::VectorXd q(6);
    q << -0.4, -1.3, 1.1, 0.2, q5, -0.6;
    EXPECT_GE(
        CheckAllSolutions(*model, "tool0", q, NeutralConfiguration(*model), 0, nullptr, q5 >= 1e-4),
        1);
  }
  // Shoulder: the wrist nearly over joint 1's axis is not reachable by the UR5 (its shoulder
  // offset d4), so elbow-stretched poses stand in: near the boundary of the workspace.
  Eigen::VectorXd q(6);
  q << 0.5, -0.7, 1e-5, 0.3, 1.2, 0.4;
  CheckAllSolutions(*model, "tool0", q, NeutralConfiguration(*model), 0);
}

TEST(Analytic, UnreachablePoseHasNoSolution) {
  const auto model = iktest::Compile(samples::Ur5Dh());
  ASSERT_NE(model, nullptr);
  IkWorkspace ws(*model);
  IkRequest request;
  request.method = IkMethod::kAnalytic;
  IkTarget t;
  t.frame = "tool0";
  t.position = Eigen::Vector3d(3.0, 0.0, 0.5);  // UR5 reaches ~0.95 m
  t.orientation = Eigen::Quaterniond::Identity();
  request.targets = {t};
  absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->solutions.empty());
  EXPECT_FALSE(r->converged);
  EXPECT_EQ(r->stop_reason, StopReason::kUnreachable);
}

// A DH arm of our own making: PUMA-like with a wrist offset `a5` along x of link 5.
Skeleton OffsetWristArm(double a5) {
  Skeleton s = samples::Puma560Dh();
  for (FrameSpec& f : s.frames) {
    if (f.name == "link6") f.position.x() += a5;
  }
  s.name = "offset_wrist";
  return s;
}

TEST(Analytic, RefusesGeometriesWithoutAClosedFormSayingWhy) {
  {
    const auto model = iktest::Compile(OffsetWristArm(0.0114));
    ASSERT_NE(model, nullptr);
    IkWorkspace ws(*model);
    Eigen::VectorXd q = NeutralConfiguration(*model);
    const IkRequest request = PoseRequest(*model, q, "flange", q);
    absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(r.status().message()),
                HasSubstr("axes 4, 5, 6 do not meet in one point (they pass 0.0"));
    // The default method iterates instead.
    IkRequest numeric = request;
    numeric.method = IkMethod::kDampedLeastSquares;
    absl::StatusOr<IkResult> n = SolveIk(*model, ws, numeric);
    ASSERT_TRUE(n.ok()) << n.status();
    EXPECT_EQ(n->method, IkMethod::kDampedLeastSquares);
    EXPECT_TRUE(n->converged);
  }
  {
    const auto model = iktest::Compile(samples::PlanarThreeLink());
    IkWorkspace ws(*model);
    IkRequest request;
    request.method = IkMethod::kAnalytic;
    request.targets = {iktest::TargetAt(*model, NeutralConfiguration(*model), "tip", true, true)};
    absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(r.status().message()), HasSubstr("3 degrees of freedom move"));
  }
  {
    // Position only.
    const auto model = iktest::Compile(samples::Ur5Dh());
    IkWorkspace ws(*model);
    IkRequest request;
    request.method = IkMethod::kAnalytic;
    request.targets = {
        iktest::TargetAt(*model, NeutralConfiguration(*model), "tool0", true, false)};
    absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
    ASSERT_FALSE(r.ok());
    EXPECT_THAT(std::string(r.status().message()), HasSubstr("full pose"));
    request.redundancy_samples = 0;
    r = SolveIk(*model, ws, request);
    ASSERT_FALSE(r.ok());
    EXPECT_THAT(std::string(r.status().message()), HasSubstr("redundancy_samples"));
  }
}

TEST(Analytic, DefaultMethodAnswersInClosedFormNearestToTheSeed) {
  const auto model = iktest::Compile(samples::Ur5Dh());
  ASSERT_NE(model, nullptr);
  const std::vector<int> frames = iktest::ChainFrames(*model, "world", "tool0");
  Rng rng(25);
  IkWorkspace ws(*model);
  for (int i = 0; i < 50; ++i) {
    const Eigen::VectorXd q = iktest::RandomOn(*model, frames, NeutralConfiguration(*model), rng);
    const Eigen::VectorXd seed =
        iktest::RandomOn(*model, frames, NeutralConfiguration(*model), rng);
    IkRequest request = PoseRequest(*model, q, "tool0", seed);
    request.method = IkMethod::kDampedLeastSquares;
    absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_EQ(r->method, IkMethod::kAnalytic);
    EXPECT_TRUE(r->converged);
    iktest::ExpectReaches(*model, request, *r);
    ASSERT_FALSE(r->solutions.empty());
    const auto dist = [&](const Eigen::VectorXd& s) { return (s - seed).squaredNorm(); };
    for (const Eigen::VectorXd& s : r->solutions) EXPECT_LE(dist(r->q), dist(s) + 1e-12);
    request.closed_form = false;
    r = SolveIk(*model, ws, request);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->method, IkMethod::kDampedLeastSquares);
    EXPECT_TRUE(r->solutions.empty());
  }
}

TEST(Analytic, ToolOffsetAndFixedReferenceFrameAreAccepted) {
  const auto model = iktest::Compile(samples::Ur5Dh());
  ASSERT_NE(model, nullptr);
  Eigen::VectorXd q(6);
  q << 0.2, -1.0, 1.2, -0.8, 0.9, 0.3;
  const Eigen::Quaterniond tool(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()));
  const Eigen::Vector3d point(0.01, -0.02, 0.15);
  const Pose frame = WorldPose(*model, q, "tool0");
  IkTarget t;
  t.frame = "tool0";
  t.point_in_frame = point;
  t.tool_orientation = tool;
  t.reference_frame = "base_link";
  t.position = frame.rotation * point + frame.translation;
  t.orientation = Eigen::Quaterniond(frame.rotation * tool.toRotationMatrix());
  IkRequest request;
  request.method = IkMethod::kAnalytic;
  request.targets = {t};
  request.position_tolerance = 1e-10;
  request.orientation_tolerance = 1e-10;
  IkWorkspace ws(*model);
  absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->solutions.size(), 8u);
  bool generating = false;
  for (const Eigen::VectorXd& s : r->solutions) {
    const Pose p = WorldPose(*model, s, "tool0");
    EXPECT_LE((p.rotation * point + p.translation - *t.position).norm(), 1e-10);
    EXPECT_LE(AngleBetween(p.rotation * tool.toRotationMatrix(), t.orientation->toRotationMatrix()),
              1e-10);
    generating = generating || (s - q).cwiseAbs().maxCoeff() < 1e-6;
  }
  EXPECT_TRUE(generating);
}

TEST(Analytic, SevenJointArmSampledByOneJoint) {
  const auto model = iktest::Compile(samples::Iiwa14Dh());
  ASSERT_NE(model, nullptr);
  const std::vector<int> frames = iktest::ChainFrames(*model, "world", "flange");
  Rng rng(26);
  IkWorkspace ws(*model);
  int solved = 0;
  int total = 0;
  int spread = 0;
  for (const char* joint : {"", "joint7"}) {
    for (int i = 0; i < 20; ++i) {
      const Eigen::VectorXd q = iktest::RandomOn(*model, frames, NeutralConfiguration(*model), rng);
      IkRequest request = PoseRequest(*model, q, "flange", NeutralConfiguration(*model));
      request.redundancy_samples = 16;
      request.redundancy_joint = joint;
      absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
      ASSERT_TRUE(r.ok()) << r.status();
      EXPECT_FALSE(r->redundancy_joint.empty());
      if (std::string(joint) == "joint7") {
        EXPECT_EQ(r->redundancy_joint, "joint7");
        EXPECT_TRUE(r->geometry_reversed);  // joints 1..6: a spherical shoulder
      }
      solved += r->solutions.empty() ? 0 : 1;
      total += 1;
      if (r->solutions.empty()) continue;
      // The self-motion is covered: solutions at several values of the redundancy joint.
      const int rq = model->idx_q[model->FindJoint(r->redundancy_joint)->value];
      double lo = 1e9;
      double hi = -1e9;
      for (const Eigen::VectorXd& s : r->solutions) {
        lo = std::min(lo, s[rq]);
        hi = std::max(hi, s[rq]);
      }
      spread += hi - lo > 0.1 ? 1 : 0;
      const Pose goal = WorldPose(*model, q, "flange");
      for (const Eigen::VectorXd& s : r->solutions) {
        const Pose p = WorldPose(*model, s, "flange");
        EXPECT_LE((p.translation - goal.translation).norm(), 1e-10);
        EXPECT_LE(AngleBetween(p.rotation, goal.rotation), 1e-10);
        EXPECT_TRUE(WithinLimits(*model, s));
      }
    }
  }
  std::printf("7-joint poses with solutions: %d of %d\n", solved, total);
  EXPECT_GE(solved, total * 3 / 4);
  EXPECT_GE(spread, solved * 3 / 4);
  IkRequest bad = PoseRequest(*model, NeutralConfiguration(*model), "flange", {});
  bad.redundancy_joint = "nope";
  absl::StatusOr<IkResult> r = SolveIk(*model, ws, bad);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("'nope'"));
}

TEST(Analytic, SharedSevenJointArms) {
  struct Arm {
    const char* file;
    const char* tip;
  };
  for (const Arm& arm : {Arm{"iiwa14.urdf", "iiwa_link_ee"}, Arm{"panda.urdf", "panda_link8"}}) {
    const auto model = iktest::LoadShared(arm.file);
    if (model == nullptr) GTEST_SKIP() << "shared models not found at " << iktest::ModelsDir();
    absl::StatusOr<ChainDescription> d = DescribeChain(*model, "", arm.tip);
    ASSERT_TRUE(d.ok()) << d.status();
    EXPECT_NE(d->geometry, ChainGeometry::kNone) << arm.file << ": " << d->reason;
    EXPECT_FALSE(d->redundancy_joint.empty()) << arm.file;
    const std::vector<int> frames = iktest::ChainFrames(*model, "world", arm.tip);
    Rng rng(27);
    IkWorkspace ws(*model);
    for (int i = 0; i < 10; ++i) {
      const Eigen::VectorXd q = iktest::RandomOn(*model, frames, NeutralConfiguration(*model), rng);
      IkRequest request = PoseRequest(*model, q, arm.tip, q);
      request.tips = {arm.tip};
      request.redundancy_samples = 16;
      absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
      ASSERT_TRUE(r.ok()) << arm.file << ": " << r.status();
      // The seed's own value of the redundancy joint is sampled first: from the generating
      // configuration, it is found.
      ASSERT_FALSE(r->solutions.empty()) << arm.file << " sample " << i;
      EXPECT_LT(JointGap(*model, frames, r->q, q), 1e-6) << arm.file << " sample " << i;
      iktest::ExpectReaches(*model, request, *r);
    }
  }
}

TEST(DescribeChain, NamesTheClassOrTheMissingProperty) {
  const auto ur5 = iktest::Compile(samples::Ur5Dh());
  absl::StatusOr<ChainDescription> d = DescribeChain(*ur5, "", "tool0");
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(d->geometry, ChainGeometry::kThreeParallel);
  EXPECT_EQ(d->max_solutions, 8);
  EXPECT_EQ(d->joints.size(), 6u);
  EXPECT_EQ(d->joints.front(), "joint1");

  const auto puma = iktest::Compile(samples::Puma560Dh());
  d = DescribeChain(*puma, "base_link", "flange");
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->geometry, ChainGeometry::kSphericalWristParallel);

  d = DescribeChain(*ur5, "", "link5");
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->geometry, ChainGeometry::kNone);
  EXPECT_THAT(d->reason, HasSubstr("5 degrees of freedom move"));

  const auto offset = iktest::Compile(OffsetWristArm(0.05));
  d = DescribeChain(*offset, "", "flange");
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->geometry, ChainGeometry::kNone);
  EXPECT_THAT(d->reason, HasSubstr("axes 4, 5, 6 do not meet in one point"));

  const auto planar = iktest::Compile(samples::PlanarTwoLink());
  d = DescribeChain(*planar, "", "tip");
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->geometry, ChainGeometry::kTwoLinkPlanar);

  EXPECT_EQ(DescribeChain(*ur5, "", "no_such_frame").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(DescribeChain(*ur5, "tool0", "link2").status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace kin

namespace kin {
namespace {

// The lecture's 2-link arm through method analytic: both elbow branches, each reaching the
// point (the lecture's closed form), the seed's branch first.
TEST(Analytic, TwoLinkPlanarArmGivesBothElbowBranches) {
  const auto model = iktest::Compile(samples::PlanarTwoLink(1.0, 0.7));
  ASSERT_NE(model, nullptr);
  IkWorkspace ws(*model);
  IkRequest request;
  request.method = IkMethod::kAnalytic;
  IkTarget t;
  t.frame = "tip";
  t.position = Eigen::Vector3d(1.2, 0.5, 0.0);
  request.targets = {t};
  request.seed = Eigen::Vector2d(0.1, 0.8);
  absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->geometry, ChainGeometry::kTwoLinkPlanar);
  EXPECT_EQ(r->method, IkMethod::kAnalytic);
  ASSERT_EQ(r->solutions.size(), 2u);
  for (const Eigen::VectorXd& s : r->solutions) {
    const Pose p = iktest::WorldPose(*model, s, "tip");
    EXPECT_LT((p.translation - *t.position).norm(), 1e-12);
  }
  // Elbow angles of opposite signs; the first is the seed's (positive) one.
  EXPECT_GT(r->solutions[0][1], 0.0);
  EXPECT_LT(r->solutions[1][1], 0.0);
}

}  // namespace
}  // namespace kin

namespace kin {
namespace {

// The 7-joint sampling stops at a cancellation (as at the deadline) with what it found; 4096
// samples (the largest count, where the finer second pass has no room) are all solved.
TEST(Analytic, SevenJointSamplingStopsWhenCancelled) {
  const auto model = iktest::Compile(samples::Iiwa14Dh());
  ASSERT_NE(model, nullptr);
  Eigen::VectorXd q(7);
  q << 0.3, 0.5, -0.2, 1.1, 0.4, -0.6, 0.2;
  IkWorkspace ws(*model);
  IkRequest request = PoseRequest(*model, q, "flange", q);
  request.redundancy_samples = 4096;
  int polls = 0;
  request.cancelled = [&polls] { return ++polls >= 2; };
  absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(polls, 2) << "the sampling should poll every few samples and stop at the second";
  // The seed's own value was solved first: the seed itself is among what was found.
  ASSERT_FALSE(r->solutions.empty());
  EXPECT_LT((r->solutions[0] - q).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT(r->solutions.size(), 8u * 32u);  // far fewer than 4096 samples' worth
  request.cancelled = nullptr;
  for (int samples : {64, 4096}) {
    request.redundancy_samples = samples;
    absl::StatusOr<IkResult> full = SolveIk(*model, ws, request);
    ASSERT_TRUE(full.ok());
    EXPECT_GT(full->solutions.size(), r->solutions.size()) << samples << " samples";
  }
}

}  // namespace
}  // namespace kin

namespace kin {
namespace {

// Unbounded (continuous) joints: every solution at the representative nearest the seed, that
// is within pi of it on every joint.
TEST(Analytic, ContinuousJointsAreWrappedNearestTheSeed) {
  Skeleton s = samples::Ur5Dh();
  for (FrameSpec& f : s.frames) {
    if (f.type != JointType::kRevolute) continue;
    f.lower = {-std::numeric_limits<double>::infinity()};
    f.upper = {std::numeric_limits<double>::infinity()};
  }
  const auto model = iktest::Compile(s);
  ASSERT_NE(model, nullptr);
  Eigen::VectorXd q(6);
  q << 0.3, -1.2, 1.5, -0.9, 1.1, 0.4;
  Eigen::VectorXd seed(6);
  seed << 7.0, -9.0, 12.0, 20.0, -6.5, 3.0;  // several turns away
  IkWorkspace ws(*model);
  absl::StatusOr<IkResult> r = SolveIk(*model, ws, PoseRequest(*model, q, "tool0", seed));
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->solutions.size(), 8u);
  for (const Eigen::VectorXd& sol : r->solutions) {
    for (int j = 0; j < 6; ++j) EXPECT_LE(std::abs(sol[j] - seed[j]), kPi + 1e-9) << j;
  }
  EXPECT_EQ(r->solutions_outside_limits, 0);
}

}  // namespace
}  // namespace kin
