// SPDX-License-Identifier: Apache-2.0
// File: tests/ik/ik_goals_test.cc
//
// Issue 13's IK goals against independent references: the Jacobian of every new error against
// central finite differences of the error itself; solved answers checked by forward kinematics
// (ComputeFramePose, the core library's FK, not the solver's); the posture objective against
// the optimum of a 3-link planar arm computed by a dense sweep of its one-dimensional solution
// set; priorities by checking that a conflicting lower level leaves level 0 converged.

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include "gtest/gtest.h"
#include "ik_test_util.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/ik/common.h"
#include "kinematics/ik/ik.h"
#include "kinematics/rotation.h"
#include "kinematics/skeleton.h"
#include "kinematics/workspace.h"

namespace kin {
namespace {

using iktest::Compile;

FrameSpec Joint(const std::string& name, const std::string& parent, JointType type,
                const Eigen::Vector3d& position, const Eigen::Vector3d& axis) {
  FrameSpec f;
  f.name = name;
  f.parent = parent;
  f.type = type;
  f.position = position;
  f.axis = axis;
  return f;
}

// A torso on a base link that is not called "world", with two 4-joint arms; the right wrist is
// a ball joint. Limits are left unbounded: the finite-difference tests need smooth errors.
Skeleton TwoArms() {
  Skeleton s;
  s.name = "two_arms";
  s.frames.push_back(Joint("pedestal", "", JointType::kFixed, {0, 0, 0}, {0, 0, 1}));
  s.frames.push_back(Joint("torso", "pedestal", JointType::kRevolute, {0, 0, 0.5}, {0, 0, 1}));
  for (const char* side : {"l", "r"}) {
    const std::string p(side);
    const double y = p == "l" ? 0.2 : -0.2;
    s.frames.push_back(
        Joint(p + "_shoulder", "torso", JointType::kRevolute, {0, y, 0.4}, {0, 1, 0}));
    s.frames.push_back(
        Joint(p + "_upper", p + "_shoulder", JointType::kRevolute, {0, 0, 0}, {1, 0, 0}));
    s.frames.push_back(
        Joint(p + "_elbow", p + "_upper", JointType::kRevolute, {0.3, 0, 0}, {0, 1, 0.2}));
    if (p == "l") {
      s.frames.push_back(
          Joint("l_wrist", "l_elbow", JointType::kRevolute, {0.25, 0, 0}, {1, 0, 0}));
    } else {
      s.frames.push_back(Joint("r_wrist", "r_elbow", JointType::kBall, {0.25, 0, 0}, {0, 0, 1}));
    }
    s.frames.push_back(Joint(p + "_hand", p + "_wrist", JointType::kFixed, {0.1, 0, 0}, {0, 0, 1}));
  }
  return s;
}

// A planar arm of revolute joints about z with links of the given lengths along x; tip "tip".
Skeleton PlanarArm(const std::vector<double>& lengths) {
  Skeleton s;
  s.name = "planar";
  std::string parent;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  s.frames.push_back(Joint("base", "", JointType::kFixed, {0, 0, 0}, {0, 0, 1}));
  parent = "base";
  for (size_t i = 0; i < lengths.size(); ++i) {
    const std::string name = "j" + std::to_string(i + 1);
    s.frames.push_back(Joint(name, parent, JointType::kRevolute, offset, {0, 0, 1}));
    parent = name;
    offset = Eigen::Vector3d(lengths[i], 0, 0);
  }
  s.frames.push_back(Joint("tip", parent, JointType::kFixed, offset, {0, 0, 1}));
  return s;
}

Pose FramePose(const Model& model, const Eigen::VectorXd& q, const std::string& frame,
               const std::string& reference = "world") {
  Workspace ws(model);
  absl::StatusOr<Pose> p =
      ComputeFramePose(model, ws, q, *model.FindFrame(frame), *model.FindFrame(reference));
  EXPECT_TRUE(p.ok()) << p.status();
  return p.ok() ? *p : Pose();
}

double AngleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// ---------------------------------------------------------------------------------------------
// Jacobians against central finite differences of the errors.

struct FdCase {
  std::string name;
  IkTarget target;
};

std::vector<FdCase> FdCases() {
  std::vector<FdCase> cases;
  const Eigen::Quaterniond q_target(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  {
    FdCase c{"relative_pose", {}};
    c.target.frame = "l_hand";
    c.target.reference_frame = "r_hand";
    c.target.position = Eigen::Vector3d(0.1, 0.2, -0.1);
    c.target.orientation = q_target;
    cases.push_back(c);
  }
  {
    FdCase c{"tool_pose_in_world", {}};
    c.target.frame = "r_hand";
    c.target.point_in_frame = Eigen::Vector3d(0.05, 0.02, 0.1);
    c.target.tool_orientation =
        Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()));
    c.target.position = Eigen::Vector3d(0.4, -0.2, 0.8);
    c.target.orientation = q_target;
    c.target.position_weight = 2.0;
    c.target.orientation_weight = 0.5;
    cases.push_back(c);
  }
  {
    FdCase c{"bounds_free_z_in_moving_frame", {}};
    c.target.frame = "l_hand";
    c.target.reference_frame = "torso";
    c.target.position = Eigen::Vector3d(0.3, 0.3, 0.3);
    c.target.orientation = q_target;
    AxisBounds pb;
    pb.lower = Eigen::Vector3d(-0.01, -HUGE_VAL, -0.02);
    pb.upper = Eigen::Vector3d(0.01, HUGE_VAL, 0.0);
    c.target.position_bounds = pb;
    AxisBounds ob;
    ob.lower = Eigen::Vector3d(0, 0, -HUGE_VAL);
    ob.upper = Eigen::Vector3d(0, 0, HUGE_VAL);
    c.target.orientation_bounds = ob;
    cases.push_back(c);
  }
  {
    FdCase c{"cone_relative", {}};
    c.target.frame = "r_hand";
    c.target.reference_frame = "l_elbow";
    c.target.cone = IkCone{Eigen::Vector3d::UnitX(), Eigen::Vector3d(0, 0.6, 0.8), 0.2};
    cases.push_back(c);
  }
  {
    FdCase c{"look_at_point_on_other_arm", {}};
    c.target.frame = "l_hand";
    c.target.reference_frame = "r_elbow";
    c.target.look_at = IkLookAt{Eigen::Vector3d::UnitX(), Eigen::Vector3d(0.1, 0.3, 0.2)};
    c.target.position = Eigen::Vector3d(0.2, 0.2, 0.2);  // with a position in the same target
    cases.push_back(c);
  }
  return cases;
}

class GoalJacobian : public ::testing::TestWithParam<FdCase> {};

TEST_P(GoalJacobian, MatchesFiniteDifferences) {
  const std::shared_ptr<const Model> model = Compile(TwoArms());
  ASSERT_NE(model, nullptr);
  IkWorkspace ws(*model);
  IkRequest request;
  request.targets = {GetParam().target};
  ASSERT_TRUE(ik_internal::SetUp(*model, ws, request).ok());
  ASSERT_TRUE(ws.tasks[0].general);
  ik_internal::Settings settings;
  Rng rng(13);
  Eigen::VectorXd e_plus(ws.rows), e_minus(ws.rows), qh(model->nq), step(ws.cols);
  int checked = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(*model, rng);
    ik_internal::Evaluate(*model, ws, settings, q, ws.error);
    // The rotation log is ambiguous near pi: the exact Jacobian is defined away from it.
    if (ws.tasks[0].has_orientation && ws.tasks[0].rotation_vector.norm() > 3.0) continue;
    ik_internal::TaskJacobian(*model, ws);
    const Eigen::MatrixXd jac = ws.jacobian.topRows(ws.rows);
    constexpr double kH = 1e-6;
    for (int c = 0; c < ws.cols; ++c) {
      step.setZero();
      step[c] = kH;
      ik_internal::IntegrateColumns(ws, q, step, false, qh);
      ik_internal::Evaluate(*model, ws, settings, qh, e_plus);
      step[c] = -kH;
      ik_internal::IntegrateColumns(ws, q, step, false, qh);
      ik_internal::Evaluate(*model, ws, settings, qh, e_minus);
      // Residual rows are -f: the Jacobian is df/dq = -de/dq.
      const Eigen::VectorXd fd = -(e_plus.head(ws.rows) - e_minus.head(ws.rows)) / (2 * kH);
      for (int r = 0; r < ws.rows; ++r) {
        EXPECT_NEAR(jac(r, c), fd[r], 2e-6 * (1.0 + std::abs(fd[r])))
            << GetParam().name << " trial " << trial << " row " << r << " column " << c;
      }
    }
    ++checked;
  }
  EXPECT_GE(checked, 30);
}

