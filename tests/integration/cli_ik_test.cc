// SPDX-License-Identifier: Apache-2.0
// File: tests/integration/cli_ik_test.cc
//
// The flags `ik` and `session` gained for issue 13, one test per group: the chain (--base,
// --tips, --active_joints), the per-target shapes (--reference, --tool_orientation,
// --position_bounds, --orientation_bounds / --free_axis, --cone, --look_at, --priority), joint
// weights and objectives, and joint steps (--continuity_radius, --max_joint_step), with the new
// result fields in the JSON and table outputs; and strict parsing: a value the CLI cannot read
// exits 2 naming the flag. The real CLI binary against a real server on a loopback port; answers
// are checked with ForwardKinematics calls through the client library.

#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <cmath>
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
#include "absl/strings/str_join.h"
#include "kinematics/client.h"
#include "tests/support/files.h"
#include "tests/support/server_process.h"

namespace kin {
namespace {

namespace v1 = ::kinematics::v1;

const std::string kCli = testing::CliBinary();

std::pair<int, std::string> RunCli(const std::string& command) {
  testing::CommandResult r = testing::RunAll(command);
  return {r.status, std::move(r.output)};
}

// Numbers as a JSON list.
std::string Json(const std::vector<double>& v) {
  return absl::StrCat("[", absl::StrJoin(v, ","), "]");
}

class CliIkTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(server_.ok());
    client_ = std::make_unique<client::KinematicsClient>(server_.address());
    auto reg = client_->RegisterUrdf(
        testing::ReadFileOrEmpty(std::string(KIN_SAMPLES_DIR) + "/two_arm.urdf"));
    ASSERT_TRUE(reg.ok()) << reg.status();
    id_ = reg->info().skeleton_id();
    for (int j = 0; j < reg->info().joint_names_size(); ++j) {
      index_[reg->info().joint_names(j)] = reg->info().joint_q_index(j);
    }
    seed_.assign(reg->info().nq(), 0.1);
    goal_ = seed_;
    for (const auto& [joint, v] : std::map<std::string, double>{{"torso_yaw", 0.5},
                                                                {"l_j1", 0.3},
                                                                {"l_j2", -0.5},
                                                                {"l_j3", 1.1},
                                                                {"l_j5", 0.6},
                                                                {"l_j6", -0.4}}) {
      goal_[index_[joint]] = v;
    }
  }

  // `ik` on the two-arm skeleton from seed_, with `flags`.
  std::string Ik(const std::string& flags) const {
    return absl::StrCat(kCli, " --server=", server_.address(), " ik --skeleton_id=", id_,
                        " --seed='", Json(seed_), "' ", flags);
  }

  // Runs `ik` with `flags` (exit 0 expected) and returns its first result.
  v1::IkResult Solve(const std::string& flags) {
    auto [rc, out] = RunCli(Ik(flags + " --compact") + " 2>&1");
    EXPECT_EQ(rc, 0) << flags << "\n" << out;
    v1::SolveIkResponse r;
    EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(out, &r).ok()) << out;
    return r.results_size() == 1 ? r.results(0) : v1::IkResult();
  }

  // reference_T_frame at q, by FK through the client.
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
    if (!r.ok()) return pose;
    pose.translation() = Eigen::Vector3d(r->poses(0), r->poses(1), r->poses(2));
    pose.linear() =
        Eigen::Quaterniond(r->poses(3), r->poses(4), r->poses(5), r->poses(6)).toRotationMatrix();
    return pose;
  }

  // An IkTarget JSON for `frame` at `pose` (position and orientation; orientation left out when
  // `orientation` is false).
  static std::string Target(const std::string& frame, const Eigen::Isometry3d& pose,
                            bool orientation = true) {
    const Eigen::Vector3d p = pose.translation();
    const Eigen::Quaterniond q(pose.linear());
    std::string json = absl::StrCat("{\"frame\":\"", frame, "\",\"position\":{\"x\":", p.x(),
                                    ",\"y\":", p.y(), ",\"z\":", p.z(), "}");
    if (orientation) {
      absl::StrAppend(&json, ",\"orientation\":{\"w\":", q.w(), ",\"x\":", q.x(), ",\"y\":", q.y(),
                      ",\"z\":", q.z(), "}");
    }
    return json + "}";
  }

  static std::vector<double> Q(const v1::IkResult& r) {
    return {r.configuration().begin(), r.configuration().end()};
  }

  testing::ServerProcess server_{{"--log_errors=false"}};
  std::unique_ptr<client::KinematicsClient> client_;
  std::string id_;
  std::map<std::string, int> index_;
  std::vector<double> seed_, goal_;
};

