// SPDX-License-Identifier: Apache-2.0
// File: tests/integration/cli_analytic_test.cc
//
// The closed form through kinematics-cli: `ik --method=analytic` (JSON: every solution;
// --all_solutions --output=table: one row per solution with its error checked by
// ForwardKinematics), --numeric_only, --redundancy_samples / --redundancy_joint and their
// malformed values, and `describe-chain` (JSON and table). The real CLI binary against a real
// server on a loopback port (preloaded samples); answers are checked with ForwardKinematics calls
// through the client library.

#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "kinematics/client.h"
#include "kinematics/samples.h"
#include "tests/integration/skeleton_proto.h"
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

class CliAnalyticTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(server_.ok());
    client_ = std::make_unique<client::KinematicsClient>(server_.address());
    for (auto [skeleton, id] :
         {std::pair{samples::Ur5Dh(), &ur5_}, std::pair{samples::Iiwa14Dh(), &iiwa_},
          std::pair{samples::PlanarThreeLink(), &planar3_}}) {
      auto r = client_->RegisterSkeleton(testing::ToProto(skeleton));
      ASSERT_TRUE(r.ok()) << r.status();
      *id = r->info().skeleton_id();
    }
    // A generic UR5 configuration (no wrist, elbow or shoulder singularity) and its tool pose.
    q_ = {0.4, -1.1, 1.3, -0.7, 0.9, 0.3};
    auto fk = client_->ForwardKinematics(ur5_, q_, {"tool0"});
    ASSERT_TRUE(fk.ok()) << fk.status();
    pose_.assign(fk->poses().begin(), fk->poses().end());
  }

  // The IkTarget JSON of `frame` at the pose of 7 values `p`, every digit kept (absl::StrCat
  // would round to 6 significant digits, 1e-7 m off).
  static std::string Target(const std::string& frame, const double* p) {
    return absl::StrFormat(
        "{\"frame\":\"%s\",\"position\":{\"x\":%.17g,\"y\":%.17g,\"z\":%.17g},"
        "\"orientation\":{\"w\":%.17g,\"x\":%.17g,\"y\":%.17g,\"z\":%.17g}}",
        frame, p[0], p[1], p[2], p[3], p[4], p[5], p[6]);
  }
  std::string Target() const { return Target("tool0", pose_.data()); }

  std::string Cli(const std::string& command) const {
    return absl::StrCat(kCli, " --server=", server_.address(), " ", command);
  }

  // `ik` on the UR5 with the target and `flags`.
  std::string Ik(const std::string& flags) const {
    return Cli(absl::StrCat("ik --skeleton_id=", ur5_, " --target='", Target(), "' ", flags));
  }

  // The error of tool0 at q to pose_: position (m) and orientation (rad).
  std::pair<double, double> Error(const std::vector<double>& q) {
    auto fk = client_->ForwardKinematics(ur5_, q, {"tool0"});
    EXPECT_TRUE(fk.ok()) << fk.status();
    if (!fk.ok()) return {INFINITY, INFINITY};
    const Eigen::Vector3d p(fk->poses(0), fk->poses(1), fk->poses(2));
    const Eigen::Quaterniond r(fk->poses(3), fk->poses(4), fk->poses(5), fk->poses(6));
    const Eigen::Quaterniond want(pose_[3], pose_[4], pose_[5], pose_[6]);
    return {(p - Eigen::Vector3d(pose_[0], pose_[1], pose_[2])).norm(), r.angularDistance(want)};
  }

  testing::ServerProcess server_{{"--log_errors=false"}};
  std::unique_ptr<client::KinematicsClient> client_;
  std::string ur5_, iiwa_, planar3_;
  std::vector<double> q_, pose_;
};