INSTANTIATE_TEST_SUITE_P(Goals, GoalJacobian, ::testing::ValuesIn(FdCases()),
                         [](const auto& info) { return info.param.name; });

// ---------------------------------------------------------------------------------------------
// Solved answers verified by forward kinematics.

// Solves `request` on `model`; fails the test on a bad status.
IkResult Solve(const Model& model, const IkRequest& request) {
  IkWorkspace ws(model);
  absl::StatusOr<IkResult> r = SolveIk(model, ws, request);
  EXPECT_TRUE(r.ok()) << r.status();
  return r.ok() ? *r : IkResult();
}

TEST(Goals, RelativePoseBetweenTwoMovingHands) {
  const std::shared_ptr<const Model> model = Compile(TwoArms());
  Rng rng(7);
  int converged = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd goal_q = RandomConfiguration(*model, rng);
    const Pose relative = FramePose(*model, goal_q, "l_hand", "r_hand");
    IkRequest request;
    IkTarget t;
    t.frame = "l_hand";
    t.reference_frame = "r_hand";
    t.position = relative.translation;
    t.orientation = Eigen::Quaterniond(relative.rotation);
    request.targets = {t};
    request.seed = RandomConfiguration(*model, rng);
    const IkResult r = Solve(*model, request);
    if (!r.converged) continue;
    ++converged;
    const Pose got = FramePose(*model, r.q, "l_hand", "r_hand");
    EXPECT_LE((got.translation - relative.translation).norm(), 1e-5 + 1e-9);
    EXPECT_LE(RotationLog(got.rotation.transpose() * relative.rotation).norm(), 1e-5 + 1e-9);
  }
  EXPECT_EQ(converged, 50);
}

