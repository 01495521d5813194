// SPDX-License-Identifier: Apache-2.0
// kinematics-cli as a person uses it: --help and COMMAND --help, strict enum flags, unknown
// commands, --output=table against the JSON answer of the same call, and errors that say what
// to do next. The real CLI binary against a real server on a loopback port.

#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "kinematics/client.h"
#include "kinematics/samples.h"
#include "tests/integration/skeleton_proto.h"
#include "tests/support/files.h"
#include "tests/support/server_process.h"

namespace kin {
namespace {

namespace v1 = ::kinematics::v1;

// Runs `command` with a shell, stderr into stdout; returns {exit status, output}.
std::pair<int, std::string> RunCli(const std::string& command) {
  testing::CommandResult r = testing::RunAll(command);
  return {r.status, std::move(r.output)};
}

// The commands and, for each, flags its help must list (written here, not read from the CLI).
const std::map<std::string, std::vector<std::string>>& ExpectedFlags() {
  static const auto* flags = new std::map<std::string, std::vector<std::string>>{
      {"health", {"--service"}},
      {"register", {}},
      {"get", {"--skeleton_id"}},
      {"fk", {"--skeleton_id", "--skeleton", "--q", "--frames", "--reference", "--layout"}},
      {"jacobian", {"--q", "--frame", "--point", "--expressed_in"}},
      {"ik",
       {"--target",
        "--seed",
        "--method",
        "--options",
        "--base",
        "--tips",
        "--active_joints",
        "--joint_weights",
        "--posture_weight",
        "--posture",
        "--limit_centering_weight",
        "--manipulability_weight",
        "--continuity_radius",
        "--max_joint_step",
        "--reference",
        "--tool_orientation",
        "--position_bounds",
        "--orientation_bounds",
        "--free_axis",
        "--cone",
        "--look_at",
        "--priority"}},
      {"session", {"--seed", "--options", "--base", "--max_joint_step", "--free_axis"}},
      {"interpolate", {"--keys", "--times", "--rate", "--scalar", "--rotation", "--clamp"}},
      {"motion", {"--bvh", "--scale", "--every", "--first", "--count", "--layout"}},
      {"cartesian-path", {"--start", "--waypoints", "--max_step_m", "--free_orientation"}},
  };
  return *flags;
}

const std::string kCli = testing::CliBinary();
// A port nothing listens on: commands that must fail before any call never reach it.
const std::string kNowhere = kCli + " --server=127.0.0.1:1 ";

TEST(CliHelpTest, HelpListsEveryCommandWithAnExampleAndTheGlobalFlags) {
  for (const std::string args : {"--help", "-h", "help"}) {
    auto [rc, out] = RunCli(kNowhere + args);
    EXPECT_EQ(rc, 0) << args << "\n" << out;
    EXPECT_FALSE(absl::StrContains(out, "No flags matched")) << out;
    for (const auto& [command, flags] : ExpectedFlags()) {
      EXPECT_TRUE(absl::StrContains(out, "\n  " + command + " ")) << command << "\n" << out;
      EXPECT_TRUE(absl::StrContains(out, "e.g. kinematics-cli " + command) ||
                  absl::StrContains(out, "| kinematics-cli " + command))
          << command << "\n"
          << out;
    }
    for (const char* flag : {"--server=127.0.0.1:50051", "--deadline_ms=10000", "--output=json",
                             "--tls_ca", "--service_config", "--compact"}) {
      EXPECT_TRUE(absl::StrContains(out, flag)) << flag << "\n" << out;
    }
  }
}

TEST(CliHelpTest, CommandHelpListsItsFlagsWithDefaultsAndAnExample) {
  for (const auto& [command, flags] : ExpectedFlags()) {
    for (const std::string& args : {command + " --help", "help " + command}) {
      auto [rc, out] = RunCli(kNowhere + args);
      EXPECT_EQ(rc, 0) << args << "\n" << out;
      EXPECT_TRUE(absl::StrContains(out, "Usage: kinematics-cli [global flags] " + command)) << out;
      EXPECT_TRUE(absl::StrContains(out, "Example:\n")) << out;
      EXPECT_TRUE(absl::StrContains(out, "--server=127.0.0.1:50051")) << out;
      for (const std::string& flag : flags) {
        EXPECT_TRUE(absl::StrContains(out, "  " + flag + "=")) << args << ": " << flag << "\n"
                                                               << out;
      }
    }
  }
  // Enum flags list their values; defaults are shown.
  auto [rc, out] = RunCli(kNowhere + "ik --help");
  EXPECT_EQ(rc, 0);
  EXPECT_TRUE(absl::StrContains(out, "damped_least_squares")) << out;
  EXPECT_TRUE(absl::StrContains(out, "ccd")) << out;
  auto [fk_rc, fk_out] = RunCli(kNowhere + "fk --help");
  EXPECT_TRUE(absl::StrContains(fk_out, "One of: quaternion, matrix")) << fk_out;
  EXPECT_TRUE(absl::StrContains(fk_out, "One of: json, table")) << fk_out;
}

TEST(CliUsageTest, UnknownOrMissingCommandExitsTwoListingTheCommands) {
  for (const std::string args : {"frobnicate --q='[0]'", "", "help frobnicate"}) {
    auto [rc, out] = RunCli(kNowhere + args);
    EXPECT_EQ(rc, 2) << args << "\n" << out;
    EXPECT_TRUE(absl::StrContains(out, "fk, jacobian, ik")) << out;
    if (!args.empty()) {
      EXPECT_TRUE(absl::StrContains(out, "'frobnicate'")) << out;
    }
  }
}

TEST(CliUsageTest, MisspeltEnumValuesExitTwoNamingFlagValueAndChoices) {
  const std::vector<std::tuple<std::string, std::string, std::string>> cases = {
      {"fk --skeleton_id=x --q='[0,0]' --layout=matrx", "--layout=matrx", "quaternion, matrix"},
      {"fk --skeleton_id=x --q='[0,0]' --output=tabel", "--output=tabel", "json, table"},
      {"ik --skeleton_id=x --method=cdd", "--method=cdd", "ccd"},
      {"interpolate --skeleton_id=x --scalar=quintic", "--scalar=quintic", "cubic"},
      {"interpolate --skeleton_id=x --rotation=slerpp", "--rotation=slerpp", "squad"},
      {"motion --bvh=x.bvh --layout=Matrix4", "--layout=Matrix4", "matrix"},
  };
  for (const auto& [args, named, accepted] : cases) {
    auto [rc, out] = RunCli(kNowhere + args);
    EXPECT_EQ(rc, 2) << args << "\n" << out;
    EXPECT_TRUE(absl::StrContains(out, "error: INVALID_ARGUMENT: " + named)) << out;
    EXPECT_TRUE(absl::StrContains(out, "accepted: ")) << out;
    EXPECT_TRUE(absl::StrContains(out, accepted)) << out;
  }
  // Accepted spellings: any case, and the proto names.
  auto [rc, out] = RunCli(kNowhere + "fk --help --layout=MATRIX --method=IK_METHOD_CCD");
  EXPECT_EQ(rc, 0) << out;
  // A table where the command has none.
  auto [session_rc, session_out] = RunCli(kNowhere + "session --skeleton_id=x --output=table");
  EXPECT_EQ(session_rc, 2) << session_out;
  EXPECT_TRUE(absl::StrContains(session_out, "--output=table")) << session_out;
}

// Rows of a table: each line split on spaces, the header first.
std::vector<std::vector<std::string>> Rows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  for (absl::string_view line : absl::StrSplit(text, '\n', absl::SkipEmpty())) {
    rows.push_back(absl::StrSplit(line, ' ', absl::SkipEmpty()));
  }
  return rows;
}

class CliServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(server_.ok());
    client::KinematicsClient client(server_.address());
    auto reg = client.RegisterSkeleton(testing::ToProto(samples::PlanarTwoLink()));
    ASSERT_TRUE(reg.ok()) << reg.status();
    id_ = reg->info().skeleton_id();
    joints_ = {reg->info().joint_names().begin(), reg->info().joint_names().end()};
    ASSERT_EQ(joints_.size(), 2u);
  }
  std::string Cli() const { return kCli + " --server=" + server_.address() + " "; }

  testing::ServerProcess server_{{"--log_errors=false"}};
  std::string id_;
  std::vector<std::string> joints_;
};

