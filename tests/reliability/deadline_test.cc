// SPDX-License-Identifier: Apache-2.0
// File: tests/reliability/deadline_test.cc
//
// Deadlines and cancellation against the real server: IK, batch FK and IkSession honour the
// client's deadline (they answer before it — IK with its best result so far — or the call ends
// DEADLINE_EXCEEDED), and a cancelled or expired call stops its work on the server (its CPU time
// stops growing; its log says why it stopped). Margins are generous: behaviour, not speed.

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

class Deadlines : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerOptions options;
    options.flags = {"--threads=2", "--max_ik_timeout_ms=10000", "--log_errors=true"};
    server_ = std::make_unique<ServerProcess>(options);
    ASSERT_TRUE(server_->ok()) << server_->log();
    client_ = std::make_unique<KinematicsClient>(server_->address());
    auto reg = client_->RegisterSkeleton(ChainSkeleton(7, 0.2, "deadline_arm"));
    ASSERT_TRUE(reg.ok()) << reg.status();
    id_ = reg->info().skeleton_id();
  }

  // Problems that cannot converge (two position targets 20 cm apart on one frame), with an
  // unbounded iteration and restart count: each runs until its time budget.
  v1::SolveIkRequest Hopeless(int problems, double timeout_ms) const {
    v1::SolveIkRequest r;
    r.set_skeleton_id(id_);
    r.mutable_options()->set_timeout_ms(timeout_ms);
    r.mutable_options()->set_max_iterations(2000000000);
    r.mutable_options()->set_max_restarts(1000000);
    for (int i = 0; i < problems; ++i) {
      v1::IkProblem* p = r.add_problems();
      for (double x : {0.3, 0.5}) {
        v1::IkTarget* t = p->add_targets();
        t->set_frame("tip");
        t->mutable_position()->set_x(x);
        t->mutable_position()->set_y(0.4);
      }
    }
    return r;
  }

  // Waits until the server's CPU time grows by less than `max_seconds` over `window`, up to
  // `timeout`; the last growth measured.
  double WaitQuiet(absl::Duration window, double max_seconds, absl::Duration timeout) {
    const absl::Time until = absl::Now() + timeout;
    double growth = 1e9;
    while (absl::Now() < until) {
      const double before = server_->CpuSeconds();
      absl::SleepFor(window);
      growth = server_->CpuSeconds() - before;
      if (growth < max_seconds) break;
    }
    return growth;
  }

  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<KinematicsClient> client_;
  std::string id_;
};

TEST_F(Deadlines, IkAnswersBeforeTheDeadlineWithItsBestResult) {
  // Budget 5 s, deadline 1 s: the server shortens the solve to the deadline minus a margin and
  // answers OK with STOP_REASON_DEADLINE. OK itself proves the answer beat the deadline (the
  // client would report DEADLINE_EXCEEDED otherwise): no wall-clock bound, which a loaded
  // machine can break without the semantics being wrong (issue 11).
  auto r = client_->SolveIk(Hopeless(1, 5000), CallOptions{absl::Seconds(1)});
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->results_size(), 1);
  const v1::IkResult& res = r->results(0);
  EXPECT_EQ(res.stop_reason(), v1::STOP_REASON_DEADLINE);
  EXPECT_EQ(res.configuration_size(), 7);  // the best configuration so far
  EXPECT_GT(res.iterations(), 0);
  EXPECT_LT(res.elapsed_ms(), 1000);  // the solver's own clock: it stopped before the deadline
}

TEST_F(Deadlines, IkBatchPastTheDeadlineEndsInTimeAndStopsWorking) {
  // 40 problems x 500 ms = 20 s of work, deadline 1 s.
  const absl::Time start = absl::Now();
  auto r = client_->SolveIk(Hopeless(40, 500), CallOptions{absl::Seconds(1)});
  const absl::Duration wall = absl::Now() - start;
  // Either the whole batch is answered in time (impossible here) or DEADLINE_EXCEEDED.
  EXPECT_EQ(r.status().code(), absl::StatusCode::kDeadlineExceeded) << r.status();
  EXPECT_LT(wall, absl::Seconds(3));
  // The server stops too: its CPU use falls to (almost) nothing well before the 20 s of work.
  const double growth = WaitQuiet(absl::Milliseconds(500), 0.1, absl::Seconds(5));
  EXPECT_LT(growth, 0.1) << "the server kept working after the deadline";
  // The server logged that it stopped the batch (gRPC marks a call whose deadline passed as
  // cancelled, so the handler may see either).
  const std::string log = server_->log();
  EXPECT_TRUE(absl::StrContains(log, "error SolveIk: DEADLINE_EXCEEDED") ||
              absl::StrContains(log, "error SolveIk: CANCELLED"))
      << log;
}

