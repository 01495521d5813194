// SPDX-License-Identifier: Apache-2.0
// File: tests/integration/ik_goals_test.cc
//
// The IK goals of issue 13 through the service (kinematics.v1 fields added for them): chains
// (base, tips, active joints), targets relative to a moving frame, tool orientations, per-axis
// bounds and free axes, cones, look-at, priorities, joint weights, secondary objectives, the
// continuity radius and the largest joint step, in SolveIk and in IkSession; and their bad
// inputs, each with its exact code and the proto field in the message. The real server on a
// loopback port, driven through the client library. Every answer is checked with a
// ForwardKinematics call to the same server (an independent code path from the solver's own
// error), never with the solver's reported residuals alone.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/time.h"
#include "kinematics/client.h"
#include "kinematics/samples.h"
#include "tests/integration/skeleton_proto.h"
#include "tests/support/files.h"
#include "tests/support/server_process.h"

namespace kin {
namespace {

namespace v1 = ::kinematics::v1;
using client::KinematicsClient;

constexpr double kInf = std::numeric_limits<double>::infinity();
// Answers converge to 1e-5 (the default tolerances); FK of the answer is checked to 1e-4.
constexpr double kTol = 1e-4;

void SetVector(const Eigen::Vector3d& v, v1::Vector3* out) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}

void SetQuaternion(const Eigen::Quaterniond& q, v1::Quaternion* out) {
  out->set_w(q.w());
  out->set_x(q.x());
  out->set_y(q.y());
  out->set_z(q.z());
}

// The angle between two unit directions, radians.
double Angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

class IkGoalsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = testing::StartSharedServer({"--max_ik_timeout_ms=5000", "--log_errors=false"});
  }
  static void TearDownTestSuite() { testing::StopSharedServer(server_); }
  void SetUp() override {
    ASSERT_NE(server_, nullptr);
    client_ = std::make_unique<KinematicsClient>(server_->address());
    auto r = client_->RegisterUrdf(
        testing::ReadFileOrEmpty(std::string(KIN_SAMPLES_DIR) + "/two_arm.urdf"));
    ASSERT_TRUE(r.ok()) << r.status();
    info_ = r->info();
    id_ = info_.skeleton_id();
    ASSERT_EQ(info_.nq(), 13);
    for (int j = 0; j < info_.joint_names_size(); ++j) {
      index_[info_.joint_names(j)] = info_.joint_q_index(j);
    }
  }

  int Index(const std::string& joint) const {
    auto it = index_.find(joint);
    EXPECT_NE(it, index_.end()) << joint;
    return it == index_.end() ? 0 : it->second;
  }

  // A configuration: every joint at `value`, then the given joints overridden.
  std::vector<double> Config(double value, const std::map<std::string, double>& joints = {}) const {
    std::vector<double> q(info_.nq(), value);
    for (const auto& [name, v] : joints) q[Index(name)] = v;
    return q;
  }

  // A pose with no error case: reachable configuration used to make targets.
  std::vector<double> Reachable() const {
    return Config(0.0, {{"torso_yaw", 0.4},
                        {"l_j1", 0.3},
                        {"l_j2", -0.5},
                        {"l_j3", 1.1},
                        {"l_j4", 0.2},
                        {"l_j5", 0.6},
                        {"l_j6", -0.4},
                        {"r_j1", -0.2},
                        {"r_j2", 0.4},
                        {"r_j3", 0.9},
                        {"r_j5", -0.3}});
  }
  std::vector<double> Seed() const { return Config(0.1, {{"torso_yaw", -0.3}}); }

  // reference_T_frame at q by a ForwardKinematics call (reference empty: the root).
  Eigen::Isometry3d Fk(const std::vector<double>& q, const std::string& frame,
                       const std::string& reference = "") {
    v1::ForwardKinematicsRequest req;
    req.set_skeleton_id(id_);
    req.mutable_configurations()->Assign(q.begin(), q.end());
    req.add_frames(frame);
    req.set_reference_frame(reference);
    auto r = client_->ForwardKinematics(req);
    EXPECT_TRUE(r.ok()) << r.status();
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    if (!r.ok() || r->poses_size() != 7) return pose;
    pose.translation() = Eigen::Vector3d(r->poses(0), r->poses(1), r->poses(2));
    pose.linear() =
        Eigen::Quaterniond(r->poses(3), r->poses(4), r->poses(5), r->poses(6)).toRotationMatrix();
    return pose;
  }

  // A request on the two-arm skeleton with `seed` and one empty problem.
  v1::SolveIkRequest Request(const std::vector<double>& seed) const {
    v1::SolveIkRequest req;
    req.set_skeleton_id(id_);
    req.mutable_options()->set_timeout_ms(2000);
    req.mutable_options()->set_random_seed(7);
    req.add_problems()->mutable_seed()->Assign(seed.begin(), seed.end());
    return req;
  }

  // A target for `frame` at `pose` (position and orientation).
  static v1::IkTarget PoseTarget(const std::string& frame, const Eigen::Isometry3d& pose) {
    v1::IkTarget t;
    t.set_frame(frame);
    SetVector(pose.translation(), t.mutable_position());
    SetQuaternion(Eigen::Quaterniond(pose.linear()), t.mutable_orientation());
    return t;
  }

  // Solves `req` (OK expected) and returns its first result.
  v1::IkResult Solve(const v1::SolveIkRequest& req) {
    auto r = client_->SolveIk(req);
    EXPECT_TRUE(r.ok()) << r.status();
    if (!r.ok() || r->results_size() != 1) return v1::IkResult();
    return r->results(0);
  }

  static std::vector<double> Q(const v1::IkResult& r) {
    return {r.configuration().begin(), r.configuration().end()};
  }

  static testing::ServerProcess* server_;
  std::unique_ptr<KinematicsClient> client_;
  v1::SkeletonInfo info_;
  std::string id_;
  std::map<std::string, int> index_;
};
testing::ServerProcess* IkGoalsTest::server_ = nullptr;