TEST(Goals, ChainFromBaseToTipMovesOnlyItsJointsAndTargetsAreInTheBase) {
  const std::shared_ptr<const Model> model = Compile(TwoArms());
  Rng rng(8);
  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::VectorXd goal_q = RandomConfiguration(*model, rng);
    const Pose in_torso = FramePose(*model, goal_q, "l_hand", "torso");
    IkRequest request;
    request.base = "torso";
    request.tips = {"l_hand"};
    IkTarget t;
    t.frame = "l_hand";
    t.position = in_torso.translation;  // in the base: no reference_frame needed
    t.orientation = Eigen::Quaterniond(in_torso.rotation);
    request.targets = {t};
    request.seed = RandomConfiguration(*model, rng);
    const IkResult r = Solve(*model, request);
    ASSERT_TRUE(r.converged) << trial;
    const Pose got = FramePose(*model, r.q, "l_hand", "torso");
    EXPECT_LE((got.translation - in_torso.translation).norm(), 1.1e-5);
    // Every joint outside torso -> l_hand kept its seed value exactly.
    for (const char* joint : {"torso", "r_shoulder", "r_upper", "r_elbow"}) {
      const int qi = model->idx_q[model->FindFrame(joint)->value];
      EXPECT_EQ(r.q[qi], request.seed[qi]) << joint;
    }
    const int ball = model->idx_q[model->FindFrame("r_wrist")->value];
    EXPECT_EQ(r.q.segment<4>(ball), request.seed.segment<4>(ball));
  }
}

TEST(Goals, WorldNamesTheRootWhateverItIsCalled) {
  const std::shared_ptr<const Model> model = Compile(TwoArms());
  ASSERT_EQ(model->frame_names[0], "pedestal");
  Rng rng(9);
  const Eigen::VectorXd goal_q = RandomConfiguration(*model, rng);
  IkRequest request;
  IkTarget t;
  t.frame = "r_hand";
  t.reference_frame = "world";
  t.position = FramePose(*model, goal_q, "r_hand").translation;
  request.targets = {t};
  const IkResult r = Solve(*model, request);
  EXPECT_TRUE(r.converged);
  EXPECT_LE((FramePose(*model, r.q, "r_hand").translation - *t.position).norm(), 1.1e-5);
}

TEST(Goals, FreeRotationAboutTheToolZ) {
  const std::shared_ptr<const Model> model = iktest::LoadShared("panda.urdf");
  if (model == nullptr) GTEST_SKIP() << "../shared/models/urdf/panda.urdf is absent";
  Rng rng(10);
  int converged = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::VectorXd goal_q = RandomConfiguration(*model, rng);
    const Pose goal = FramePose(*model, goal_q, "panda_link8");
    IkRequest request;
    IkTarget t;
    t.frame = "panda_link8";
    t.position = goal.translation;
    // The goal rotated about its own z: the same 5-DOF target.
    t.orientation = Eigen::Quaterniond(
        goal.rotation * Eigen::AngleAxisd(rng.Uniform(-3, 3), Eigen::Vector3d::UnitZ()));
    AxisBounds free_z;
    free_z.lower = Eigen::Vector3d(0, 0, -HUGE_VAL);
    free_z.upper = Eigen::Vector3d(0, 0, HUGE_VAL);
    t.orientation_bounds = free_z;
    request.targets = {t};
    const IkResult r = Solve(*model, request);
    if (!r.converged) continue;
    ++converged;
    const Pose got = FramePose(*model, r.q, "panda_link8");
    EXPECT_LE((got.translation - goal.translation).norm(), 1.1e-5);
    EXPECT_LE(AngleBetween(got.rotation.col(2), goal.rotation.col(2)), 1.1e-5);
  }
  EXPECT_EQ(converged, 100);
}