TEST_F(CliServerTest, FkTableAgreesWithTheJsonAnswer) {
  const std::string fk = Cli() + "fk --skeleton_id=" + id_ + " --q='[0.5,0.3]'";
  auto [json_rc, json] = RunCli(fk + " --compact");
  ASSERT_EQ(json_rc, 0) << json;
  v1::ForwardKinematicsResponse r;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json, &r).ok()) << json;
  ASSERT_EQ(r.pose_size(), 7);
  ASSERT_EQ(r.num_configurations(), 1);
  // The same with --output=json explicitly, and the table in both pose layouts.
  auto [explicit_rc, explicit_json] = RunCli(fk + " --compact --output=json");
  EXPECT_EQ(explicit_json, json);
  for (const std::string layout : {"", " --layout=matrix"}) {
    SCOPED_TRACE(layout);
    auto [rc, table] = RunCli(fk + layout + " --output=table");
    ASSERT_EQ(rc, 0) << table;
    const auto rows = Rows(table);
    ASSERT_EQ(rows.size(), static_cast<size_t>(r.frames_size()) + 1) << table;
    EXPECT_EQ(rows[0], (std::vector<std::string>{"frame", "x", "y", "z", "qw", "qx", "qy", "qz",
                                                 "roll_deg", "pitch_deg", "yaw_deg"}));
    for (int f = 0; f < r.frames_size(); ++f) {
      const std::vector<std::string>& row = rows[f + 1];
      ASSERT_EQ(row.size(), 11u) << table;
      EXPECT_EQ(row[0], r.frames(f));
      for (int k = 0; k < 7; ++k) {
        EXPECT_NEAR(std::stod(row[1 + k]), r.poses(f * 7 + k), 1e-6) << table;
      }
    }
    // The tip of the lecture's 2-link arm: x = cos q1 + cos(q1+q2), yaw = q1 + q2.
    const std::vector<std::string>& tip = rows.back();
    EXPECT_EQ(tip[0], "tip");
    EXPECT_NEAR(std::stod(tip[1]), std::cos(0.5) + std::cos(0.8), 1e-6);
    EXPECT_NEAR(std::stod(tip[8]), 0.0, 1e-3);
    EXPECT_NEAR(std::stod(tip[9]), 0.0, 1e-3);
    EXPECT_NEAR(std::stod(tip[10]), 0.8 * 180 / M_PI, 1e-3);
  }
  // A batch gets a config column.
  auto [batch_rc, batch] = RunCli(Cli() + "fk --skeleton_id=" + id_ +
                                  " --q='[[0,0],[0.5,0.3]]' --frames=tip --output=table");
  ASSERT_EQ(batch_rc, 0) << batch;
  const auto rows = Rows(batch);
  ASSERT_EQ(rows.size(), 3u) << batch;
  EXPECT_EQ(rows[0][0], "config");
  EXPECT_EQ(rows[1][0], "0");
  EXPECT_NEAR(std::stod(rows[1][2]), 2.0, 1e-9);
  EXPECT_EQ(rows[2][0], "1");
}