// Expects the pose of `frame` in `reference` at q to be `want` within kTol.
#define EXPECT_POSE_NEAR(got, want)                                                           \
  do {                                                                                        \
    EXPECT_LT(((got).translation() - (want).translation()).norm(), kTol);                     \
    EXPECT_LT(Eigen::AngleAxisd((got).linear() * (want).linear().transpose()).angle(), kTol); \
  } while (0)

// ---------------------------------------------------------------------------------------------
// Targets relative to a moving frame; "world"
// ---------------------------------------------------------------------------------------------

TEST_F(IkGoalsTest, ReferenceFrameIsAMovingFrame) {
  // The left hand relative to the right hand: both arms and the torso may move; the relative
  // pose computed by FK (reference_frame = r_hand) from the answer is the target.
  const Eigen::Isometry3d want = Fk(Reachable(), "l_hand", "r_hand");
  v1::SolveIkRequest req = Request(Seed());
  v1::IkTarget* t = req.mutable_problems(0)->add_targets();
  *t = PoseTarget("l_hand", want);
  t->set_reference_frame("r_hand");
  const v1::IkResult r = Solve(req);
  ASSERT_TRUE(r.converged()) << r.DebugString();
  EXPECT_POSE_NEAR(Fk(Q(r), "l_hand", "r_hand"), want);
  // Not a frozen transform: the right hand moved too (its world pose is not the seed's).
  EXPECT_GT((Fk(Q(r), "r_hand").translation() - Fk(Seed(), "r_hand").translation()).norm(), 1e-3);
}

TEST_F(IkGoalsTest, WorldNamesTheRootWhateverItIsCalled) {
  // The URDF's root link is "floor": "world" names it as a reference frame and as a base.
  ASSERT_EQ(info_.frame_names(0), "floor");
  const Eigen::Isometry3d want = Fk(Reachable(), "l_hand");
  for (const std::string reference : {"world", "floor", ""}) {
    SCOPED_TRACE(reference);
    v1::SolveIkRequest req = Request(Seed());
    v1::IkTarget* t = req.mutable_problems(0)->add_targets();
    *t = PoseTarget("l_hand", want);
    t->set_reference_frame(reference);
    const v1::IkResult r = Solve(req);
    ASSERT_TRUE(r.converged()) << r.DebugString();
    EXPECT_POSE_NEAR(Fk(Q(r), "l_hand"), want);
  }
  v1::SolveIkRequest based = Request(Seed());
  based.mutable_options()->set_base("world");
  *based.mutable_problems(0)->add_targets() = PoseTarget("l_hand", want);
  const v1::IkResult r = Solve(based);
  ASSERT_TRUE(r.converged()) << r.DebugString();
  EXPECT_POSE_NEAR(Fk(Q(r), "l_hand"), want);
}

// ---------------------------------------------------------------------------------------------
// Chains: base, tips, active joints
// ---------------------------------------------------------------------------------------------

TEST_F(IkGoalsTest, BaseAndTipMoveOnlyTheChainAndTargetsAreInTheBase) {
  // Base torso, tip l_hand: the target (no reference_frame) is in the torso; the torso joint and
  // the right arm keep their seed values exactly.
  const Eigen::Isometry3d want = Fk(Reachable(), "l_hand", "torso");
  v1::SolveIkRequest req = Request(Seed());
  req.mutable_options()->set_base("torso");
  req.mutable_options()->add_tips("l_hand");
  *req.mutable_problems(0)->add_targets() = PoseTarget("l_hand", want);
  const v1::IkResult r = Solve(req);
  ASSERT_TRUE(r.converged()) << r.DebugString();
  EXPECT_POSE_NEAR(Fk(Q(r), "l_hand", "torso"), want);
  const std::vector<double> seed = Seed();
  for (const std::string joint : {"torso_yaw", "r_j1", "r_j2", "r_j3", "r_j4", "r_j5", "r_j6"}) {
    EXPECT_EQ(r.configuration(Index(joint)), seed[Index(joint)]) << joint;
  }
  // Tips alone (base: the root): the torso may move, the right arm may not.
  v1::SolveIkRequest tips = Request(Seed());
  tips.mutable_options()->add_tips("l_hand");
  *tips.mutable_problems(0)->add_targets() = PoseTarget("l_hand", Fk(Reachable(), "l_hand"));
  const v1::IkResult t = Solve(tips);
  ASSERT_TRUE(t.converged()) << t.DebugString();
  EXPECT_POSE_NEAR(Fk(Q(t), "l_hand"), Fk(Reachable(), "l_hand"));
  for (const std::string joint : {"r_j1", "r_j2", "r_j3", "r_j4", "r_j5", "r_j6"}) {
    EXPECT_EQ(t.configuration(Index(joint)), seed[Index(joint)]) << joint;
  }
}