TEST(Goals, LookAtAndConeVerifiedByFk) {
  const std::shared_ptr<const Model> model = Compile(TwoArms());
  Rng rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d point(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(0, 2));
    IkRequest request;
    IkTarget look;
    look.frame = "l_hand";
    look.look_at = IkLookAt{Eigen::Vector3d::UnitX(), point};
    IkTarget cone;
    cone.frame = "r_hand";
    cone.reference_frame = "torso";
    cone.cone = IkCone{Eigen::Vector3d::UnitZ(), Eigen::Vector3d(0, 0, -1), 0.3};
    request.targets = {look, cone};
    request.seed = RandomConfiguration(*model, rng);
    const IkResult r = Solve(*model, request);
    ASSERT_TRUE(r.converged) << trial;
    const Pose hand = FramePose(*model, r.q, "l_hand");
    EXPECT_LE(AngleBetween(hand.rotation.col(0), point - hand.translation), 1.1e-5);
    const Pose r_hand = FramePose(*model, r.q, "r_hand", "torso");
    EXPECT_LE(AngleBetween(r_hand.rotation.col(2), Eigen::Vector3d(0, 0, -1)), 0.3 + 1.1e-5);
  }
}

TEST(Goals, PositionFreeAlongALine) {
  const std::shared_ptr<const Model> model = Compile(TwoArms());
  IkRequest request;
  IkTarget t;
  t.frame = "l_hand";
  t.position = Eigen::Vector3d(0.3, 0.3, 1.0);
  t.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()));
  AxisBounds line;  // the target's x free, y and z exact
  line.lower = Eigen::Vector3d(-HUGE_VAL, 0, 0);
  line.upper = Eigen::Vector3d(HUGE_VAL, 0, 0);
  t.position_bounds = line;
  AxisBounds any;  // orientation only defines the frame of the line
  any.lower = Eigen::Vector3d::Constant(-HUGE_VAL);
  any.upper = Eigen::Vector3d::Constant(HUGE_VAL);
  t.orientation_bounds = any;
  request.targets = {t};
  const IkResult r = Solve(*model, request);
  ASSERT_TRUE(r.converged);
  const Eigen::Matrix3d frame = t.orientation->toRotationMatrix();
  const Eigen::Vector3d d =
      frame.transpose() * (FramePose(*model, r.q, "l_hand").translation - *t.position);
  EXPECT_LE(std::hypot(d.y(), d.z()), 1.1e-5);
}

// ---------------------------------------------------------------------------------------------
// Priorities and objectives.

TEST(Goals, ConflictingLowerLevelNeverDegradesLevelZero) {
  const std::shared_ptr<const Model> model = Compile(PlanarArm({0.5, 0.4, 0.3}));
  Rng rng(12);
  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::VectorXd goal_q = RandomConfiguration(*model, rng);
    IkTarget tip;
    tip.frame = "tip";
    tip.position = FramePose(*model, goal_q, "tip").translation;
    IkTarget elbow;  // far away: conflicts with the tip target
    elbow.frame = "j3";
    elbow.position = Eigen::Vector3d(-2.0, 1.5, 0.0);
    elbow.priority = 1;
    IkRequest request;
    request.seed = RandomConfiguration(*model, rng);
    request.targets = {tip};
    const IkResult alone = Solve(*model, request);
    request.targets = {tip, elbow};
    const IkResult both = Solve(*model, request);
    ASSERT_TRUE(alone.converged);
    ASSERT_EQ(both.levels.size(), 2u);
    EXPECT_TRUE(both.levels[0].converged) << trial;
    EXPECT_LE(both.target_errors[0].position_error, 1e-5);
    EXPECT_FALSE(both.levels[1].converged);
    // The elbow got as close as the tip target allows: no farther than where the tip-only
    // answer left it.
    EXPECT_LE(both.target_errors[1].position_error,
              (FramePose(*model, alone.q, "j3").translation - *elbow.position).norm() + 1e-9);
  }
}