TEST_F(CliIkTest, ChainFlagsMoveOnlyTheChain) {
  const Eigen::Isometry3d want = Fk(goal_, "l_hand", "torso");
  const std::string target = " --target='" + Target("l_hand", want) + "'";
  for (const std::string chain : {"--base=torso --tips=l_hand",
                                  "--active_joints=l_j1,l_j2,l_j3,l_j4,l_j5,l_j6 "
                                  "--reference=torso"}) {
    SCOPED_TRACE(chain);
    const v1::IkResult r = Solve(chain + target);
    ASSERT_TRUE(r.converged()) << r.DebugString();
    const Eigen::Isometry3d got = Fk(Q(r), "l_hand", "torso");
    EXPECT_LT((got.translation() - want.translation()).norm(), 1e-4);
    for (const std::string joint : {"torso_yaw", "r_j1", "r_j3", "r_j6"}) {
      EXPECT_EQ(r.configuration(index_[joint]), seed_[index_[joint]]) << joint;
    }
  }
  // Unknown names are the server's NOT_FOUND (exit 5), naming the option.
  auto [rc, out] = RunCli(Ik("--base=ghost" + target) + " 2>&1");
  EXPECT_EQ(rc, 5) << out;
  EXPECT_TRUE(absl::StrContains(out, "options.base")) << out;
}

TEST_F(CliIkTest, TargetShapeFlagsApplyToEachTarget) {
  const Eigen::Isometry3d left = Fk(goal_, "l_hand");
  // --free_axis=z with the last wrist joint locked and the target turned about its z.
  Eigen::Isometry3d turned = Fk(goal_, "l_hand", "torso");
  turned.linear() =
      turned.linear() * Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const v1::IkResult free = Solve(
      "--base=torso --options='{\"locked_joints\":[\"l_j6\"]}' "
      "--free_axis=z --target='" +
      Target("l_hand", turned) + "'");
  ASSERT_TRUE(free.converged()) << free.DebugString();
  const Eigen::Isometry3d got = Fk(Q(free), "l_hand", "torso");
  EXPECT_LT((got.translation() - turned.translation()).norm(), 1e-4);
  EXPECT_LT((got.linear().col(2) - turned.linear().col(2)).norm(), 1e-4);
  // The same bounds in the general form, and in the target's JSON (the JSON mapping's
  // "Infinity").
  for (const std::string& bounds :
       {std::string("--orientation_bounds=z=-inf:inf"),
        std::string("--target='") +
            Target("l_hand", turned).substr(0, Target("l_hand", turned).size() - 1) +
            ",\"orientation_bounds\":{\"lower\":{\"z\":\"-Infinity\"},\"upper\":{\"z\":"
            "\"Infinity\"}}}'"}) {
    SCOPED_TRACE(bounds);
    const std::string t = absl::StartsWith(bounds, "--target")
                              ? bounds
                              : bounds + " --target='" + Target("l_hand", turned) + "'";
    const v1::IkResult r = Solve("--base=torso --options='{\"locked_joints\":[\"l_j6\"]}' " + t);
    EXPECT_TRUE(r.converged()) << r.DebugString();
  }
  // --priority per target, --look_at on a target with no other goal, --reference, a tool pose
  // and position bounds: two targets, ';' separating their values.
  const Eigen::Vector3d point(1.5, -0.8, 0.3);
  const v1::IkResult two =
      Solve("--target='" + Target("l_hand", left) +
            ";{\"frame\":\"r_hand\"}' --priority='0;1' "
            "--look_at=';[" +
            absl::StrJoin({point.x(), point.y(), point.z()}, ",") + "]' --output=json");
  ASSERT_EQ(two.levels_size(), 2) << two.DebugString();
  EXPECT_TRUE(two.levels(0).converged());
  EXPECT_TRUE(two.levels(1).converged()) << two.DebugString();
  const Eigen::Isometry3d right = Fk(Q(two), "r_hand");
  const Eigen::Vector3d aim = (point - right.translation()).normalized();
  EXPECT_LT(right.linear().col(2).cross(aim).norm(), 1e-4);
  EXPECT_GT(right.linear().col(2).dot(aim), 0);
  // A tool 10 cm along the hand's x turned about y, its pose given in the right hand's frame.
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.translation() = Eigen::Vector3d(0.1, 0, 0);
  tool.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Isometry3d rel = Fk(goal_, "r_hand").inverse() * Fk(goal_, "l_hand") * tool;
  const Eigen::Quaterniond tq(tool.linear());
  const std::string target = Target("l_hand", rel);
  const v1::IkResult with_tool = Solve("--reference=r_hand --tool_orientation='[" +
                                       absl::StrJoin({tq.w(), tq.x(), tq.y(), tq.z()}, ",") +
                                       "]' --target='" + target.substr(0, target.size() - 1) +
                                       ",\"point\":{\"x\":0.1}}' --position_bounds=x=-0.01:0.01");
  ASSERT_TRUE(with_tool.converged()) << with_tool.DebugString();
  const Eigen::Isometry3d got_rel =
      Fk(Q(with_tool), "r_hand").inverse() * Fk(Q(with_tool), "l_hand") * tool;
  EXPECT_LT(Eigen::AngleAxisd(got_rel.linear() * rel.linear().transpose()).angle(), 1e-4);
  EXPECT_LT((got_rel.translation() - rel.translation()).norm(), 0.01 + 1e-4);
  // --cone: the hand's x within 0.2 rad of -z, at the left target's position.
  const v1::IkResult cone = Solve("--cone='[1,0,0,0,0,-1,0.2]' --target='" +
                                  Target("l_hand", left, /*orientation=*/false) + "'");
  ASSERT_TRUE(cone.converged()) << cone.DebugString();
  EXPECT_LE(std::acos(-Fk(Q(cone), "l_hand").linear()(2, 0)), 0.2 + 1e-4);
}