TEST_F(IkGoalsTest, ActiveJointsAreTheOnlyOnesThatMove) {
  const Eigen::Isometry3d want = Fk(Reachable(), "l_hand", "torso");
  v1::SolveIkRequest req = Request(Seed());
  for (int j = 1; j <= 6; ++j) req.mutable_options()->add_active_joints(absl::StrCat("l_j", j));
  v1::IkTarget* t = req.mutable_problems(0)->add_targets();
  *t = PoseTarget("l_hand", want);
  t->set_reference_frame("torso");
  const v1::IkResult r = Solve(req);
  ASSERT_TRUE(r.converged()) << r.DebugString();
  EXPECT_POSE_NEAR(Fk(Q(r), "l_hand", "torso"), want);
  const std::vector<double> seed = Seed();
  for (const std::string joint : {"torso_yaw", "r_j1", "r_j2", "r_j3", "r_j4", "r_j5", "r_j6"}) {
    EXPECT_EQ(r.configuration(Index(joint)), seed[Index(joint)]) << joint;
  }
}

// ---------------------------------------------------------------------------------------------
// Tools, bounds, free axes, cones, look-at
// ---------------------------------------------------------------------------------------------

TEST_F(IkGoalsTest, ToolPoseIsFixedInTheFrame) {
  // A tool 10 cm along the hand's x, turned 90 degrees about the hand's y: the tool's world pose
  // (hand pose * tool pose, from FK of the answer) is the target.
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.translation() = Eigen::Vector3d(0.1, 0, 0);
  tool.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Isometry3d want = Fk(Reachable(), "l_hand") * tool;
  v1::SolveIkRequest req = Request(Seed());
  req.mutable_options()->set_base("torso");
  v1::IkTarget* t = req.mutable_problems(0)->add_targets();
  *t = PoseTarget("l_hand", want);
  t->set_reference_frame("world");
  SetVector(tool.translation(), t->mutable_point());
  SetQuaternion(Eigen::Quaterniond(tool.linear()), t->mutable_tool_orientation());
  const v1::IkResult r = Solve(req);
  ASSERT_TRUE(r.converged()) << r.DebugString();
  EXPECT_POSE_NEAR(Fk(Q(r), "l_hand") * tool, want);
}

TEST_F(IkGoalsTest, FreeAxisLeavesTheRotationAboutZFree) {
  // The last wrist joint (the hand's z) locked and the target turned 1 rad about its z: the
  // full pose is out of reach of the 5 joints left, the 5-DOF target (position and z axis) is
  // not.
  Eigen::Isometry3d want = Fk(Reachable(), "l_hand", "torso");
  want.linear() =
      want.linear() * Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  v1::SolveIkRequest req = Request(Seed());
  req.mutable_options()->set_base("torso");
  req.mutable_options()->add_locked_joints("l_j6");
  v1::IkTarget* t = req.mutable_problems(0)->add_targets();
  *t = PoseTarget("l_hand", want);
  v1::AxisBounds* b = t->mutable_orientation_bounds();
  b->mutable_lower()->set_z(-kInf);
  b->mutable_upper()->set_z(kInf);
  const v1::IkResult r = Solve(req);
  ASSERT_TRUE(r.converged()) << r.DebugString();
  const Eigen::Isometry3d got = Fk(Q(r), "l_hand", "torso");
  EXPECT_LT((got.translation() - want.translation()).norm(), kTol);
  EXPECT_LT(Angle(got.linear().col(2), want.linear().col(2)), kTol);
  // Without the free axis the same target does not converge.
  t->clear_orientation_bounds();
  req.mutable_options()->set_timeout_ms(200);
  EXPECT_FALSE(Solve(req).converged());
}

TEST_F(IkGoalsTest, PositionBoundsFreeALine) {
  // A target 2 m beyond reach along the world x, free along x: the hand ends on the line
  // through the target parallel to x (y and z exact).
  const Eigen::Vector3d p = Fk(Reachable(), "l_hand").translation();
  v1::SolveIkRequest req = Request(Seed());
  v1::IkTarget* t = req.mutable_problems(0)->add_targets();
  t->set_frame("l_hand");
  SetVector(p + Eigen::Vector3d(2.0, 0, 0), t->mutable_position());
  t->mutable_position_bounds()->mutable_lower()->set_x(-kInf);
  t->mutable_position_bounds()->mutable_upper()->set_x(kInf);
  const v1::IkResult r = Solve(req);
  ASSERT_TRUE(r.converged()) << r.DebugString();
  const Eigen::Vector3d got = Fk(Q(r), "l_hand").translation();
  EXPECT_NEAR(got.y(), p.y(), kTol);
  EXPECT_NEAR(got.z(), p.z(), kTol);
  // A finite box: within 5 cm along y of the point.
  t->mutable_position_bounds()->Clear();
  SetVector(p + Eigen::Vector3d(0, 0.2, 0), t->mutable_position());
  t->mutable_position_bounds()->mutable_lower()->set_y(-0.05);
  t->mutable_position_bounds()->mutable_upper()->set_y(0.05);
  const v1::IkResult box = Solve(req);
  ASSERT_TRUE(box.converged()) << box.DebugString();
  const Eigen::Vector3d in_box = Fk(Q(box), "l_hand").translation();
  EXPECT_NEAR(in_box.x(), p.x(), kTol);
  EXPECT_NEAR(in_box.z(), p.z(), kTol);
  EXPECT_GE(in_box.y(), p.y() + 0.15 - kTol);
  EXPECT_LE(in_box.y(), p.y() + 0.25 + kTol);
}

