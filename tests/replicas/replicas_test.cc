// SPDX-License-Identifier: Apache-2.0
// File: tests/replicas/replicas_test.cc
//
// Interchangeable replicas: three real kinematics-server processes on free loopback ports and
// one client channel with the round_robin policy over all three
// ("ipv4:127.0.0.1:P1,127.0.0.1:P2,127.0.0.1:P3"). The skeleton is registered once, through the
// channel (so on one replica); KinematicsClient re-registers it transparently on the replicas
// that answer NOT_FOUND. A client interceptor records which replica answered each call (the
// call's peer). Checked: 300 FK calls succeed with the closed-form answer, every replica serves
// some, every replica ends up holding the skeleton under the same content-hash id; killing one
// replica (SIGKILL) or draining it (SIGTERM) while calls are running loses no call (retry policy
// on UNAVAILABLE in the channel's service config).

#include <signal.h>
#include <sys/types.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/create_channel.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/support/client_interceptor.h>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/synchronization/notification.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "gtest/gtest.h"
#include "kinematics/client.h"
#include "tests/support/server_process.h"

namespace kin {
namespace {

namespace v1 = ::kinematics::v1;
using client::KinematicsClient;
using testing::ServerProcess;

constexpr double kLengths[3] = {0.5, 0.4, 0.3};  // planar 3-link arm, metres
constexpr double kTol = 1e-9;
constexpr char kFkMethod[] = "/kinematics.v1.Kinematics/ForwardKinematics";

// round_robin over every resolved address; retry of UNAVAILABLE calls (a replica that died with
// the call in flight, a pick that raced its disconnection, a draining replica refusing the
// call) and of CANCELLED ones (a call that reached a replica's transport just as its gRPC
// server shut down is cancelled by the server: gRPC 1.51 kills calls not yet matched to a
// handler at Shutdown). Every Kinematics RPC is idempotent (content-addressed registration),
// so retrying is safe; a call the client cancels itself is never retried.
constexpr char kServiceConfig[] = R"json({
  "loadBalancingConfig": [{"round_robin": {}}],
  "methodConfig": [{
    "name": [{"service": "kinematics.v1.Kinematics"}],
    "retryPolicy": {
      "maxAttempts": 5,
      "initialBackoff": "0.02s",
      "maxBackoff": "0.5s",
      "backoffMultiplier": 2,
      "retryableStatusCodes": ["UNAVAILABLE", "CANCELLED"]
    }
  }]
})json";

// PeerStats: per peer ("ipv4:127.0.0.1:P") and per status code, the FK calls answered.
class PeerStats {
 public:
  void Record(const std::string& peer, grpc::StatusCode code) {
    std::lock_guard<std::mutex> lock(mu_);
    ++counts_[peer][code];
  }
  int Count(int port, grpc::StatusCode code) const {
    std::lock_guard<std::mutex> lock(mu_);
    int n = 0;
    for (const auto& [peer, by_code] : counts_) {
      if (!absl::EndsWith(peer, absl::StrCat(":", port))) continue;
      auto it = by_code.find(code);
      if (it != by_code.end()) n += it->second;
    }
    return n;
  }
  std::string DebugString() const {
    std::lock_guard<std::mutex> lock(mu_);
    std::vector<std::string> parts;
    for (const auto& [peer, by_code] : counts_) {
      for (const auto& [code, n] : by_code) {
        parts.push_back(absl::StrCat(peer.empty() ? "(no peer)" : peer, " code ", code, ": ", n));
      }
    }
    return absl::StrJoin(parts, "; ");
  }

 private:
  mutable std::mutex mu_;
  std::map<std::string, std::map<grpc::StatusCode, int>> counts_;
};

// Records the peer and final status of every ForwardKinematics call of the channel.
class PeerInterceptor : public grpc::experimental::Interceptor {
 public:
  PeerInterceptor(grpc::experimental::ClientRpcInfo* info, PeerStats* stats)
      : info_(info), stats_(stats) {}
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::POST_RECV_STATUS) &&
        std::string(info_->method()) == kFkMethod) {
      stats_->Record(info_->client_context()->peer(), methods->GetRecvStatus()->error_code());
    }
    methods->Proceed();
  }

 private:
  grpc::experimental::ClientRpcInfo* info_;
  PeerStats* stats_;
};

class PeerInterceptorFactory : public grpc::experimental::ClientInterceptorFactoryInterface {
 public:
  explicit PeerInterceptorFactory(PeerStats* stats) : stats_(stats) {}
  grpc::experimental::Interceptor* CreateClientInterceptor(
      grpc::experimental::ClientRpcInfo* info) override {
    return new PeerInterceptor(info, stats_);
  }