TEST_F(Deadlines, BatchFkHonoursTheDeadline) {
  // 50000 configurations of 7 values (2.8 MB): the server checks the deadline every 2048.
  constexpr int kConfigurations = 50000;
  v1::ForwardKinematicsRequest req;
  req.set_skeleton_id(id_);
  req.add_frames("tip");
  req.mutable_configurations()->Reserve(kConfigurations * 7);
  for (int i = 0; i < kConfigurations * 7; ++i) req.add_configurations(1e-6 * (i % 1000));
  // Generous deadline: the whole batch answers.
  auto ok = client_->ForwardKinematics(req, CallOptions{absl::Seconds(60)});
  ASSERT_TRUE(ok.ok()) << ok.status();
  EXPECT_EQ(ok->num_configurations(), kConfigurations);
  // 5 ms: the call ends DEADLINE_EXCEEDED (the server finds the deadline past when the request
  // arrives or between chunks) and nothing keeps running.
  const absl::Time start = absl::Now();
  auto late = client_->ForwardKinematics(req, CallOptions{absl::Milliseconds(5)});
  EXPECT_EQ(late.status().code(), absl::StatusCode::kDeadlineExceeded) << late.status();
  EXPECT_LT(absl::Now() - start, absl::Seconds(5));
  const double growth = WaitQuiet(absl::Milliseconds(500), 0.1, absl::Seconds(5));
  EXPECT_LT(growth, 0.1);
  auto health = client_->Health();
  ASSERT_TRUE(health.ok()) << health.status();
}

TEST_F(Deadlines, CancelledIkBatchStopsItsWork) {
  // 20 problems x 400 ms = 8 s of work; cancelled after 300 ms.
  const v1::SolveIkRequest req = Hopeless(20, 400);
  grpc::ClientContext ctx;
  ctx.set_deadline(DeadlineIn(absl::Seconds(60)));
  v1::SolveIkResponse resp;
  grpc::Status status;
  std::thread call([&] { status = client_->stub().SolveIk(&ctx, req, &resp); });
  absl::SleepFor(absl::Milliseconds(300));
  const double cpu_at_cancel = server_->CpuSeconds();
  ctx.TryCancel();
  call.join();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED) << status.error_message();
  // The problem being solved may run to its 400 ms budget; then the server stops.
  const double growth = WaitQuiet(absl::Milliseconds(500), 0.1, absl::Seconds(5));
  EXPECT_LT(growth, 0.1) << "the server kept working after the cancellation";
  EXPECT_LT(server_->CpuSeconds() - cpu_at_cancel, 3.0);
  // The server saw the cancellation between problems and logged it.
  const absl::Time until = absl::Now() + absl::Seconds(5);
  while (!absl::StrContains(server_->log(), "CANCELLED") && absl::Now() < until) {
    absl::SleepFor(absl::Milliseconds(50));
  }
  EXPECT_TRUE(absl::StrContains(server_->log(), "CANCELLED")) << server_->log();
}