TEST_F(IkGoalsTest, ConeKeepsTheToolAxisNearADirection) {
  // The hand's x axis within 0.2 rad of the world's -z (pointing down), and a position.
  const Eigen::Vector3d p = Fk(Reachable(), "l_hand").translation();
  v1::SolveIkRequest req = Request(Seed());
  v1::IkTarget* t = req.mutable_problems(0)->add_targets();
  t->set_frame("l_hand");
  SetVector(p, t->mutable_position());
  t->mutable_cone()->mutable_axis()->set_x(2.0);  // any length
  t->mutable_cone()->mutable_direction()->set_z(-1.0);
  t->mutable_cone()->set_max_angle(0.2);
  const v1::IkResult r = Solve(req);
  ASSERT_TRUE(r.converged()) << r.DebugString();
  const Eigen::Isometry3d got = Fk(Q(r), "l_hand");
  EXPECT_LT((got.translation() - p).norm(), kTol);
  EXPECT_LE(Angle(got.linear().col(0), -Eigen::Vector3d::UnitZ()), 0.2 + kTol);
}

TEST_F(IkGoalsTest, LookAtPointsTheAxisAtThePoint) {
  // The right hand's z axis (unset: +z) aims at a point in front of the robot; no position.
  const Eigen::Vector3d point(1.5, 0.8, 0.3);
  v1::SolveIkRequest req = Request(Seed());
  v1::IkTarget* t = req.mutable_problems(0)->add_targets();
  t->set_frame("r_hand");
  SetVector(point, t->mutable_look_at()->mutable_point());
  const v1::IkResult r = Solve(req);
  ASSERT_TRUE(r.converged()) << r.DebugString();
  const Eigen::Isometry3d got = Fk(Q(r), "r_hand");
  EXPECT_LT(Angle(got.linear().col(2), (point - got.translation()).normalized()), kTol);
  // The point given in a moving frame (10 cm along the left hand's x), another axis.
  t->set_reference_frame("l_hand");
  t->mutable_look_at()->mutable_axis()->set_y(1.0);
  t->mutable_look_at()->mutable_point()->Clear();
  t->mutable_look_at()->mutable_point()->set_x(0.1);
  const v1::IkResult rel = Solve(req);
  ASSERT_TRUE(rel.converged()) << rel.DebugString();
  const Eigen::Isometry3d hand = Fk(Q(rel), "r_hand");
  const Eigen::Vector3d aimed = Fk(Q(rel), "l_hand") * Eigen::Vector3d(0.1, 0, 0);
  EXPECT_LT(Angle(hand.linear().col(1), (aimed - hand.translation()).normalized()), kTol);
}

// ---------------------------------------------------------------------------------------------
// Priorities
// ---------------------------------------------------------------------------------------------

TEST_F(IkGoalsTest, PrioritiesReportEachLevelAndLowerOnesNeverDegradeHigherOnes) {
  // Level 0: the left hand's pose. Level 1: the right hand 3 m away, out of reach, and in
  // conflict through the torso. Level 0 converges as it does alone; level 1 is reported with
  // its residual.
  const Eigen::Isometry3d want = Fk(Reachable(), "l_hand");
  v1::SolveIkRequest req = Request(Seed());
  *req.mutable_problems(0)->add_targets() = PoseTarget("l_hand", want);
  v1::IkTarget* far = req.mutable_problems(0)->add_targets();
  far->set_frame("r_hand");
  far->mutable_position()->set_x(3.0);
  far->mutable_position()->set_y(-3.0);
  far->set_priority(1);
  req.mutable_options()->set_timeout_ms(500);
  const v1::IkResult r = Solve(req);
  ASSERT_EQ(r.levels_size(), 2) << r.DebugString();
  EXPECT_EQ(r.levels(0).priority(), 0);
  EXPECT_TRUE(r.levels(0).converged());
  EXPECT_LE(r.levels(0).position_error(), 1e-5);
  EXPECT_EQ(r.levels(1).priority(), 1);
  EXPECT_FALSE(r.levels(1).converged());
  EXPECT_GT(r.levels(1).position_error(), 1.0);
  EXPECT_POSE_NEAR(Fk(Q(r), "l_hand"), want);
  // The level-1 residual is that of the right hand, measured by FK.
  const Eigen::Vector3d right = Fk(Q(r), "r_hand").translation();
  EXPECT_NEAR(r.levels(1).position_error(), (right - Eigen::Vector3d(3, -3, 0)).norm(), 1e-6);
}

// ---------------------------------------------------------------------------------------------
// Joint weights, objectives
// ---------------------------------------------------------------------------------------------