TEST_F(CliServerTest, JacobianAndIkTablesNameRowsAndJoints) {
  const std::string jac = Cli() + "jacobian --skeleton_id=" + id_ + " --q='[0.5,0.3]' --frame=tip";
  auto [json_rc, json] = RunCli(jac + " --compact");
  ASSERT_EQ(json_rc, 0) << json;
  v1::ComputeJacobianResponse r;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json, &r).ok()) << json;
  auto [rc, table] = RunCli(jac + " --output=table");
  ASSERT_EQ(rc, 0) << table;
  const auto rows = Rows(table);
  ASSERT_GE(rows.size(), 7u) << table;
  EXPECT_EQ(rows[0], joints_) << table;
  const char* labels[6] = {"vx", "vy", "vz", "wx", "wy", "wz"};
  for (int i = 0; i < 6; ++i) {
    ASSERT_EQ(rows[i + 1].size(), 3u) << table;
    EXPECT_EQ(rows[i + 1][0], labels[i]);
    for (int j = 0; j < 2; ++j)
      EXPECT_NEAR(std::stod(rows[i + 1][1 + j]), r.jacobian(i * 2 + j), 1e-6);
  }

  auto [ik_rc, ik] = RunCli(Cli() + "ik --skeleton_id=" + id_ +
                            " --seed='[0.3,0.3]' --target='{\"frame\":\"tip\",\"position\":"
                            "{\"x\":1.2,\"y\":0.5}}' --output=table");
  ASSERT_EQ(ik_rc, 0) << ik;
  EXPECT_TRUE(absl::StrContains(ik, "problem 0: converged=yes")) << ik;
  EXPECT_TRUE(absl::StrContains(ik, "position_error_m")) << ik;
  EXPECT_TRUE(absl::StrContains(ik, "orientation_error_deg")) << ik;
  for (const std::string& joint : joints_) {
    EXPECT_TRUE(absl::StrContains(ik, "\n" + joint + " ")) << ik;
  }
}

