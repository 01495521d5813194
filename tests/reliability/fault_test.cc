// SPDX-License-Identifier: Apache-2.0
// File: tests/reliability/fault_test.cc
//
// Faults: kill -9 of the server in the middle of an IkSession (the client sees UNAVAILABLE,
// reconnects to a server restarted on the same port, which has forgotten the skeleton, re-
// registers it transparently and carries on); SIGTERM with calls in flight (every one of them
// is answered, new calls are refused UNAVAILABLE, exit status 0); truncated, corrupted, empty
// and missing files given to kinematics-cli (a clean error: non-zero exit status, an "error:"
// line naming the problem, no crash).

#include <signal.h>

#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "kinematics/client.h"
#include "tests/reliability/rel_support.h"

namespace kin::reliability {
namespace {

using client::CallOptions;
using client::KinematicsClient;

v1::IkTarget Target(double x, double y) {
  v1::IkTarget t;
  t.set_frame("tip");
  t.mutable_position()->set_x(x);
  t.mutable_position()->set_y(y);
  return t;
}

TEST(Faults, KillDuringSessionThenReconnectReregisterAndCarryOn) {
  auto server = std::make_unique<ServerProcess>(WithFlags({"--log_errors=false"}));
  ASSERT_TRUE(server->ok()) << server->log();
  const int port = server->port();
  KinematicsClient client(server->address());
  // A skeleton only this client knows (not a preloaded sample).
  auto reg = client.RegisterSkeleton(ChainSkeleton(3, 0.3, "fault_arm"));
  ASSERT_TRUE(reg.ok()) << reg.status();
  v1::IkSessionOpen open;
  open.set_skeleton_id(reg->info().skeleton_id());
  auto session = client.OpenIkSession(open, absl::Seconds(120));
  ASSERT_TRUE(session.ok()) << session.status();
  for (int i = 0; i < 5; ++i) {
    auto r = (*session)->Solve(Target(0.5, 0.1 + 0.02 * i));
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_TRUE(r->converged());
  }
  server->Signal(SIGKILL);
  EXPECT_EQ(server->Wait(), -SIGKILL);
  auto broken = (*session)->Solve(Target(0.5, 0.3));
  EXPECT_EQ(broken.status().code(), absl::StatusCode::kUnavailable) << broken.status();
  session->reset();

  // Restart on the same port: a fresh server that knows nothing of fault_arm.
  ServerOptions again;
  again.port = port;
  again.flags = {"--log_errors=false"};
  server = std::make_unique<ServerProcess>(again);
  ASSERT_TRUE(server->ok()) << server->log();
  ASSERT_EQ(server->port(), port);
  // The same client (same channel) reconnects; its first calls may still see UNAVAILABLE while
  // the channel backs off, so retry those for a while.
  absl::StatusOr<std::unique_ptr<client::IkSessionClient>> reopened;
  const absl::Time until = absl::Now() + absl::Seconds(30);
  do {
    reopened = client.OpenIkSession(open, absl::Seconds(120));
    if (reopened.ok() || reopened.status().code() != absl::StatusCode::kUnavailable) break;
    absl::SleepFor(absl::Milliseconds(100));
  } while (absl::Now() < until);
  ASSERT_TRUE(reopened.ok()) << reopened.status();
  EXPECT_GE(client.reregistrations(), 1);
  EXPECT_EQ((*reopened)->info().skeleton_id(), reg->info().skeleton_id());
  for (int i = 5; i < 10; ++i) {
    auto r = (*reopened)->Solve(Target(0.5, 0.1 + 0.02 * i));
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_TRUE(r->converged());
  }
  EXPECT_TRUE((*reopened)->Close().ok());
  // Unary calls by id work too (the skeleton is back in the new server's cache).
  auto fk = client.ForwardKinematics(reg->info().skeleton_id(), {0.1, 0.2, 0.3}, {"tip"});
  ASSERT_TRUE(fk.ok()) << fk.status();
}

// A second server on a port in use fails to start and says why (gRPC's default SO_REUSEPORT
// would let both listen and split the calls between them).
TEST(Faults, SecondServerOnAPortInUseRefusesToStart) {
  ServerProcess first;
  ASSERT_TRUE(first.ok()) << first.log();
  ServerOptions options;
  options.port = first.port();
  options.start_timeout = absl::Seconds(20);
  ServerProcess second(options);
  EXPECT_FALSE(second.ok());
  EXPECT_NE(second.Wait(absl::Seconds(20)), 0);
  EXPECT_TRUE(absl::StrContains(second.log(), "address already in use")) << second.log();
  EXPECT_TRUE(first.Alive());
  // Both with --reuse_port: both listen (the documented opt-in).
  ServerProcess shared_a(std::vector<std::string>{"--reuse_port=true"});
  ASSERT_TRUE(shared_a.ok()) << shared_a.log();
  ServerOptions shared;
  shared.port = shared_a.port();
  shared.flags = {"--reuse_port=true"};
  ServerProcess shared_b(shared);
  EXPECT_TRUE(shared_b.ok()) << shared_b.log();
}

TEST(Faults, SigtermWithCallsInFlightLosesNone) {
  auto server = std::make_unique<ServerProcess>(
      WithFlags({"--threads=2", "--grace_period_ms=20000", "--log_errors=false"}));
  ASSERT_TRUE(server->ok()) << server->log();
  KinematicsClient client(server->address());
  auto reg = client.RegisterSkeleton(ChainSkeleton(7, 0.2, "drain_arm"));
  ASSERT_TRUE(reg.ok()) << reg.status();
  const std::string id = reg->info().skeleton_id();
  // Each IK call takes its whole 600 ms budget (conflicting targets); with 2 pool threads the
  // six calls queue for about 2 s, so every one is in flight when SIGTERM arrives.
  v1::SolveIkRequest ik;
  ik.set_skeleton_id(id);
  ik.mutable_options()->set_timeout_ms(600);
  ik.mutable_options()->set_max_iterations(2000000000);
  ik.mutable_options()->set_max_restarts(1000000);
  v1::IkProblem* p = ik.add_problems();
  for (double x : {0.3, 0.5}) *p->add_targets() = Target(x, 0.4);
  // An open session is in flight as well (opened first: the pool will be busy).
  v1::IkSessionOpen open;
  open.set_skeleton_id(id);
  auto session = client.OpenIkSession(open, absl::Seconds(60));
  ASSERT_TRUE(session.ok()) << session.status();
  ASSERT_TRUE((*session)->Solve(Target(0.6, 0.2)).ok());
  constexpr int kCalls = 6;
  std::vector<absl::Status> results(kCalls);
  std::vector<std::thread> threads;
  for (int i = 0; i < kCalls; ++i) {
    threads.emplace_back(
        [&, i] { results[i] = client.SolveIk(ik, CallOptions{absl::Seconds(60)}).status(); });
  }
  // Let the calls reach the server: under a sanitizer on a loaded machine 300 ms was not always
  // enough (a call still on its way is refused UNAVAILABLE by the drain). After 1 s the first
  // two may have ended (OK), the others are running or queued.
  absl::SleepFor(absl::Milliseconds(1000));
  server->Signal(SIGTERM);
  absl::SleepFor(absl::Milliseconds(200));
  // New calls are refused while the old ones drain.
  auto refused = client.ForwardKinematics(id, std::vector<double>(7, 0.0), {"tip"});
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kUnavailable) << refused.status();
  // The session in flight carries on until the client closes it.
  auto step = (*session)->Solve(Target(0.6, 0.25));
  EXPECT_TRUE(step.ok()) << step.status();
  EXPECT_TRUE((*session)->Close().ok());
  for (std::thread& t : threads) t.join();
  for (int i = 0; i < kCalls; ++i) EXPECT_TRUE(results[i].ok()) << i << ": " << results[i];
  EXPECT_EQ(server->Wait(absl::Seconds(30)), 0) << server->log();
}

class CliFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = std::make_unique<ServerProcess>(WithFlags({"--log_errors=false"}));
    ASSERT_TRUE(server_->ok()) << server_->log();
    urdf_ = ReadFileOrEmpty(std::string(KIN_SAMPLES_DIR) + "/planar_2link.urdf");
    ASSERT_FALSE(urdf_.empty()) << "samples/planar_2link.urdf is missing";
  }

  // Runs kinematics-cli with `args`; checks a clean failure: exit status in 1..127 (not a
  // signal), an "error: <CODE>:" line containing `substring`.
  void ExpectCleanError(const std::string& args, const std::string& code,
                        const std::string& substring, const std::string& stdin_file = "") {
    std::string out;
    const std::string command =
        absl::StrCat(CliBinary(), " --server=", server_->address(), " --deadline_ms=10000 ", args,
                     stdin_file.empty() ? " </dev/null" : " <" + stdin_file);
    const int status = RunCommand(command, &out);
    EXPECT_GT(status, 0) << command << "\n" << out;
    EXPECT_LT(status, 128) << command << "\n" << out;
    EXPECT_TRUE(absl::StrContains(out, absl::StrCat("error: ", code, ": "))) << command << "\n"
                                                                             << out;
    EXPECT_TRUE(absl::StrContains(out, substring)) << command << "\n" << out;
    // The message after "error: CODE: " says something.
    const size_t at = out.find(absl::StrCat("error: ", code, ": "));
    if (at != std::string::npos) {
      const std::string rest = out.substr(at + code.size() + 9);
      EXPECT_NE(rest.find_first_not_of(" \n"), std::string::npos) << "empty message: " << out;
    }
  }

  TempDir dir_;
  std::unique_ptr<ServerProcess> server_;
  std::string urdf_;
};

