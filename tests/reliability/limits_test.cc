// SPDX-License-Identifier: Apache-2.0
// File: tests/reliability/limits_test.cc
//
// Every server limit is a flag and is answered with RESOURCE_EXHAUSTED or INVALID_ARGUMENT as
// docs/service.md says: --max_message_mb (request and answer), --max_dof, --max_frames,
// --max_batch (FK configurations, IK problems), --max_skeletons and --max_cache_mb (LRU
// eviction, a skeleton larger than the cache), --max_ik_timeout_ms / --default_ik_timeout_ms
// (IK time per request), --max_sessions. Each limit is checked just below and just above.

#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "kinematics/client.h"
#include "tests/reliability/rel_support.h"

namespace kin::reliability {
namespace {

using client::KinematicsClient;

#define EXPECT_STATUS(expr, absl_code, substring)                                    \
  do {                                                                               \
    const auto& r_ = (expr);                                                         \
    EXPECT_EQ(r_.status().code(), absl::StatusCode::absl_code) << r_.status();       \
    EXPECT_TRUE(absl::StrContains(r_.status().message(), substring)) << r_.status(); \
  } while (0)

struct Server {
  explicit Server(std::vector<std::string> flags) {
    flags.push_back("--log_errors=false");
    ServerOptions options;
    options.flags = std::move(flags);
    process = std::make_unique<ServerProcess>(options);
    if (process->ok()) client = std::make_unique<KinematicsClient>(process->address());
  }
  std::unique_ptr<ServerProcess> process;
  std::unique_ptr<KinematicsClient> client;
};

v1::ForwardKinematicsRequest Fk(const std::string& id, int n, int nq) {
  v1::ForwardKinematicsRequest r;
  r.set_skeleton_id(id);
  for (int i = 0; i < n * nq; ++i) r.add_configurations(0.001 * i);
  return r;
}

v1::SolveIkRequest Ik(const std::string& id, int problems, double timeout_ms) {
  v1::SolveIkRequest r;
  r.set_skeleton_id(id);
  r.mutable_options()->set_timeout_ms(timeout_ms);
  for (int i = 0; i < problems; ++i) {
    v1::IkTarget* t = r.add_problems()->add_targets();
    t->set_frame("tip");
    t->mutable_position()->set_x(0.4);
    t->mutable_position()->set_y(0.1 + 0.001 * i);
  }
  return r;
}

TEST(Limits, MessageSizeOfRequestAndAnswer) {
  Server s({"--max_message_mb=1", "--max_batch=1000000"});
  ASSERT_TRUE(s.process->ok()) << s.process->log();
  auto reg = s.client->RegisterSkeleton(ChainSkeleton(2, 0.5, "msg"));
  ASSERT_TRUE(reg.ok()) << reg.status();
  const std::string id = reg->info().skeleton_id();
  // Request: 60000 configurations x 2 values = 960 kB (< 1 MiB) with one frame: fine.
  v1::ForwardKinematicsRequest small = Fk(id, 60000, 2);
  small.add_frames("tip");
  // Answer: 60000 x 7 x 8 = 3.4 MB > 1 MiB: refused before computing, by the server.
  EXPECT_STATUS(s.client->ForwardKinematics(small), kResourceExhausted, "--max_message_mb = 1");
  // A request above 1 MiB is refused by gRPC's receive limit.
  EXPECT_STATUS(s.client->ForwardKinematics(Fk(id, 70000, 2)), kResourceExhausted,
                "larger than max");
  // Just below both: 15000 configurations x 1 frame x 7 values = 840 kB answer.
  v1::ForwardKinematicsRequest ok = Fk(id, 15000, 2);
  ok.add_frames("tip");
  auto r = s.client->ForwardKinematics(ok);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->num_configurations(), 15000);
}

TEST(Limits, DofAndFrames) {
  Server s({"--max_dof=8", "--max_frames=32"});
  ASSERT_TRUE(s.process->ok()) << s.process->log();
  EXPECT_TRUE(s.client->RegisterSkeleton(ChainSkeleton(8, 0.1, "dof8")).ok());
  EXPECT_STATUS(s.client->RegisterSkeleton(ChainSkeleton(9, 0.1, "dof9")), kResourceExhausted,
                "--max_dof = 8");
  // Inline skeletons obey the same limit.
  v1::ForwardKinematicsRequest inline_fk;
  *inline_fk.mutable_inline_skeleton()->mutable_skeleton() = ChainSkeleton(9, 0.1, "dof9b");
  for (int i = 0; i < 9; ++i) inline_fk.add_configurations(0);
  EXPECT_STATUS(s.client->ForwardKinematics(inline_fk), kResourceExhausted, "--max_dof = 8");
  // Frames: --max_frames=32 counts frames, the root included (issue 11: it used to count
  // joints, one more); a fixed-only tree has no DOF.
  auto fixed_tree = [](int joints) {
    v1::Skeleton sk;
    sk.set_name(absl::StrCat("fixed", joints));
    sk.add_frames()->set_name("base");
    for (int i = 0; i < joints; ++i) {
      v1::Frame* f = sk.add_frames();
      f->set_name(absl::StrCat("f", i));
      f->set_parent("base");
      f->set_type(v1::JOINT_TYPE_FIXED);
    }
    return sk;
  };
  EXPECT_TRUE(s.client->RegisterSkeleton(fixed_tree(31)).ok());  // 32 frames
  EXPECT_STATUS(s.client->RegisterSkeleton(fixed_tree(32)), kInvalidArgument,
                "33 frames, more than the server's limit --max_frames = 32");
}

TEST(Limits, BatchSizeForFkAndIk) {
  Server s({"--max_batch=32", "--default_ik_timeout_ms=5"});
  ASSERT_TRUE(s.process->ok()) << s.process->log();
  auto reg = s.client->RegisterSkeleton(ChainSkeleton(2, 0.5, "batch"));
  ASSERT_TRUE(reg.ok()) << reg.status();
  const std::string id = reg->info().skeleton_id();
  EXPECT_TRUE(s.client->ForwardKinematics(Fk(id, 32, 2)).ok());
  EXPECT_STATUS(s.client->ForwardKinematics(Fk(id, 33, 2)), kResourceExhausted,
                "33 configurations, more than the server's limit --max_batch = 32");
  auto ok = s.client->SolveIk(Ik(id, 32, 5));
  ASSERT_TRUE(ok.ok()) << ok.status();
  EXPECT_EQ(ok->results_size(), 32);
  EXPECT_STATUS(s.client->SolveIk(Ik(id, 33, 5)), kResourceExhausted,
                "33 problems, more than the server's limit --max_batch = 32");
}

TEST(Limits, SkeletonCountEvictsLeastRecentlyUsed) {
  Server s({"--max_skeletons=4", "--preload_samples=false"});
  ASSERT_TRUE(s.process->ok()) << s.process->log();
  std::vector<std::string> ids;
  for (int i = 0; i < 6; ++i) {
    auto r = s.client->RegisterSkeleton(ChainSkeleton(2, 0.1 + 0.1 * i, absl::StrCat("n", i)));
    ASSERT_TRUE(r.ok()) << r.status();
    ids.push_back(r->info().skeleton_id());
  }
  // Raw stub (no transparent re-registration): the two oldest are gone, the four newest stay.
  for (int i = 0; i < 6; ++i) {
    grpc::ClientContext ctx;
    ctx.set_deadline(DeadlineIn(absl::Seconds(10)));
    v1::GetSkeletonRequest req;
    req.set_skeleton_id(ids[i]);
    v1::GetSkeletonResponse resp;
    const grpc::Status st = s.client->stub().GetSkeleton(&ctx, req, &resp);
    if (i < 2) {
      EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND) << i;
      EXPECT_TRUE(absl::StrContains(st.error_message(), "register the skeleton again"));
    } else {
      EXPECT_TRUE(st.ok()) << i << ": " << st.error_message();
    }
  }
  // Through the client library the evicted id works again (re-registered transparently).
  auto fk = s.client->ForwardKinematics(ids[0], {0.0, 0.0}, {"tip"});
  ASSERT_TRUE(fk.ok()) << fk.status();
  EXPECT_GE(s.client->reregistrations(), 1);
}