// The planar 3-link arm reaching a point (one redundant DOF): what weights and objectives
// change is visible in the joint values.
class IkRedundantTest : public IkGoalsTest {
 protected:
  void SetUp() override {
    IkGoalsTest::SetUp();
    auto r = client_->RegisterSkeleton(testing::ToProto(samples::PlanarThreeLink()));
    ASSERT_TRUE(r.ok()) << r.status();
    arm_ = r->info().skeleton_id();
  }
  v1::SolveIkRequest Reach() const {
    v1::SolveIkRequest req;
    req.set_skeleton_id(arm_);
    req.mutable_options()->set_timeout_ms(1000);
    v1::IkProblem* p = req.add_problems();
    for (double q : {0.2, 0.4, 0.4}) p->add_seed(q);
    v1::IkTarget* t = p->add_targets();
    t->set_frame("tip");
    t->mutable_position()->set_x(1.2);
    t->mutable_position()->set_y(1.0);
    return req;
  }
  // The tip of the answer by FK through the server.
  Eigen::Vector3d Tip(const v1::IkResult& r) {
    auto fk = client_->ForwardKinematics(arm_, Q(r), {"tip"});
    EXPECT_TRUE(fk.ok()) << fk.status();
    return fk.ok() ? Eigen::Vector3d(fk->poses(0), fk->poses(1), fk->poses(2))
                   : Eigen::Vector3d::Zero();
  }
  std::string arm_;
};

TEST_F(IkRedundantTest, AHeavyJointMovesLess) {
  const v1::IkResult plain = Solve(Reach());
  ASSERT_TRUE(plain.converged()) << plain.DebugString();
  v1::SolveIkRequest req = Reach();
  v1::JointWeight* w = req.mutable_options()->add_joint_weights();
  w->set_joint("theta1");
  w->set_weight(1000.0);
  const v1::IkResult heavy = Solve(req);
  ASSERT_TRUE(heavy.converged()) << heavy.DebugString();
  EXPECT_LT((Tip(heavy) - Eigen::Vector3d(1.2, 1.0, 0)).norm(), kTol);
  const double moved_plain = std::abs(plain.configuration(0) - 0.2);
  const double moved_heavy = std::abs(heavy.configuration(0) - 0.2);
  EXPECT_GT(moved_plain, 0.05) << plain.DebugString();
  EXPECT_LT(moved_heavy, 0.2 * moved_plain) << heavy.DebugString();
}

// The configurations of the planar 3-link arm (links 1, 0.8, 0.5) that put the tip at (x, y)
// form a curve parameterized by the tip's angle phi; this is its closed form on the elbow branch
// theta2 > 0 (the lecture's Al-Kashi for the wrist point).
std::vector<double> ThreeLinkOnCurve(double x, double y, double phi) {
  const double wx = x - 0.5 * std::cos(phi), wy = y - 0.5 * std::sin(phi);
  const double t2 = std::acos((wx * wx + wy * wy - 1.0 - 0.64) / (2 * 0.8));
  const double t1 = std::atan2(wy, wx) - std::atan2(0.8 * std::sin(t2), 1.0 + 0.8 * std::cos(t2));
  return {t1, t2, phi - t1 - t2};
}

TEST_F(IkRedundantTest, PostureObjectiveReachesTheClosedFormOptimum) {
  // The posture is another solution on the same curve of solutions (its tip angle 0.6 rad
  // below the plain answer's): the objective's optimum is the posture itself, reached by
  // moving along the curve, with the target kept.
  const v1::IkResult plain = Solve(Reach());
  ASSERT_TRUE(plain.converged());
  ASSERT_GT(plain.configuration(1), 0.0) << "the answer is on the other elbow branch";
  EXPECT_EQ(plain.objective_iterations(), 0);
  const double phi = plain.configuration(0) + plain.configuration(1) + plain.configuration(2);
  const std::vector<double> posture = ThreeLinkOnCurve(1.2, 1.0, phi - 0.6);
  const auto distance = [&](const v1::IkResult& r) {
    double d = 0;
    for (int i = 0; i < 3; ++i) d += std::pow(r.configuration(i) - posture[i], 2);
    return std::sqrt(d);
  };
  ASSERT_GT(distance(plain), 0.5);
  v1::SolveIkRequest req = Reach();
  v1::IkObjectives* o = req.mutable_options()->mutable_objectives();
  o->set_posture_weight(1.0);
  o->mutable_posture()->Assign(posture.begin(), posture.end());
  const v1::IkResult r = Solve(req);
  ASSERT_TRUE(r.converged()) << r.DebugString();
  EXPECT_LT((Tip(r) - Eigen::Vector3d(1.2, 1.0, 0)).norm(), kTol);
  EXPECT_GT(r.objective_iterations(), 0);
  EXPECT_LT(distance(r), 1e-4) << r.DebugString();
  // The objective is 0.5 * w * |q - posture|^2 at the answer.
  EXPECT_NEAR(r.objective(), 0.5 * std::pow(distance(r), 2), 1e-9);
}