 private:
  PeerStats* stats_;
};

v1::Skeleton PlanarThreeLink() {
  v1::Skeleton s;
  s.set_name("replica_planar_3link");
  v1::Frame* base = s.add_frames();
  base->set_name("base");
  std::string parent = "base";
  double offset = 0;
  for (int i = 0; i < 3; ++i) {
    v1::Frame* f = s.add_frames();
    f->set_name(absl::StrCat("link", i + 1));
    f->set_parent(parent);
    f->set_joint_name(absl::StrCat("q", i + 1));
    f->set_type(v1::JOINT_TYPE_REVOLUTE);
    f->mutable_position()->set_x(offset);
    f->mutable_axis()->set_z(1);
    parent = f->name();
    offset = kLengths[i];
  }
  v1::Frame* tip = s.add_frames();
  tip->set_name("tip");
  tip->set_parent(parent);
  tip->set_type(v1::JOINT_TYPE_FIXED);
  tip->mutable_position()->set_x(offset);
  return s;
}

// The closed form: tip (x, y) of the planar 3-link arm.
std::pair<double, double> Tip(const std::vector<double>& q) {
  double x = 0, y = 0, angle = 0;
  for (int i = 0; i < 3; ++i) {
    angle += q[i];
    x += kLengths[i] * std::cos(angle);
    y += kLengths[i] * std::sin(angle);
  }
  return {x, y};
}

// Three replicas and one round_robin channel over them, with the peer-recording interceptor.
class ReplicasTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (auto& s : servers_) {
      s = std::make_unique<ServerProcess>(
          std::vector<std::string>{"--threads=1", "--preload_samples=false"});
      ASSERT_TRUE(s->ok()) << s->log();
    }
    const std::string target = absl::StrCat("ipv4:", servers_[0]->address(), ",",
                                            servers_[1]->address(), ",", servers_[2]->address());
    grpc::ChannelArguments args;
    args.SetServiceConfigJSON(kServiceConfig);
    std::vector<std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>> icpt;
    icpt.push_back(std::make_unique<PeerInterceptorFactory>(&stats_));
    channel_ = grpc::experimental::CreateCustomChannelWithInterceptors(
        target, grpc::InsecureChannelCredentials(), args, std::move(icpt));
    client_ = std::make_unique<KinematicsClient>(channel_);
  }

  void TearDown() override {
    client_.reset();
    channel_.reset();
  }

  // One FK call of the tip for a deterministic pseudo-random q; checks the closed form.
  void CheckedFk(std::mt19937* rng, std::atomic<int>* failures) {
    std::uniform_real_distribution<double> angle(-3.0, 3.0);
    std::vector<double> q = {angle(*rng), angle(*rng), angle(*rng)};
    absl::StatusOr<v1::ForwardKinematicsResponse> fk = client_->ForwardKinematics(id_, q, {"tip"});
    if (!fk.ok()) {
      ++*failures;
      ADD_FAILURE() << "FK failed: " << fk.status();
      return;
    }
    const auto [x, y] = Tip(q);
    EXPECT_NEAR(fk->poses(0), x, kTol);
    EXPECT_NEAR(fk->poses(1), y, kTol);
    EXPECT_NEAR(fk->poses(2), 0.0, kTol);
  }

  void RunStopOneReplicaMidRun(int signal_number);

  int OkOn(int replica) const {
    return stats_.Count(servers_[replica]->port(), grpc::StatusCode::OK);
  }

  std::unique_ptr<ServerProcess> servers_[3];
  PeerStats stats_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<KinematicsClient> client_;
  std::string id_;
};