TEST(Limits, CacheMemoryEvictsAndRefusesASkeletonLargerThanTheCache) {
  Server s({"--max_cache_mb=1", "--max_skeletons=1000", "--max_dof=4096", "--max_frames=4096",
            "--preload_samples=false", "--threads=2"});
  ASSERT_TRUE(s.process->ok()) << s.process->log();
  // A 1500-DOF chain needs far more than 1 MiB (its 6 x 1500 Jacobians, IK matrices, ...).
  EXPECT_STATUS(s.client->RegisterSkeleton(ChainSkeleton(1500, 0.01, "huge")), kResourceExhausted,
                "--max_cache_mb = 1");
  // Medium skeletons: 100 registrations of 40-DOF chains (each entry some tens of kB) do not
  // fit in 1 MiB: the oldest are evicted although the entry count limit (1000) is far away.
  // (No lookups in between: a lookup makes an entry the most recently used.)
  std::vector<std::string> ids;
  for (int i = 0; i < 100; ++i) {
    auto r = s.client->RegisterSkeleton(ChainSkeleton(40, 0.01 + 0.001 * i, absl::StrCat("m", i)));
    ASSERT_TRUE(r.ok()) << i << ": " << r.status();
    ids.push_back(r->info().skeleton_id());
  }
  std::vector<bool> cached(ids.size());
  int kept = 0;
  for (size_t i = ids.size(); i-- > 0;) {  // newest first, so the lookups evict nothing
    grpc::ClientContext ctx;
    ctx.set_deadline(DeadlineIn(absl::Seconds(10)));
    v1::GetSkeletonRequest req;
    req.set_skeleton_id(ids[i]);
    v1::GetSkeletonResponse resp;
    const grpc::Status st = s.client->stub().GetSkeleton(&ctx, req, &resp);
    cached[i] = st.ok();
    kept += st.ok();
    if (!st.ok()) {
      EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND);
    }
  }
  std::printf("cache 1 MiB: %d of 100 40-DOF skeletons still cached\n", kept);
  EXPECT_FALSE(cached.front()) << "the oldest entry was not evicted";
  EXPECT_TRUE(cached.back()) << "the newest entry was evicted";
  EXPECT_GT(kept, 0);
  EXPECT_LT(kept, 100);
  // Least recently used first: the cached ones are the newest, contiguous.
  for (size_t i = 1; i < cached.size(); ++i) {
    EXPECT_TRUE(!cached[i - 1] || cached[i])
        << "entry " << i - 1 << " kept but " << i << " evicted";
  }
}