TEST_F(IkGoalsTest, LimitCenteringAndManipulabilityKeepTheTarget) {
  const Eigen::Isometry3d want = Fk(Reachable(), "l_hand", "torso");
  for (const bool centering : {true, false}) {
    SCOPED_TRACE(centering ? "limit centering" : "manipulability");
    v1::SolveIkRequest req = Request(Seed());
    req.mutable_options()->set_base("torso");
    req.mutable_options()->add_tips("l_hand");
    v1::IkObjectives* o = req.mutable_options()->mutable_objectives();
    if (centering) {
      o->set_limit_centering_weight(1.0);
    } else {
      o->set_manipulability_weight(0.1);
    }
    *req.mutable_problems(0)->add_targets() = PoseTarget("l_hand", want);
    const v1::IkResult r = Solve(req);
    ASSERT_TRUE(r.converged()) << r.DebugString();
    EXPECT_GT(r.objective_iterations(), 0) << r.DebugString();
    EXPECT_POSE_NEAR(Fk(Q(r), "l_hand", "torso"), want);
  }
}

// ---------------------------------------------------------------------------------------------
// Joint steps: max_joint_step, continuity_radius, sessions
// ---------------------------------------------------------------------------------------------

TEST_F(IkGoalsTest, MaxJointStepIsReportedAndBoundsTheAnswer) {
  const std::vector<double> seed = Seed();
  v1::SolveIkRequest req = Request(seed);
  *req.mutable_problems(0)->add_targets() = PoseTarget("l_hand", Fk(Reachable(), "l_hand"));
  const v1::IkResult free = Solve(req);
  ASSERT_TRUE(free.converged());
  double largest = 0;
  for (int i = 0; i < info_.nq(); ++i) {
    largest = std::max(largest, std::abs(free.configuration(i) - seed[i]));
  }
  EXPECT_NEAR(free.max_joint_step(), largest, 1e-9);
  EXPECT_FALSE(free.joint_step_exceeded());
  // A bound far below what the target needs: no answer moves a joint more than it.
  req.mutable_options()->set_max_joint_step(0.05);
  req.mutable_options()->set_timeout_ms(300);
  const v1::IkResult bounded = Solve(req);
  EXPECT_FALSE(bounded.converged());
  EXPECT_TRUE(bounded.joint_step_exceeded()) << bounded.DebugString();
  EXPECT_LE(bounded.max_joint_step(), 0.05 + 1e-12);
  for (int i = 0; i < info_.nq(); ++i) {
    EXPECT_LE(std::abs(bounded.configuration(i) - seed[i]), 0.05 + 1e-12) << i;
  }
}

TEST_F(IkGoalsTest, MaxJointStepAnswerIsTheBestWithinTheBound) {
  // A bound of 0.2 rad per joint where the target needs 0.5: no converged answer, but the
  // configurations within the bound include better ones than the seed (e.g. 0.2 / 0.5 of the
  // way to the free answer, checked here by FK), so "the best configuration within the bound"
  // is nearer the target than the seed is.
  const std::vector<double> seed = Config(0.1);
  const Eigen::Vector3d target(0.5, 0.3, 0.9);
  v1::SolveIkRequest req = Request(seed);
  v1::IkTarget* t = req.mutable_problems(0)->add_targets();
  t->set_frame("l_hand");
  SetVector(target, t->mutable_position());
  const v1::IkResult free = Solve(req);
  ASSERT_TRUE(free.converged());
  ASSERT_GT(free.max_joint_step(), 0.2);
  const double ratio = 0.2 / free.max_joint_step();
  std::vector<double> partway = seed;
  for (int i = 0; i < info_.nq(); ++i) partway[i] += ratio * (free.configuration(i) - seed[i]);
  const double seed_error = (Fk(seed, "l_hand").translation() - target).norm();
  const double partway_error = (Fk(partway, "l_hand").translation() - target).norm();
  ASSERT_LT(partway_error, seed_error);
  req.mutable_options()->set_max_joint_step(0.2);
  req.mutable_options()->set_timeout_ms(300);
  const v1::IkResult bounded = Solve(req);
  EXPECT_TRUE(bounded.joint_step_exceeded());
  EXPECT_LE(bounded.max_joint_step(), 0.2 + 1e-12);
  // The solver is local: the best configuration it finds within the bound is nearer the
  // target than the seed, though not necessarily as near as the straight partway point (seen:
  // 0.102 m against 0.092 m).
  EXPECT_LT(bounded.position_error(), seed_error) << "partway error " << partway_error << "\n"
                                                  << bounded.DebugString();
}

TEST_F(IkGoalsTest, ContinuityRadiusStopsTheRestartsAtTheFirstNearSolution) {
  // NEAREST_TO_SEED spends every restart looking for a nearer solution; with a radius wider
  // than the first solution's step it stops there.
  v1::SolveIkRequest req = Request(Seed());
  req.mutable_options()->set_continuity(v1::CONTINUITY_NEAREST_TO_SEED);
  req.mutable_options()->set_max_restarts(20);
  *req.mutable_problems(0)->add_targets() = PoseTarget("l_hand", Fk(Reachable(), "l_hand"));
  const v1::IkResult all = Solve(req);
  ASSERT_TRUE(all.converged());
  EXPECT_GT(all.restarts(), 0);
  req.mutable_options()->set_continuity_radius(10.0);
  const v1::IkResult first = Solve(req);
  ASSERT_TRUE(first.converged());
  EXPECT_LT(first.restarts(), all.restarts());
  EXPECT_LE(first.max_joint_step(), 10.0);
}

