// SPDX-License-Identifier: Apache-2.0
// File: tests/integration/server_info_test.cc
//
// The version and the server's own description, end to end: GetServerInfo reports the version
// CMake was given (passed to this test separately, as KIN_TEST_PROJECT_VERSION), the runtime
// versions this test links, and exactly the limits the server was started with — and those are
// the limits it enforces. --version of both programs and the ready line carry the same version.

#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "kinematics/client.h"
#include "kinematics/version.h"
#include "tests/support/files.h"
#include "tests/support/server_process.h"

namespace kin {
namespace {

namespace v1 = ::kinematics::v1;
using testing::CliBinary;
using testing::RunStdout;
using testing::ServerBinary;
using testing::ServerProcess;

TEST(ServerInfoTest, ReportsVersionBuildAndTheLimitsItWasStartedWith) {
  ServerProcess server({"--max_batch=777", "--max_dof=99", "--max_frames=321", "--max_message_mb=3",
                        "--max_sessions=17", "--default_ik_timeout_ms=12",
                        "--max_ik_timeout_ms=345", "--max_skeletons=5", "--max_cache_mb=7",
                        "--threads=3", "--max_queue=33", "--preload_samples=false"});
  ASSERT_TRUE(server.ok()) << server.log();
  client::KinematicsClient client(server.address());
  absl::StatusOr<v1::GetServerInfoResponse> info = client.GetServerInfo();
  ASSERT_TRUE(info.ok()) << info.status();

  EXPECT_EQ(info->version(), KIN_TEST_PROJECT_VERSION);
  EXPECT_EQ(info->version(), std::string(kVersion));
  ASSERT_EQ(info->api_versions_size(), 1);
  EXPECT_EQ(info->api_versions(0), "kinematics.v1");
  EXPECT_FALSE(info->tls());
  EXPECT_EQ(info->build().grpc_version(), grpc::Version());
  EXPECT_EQ(info->build().eigen_version(),
            absl::StrCat(EIGEN_WORLD_VERSION, ".", EIGEN_MAJOR_VERSION, ".", EIGEN_MINOR_VERSION));
  EXPECT_TRUE(absl::StartsWith(info->build().protobuf_version(), "3.")) << info->DebugString();
  EXPECT_FALSE(info->build().build_type().empty());
  EXPECT_FALSE(info->build().compiler().empty());

  const v1::ServerLimits& limits = info->limits();
  EXPECT_EQ(limits.max_batch(), 777);
  EXPECT_EQ(limits.max_dof(), 99);
  EXPECT_EQ(limits.max_frames(), 321);
  EXPECT_EQ(limits.max_message_bytes(), int64_t{3} << 20);
  EXPECT_EQ(limits.max_sessions(), 17);
  EXPECT_EQ(limits.default_ik_timeout_ms(), 12);
  EXPECT_EQ(limits.max_ik_timeout_ms(), 345);
  EXPECT_EQ(limits.max_skeletons(), 5);
  EXPECT_EQ(limits.max_cache_bytes(), int64_t{7} << 20);
  EXPECT_EQ(limits.cpu_threads(), 3);
  EXPECT_EQ(limits.max_queue(), 33);

  // The reported batch limit is the enforced one: 777 configurations pass, 778 do not.
  v1::SkeletonSource source;
  source.set_urdf(testing::ReadFileOrEmpty(KIN_SAMPLES_DIR "/planar_2link.urdf"));
  absl::StatusOr<v1::RegisterSkeletonResponse> reg = client.Register(source);
  ASSERT_TRUE(reg.ok()) << reg.status();
  const std::string& id = reg->info().skeleton_id();
  EXPECT_TRUE(client.ForwardKinematics(id, std::vector<double>(2 * 777, 0.1), {"tip"}).ok());
  absl::StatusOr<v1::ForwardKinematicsResponse> over =
      client.ForwardKinematics(id, std::vector<double>(2 * 778, 0.1), {"tip"});
  EXPECT_EQ(over.status().code(), absl::StatusCode::kResourceExhausted) << over.status();

  // The ready line names the version.
  EXPECT_TRUE(absl::StrContains(
      server.log(), absl::StrCat("kinematics-server ", KIN_TEST_PROJECT_VERSION, " serving")))
      << server.log();

  // The CLI's info command prints the same answer as JSON.
  const testing::CommandResult cli =
      RunStdout(absl::StrCat(CliBinary(), " --server=", server.address(), " info"));
  ASSERT_EQ(cli.status, 0) << cli.output;
  v1::GetServerInfoResponse parsed;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(cli.output, &parsed).ok()) << cli.output;
  EXPECT_EQ(parsed.version(), KIN_TEST_PROJECT_VERSION);
  EXPECT_EQ(parsed.limits().max_batch(), 777);
}

TEST(ServerInfoTest, VersionFlagOfBothProgramsPrintsTheVersionAndExitsZero) {
  const testing::CommandResult server = RunStdout(ServerBinary() + " --version");
  EXPECT_EQ(server.status, 0);
  EXPECT_TRUE(absl::StartsWith(server.output,
                               absl::StrCat("kinematics-server ", KIN_TEST_PROJECT_VERSION, " (")))
      << server.output;
  const testing::CommandResult cli = RunStdout(CliBinary() + " --version");
  EXPECT_EQ(cli.status, 0);
  EXPECT_EQ(cli.output, absl::StrCat("kinematics-cli ", KIN_TEST_PROJECT_VERSION, "\n"));
}

}  // namespace
}  // namespace kin