TEST(Limits, IkTimePerRequest) {
  Server s({"--max_ik_timeout_ms=300", "--default_ik_timeout_ms=40"});
  ASSERT_TRUE(s.process->ok()) << s.process->log();
  auto reg = s.client->RegisterSkeleton(ChainSkeleton(7, 0.2, "ik_time"));
  ASSERT_TRUE(reg.ok()) << reg.status();
  const std::string id = reg->info().skeleton_id();
  EXPECT_STATUS(s.client->SolveIk(Ik(id, 1, 301)), kInvalidArgument,
                "timeout_ms: 301 is above the server's limit --max_ik_timeout_ms = 300");
  // Two conflicting position targets for the same frame cannot both be met: the solve runs
  // until its budget (restarts and iterations unbounded for the purpose).
  auto conflicting = [&](double timeout_ms) {
    v1::SolveIkRequest r;
    r.set_skeleton_id(id);
    r.mutable_options()->set_timeout_ms(timeout_ms);
    r.mutable_options()->set_max_iterations(2000000000);
    r.mutable_options()->set_max_restarts(1000000);
    v1::IkProblem* p = r.add_problems();
    for (double x : {0.3, 0.5}) {
      v1::IkTarget* t = p->add_targets();
      t->set_frame("tip");
      t->mutable_position()->set_x(x);
      t->mutable_position()->set_y(0.4);
    }
    return r;
  };
  for (double timeout_ms : {0.0, 150.0}) {  // 0: --default_ik_timeout_ms (40)
    const double budget = timeout_ms == 0 ? 40 : timeout_ms;
    const absl::Time start = absl::Now();
    auto r = s.client->SolveIk(conflicting(timeout_ms));
    const double wall_ms = absl::ToDoubleMilliseconds(absl::Now() - start);
    ASSERT_TRUE(r.ok()) << r.status();
    const v1::IkResult& res = r->results(0);
    EXPECT_FALSE(res.converged());
    EXPECT_EQ(res.stop_reason(), v1::STOP_REASON_DEADLINE) << res.DebugString();
    // Behaviour, not speed: the solver used about its budget, not many times it (its clock
    // runs while a loaded machine deschedules it, hence the slack), and the call did not take
    // many seconds.
    EXPECT_LE(res.elapsed_ms(), 2 * budget + 1000) << budget;
    EXPECT_GE(res.elapsed_ms(), 0.5 * budget) << budget;
    EXPECT_LT(wall_ms, 20000) << budget;
  }
}

TEST(Limits, ConcurrentSessions) {
  Server s({"--max_sessions=2"});
  ASSERT_TRUE(s.process->ok()) << s.process->log();
  auto reg = s.client->RegisterSkeleton(ChainSkeleton(2, 0.5, "sessions"));
  ASSERT_TRUE(reg.ok()) << reg.status();
  v1::IkSessionOpen open;
  open.set_skeleton_id(reg->info().skeleton_id());
  auto a = s.client->OpenIkSession(open, absl::Seconds(60));
  auto b = s.client->OpenIkSession(open, absl::Seconds(60));
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_STATUS(s.client->OpenIkSession(open, absl::Seconds(60)), kResourceExhausted,
                "--max_sessions = 2");
  // The open ones keep working.
  v1::IkTarget t;
  t.set_frame("tip");
  t.mutable_position()->set_x(0.6);
  t.mutable_position()->set_y(0.4);
  EXPECT_TRUE((*a)->Solve(t).ok());
  // Closing one frees a slot (the server counts it down when the stream is done).
  EXPECT_TRUE((*a)->Close().ok());
  a->reset();
  absl::StatusOr<std::unique_ptr<client::IkSessionClient>> c;
  for (int i = 0; i < 100; ++i) {
    c = s.client->OpenIkSession(open, absl::Seconds(60));
    if (c.ok() || c.status().code() != absl::StatusCode::kResourceExhausted) break;
    absl::SleepFor(absl::Milliseconds(20));
  }
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_TRUE((*c)->Solve(t).ok());
  EXPECT_TRUE((*b)->Solve(t).ok());
}

}  // namespace
}  // namespace kin::reliability