TEST_F(IkGoalsTest, SessionStepsStopNearThePreviousSolutionAndReportTheirJump) {
  // A session with default options: a small move of the target is solved without spending the
  // session's 4 restarts (default continuity radius), and each answer reports its largest joint
  // change from the previous one.
  const std::vector<double> q0 = Reachable();
  v1::IkSessionOpen open;
  open.set_skeleton_id(id_);
  open.mutable_seed()->Assign(q0.begin(), q0.end());
  open.mutable_options()->set_base("torso");
  open.mutable_options()->add_tips("l_hand");
  auto session = client_->OpenIkSession(open, absl::Seconds(60));
  ASSERT_TRUE(session.ok()) << session.status();
  std::vector<double> previous = q0;
  Eigen::Isometry3d pose = Fk(q0, "l_hand", "torso");
  for (int step = 0; step < 10; ++step) {
    pose.translation().z() += 0.005;
    auto r = (*session)->Solve(PoseTarget("l_hand", pose));
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_TRUE(r->converged()) << step;
    EXPECT_EQ(r->restarts(), 0) << step;
    double largest = 0;
    for (int i = 0; i < info_.nq(); ++i) {
      largest = std::max(largest, std::abs(r->configuration(i) - previous[i]));
    }
    EXPECT_NEAR(r->max_joint_step(), largest, 1e-9) << step;
    EXPECT_LT(r->max_joint_step(), 0.5) << step;
    EXPECT_POSE_NEAR(Fk(Q(*r), "l_hand", "torso"), pose);
    previous = Q(*r);
  }
  EXPECT_TRUE((*session)->Close().ok());
}

TEST_F(IkGoalsTest, SessionMaxJointStepRefusesABranchJump) {
  const std::vector<double> q0 = Seed();
  v1::IkSessionOpen open;
  open.set_skeleton_id(id_);
  open.mutable_seed()->Assign(q0.begin(), q0.end());
  open.mutable_options()->set_max_joint_step(0.1);
  open.mutable_options()->set_timeout_ms(300);
  auto session = client_->OpenIkSession(open, absl::Seconds(60));
  ASSERT_TRUE(session.ok()) << session.status();
  auto r = (*session)->Solve(PoseTarget("l_hand", Fk(Reachable(), "l_hand")));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->converged());
  EXPECT_TRUE(r->joint_step_exceeded());
  EXPECT_LE(r->max_joint_step(), 0.1 + 1e-12);
  EXPECT_TRUE((*session)->Close().ok());
}

// ---------------------------------------------------------------------------------------------
// Bad input: exact code, the proto field in the message
// ---------------------------------------------------------------------------------------------

struct BadCase {
  const char* name;
  std::function<void(v1::SolveIkRequest*)> mutate;
  absl::StatusCode code;
  const char* field;  // substring of the message
};