TEST_F(CliAnalyticTest, IkAnalyticPrintsEverySolution) {
  // JSON: the whole answer, its solutions included.
  auto [rc, out] = RunCli(Ik("--method=analytic --compact 2>&1"));
  ASSERT_EQ(rc, 0) << out;
  v1::SolveIkResponse r;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(out, &r).ok()) << out;
  ASSERT_EQ(r.results_size(), 1);
  const v1::IkResult& result = r.results(0);
  EXPECT_EQ(result.method(), v1::IK_METHOD_ANALYTIC);
  EXPECT_EQ(result.geometry(), v1::CHAIN_GEOMETRY_THREE_PARALLEL);
  ASSERT_EQ(result.solutions_size(), 8) << out;
  for (const v1::Configuration& s : result.solutions()) {
    const auto [position, orientation] = Error({s.values().begin(), s.values().end()});
    EXPECT_LT(position, 1e-9);
    EXPECT_LT(orientation, 1e-9);
  }

  // Table: one row per solution, its index, its six joint values and the errors the CLI checked.
  auto [table_rc, table] = RunCli(Ik("--method=analytic --all_solutions --output=table 2>&1"));
  ASSERT_EQ(table_rc, 0) << table;
  EXPECT_TRUE(absl::StrContains(table, "closed form: geometry=three_parallel")) << table;
  EXPECT_TRUE(absl::StrContains(table, "solutions=8")) << table;
  const std::vector<std::string> lines = absl::StrSplit(table, '\n');
  int header = -1;
  for (int i = 0; i < static_cast<int>(lines.size()); ++i) {
    if (absl::StartsWith(lines[i], "solution ")) header = i;
  }
  ASSERT_GE(header, 0) << table;
  EXPECT_TRUE(absl::StrContains(lines[header], "joint1")) << lines[header];
  EXPECT_TRUE(absl::StrContains(lines[header], "position_error_m")) << lines[header];
  for (int s = 0; s < 8; ++s) {
    ASSERT_LT(header + 1 + s, static_cast<int>(lines.size()));
    const std::vector<std::string> cells =
        absl::StrSplit(lines[header + 1 + s], ' ', absl::SkipWhitespace());
    ASSERT_EQ(cells.size(), 1u + 6u + 2u) << lines[header + 1 + s];
    EXPECT_EQ(cells[0], absl::StrCat(s));
    for (int j = 0; j < 6; ++j) {
      double printed = 0;
      ASSERT_TRUE(absl::SimpleAtod(cells[1 + j], &printed)) << cells[1 + j];
      EXPECT_NEAR(printed, result.solutions(s).values(j), 1e-6);  // printed to 6 decimals
    }
    double position = 1, orientation = 1;
    ASSERT_TRUE(absl::SimpleAtod(cells[7], &position)) << cells[7];
    ASSERT_TRUE(absl::SimpleAtod(cells[8], &orientation)) << cells[8];
    EXPECT_LT(position, 1e-6);
    EXPECT_LT(orientation, 1e-6);
  }
  // Without --all_solutions the table says how to list them.
  auto [short_rc, brief] = RunCli(Ik("--method=analytic --output=table 2>&1"));
  ASSERT_EQ(short_rc, 0) << brief;
  EXPECT_TRUE(absl::StrContains(brief, "(--all_solutions lists them)")) << brief;
  EXPECT_FALSE(absl::StrContains(brief, "position_error_m  orientation_error_deg\n0 ")) << brief;
}

TEST_F(CliAnalyticTest, ClosedFormFlags) {
  // The default method answers in closed form, --numeric_only iterates.
  auto [rc, out] = RunCli(Ik("--compact 2>&1"));
  ASSERT_EQ(rc, 0) << out;
  v1::SolveIkResponse closed;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(out, &closed).ok()) << out;
  EXPECT_EQ(closed.results(0).method(), v1::IK_METHOD_ANALYTIC);
  auto [numeric_rc, numeric_out] = RunCli(Ik("--numeric_only --compact 2>&1"));
  ASSERT_EQ(numeric_rc, 0) << numeric_out;
  v1::SolveIkResponse numeric;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(numeric_out, &numeric).ok());
  EXPECT_EQ(numeric.results(0).method(), v1::IK_METHOD_DAMPED_LEAST_SQUARES) << numeric_out;

  // --redundancy_samples / --redundancy_joint on the iiwa14: its flange at a generic pose.
  auto fk = client_->ForwardKinematics(
      iiwa_, std::vector<double>{0.3, 0.5, -0.2, -1.0, 0.4, 0.8, 0.1}, {"flange"});
  ASSERT_TRUE(fk.ok()) << fk.status();
  const std::string target = Target("flange", fk->poses().data());
  auto describe = client_->DescribeChain(iiwa_, "", "flange");
  ASSERT_TRUE(describe.ok()) << describe.status();
  const std::string iiwa_ik = Cli(absl::StrCat("ik --skeleton_id=", iiwa_, " --target='", target,
                                               "' --method=analytic --compact "));
  auto [iiwa_rc, iiwa_out] = RunCli(iiwa_ik + "--redundancy_samples=16 --redundancy_joint=" +
                                    describe->redundancy_joint() + " 2>&1");
  ASSERT_EQ(iiwa_rc, 0) << iiwa_out;
  v1::SolveIkResponse iiwa;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(iiwa_out, &iiwa).ok()) << iiwa_out;
  EXPECT_EQ(iiwa.results(0).redundancy_joint(), describe->redundancy_joint());

  // Malformed: an integer the CLI cannot read exits 2 naming the flag; a value out of range is
  // the server's INVALID_ARGUMENT (exit 3) naming the field; an unknown joint NOT_FOUND (5).
  auto [bad_rc, bad] = RunCli(iiwa_ik + "--redundancy_samples=many 2>&1");
  EXPECT_EQ(bad_rc, 2) << bad;
  EXPECT_TRUE(absl::StrContains(bad, "--redundancy_samples=many: not an integer")) << bad;
  auto [range_rc, range] = RunCli(iiwa_ik + "--redundancy_samples=5000 2>&1");
  EXPECT_EQ(range_rc, 3) << range;
  EXPECT_TRUE(absl::StrContains(range, "options.redundancy_samples: 5000")) << range;
  auto [joint_rc, joint] = RunCli(iiwa_ik + "--redundancy_joint=ghost 2>&1");
  EXPECT_EQ(joint_rc, 5) << joint;
  EXPECT_TRUE(absl::StrContains(joint, "ghost")) << joint;
  auto [method_rc, method] = RunCli(Ik("--method=analytik 2>&1"));
  EXPECT_EQ(method_rc, 2) << method;
  EXPECT_TRUE(absl::StrContains(method, "accepted: ")) << method;
  EXPECT_TRUE(absl::StrContains(method, "analytic")) << method;
}