TEST(Goals, ALowerLevelWithManyRowsStaysCheap) {
  // 2000 targets in level 1 (12000 rows against 10 columns): the null-space phase works on the
  // 10 x 10 systems, not on 12000 x 12000 ones.
  const std::shared_ptr<const Model> model = Compile(TwoArms());
  IkRequest request;
  IkTarget left;
  left.frame = "l_hand";
  left.position = Eigen::Vector3d(0.3, 0.3, 1.0);
  request.targets = {left};
  Rng rng(18);
  for (int i = 0; i < 2000; ++i) {
    IkTarget t;
    t.frame = "r_hand";
    t.position = Eigen::Vector3d(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(0, 2));
    t.orientation = RandomQuaternion(rng);
    t.priority = 1;
    request.targets.push_back(t);
  }
  request.objectives.max_iterations = 5;
  const IkResult r = Solve(*model, request);
  ASSERT_EQ(r.levels.size(), 2u);
  EXPECT_TRUE(r.levels[0].converged);
  EXPECT_FALSE(r.levels[1].converged);
  EXPECT_TRUE(r.q.allFinite());
}

// Both hands at positions one random configuration reaches: the left hand at level 0, the
// right at level 1; a random seed.
IkRequest TwoHandsInTwoLevels(const Model& model, Rng& rng) {
  const Eigen::VectorXd goal_q = RandomConfiguration(model, rng);
  IkTarget left;
  left.frame = "l_hand";
  left.position = FramePose(model, goal_q, "l_hand").translation;
  IkTarget right = left;
  right.frame = "r_hand";
  right.position = FramePose(model, goal_q, "r_hand").translation;
  right.priority = 1;
  IkRequest request;
  request.seed = RandomConfiguration(model, rng);
  request.targets = {left, right};
  return request;
}

TEST(Goals, ReachableLowerLevelConverges) {
  const std::shared_ptr<const Model> model = Compile(TwoArms());
  Rng rng(14);
  for (int trial = 0; trial < 20; ++trial) {
    IkRequest request = TwoHandsInTwoLevels(*model, rng);
    const IkResult r = Solve(*model, request);
    ASSERT_EQ(r.levels.size(), 2u);
    EXPECT_TRUE(r.levels[0].converged);
    EXPECT_TRUE(r.converged) << trial << ": level 1 error " << r.levels[1].position_error
                             << " after " << r.objective_iterations << " iterations";
  }
}

// The optimum of 0.5 |q - p|^2 over the 3-link planar arm's configurations reaching (x, y):
// the solution set is one-dimensional (the tip's heading phi); swept densely, both elbows.
double PostureOptimum(const std::vector<double>& l, const Eigen::Vector2d& target,
                      const Eigen::Vector3d& p, Eigen::Vector3d* best_q) {
  double best = HUGE_VAL;
  constexpr int kSteps = 400000;
  for (int i = 0; i < kSteps; ++i) {
    const double phi = -kPi + 2 * kPi * i / kSteps;
    const Eigen::Vector2d w = target - l[2] * Eigen::Vector2d(std::cos(phi), std::sin(phi));
    const double c2 = (w.squaredNorm() - l[0] * l[0] - l[1] * l[1]) / (2 * l[0] * l[1]);
    if (std::abs(c2) > 1) continue;
    for (double sign : {1.0, -1.0}) {
      const double q2 = sign * std::acos(c2);
      const double q1 =
          std::atan2(w.y(), w.x()) - std::atan2(l[1] * std::sin(q2), l[0] + l[1] * std::cos(q2));
      const double q3 = phi - q1 - q2;
      const Eigen::Vector3d q(WrapAngle(q1 - p[0]) + p[0], WrapAngle(q2 - p[1]) + p[1],
                              WrapAngle(q3 - p[2]) + p[2]);
      const double cost = 0.5 * (q - p).squaredNorm();
      if (cost < best) {
        best = cost;
        *best_q = q;
      }
    }
  }
  return best;
}