TEST_F(IkGoalsTest, BadInputNamesTheProtoField) {
  using C = absl::StatusCode;
  const auto target = [](v1::SolveIkRequest* r) {
    return r->mutable_problems(0)->mutable_targets(0);
  };
  const auto options = [](v1::SolveIkRequest* r) { return r->mutable_options(); };
  const std::vector<BadCase> cases = {
      {"inverted position bounds",
       [&](auto* r) { target(r)->mutable_position_bounds()->mutable_lower()->set_x(0.1); },
       C::kInvalidArgument, "problems[0].targets[0].position_bounds"},
      {"inverted orientation bounds",
       [&](auto* r) {
         SetQuaternion(Eigen::Quaterniond::Identity(), target(r)->mutable_orientation());
         target(r)->mutable_orientation_bounds()->mutable_upper()->set_z(-0.1);
       },
       C::kInvalidArgument, "problems[0].targets[0].orientation_bounds"},
      {"NaN bound",
       [&](auto* r) { target(r)->mutable_position_bounds()->mutable_upper()->set_y(NAN); },
       C::kInvalidArgument, "problems[0].targets[0].position_bounds.upper"},
      {"orientation bounds without orientation",
       [&](auto* r) { target(r)->mutable_orientation_bounds()->mutable_upper()->set_z(kInf); },
       C::kInvalidArgument, "problems[0].targets[0].orientation_bounds"},
      {"cone angle 0", [&](auto* r) { target(r)->mutable_cone()->mutable_direction()->set_z(1); },
       C::kInvalidArgument, "problems[0].targets[0].cone.max_angle"},
      {"cone angle above pi", [&](auto* r) { target(r)->mutable_cone()->set_max_angle(3.5); },
       C::kInvalidArgument, "problems[0].targets[0].cone.max_angle"},
      {"cone zero axis",
       [&](auto* r) {
         target(r)->mutable_cone()->mutable_axis();
         target(r)->mutable_cone()->set_max_angle(0.5);
       },
       C::kInvalidArgument, "problems[0].targets[0].cone.axis"},
      {"look_at point NaN",
       [&](auto* r) { target(r)->mutable_look_at()->mutable_point()->set_x(NAN); },
       C::kInvalidArgument, "problems[0].targets[0].look_at.point"},
      {"non-unit tool orientation",
       [&](auto* r) { target(r)->mutable_tool_orientation()->set_w(0.5); }, C::kInvalidArgument,
       "problems[0].targets[0].tool_orientation"},
      {"negative priority", [&](auto* r) { target(r)->set_priority(-1); }, C::kInvalidArgument,
       "problems[0].targets[0].priority"},
      {"17 priority levels",
       [&](auto* r) {
         for (int level = 1; level <= 16; ++level) {
           v1::IkTarget* t = r->mutable_problems(0)->add_targets();
           *t = r->problems(0).targets(0);
           t->set_priority(level);
         }
       },
       C::kInvalidArgument, "problems[0].targets[16].priority"},
      {"unknown reference frame", [&](auto* r) { target(r)->set_reference_frame("ghost"); },
       C::kNotFound, "problems[0].targets[0].reference_frame"},
      {"joint weight 0 (the proto default)",
       [&](auto* r) { options(r)->add_joint_weights()->set_joint("l_j1"); }, C::kInvalidArgument,
       "options.joint_weights[0].weight"},
      {"negative joint weight",
       [&](auto* r) {
         v1::JointWeight* w = options(r)->add_joint_weights();
         w->set_joint("l_j1");
         w->set_weight(-2);
       },
       C::kInvalidArgument, "options.joint_weights[0].weight"},
      {"unknown joint in joint_weights",
       [&](auto* r) {
         v1::JointWeight* w = options(r)->add_joint_weights();
         w->set_joint("ghost");
         w->set_weight(2);
       },
       C::kNotFound, "options.joint_weights[0]"},
      {"unknown base", [&](auto* r) { options(r)->set_base("ghost"); }, C::kNotFound,
       "options.base"},
      {"unknown tip", [&](auto* r) { options(r)->add_tips("ghost"); }, C::kNotFound,
       "options.tips[0]"},
      {"unknown active joint", [&](auto* r) { options(r)->add_active_joints("ghost"); },
       C::kNotFound, "options.active_joints[0]"},
      // The library names the tip (here the target's frame) and the base.
      {"base not an ancestor of the tip", [&](auto* r) { options(r)->set_base("r_link2"); },
       C::kInvalidArgument, "problems[0].targets[0].frame (a tip of the chain"},
      {"base not an ancestor of a listed tip",
       [&](auto* r) {
         options(r)->set_base("r_link2");
         options(r)->add_tips("l_hand");
       },
       C::kInvalidArgument, "options.tips[0]"},
      {"negative posture weight",
       [&](auto* r) { options(r)->mutable_objectives()->set_posture_weight(-1); },
       C::kInvalidArgument, "options.objectives.posture_weight"},
      {"posture of the wrong size",
       [&](auto* r) {
         options(r)->mutable_objectives()->set_posture_weight(1);
         options(r)->mutable_objectives()->add_posture(0.0);
       },
       C::kInvalidArgument, "options.objectives.posture"},
      {"posture without its weight",
       [&](auto* r) {
         for (int i = 0; i < 13; ++i) options(r)->mutable_objectives()->add_posture(0.0);
       },
       C::kInvalidArgument, "options.objectives.posture"},
      {"negative objective iterations",
       [&](auto* r) { options(r)->mutable_objectives()->set_max_iterations(-1); },
       C::kInvalidArgument, "options.objectives.max_iterations"},
      {"negative continuity radius", [&](auto* r) { options(r)->set_continuity_radius(-1); },
       C::kInvalidArgument, "options.continuity_radius"},
      {"negative max joint step", [&](auto* r) { options(r)->set_max_joint_step(-0.1); },
       C::kInvalidArgument, "options.max_joint_step"},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.name);
    v1::SolveIkRequest req = Request(Seed());
    v1::IkTarget* t = req.mutable_problems(0)->add_targets();
    t->set_frame("l_hand");
    SetVector(Fk(Reachable(), "l_hand").translation(), t->mutable_position());
    c.mutate(&req);
    auto r = client_->SolveIk(req);
    EXPECT_EQ(r.status().code(), c.code) << r.status();
    EXPECT_TRUE(absl::StrContains(r.status().message(), c.field)) << r.status();
  }
}

TEST_F(IkGoalsTest, BadOptionsOfASessionAndACartesianPathNameTheirField) {
  // A session's options are checked against the skeleton at its first step.
  v1::IkSessionOpen open;
  open.set_skeleton_id(id_);
  open.mutable_options()->set_base("ghost");
  auto session = client_->OpenIkSession(open, absl::Seconds(30));
  ASSERT_TRUE(session.ok()) << session.status();
  v1::IkTarget target;
  target.set_frame("l_hand");
  target.mutable_position()->set_x(0.5);
  auto r = (*session)->Solve(target);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kNotFound) << r.status();
  EXPECT_TRUE(absl::StrContains(r.status().message(), "open.options.base")) << r.status();
  // A Cartesian path's waypoints are world poses: no base.
  v1::ComputeCartesianPathRequest path;
  path.set_skeleton_id(id_);
  const std::vector<double> q0 = Seed();
  path.mutable_start()->Assign(q0.begin(), q0.end());
  path.set_frame("l_hand");
  SetVector(Fk(q0, "l_hand").translation(), path.add_waypoints()->mutable_position());
  path.mutable_ik_options()->set_base("torso");
  auto p = client_->ComputeCartesianPath(path);
  EXPECT_EQ(p.status().code(), absl::StatusCode::kInvalidArgument) << p.status();
  EXPECT_TRUE(absl::StrContains(p.status().message(), "ik_options.base")) << p.status();
}

}  // namespace
}  // namespace kin