TEST_F(CliServerTest, ErrorsSayWhatToDoNext) {
  auto [down_rc, down] = RunCli(kCli + " --server=127.0.0.1:1 --deadline_ms=3000 health");
  EXPECT_EQ(down_rc, 14) << down;  // UNAVAILABLE
  EXPECT_TRUE(
      absl::StrContains(down, "hint: cannot connect to 127.0.0.1:1: is the server running?"))
      << down;
  EXPECT_TRUE(absl::StrContains(down, "kinematics-server --listen=127.0.0.1:1")) << down;
  auto [frame_rc, frame] =
      RunCli(Cli() + "fk --skeleton_id=" + id_ + " --q='[0,0]' --frames=nosuch");
  EXPECT_EQ(frame_rc, 5) << frame;  // NOT_FOUND
  EXPECT_TRUE(absl::StrContains(frame, "kinematics-cli get --skeleton_id=")) << frame;
  auto [id_rc, id] = RunCli(Cli() + "fk --skeleton_id=" + std::string(64, 'e') + " --q='[0,0]'");
  EXPECT_EQ(id_rc, 5) << id;
  EXPECT_TRUE(absl::StrContains(id, "kinematics-cli register FILE")) << id;
  auto [arg_rc, arg] = RunCli(Cli() + "fk --skeleton_id=" + id_ + " --q='[0,0,0]'");
  EXPECT_EQ(arg_rc, 3) << arg;  // INVALID_ARGUMENT
  EXPECT_TRUE(absl::StrContains(arg, "kinematics-cli help fk")) << arg;
  auto [file_rc, file] = RunCli(Cli() + "register /nonexistent/arm.urdf");
  EXPECT_EQ(file_rc, 5) << file;
  EXPECT_TRUE(absl::StrContains(file, "/nonexistent/arm.urdf': No such file or directory")) << file;
  // get --output=table lists the frames the hint sends people to.
  auto [get_rc, get] = RunCli(Cli() + "get --skeleton_id=" + id_ + " --output=table");
  EXPECT_EQ(get_rc, 0) << get;
  EXPECT_TRUE(absl::StrContains(get, "frames: base, link1, link2, tip")) << get;
}

}  // namespace
}  // namespace kin