TEST_F(CliIkTest, WeightAndObjectiveFlags) {
  const std::string target =
      " --target='" + Target("l_hand", Fk(goal_, "l_hand"), /*orientation=*/false) + "'";
  const v1::IkResult plain = Solve(target);
  const v1::IkResult heavy = Solve("--joint_weights=torso_yaw:1000,l_j1:1" + target);
  ASSERT_TRUE(plain.converged());
  ASSERT_TRUE(heavy.converged());
  const int torso = index_["torso_yaw"];
  EXPECT_LT(std::abs(heavy.configuration(torso) - seed_[torso]),
            std::abs(plain.configuration(torso) - seed_[torso]))
      << plain.DebugString() << heavy.DebugString();
  for (const std::string& objective :
       {"--posture_weight=1 --posture='" + Json(goal_) + "'", std::string("--posture_weight=1"),
        std::string("--limit_centering_weight=1"), std::string("--manipulability_weight=0.1")}) {
    SCOPED_TRACE(objective);
    const v1::IkResult r = Solve(objective + target);
    EXPECT_TRUE(r.converged()) << r.DebugString();
    EXPECT_GT(r.objective_iterations(), 0) << r.DebugString();
  }
  // A weight of 0 is the server's INVALID_ARGUMENT (exit 3) naming the field.
  auto [rc, out] = RunCli(Ik("--joint_weights=l_j1:0" + target) + " 2>&1");
  EXPECT_EQ(rc, 3) << out;
  EXPECT_TRUE(absl::StrContains(out, "options.joint_weights[0].weight")) << out;
}