TEST_F(CliFiles, TruncatedCorruptedEmptyAndMissingFilesGiveCleanErrors) {
  // Sanity: the intact file registers.
  ASSERT_TRUE(WriteFile(dir_.File("good.urdf"), urdf_));
  std::string out;
  ASSERT_EQ(RunCommand(absl::StrCat(CliBinary(), " --server=", server_->address(), " register ",
                                    dir_.File("good.urdf")),
                       &out),
            0)
      << out;

  ASSERT_TRUE(WriteFile(dir_.File("truncated.urdf"), urdf_.substr(0, urdf_.size() / 2)));
  ExpectCleanError("register " + dir_.File("truncated.urdf"), "INVALID_ARGUMENT", "source.urdf");
  std::string corrupted = urdf_;
  for (size_t i = 40; i < corrupted.size(); i += 37)
    corrupted[i] = static_cast<char>(0x80 + i % 97);
  ASSERT_TRUE(WriteFile(dir_.File("corrupted.urdf"), corrupted));
  // Bytes that are not UTF-8 in a URDF file: the text goes into a proto3 string field, so the
  // request is not a valid message; still a clean INVALID_ARGUMENT with a message is expected.
  ExpectCleanError("register " + dir_.File("corrupted.urdf"), "INVALID_ARGUMENT", "");
  ASSERT_TRUE(WriteFile(dir_.File("empty.urdf"), ""));
  ExpectCleanError("register " + dir_.File("empty.urdf"), "INVALID_ARGUMENT", "urdf");
  ASSERT_TRUE(WriteFile(dir_.File("binary.urdf"), std::string("\x00\x01\x02\xff\xfe", 5)));
  ExpectCleanError("register " + dir_.File("binary.urdf"), "INVALID_ARGUMENT", "");
  // A JSON skeleton cut in the middle, and one with a wrong type.
  ASSERT_TRUE(WriteFile(dir_.File("truncated.json"),
                        "{\"name\": \"x\", \"frames\": [{\"name\": \"base\"}, {\"na"));
  ExpectCleanError("register " + dir_.File("truncated.json"), "INVALID_ARGUMENT", "truncated.json");
  ASSERT_TRUE(WriteFile(dir_.File("wrongtype.json"), "{\"name\": 3, \"frames\": \"no\"}"));
  ExpectCleanError("register " + dir_.File("wrongtype.json"), "INVALID_ARGUMENT", "wrongtype.json");
  // BVH cut after the hierarchy opened.
  ASSERT_TRUE(WriteFile(dir_.File("truncated.bvh"),
                        "HIERARCHY\nROOT Hips\n{\n  OFFSET 0.0 0.0 0.0\n  CHANNELS 6 Xposition"));
  ExpectCleanError("register " + dir_.File("truncated.bvh"), "INVALID_ARGUMENT", "bvh");
  ExpectCleanError("register " + dir_.File("missing.urdf"), "NOT_FOUND", "missing.urdf");
  ASSERT_TRUE(WriteFile(dir_.File("arm.txt"), urdf_));
  ExpectCleanError("register " + dir_.File("arm.txt"), "INVALID_ARGUMENT",
                   "unknown skeleton file type");
  // The same files inline with fk.
  ExpectCleanError("fk --skeleton=" + dir_.File("truncated.urdf") + " --q='[0,0]'",
                   "INVALID_ARGUMENT", "inline_skeleton.urdf");
  // Malformed JSON arguments and stdin lines.
  ExpectCleanError("fk --skeleton=" + dir_.File("good.urdf") + " --q='[0,'", "INVALID_ARGUMENT",
                   "--q");
  ExpectCleanError("ik --skeleton=" + dir_.File("good.urdf") + " --target='{\"frame\":'",
                   "INVALID_ARGUMENT", "--target");
  ASSERT_TRUE(WriteFile(dir_.File("session.in"), "{\"frame\":\"tip\",\"position\":{\"x\":1.2\n"));
  ExpectCleanError("session --skeleton=" + dir_.File("good.urdf"), "INVALID_ARGUMENT", "stdin line",
                   dir_.File("session.in"));
  // The server is unharmed.
  ASSERT_EQ(
      RunCommand(absl::StrCat(CliBinary(), " --server=", server_->address(), " health"), &out), 0)
      << out;
}

}  // namespace
}  // namespace kin::reliability