TEST(Goals, PostureObjectiveFindsTheClosedFormOptimum) {
  const std::vector<double> lengths = {0.5, 0.4, 0.3};
  const std::shared_ptr<const Model> model = Compile(PlanarArm(lengths));
  Rng rng(15);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd goal_q = RandomConfiguration(*model, rng);
    const Eigen::Vector3d tip = FramePose(*model, goal_q, "tip").translation;
    const Eigen::Vector3d posture(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    Eigen::Vector3d optimum_q;
    const double optimum = PostureOptimum(lengths, tip.head<2>(), posture, &optimum_q);
    IkRequest request;
    IkTarget t;
    t.frame = "tip";
    t.position = tip;
    request.targets = {t};
    request.seed = optimum_q + Eigen::Vector3d(0.2, -0.2, 0.2);  // in the optimum's basin
    request.objectives.posture_weight = 1.0;
    request.objectives.posture = posture;
    request.objectives.max_iterations = 1000;
    const IkResult r = Solve(*model, request);
    ASSERT_TRUE(r.converged);
    // The sweep's resolution (2 pi / 400000 in phi) bounds the reference's own error.
    EXPECT_LE(r.objective, optimum + 1e-6) << trial;
    EXPECT_LE((r.q - optimum_q).norm(), 1e-3) << trial;
    request.objectives.posture_weight = 0.0;
    const IkResult plain = Solve(*model, request);
    EXPECT_GE(0.5 * (plain.q - posture).squaredNorm(), r.objective - 1e-12);
  }
}

TEST(Goals, ObjectivesNeverChangeWhetherTheTargetsConverge) {
  const std::shared_ptr<const Model> model = iktest::LoadShared("iiwa14.urdf");
  if (model == nullptr) GTEST_SKIP() << "../shared/models/urdf/iiwa14.urdf is absent";
  Rng rng(16);
  const std::string tip = model->frame_names.back();
  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::VectorXd goal_q = RandomConfiguration(*model, rng);
    const Pose goal = FramePose(*model, goal_q, tip);
    IkRequest request;
    IkTarget t;
    t.frame = tip;
    t.position = goal.translation;
    t.orientation = Eigen::Quaterniond(goal.rotation);
    request.targets = {t};
    const IkResult plain = Solve(*model, request);
    request.objectives.posture_weight = 1.0;  // posture: the seed (here mid-range)
    request.objectives.limit_centering_weight = 1.0;
    const IkResult with = Solve(*model, request);
    EXPECT_EQ(plain.converged, with.converged) << trial;
    if (with.converged) {
      const Pose got = FramePose(*model, with.q, tip);
      EXPECT_LE((got.translation - goal.translation).norm(), 1.1e-5);
      // The objectives at the plain answer, computed here: the phase only ever lowers them.
      const Eigen::VectorXd mid = MidRangeConfiguration(*model);
      double plain_objective = 0.0;
      for (int v = 0; v < model->nv; ++v) {
        const double range = model->upper[v] - model->lower[v];
        const double d = plain.q[v] - mid[v];
        plain_objective += 0.5 * d * d + 0.5 * (d / range) * (d / range);
      }
      EXPECT_LE(with.objective, plain_objective + 1e-12) << trial;
      EXPECT_GT(with.objective_iterations, 0);
    }
  }
}

TEST(Goals, ObjectivesNeverStopALowerLevelFromConverging) {
  const std::shared_ptr<const Model> model = Compile(TwoArms());
  Rng rng(19);
  int plain_converged = 0, with_converged = 0;
  for (int trial = 0; trial < 30; ++trial) {
    IkRequest request = TwoHandsInTwoLevels(*model, rng);
    plain_converged += Solve(*model, request).converged ? 1 : 0;
    request.objectives.posture_weight = 1.0;
    const IkResult with = Solve(*model, request);
    with_converged += with.converged ? 1 : 0;
  }
  EXPECT_EQ(plain_converged, 30);
  EXPECT_EQ(with_converged, plain_converged);
}

TEST(Goals, TheNullSpacePhaseKeepsMaxJointStep) {
  const std::shared_ptr<const Model> model = iktest::LoadShared("iiwa14.urdf");
  if (model == nullptr) GTEST_SKIP() << "../shared/models/urdf/iiwa14.urdf is absent";
  Rng rng(20);
  const std::string tip = model->frame_names.back();
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd seed = RandomConfiguration(*model, rng);
    IkRequest request;
    request.seed = seed;
    IkTarget t;
    t.frame = tip;
    t.position = FramePose(*model, seed, tip).translation + Eigen::Vector3d(0.01, 0, 0);
    request.targets = {t};
    request.max_joint_step = 0.5;
    request.objectives.limit_centering_weight = 1.0;
    const IkResult r = Solve(*model, request);
    EXPECT_LE(r.max_joint_step, 0.5 + 1e-12) << trial;
  }
}