TEST_F(Deadlines, SessionHonoursItsDeadline) {
  v1::IkSessionOpen open;
  open.set_skeleton_id(id_);
  open.mutable_options()->set_timeout_ms(50);
  open.mutable_options()->set_max_iterations(2000000000);
  open.mutable_options()->set_max_restarts(1000000);
  const absl::Time start = absl::Now();
  const absl::Duration deadline = absl::Milliseconds(1500);
  auto session = client_->OpenIkSession(open, deadline);
  ASSERT_TRUE(session.ok()) << session.status();
  v1::IkSessionTargets step;
  for (double x : {0.3, 0.5}) {  // conflicting: every step runs its whole 50 ms budget
    v1::IkTarget* t = step.add_targets();
    t->set_frame("tip");
    t->mutable_position()->set_x(x);
    t->mutable_position()->set_y(0.4);
  }
  int answered = 0;
  absl::Status end;
  for (int i = 0; i < 1000; ++i) {
    auto r = (*session)->Solve(step);
    if (!r.ok()) {
      end = r.status();
      break;
    }
    ++answered;  // OK: it arrived before the stream's deadline (the client enforces it)
  }
  EXPECT_EQ(end.code(), absl::StatusCode::kDeadlineExceeded) << end;
  EXPECT_GT(answered, 3);
  // It ended because of the deadline, not after 1000 steps of 50 ms (generous for loaded
  // machines: the point is that it ended).
  EXPECT_LT(absl::Now() - start, deadline + absl::Seconds(20));
  const double growth = WaitQuiet(absl::Milliseconds(500), 0.1, absl::Seconds(5));
  EXPECT_LT(growth, 0.1);
}

// A session whose stream is cancelled in the middle of a step: the stream ends CANCELLED, and
// the server does not start another step. The step in progress runs to its budget (300 ms).
TEST_F(Deadlines, CancelledSessionStopsItsWork) {
  grpc::ClientContext ctx;
  ctx.set_deadline(DeadlineIn(absl::Seconds(60)));
  auto stream = client_->stub().IkSession(&ctx);
  v1::IkSessionRequest open;
  open.mutable_open()->set_skeleton_id(id_);
  open.mutable_open()->mutable_options()->set_timeout_ms(300);
  open.mutable_open()->mutable_options()->set_max_iterations(2000000000);
  open.mutable_open()->mutable_options()->set_max_restarts(1000000);
  v1::IkSessionResponse resp;
  ASSERT_TRUE(stream->Write(open) && stream->Read(&resp));
  v1::IkSessionRequest step;
  for (double x : {0.3, 0.5}) {
    v1::IkTarget* t = step.mutable_targets()->add_targets();
    t->set_frame("tip");
    t->mutable_position()->set_x(x);
    t->mutable_position()->set_y(0.4);
  }
  ASSERT_TRUE(stream->Write(step));
  std::thread canceller([&] {
    absl::SleepFor(absl::Milliseconds(100));
    ctx.TryCancel();
  });
  while (stream->Read(&resp)) {
    stream->Write(step);  // keep it busy until the cancellation lands
  }
  canceller.join();
  const grpc::Status status = stream->Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED) << status.error_message();
  const double growth = WaitQuiet(absl::Milliseconds(500), 0.1, absl::Seconds(5));
  EXPECT_LT(growth, 0.1);
  EXPECT_TRUE(client_->Health().ok());
}

// Strict form of "a cancelled call stops its work" for one long solve: a single IK problem with
// a 5 s budget, cancelled after 300 ms. The server checks cancellation only between problems and
// before each solve (docs/service.md), so the solve in progress keeps a core busy for its whole
// budget after the client has gone. This test expects the work to stop within 1.5 s of the
// cancellation.
TEST_F(Deadlines, CancelledSingleLongSolveStopsPromptly) {
  const v1::SolveIkRequest req = Hopeless(1, 5000);
  grpc::ClientContext ctx;
  ctx.set_deadline(DeadlineIn(absl::Seconds(60)));
  v1::SolveIkResponse resp;
  grpc::Status status;
  std::thread call([&] { status = client_->stub().SolveIk(&ctx, req, &resp); });
  absl::SleepFor(absl::Milliseconds(300));
  ctx.TryCancel();
  const absl::Time cancelled_at = absl::Now();
  call.join();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED) << status.error_message();
  absl::SleepFor(absl::Milliseconds(1500) - (absl::Now() - cancelled_at));
  const double before = server_->CpuSeconds();
  absl::SleepFor(absl::Milliseconds(500));
  const double growth = server_->CpuSeconds() - before;
  EXPECT_LT(growth, 0.1) << "1.5 s after the cancellation the server still burns " << growth / 0.5
                         << " cores on the cancelled solve";
  WaitQuiet(absl::Milliseconds(500), 0.1, absl::Seconds(8));  // let it finish before teardown
}

}  // namespace
}  // namespace kin::reliability