TEST_F(CliAnalyticTest, DescribeChain) {
  auto [rc, out] =
      RunCli(Cli(absl::StrCat("describe-chain --skeleton_id=", ur5_, " --tip=tool0 2>&1")));
  ASSERT_EQ(rc, 0) << out;
  v1::DescribeChainResponse ur5;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(out, &ur5).ok()) << out;
  EXPECT_EQ(ur5.geometry(), v1::CHAIN_GEOMETRY_THREE_PARALLEL);
  EXPECT_EQ(ur5.joints_size(), 6);
  EXPECT_EQ(ur5.max_solutions(), 8);

  auto [table_rc, table] = RunCli(Cli(absl::StrCat(
      "describe-chain --skeleton_id=", ur5_, " --base=world --tip=tool0 --output=table 2>&1")));
  ASSERT_EQ(table_rc, 0) << table;
  EXPECT_TRUE(absl::StrContains(table, "geometry: three_parallel\n")) << table;
  EXPECT_TRUE(absl::StrContains(table, "reversed: ")) << table;
  EXPECT_TRUE(absl::StrContains(table, "max_solutions: 8\n")) << table;
  EXPECT_TRUE(absl::StrContains(table, "joints: " + absl::StrJoin(ur5.joints(), ", ") + "\n"))
      << table;

  auto [iiwa_rc, iiwa] = RunCli(Cli(
      absl::StrCat("describe-chain --skeleton_id=", iiwa_, " --tip=flange --output=table 2>&1")));
  ASSERT_EQ(iiwa_rc, 0) << iiwa;
  EXPECT_TRUE(absl::StrContains(iiwa, "redundancy_joint: ")) << iiwa;

  auto [none_rc, none] = RunCli(Cli(
      absl::StrCat("describe-chain --skeleton_id=", planar3_, " --tip=tip --output=table 2>&1")));
  ASSERT_EQ(none_rc, 0) << none;
  EXPECT_TRUE(absl::StrContains(none, "geometry: none\nreason: ")) << none;

  // Errors: an unknown tip is NOT_FOUND (exit 5) naming it; no --tip, or a bad --q, exit 3.
  auto [tip_rc, tip] =
      RunCli(Cli(absl::StrCat("describe-chain --skeleton_id=", ur5_, " --tip=no_such_tip 2>&1")));
  EXPECT_EQ(tip_rc, 5) << tip;
  EXPECT_TRUE(absl::StrContains(tip, "no_such_tip")) << tip;
  auto [missing_rc, missing] =
      RunCli(Cli(absl::StrCat("describe-chain --skeleton_id=", ur5_, " 2>&1")));
  EXPECT_EQ(missing_rc, 3) << missing;
  EXPECT_TRUE(absl::StrContains(missing, "--tip")) << missing;
  auto [q_rc, q] = RunCli(
      Cli(absl::StrCat("describe-chain --skeleton_id=", ur5_, " --tip=tool0 --q='[1,x]' 2>&1")));
  EXPECT_EQ(q_rc, 3) << q;
  EXPECT_TRUE(absl::StrContains(q, "--q")) << q;
}

}  // namespace
}  // namespace kin