TEST(Goals, AFixedChainBaseIsFoldedIntoWorldTargets) {
  // With the torso locked nothing moves the chain's base: ccd (world targets only) takes the
  // chain, and the answer is the same pose in the base.
  const std::shared_ptr<const Model> model = Compile(TwoArms());
  Rng rng(21);
  const Eigen::VectorXd goal_q = RandomConfiguration(*model, rng);
  IkRequest request;
  request.base = "torso";
  request.tips = {"l_hand"};
  request.locked_joints = {"torso"};
  IkTarget t;
  t.frame = "l_hand";
  t.position = FramePose(*model, goal_q, "l_hand", "torso").translation;
  request.targets = {t};
  request.seed = RandomConfiguration(*model, rng);
  for (IkMethod method : {IkMethod::kDampedLeastSquares, IkMethod::kCcd}) {
    request.method = method;
    const IkResult r = Solve(*model, request);
    EXPECT_TRUE(r.converged) << IkMethodName(method);
    EXPECT_LE((FramePose(*model, r.q, "l_hand", "torso").translation - *t.position).norm(), 1.1e-5)
        << IkMethodName(method);
  }
}

TEST(Goals, JointWeightsShiftTheWorkToLighterJoints) {
  const std::shared_ptr<const Model> model = Compile(PlanarArm({0.5, 0.4, 0.3}));
  const Eigen::VectorXd seed = Eigen::Vector3d(0.3, 0.6, 0.4);
  IkRequest request;
  request.seed = seed;
  IkTarget t;
  t.frame = "tip";
  t.position = FramePose(*model, seed, "tip").translation + Eigen::Vector3d(0.02, 0.03, 0);
  request.targets = {t};
  request.restarts = false;
  const IkResult plain = Solve(*model, request);
  request.joint_weights = {{"j1", 100.0}};
  const IkResult weighted = Solve(*model, request);
  ASSERT_TRUE(plain.converged);
  ASSERT_TRUE(weighted.converged);
  // For a small displacement each answer is (nearly) the least-norm step in its own metric:
  // each is the cheaper one in its own metric, and the heavy joint moves less when weighted.
  const Eigen::Vector3d w(100, 1, 1);
  const Eigen::Vector3d dp = plain.q - seed;
  const Eigen::Vector3d dw = weighted.q - seed;
  EXPECT_LT((w.array() * dw.array().square()).sum(), (w.array() * dp.array().square()).sum());
  EXPECT_LT(dp.squaredNorm(), dw.squaredNorm());
  EXPECT_LT(std::abs(dw[0]), std::abs(dp[0]));
}

TEST(Goals, ContinuousJointsAnswerNearestTheSeed) {
  Skeleton s = PlanarArm({0.5, 0.4});
  const std::shared_ptr<const Model> model = Compile(s);
  Rng rng(17);
  for (int trial = 0; trial < 20; ++trial) {
    IkRequest request;
    request.seed = Eigen::Vector2d(rng.Uniform(-20, 20), rng.Uniform(-20, 20));
    IkTarget t;
    t.frame = "tip";
    t.position = FramePose(*model, RandomConfiguration(*model, rng), "tip").translation;
    request.targets = {t};
    const IkResult r = Solve(*model, request);
    ASSERT_TRUE(r.converged);
    for (int i = 0; i < 2; ++i) EXPECT_LE(std::abs(r.q[i] - request.seed[i]), kPi + 1e-12);
    EXPECT_LE(r.max_joint_step, kPi + 1e-12);
  }
}

TEST(Goals, MaxJointStepRefusesFarSolutions) {
  const std::shared_ptr<const Model> model = Compile(PlanarArm({0.5, 0.4}));
  IkRequest request;
  request.seed = Eigen::Vector2d(0.0, 0.5);
  IkTarget t;
  t.frame = "tip";
  t.position = FramePose(*model, Eigen::Vector2d(2.0, -0.5), "tip").translation;
  request.targets = {t};
  request.max_joint_step = 0.3;
  const IkResult r = Solve(*model, request);
  EXPECT_FALSE(r.converged);
  EXPECT_TRUE(r.joint_step_exceeded);
  EXPECT_LE(r.max_joint_step, 0.3 + 1e-12);
  request.max_joint_step = 0.0;
  EXPECT_TRUE(Solve(*model, request).converged);
}