TEST_F(ReplicasTest, CallsSpreadOverAllReplicasWhichHoldTheSameSkeletonId) {
  absl::StatusOr<v1::RegisterSkeletonResponse> reg = client_->RegisterSkeleton(PlanarThreeLink());
  ASSERT_TRUE(reg.ok()) << reg.status();
  id_ = reg->info().skeleton_id();
  ASSERT_EQ(id_.size(), 64u);

  std::mt19937 rng(42);
  std::atomic<int> failures{0};
  for (int i = 0; i < 300; ++i) CheckedFk(&rng, &failures);
  EXPECT_EQ(failures.load(), 0);

  int total_ok = 0;
  for (int r = 0; r < 3; ++r) {
    // Round robin over three healthy replicas: each serves about a third of the calls.
    EXPECT_GE(OkOn(r), 50) << "replica " << r << " served too few calls: " << stats_.DebugString();
    total_ok += OkOn(r);
  }
  EXPECT_EQ(total_ok, 300) << stats_.DebugString();
  // Registered on one replica; the others missed it (at least one NOT_FOUND), the window of
  // inline calls that followed brought it to every replica.
  EXPECT_GE(client_->reregistrations(), 1);
  std::cout << "[ replicas ] FK calls answered per replica: " << stats_.DebugString()
            << "; re-registrations: " << client_->reregistrations() << "\n";

  // Every replica now holds the skeleton, under the same content-hash id.
  for (int r = 0; r < 3; ++r) {
    client::ClientOptions no_reregistration;
    no_reregistration.reregister = false;
    KinematicsClient direct(servers_[r]->address(), no_reregistration);
    absl::StatusOr<v1::GetSkeletonResponse> got = direct.GetSkeleton(id_);
    ASSERT_TRUE(got.ok()) << "replica " << r << ": " << got.status();
    EXPECT_EQ(got->info().skeleton_id(), id_);
    absl::StatusOr<v1::RegisterSkeletonResponse> again = direct.RegisterSkeleton(PlanarThreeLink());
    ASSERT_TRUE(again.ok()) << again.status();
    EXPECT_EQ(again->info().skeleton_id(), id_) << "replica " << r;
    EXPECT_TRUE(again->already_registered()) << "replica " << r;
  }

  // Close the channel first: gRPC's server Shutdown waits (up to its deadline) for connected
  // C-core clients to close their idle connections.
  client_.reset();
  channel_.reset();
  for (auto& s : servers_) {
    EXPECT_EQ(s->Stop(SIGTERM, absl::Seconds(10)), 0) << s->log();
  }
}

// Runs 3 threads x 100 FK calls and stops the second replica with `signal_number` after 120
// calls: SIGKILL (a crash: calls in flight on it fail with UNAVAILABLE and are retried on the
// others by the channel's retry policy) or SIGTERM (a rolling update: the replica drains, refusing
// new calls with UNAVAILABLE, which are retried elsewhere). No call may fail.
void ReplicasTest::RunStopOneReplicaMidRun(int signal_number) {
  absl::StatusOr<v1::RegisterSkeletonResponse> reg = client_->RegisterSkeleton(PlanarThreeLink());
  ASSERT_TRUE(reg.ok()) << reg.status();
  id_ = reg->info().skeleton_id();

  constexpr int kThreads = 3;
  constexpr int kCallsPerThread = 100;
  constexpr int kKillAfter = 120;  // calls completed before the kill
  std::atomic<int> done{0};
  std::atomic<int> failures{0};
  absl::Notification kill_now;
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      std::mt19937 rng(1000 + t);
      for (int i = 0; i < kCallsPerThread; ++i) {
        CheckedFk(&rng, &failures);
        if (++done == kKillAfter) kill_now.Notify();
      }
    });
  }
  const bool reached = kill_now.WaitForNotificationWithTimeout(absl::Seconds(60));
  EXPECT_TRUE(reached) << kKillAfter << " calls not done within 60 s";
  const int before_kill[3] = {OkOn(0), OkOn(1), OkOn(2)};
  const int status = reached ? servers_[1]->Stop(signal_number, absl::Seconds(10)) : -1000;
  for (std::thread& t : threads) t.join();
  ASSERT_EQ(status, signal_number == SIGKILL ? -SIGKILL : 0) << servers_[1]->log();

  EXPECT_EQ(failures.load(), 0) << stats_.DebugString();
  EXPECT_EQ(OkOn(0) + OkOn(1) + OkOn(2), kThreads * kCallsPerThread) << stats_.DebugString();
  EXPECT_GT(before_kill[1], 0) << "the killed replica served nothing before: "
                               << stats_.DebugString();
  // The survivors took over the rest.
  EXPECT_GT(OkOn(0), before_kill[0]);
  EXPECT_GT(OkOn(2), before_kill[2]);
  std::cout << "[ replicas ] signal " << signal_number
            << " to replica 1; before it: " << before_kill[0] << "/" << before_kill[1] << "/"
            << before_kill[2] << " OK; at the end: " << stats_.DebugString() << "\n";

  client_.reset();
  channel_.reset();
  for (int r : {0, 2}) {
    EXPECT_EQ(servers_[r]->Stop(SIGTERM, absl::Seconds(10)), 0) << servers_[r]->log();
  }
}

TEST_F(ReplicasTest, KillingOneReplicaMidRunLosesNoCall) { RunStopOneReplicaMidRun(SIGKILL); }

TEST_F(ReplicasTest, DrainingOneReplicaMidRunLosesNoCall) { RunStopOneReplicaMidRun(SIGTERM); }

}  // namespace
}  // namespace kin