TEST_F(CliIkTest, JointStepFlagsAndTheirOutput) {
  const std::string target = " --target='" + Target("l_hand", Fk(goal_, "l_hand")) + "'";
  const v1::IkResult bounded =
      Solve("--max_joint_step=0.05 --options='{\"timeout_ms\":300}'" + target);
  EXPECT_FALSE(bounded.converged());
  EXPECT_TRUE(bounded.joint_step_exceeded()) << bounded.DebugString();
  EXPECT_LE(bounded.max_joint_step(), 0.05 + 1e-12);
  auto [rc, table] =
      RunCli(Ik("--max_joint_step=0.05 --options='{\"timeout_ms\":300}' --output=table" + target));
  ASSERT_EQ(rc, 0) << table;
  // The same request gives the same answer (fixed random seed): its step, as the JSON said.
  EXPECT_TRUE(absl::StrContains(
      table,
      absl::StrFormat("max_joint_step=%.6f joint_step_exceeded=yes", bounded.max_joint_step())))
      << table;
  EXPECT_TRUE(absl::StrContains(table, "joint_step_exceeded=yes")) << table;
  // The table of a two-level problem lists the levels.
  auto [levels_rc, levels] =
      RunCli(Ik("--output=table --target='" + Target("l_hand", Fk(goal_, "l_hand")) +
                ";{\"frame\":\"r_hand\",\"position\":{\"x\":3}}' --priority='0;2' "
                "--options='{\"timeout_ms\":200}'"));
  ASSERT_EQ(levels_rc, 0) << levels;
  EXPECT_TRUE(absl::StrContains(levels, "priority  position_error_m")) << levels;
  EXPECT_TRUE(absl::StrContains(levels, "\n2 ")) << levels;
  // --continuity_radius stops NEAREST_TO_SEED's restarts at the first near solution.
  const std::string nearest =
      " --options='{\"continuity\":\"CONTINUITY_NEAREST_TO_SEED\",\"max_restarts\":10}'";
  const v1::IkResult all = Solve(nearest + target);
  const v1::IkResult first = Solve("--continuity_radius=10" + nearest + target);
  ASSERT_TRUE(all.converged());
  ASSERT_TRUE(first.converged());
  EXPECT_LT(first.restarts(), all.restarts());
  // A session with --max_joint_step and --free_axis applied to each stdin line.
  const std::string line = Target("l_hand", Fk(goal_, "l_hand"));
  auto [session_rc, session] =
      RunCli("echo '" + line + "' | " + kCli + " --server=" + server_.address() +
             " session --skeleton_id=" + id_ + " --seed='" + Json(seed_) +
             "' --max_joint_step=0.1 --free_axis=z --options='{\"timeout_ms\":300}' 2>&1");
  ASSERT_EQ(session_rc, 0) << session;
  v1::IkSessionResponse response;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(session, &response).ok()) << session;
  EXPECT_TRUE(response.result().joint_step_exceeded()) << session;
  EXPECT_LE(response.result().max_joint_step(), 0.1 + 1e-12);
}

TEST_F(CliIkTest, UnreadableValuesExitTwoNamingTheFlag) {
  const std::string one = " --target='{\"frame\":\"l_hand\",\"position\":{\"x\":0.5}}'";
  const std::string two =
      " --target='{\"frame\":\"l_hand\",\"position\":{\"x\":0.5}};{\"frame\":\"r_hand\","
      "\"orientation\":{\"w\":1}}'";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--priority=high" + one, "--priority=high"},
      {"--priority='0;1;2'" + two, "--priority=0;1;2: 3 values"},
      {"--free_axis=w --target='{\"frame\":\"l_hand\",\"orientation\":{\"w\":1}}'",
       "--free_axis=w"},
      {"--free_axis=z" + one, "--free_axis=z: the target has no orientation"},
      {"--free_axis=z --orientation_bounds=z=0:1" + two, "--free_axis and --orientation_bounds"},
      {"--position_bounds=x=1" + one, "--position_bounds=x=1"},
      {"--position_bounds=q=0:1" + one, "--position_bounds=q=0:1"},
      {"--position_bounds=x=0:1,x=0:2" + one, "named twice"},
      {"--orientation_bounds=';z=nan:inf'" + two, "'nan' is not a number, inf or -inf"},
      {"--cone='[0,0,1]'" + one, "--cone=[0,0,1]: 3 numbers, expected 4 or 7"},
      {"--look_at=here" + one, "--look_at=here"},
      {"--tool_orientation='[1,0]'" + one, "--tool_orientation=[1,0]"},
      {"--joint_weights=l_j1" + one, "--joint_weights=l_j1: 'l_j1' is not NAME:WEIGHT"},
      {"--joint_weights=l_j1:heavy" + one, "--joint_weights=l_j1:heavy"},
      {"--posture_weight=lots" + one, "--posture_weight=lots"},
      {"--posture='[1,x]' --posture_weight=1" + one, "--posture="},
      {"--limit_centering_weight=inf" + one, "--limit_centering_weight=inf"},
      {"--manipulability_weight=." + one, "--manipulability_weight=."},
      {"--continuity_radius=nan" + one, "--continuity_radius=nan"},
      {"--max_joint_step=1rad" + one, "--max_joint_step=1rad"},
      {"--reference=torso", "--reference=torso: there is no target"},
  };
  for (const auto& [flags, named] : cases) {
    auto [rc, out] = RunCli(Ik(flags) + " 2>&1");
    EXPECT_EQ(rc, 2) << flags << "\n" << out;
    EXPECT_TRUE(absl::StrContains(out, "error: INVALID_ARGUMENT: ")) << out;
    EXPECT_TRUE(absl::StrContains(out, named)) << flags << "\n" << out;
  }
}

}  // namespace
}  // namespace kin