TEST(Goals, ContinuityRadiusStopsAtANearSolution) {
  const std::shared_ptr<const Model> model = Compile(PlanarArm({0.5, 0.4, 0.3}));
  IkRequest request;
  request.seed = Eigen::Vector3d(0.3, 0.6, 0.4);
  IkTarget t;
  t.frame = "tip";
  t.position = FramePose(*model, request.seed, "tip").translation + Eigen::Vector3d(0.01, 0, 0);
  request.targets = {t};
  request.continuity = Continuity::kNearestToSeed;
  request.max_restarts = 30;
  const IkResult exhaustive = Solve(*model, request);
  request.continuity_radius = 0.5;
  const IkResult near = Solve(*model, request);
  ASSERT_TRUE(exhaustive.converged);
  ASSERT_TRUE(near.converged);
  EXPECT_EQ(exhaustive.restarts, 30);
  EXPECT_EQ(near.restarts, 0);
  EXPECT_LE(near.max_joint_step, 0.5);
}

// ---------------------------------------------------------------------------------------------
// Bad input.

TEST(Goals, BadInputNamesTheField) {
  const std::shared_ptr<const Model> model = Compile(TwoArms());
  IkWorkspace ws(*model);
  auto expect = [&](const IkRequest& request, absl::StatusCode code, const std::string& what) {
    absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
    ASSERT_FALSE(r.ok()) << what;
    EXPECT_EQ(r.status().code(), code) << r.status();
    EXPECT_NE(std::string(r.status().message()).find(what), std::string::npos) << r.status();
  };
  IkRequest base;
  IkTarget t;
  t.frame = "l_hand";
  t.position = Eigen::Vector3d(0.3, 0.3, 1.0);
  base.targets = {t};
  {
    IkRequest r = base;
    r.targets[0].position_bounds = AxisBounds{Eigen::Vector3d(0.1, 0, 0), Eigen::Vector3d(0, 0, 0)};
    expect(r, absl::StatusCode::kInvalidArgument, "targets[0].position_bounds: axis x");
  }
  for (double angle : {0.0, -1.0, 4.0, std::nan("")}) {
    IkRequest r = base;
    r.targets[0].cone = IkCone{Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitZ(), angle};
    expect(r, absl::StatusCode::kInvalidArgument, "targets[0].cone.max_angle");
  }
  {
    IkRequest r = base;
    r.joint_weights = {{"l_elbow", 0.0}};
    expect(r, absl::StatusCode::kInvalidArgument, "joint_weights[0].weight");
    r.joint_weights = {{"nope", 1.0}};
    expect(r, absl::StatusCode::kNotFound, "joint_weights[0].joint");
  }
  {
    IkRequest r = base;
    r.base = "r_elbow";
    expect(r, absl::StatusCode::kInvalidArgument, "is not below base 'r_elbow'");
    r.base = "nope";
    expect(r, absl::StatusCode::kNotFound, "base: unknown frame");
    r.base = "torso";
    r.tips = {"nope"};
    expect(r, absl::StatusCode::kNotFound, "tips[0]: unknown frame");
  }
  {
    IkRequest r = base;
    r.targets[0].reference_frame = "nope";
    expect(r, absl::StatusCode::kNotFound, "targets[0].reference_frame: unknown frame");
    r.targets[0].reference_frame = "";
    r.targets[0].priority = -1;
    expect(r, absl::StatusCode::kInvalidArgument, "targets[0].priority");
  }
  {
    IkRequest r = base;
    r.targets[0].orientation_bounds = AxisBounds{};
    expect(r, absl::StatusCode::kInvalidArgument, "orientation_bounds: needs an orientation");
    r.targets[0].orientation_bounds.reset();
    r.targets[0].look_at = IkLookAt{Eigen::Vector3d(1, 1, 0), Eigen::Vector3d::Zero()};
    expect(r, absl::StatusCode::kInvalidArgument, "targets[0].look_at.axis");
  }
  {
    IkRequest r = base;
    r.objectives.posture_weight = -1;
    expect(r, absl::StatusCode::kInvalidArgument, "objectives.posture_weight");
    r.objectives.posture_weight = 1;
    r.objectives.posture = Eigen::VectorXd::Zero(3);
    expect(r, absl::StatusCode::kInvalidArgument, "objectives.posture has size 3");
  }
  {
    IkRequest r = base;
    for (int level = 1; level <= kMaxPriorityLevels; ++level) {
      r.targets.push_back(t);
      r.targets.back().priority = 3 * level;
    }
    expect(r, absl::StatusCode::kInvalidArgument,
           "targets[16].priority: 48 would be priority level 17; at most 16");
  }
  {
    IkRequest r = base;
    r.targets[0].reference_frame = "torso";
    r.method = IkMethod::kCcd;
    expect(r, absl::StatusCode::kInvalidArgument, "method ccd supports");
  }
}

}  // namespace
}  // namespace kin
