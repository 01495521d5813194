// SPDX-License-Identifier: Apache-2.0
// File: tests/integration/core_cache_test.cc
//
// In-process tests of the server's handler layer (server/core.h KinematicsCore) and its
// skeleton cache: what a request costs once a skeleton is cached — no compilation, no new
// scratch, and how many heap allocations (counted by replacing the global operator new in this
// binary). Also the content hash: canonical bytes independent of -0.0 and quaternion sign.

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <new>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "kinematics/model.h"
#include "kinematics/samples.h"
#include "server/core.h"
#include "tests/integration/skeleton_proto.h"
#include "tests/support/files.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace kin::server {
namespace {

namespace v1 = ::kinematics::v1;

class CoreCacheTest : public ::testing::Test {
 protected:
  CoreCacheTest() : cache_(CacheOptions{}), core_(&cache_, ServiceOptions{}) {}
  SkeletonCache cache_;
  KinematicsCore core_;
};

TEST_F(CoreCacheTest, CachedRequestsNeitherCompileNorGrowScratch) {
  v1::RegisterSkeletonRequest reg;
  *reg.mutable_source()->mutable_skeleton() = testing::ToProto(samples::Iiwa14Dh());
  v1::RegisterSkeletonResponse reg_resp;
  ASSERT_TRUE(core_.RegisterSkeleton(reg, &reg_resp, CallContext{}).ok());
  const std::string id = reg_resp.info().skeleton_id();
  EXPECT_EQ(cache_.stats().compiles, 1u);

  v1::ForwardKinematicsRequest fk;
  fk.set_skeleton_id(id);
  for (int i = 0; i < 7; ++i) fk.add_configurations(0.1 * i);
  fk.add_frames("flange");
  v1::ComputeJacobianRequest jac;
  jac.set_skeleton_id(id);
  jac.mutable_configuration()->CopyFrom(fk.configurations());
  jac.set_frame("flange");
  v1::SolveIkRequest ik;
  ik.set_skeleton_id(id);
  v1::IkTarget* t = ik.add_problems()->add_targets();
  t->set_frame("flange");
  t->mutable_position()->set_x(0.3);
  t->mutable_position()->set_z(0.8);
  // Inline: the same skeleton again with each request.
  v1::ForwardKinematicsRequest inline_fk = fk;
  *inline_fk.mutable_inline_skeleton() = reg.source();

  for (int i = 0; i < 200; ++i) {
    v1::ForwardKinematicsResponse r1;
    ASSERT_TRUE(core_.ForwardKinematics(fk, &r1, CallContext{}).ok());
    v1::ComputeJacobianResponse r2;
    ASSERT_TRUE(core_.ComputeJacobian(jac, &r2, CallContext{}).ok());
    v1::SolveIkResponse r3;
    ASSERT_TRUE(core_.SolveIk(ik, &r3, CallContext{}).ok());
    v1::ForwardKinematicsResponse r4;
    ASSERT_TRUE(core_.ForwardKinematics(inline_fk, &r4, CallContext{}).ok());
  }
  EXPECT_EQ(cache_.stats().compiles, 1u);  // never recompiled, inline included
  auto entry = cache_.Find(id);
  ASSERT_TRUE(entry.ok());
  EXPECT_EQ((*entry)->scratch_created(), 1u);  // one request at a time: one Scratch, reused

  // Heap allocations of one request, handler only (the request message exists already).
  auto count = [&](auto&& call) {
    const long before = g_allocations.load();
    call();
    return g_allocations.load() - before;
  };
  const long fk_allocs = count([&] {
    v1::ForwardKinematicsResponse r;
    ASSERT_TRUE(core_.ForwardKinematics(fk, &r, CallContext{}).ok());
  });
  const long jac_allocs = count([&] {
    v1::ComputeJacobianResponse r;
    ASSERT_TRUE(core_.ComputeJacobian(jac, &r, CallContext{}).ok());
  });
  const long ik_allocs = count([&] {
    v1::SolveIkResponse r;
    ASSERT_TRUE(core_.SolveIk(ik, &r, CallContext{}).ok());
  });
  const long inline_allocs = count([&] {
    v1::ForwardKinematicsResponse r;
    ASSERT_TRUE(core_.ForwardKinematics(inline_fk, &r, CallContext{}).ok());
  });
  std::printf(
      "heap allocations per request (handler, fresh response): FK %ld, Jacobian %ld, "
      "SolveIk %ld, FK with inline skeleton %ld\n",
      fk_allocs, jac_allocs, ik_allocs, inline_allocs);
  // The answer's fields only: FK = the poses array + the frame name; Jacobian = the matrix.
  EXPECT_LE(fk_allocs, 3);
  EXPECT_LE(jac_allocs, 2);
  // IK: the result message and the library's IkResult (q, target errors, per-level residuals);
  // the answer's levels field costs 2 (its array and its one element).
  EXPECT_LE(ik_allocs, 15);
}

// The IK deadline margin, as docs/service.md (SolveIk) states it: min(max(20 ms default,
// time left / 10, 2 x the recent scheduling-delay / overshoot peak), time left / 2).
TEST_F(CoreCacheTest, IkDeadlineMarginFollowsTheDocumentedRule) {
  EXPECT_EQ(core_.IkMargin(absl::Milliseconds(100)), absl::Milliseconds(20));  // the flag
  EXPECT_EQ(core_.IkMargin(absl::Milliseconds(30)), absl::Milliseconds(15));   // half the time left
  EXPECT_EQ(core_.IkMargin(absl::Seconds(1)), absl::Milliseconds(100));        // a tenth
  core_.ObserveSchedulingDelay(absl::Milliseconds(40));  // 2 x the peak (decays slowly)
  const absl::Duration loaded = core_.IkMargin(absl::Seconds(1));
  EXPECT_GT(loaded, absl::Milliseconds(70));
  EXPECT_LE(loaded, absl::Milliseconds(100));
  EXPECT_GT(core_.IkMargin(absl::Milliseconds(500)), absl::Milliseconds(70));  // > a tenth (50)
}

TEST_F(CoreCacheTest, CanonicalBytesIgnoreSignOfZeroAndQuaternion) {
  Skeleton a = samples::PlanarTwoLink();
  Skeleton b = a;
  b.frames[1].position.y() = -0.0;
  b.frames[1].orientation.coeffs() = -b.frames[1].orientation.coeffs();
  EXPECT_EQ(CanonicalSkeletonBytes(a), CanonicalSkeletonBytes(b));
  Skeleton c = a;
  c.frames[1].position.y() = 1e-12;
  EXPECT_NE(CanonicalSkeletonBytes(a), CanonicalSkeletonBytes(c));
  // Known-answer check of the hash itself (SHA-256 of "abc").
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

// Concurrent first requests with the same source share one build. The build sleeps 50 ms so
// that all 8 callers (started together) arrive while it runs: without sharing, 8 builds.
TEST_F(CoreCacheTest, ConcurrentFirstLookupsOfOneSourceBuildOnce) {
  SkeletonCache cache(CacheOptions{});
  auto model = CompileSkeleton(samples::Iiwa14Dh());
  ASSERT_TRUE(model.ok());
  constexpr int kThreads = 8;
  std::atomic<int> builds{0};
  std::atomic<int> ready{0};
  std::vector<absl::StatusOr<EntryPtr>> results(kThreads, absl::UnknownError("not run"));
  bool already[kThreads] = {};
  auto run = [&](const std::string& key, bool fail) {
    builds = 0;
    ready = 0;
    std::vector<std::thread> threads;
    for (int t = 0; t < kThreads; ++t) {
      threads.emplace_back([&, t] {
        ready.fetch_add(1);
        while (ready.load() < kThreads) std::this_thread::yield();
        bool a = false;
        results[t] = cache.FindOrBuildBySource(
            key,
            [&]() -> absl::StatusOr<std::shared_ptr<const Model>> {
              builds.fetch_add(1);
              std::this_thread::sleep_for(std::chrono::milliseconds(50));
              if (fail) return absl::InvalidArgumentError("source: broken on purpose");
              return *model;
            },
            &a);
        already[t] = a;
      });
    }
    for (std::thread& th : threads) th.join();
  };

  run("key-a", /*fail=*/false);
  EXPECT_EQ(builds.load(), 1);
  int fresh = 0;
  for (int t = 0; t < kThreads; ++t) {
    ASSERT_TRUE(results[t].ok()) << results[t].status();
    EXPECT_EQ(*results[t], *results[0]);  // the same entry for everyone
    fresh += already[t] ? 0 : 1;
  }
  EXPECT_EQ(fresh, 1);
  CacheStats stats = cache.stats();
  EXPECT_EQ(stats.builds, 1u);
  EXPECT_EQ(stats.compiles, 1u);
  EXPECT_EQ(stats.entries, 1u);
  // Those that arrived during the build waited for it; any that came after the insert hit.
  EXPECT_EQ(stats.shared_builds + stats.hits, static_cast<uint64_t>(kThreads - 1));
  EXPECT_GE(stats.shared_builds, 1u);

  // A failing build: everyone waiting gets its error, nothing is cached, the next call retries.
  run("key-broken", /*fail=*/true);
  EXPECT_EQ(builds.load(), 1);
  for (int t = 0; t < kThreads; ++t) {
    EXPECT_EQ(results[t].status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_EQ(results[t].status().message(), "source: broken on purpose");
  }
  EXPECT_EQ(cache.stats().entries, 1u);
  bool a = false;
  int retried = 0;
  auto again = cache.FindOrBuildBySource(
      "key-broken",
      [&]() -> absl::StatusOr<std::shared_ptr<const Model>> {
        ++retried;
        return absl::InvalidArgumentError("still broken");
      },
      &a);
  EXPECT_EQ(retried, 1);
  EXPECT_EQ(again.status().message(), "still broken");
}

// The same through the handler: 8 threads registering one URDF text at once get one id, and
// it was parsed and compiled once.
TEST_F(CoreCacheTest, ConcurrentRegistrationsOfOneUrdfCompileOnce) {
  const std::string urdf =
      testing::ReadFileOrEmpty(std::string(KIN_SAMPLES_DIR) + "/planar_2link.urdf");
  ASSERT_FALSE(urdf.empty());
  constexpr int kThreads = 8;
  std::atomic<int> ready{0};
  std::vector<std::string> ids(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      v1::RegisterSkeletonRequest reg;
      reg.mutable_source()->set_urdf(urdf);
      v1::RegisterSkeletonResponse resp;
      ready.fetch_add(1);
      while (ready.load() < kThreads) std::this_thread::yield();
      absl::Status s = core_.RegisterSkeleton(reg, &resp, CallContext{});
      ids[t] = s.ok() ? resp.info().skeleton_id() : s.ToString();
    });
  }
  for (std::thread& th : threads) th.join();
  for (int t = 0; t < kThreads; ++t) EXPECT_EQ(ids[t], ids[0]);
  EXPECT_EQ(ids[0].size(), 64u) << ids[0];
  EXPECT_EQ(cache_.stats().builds, 1u);
  EXPECT_EQ(cache_.stats().compiles, 1u);
}

TEST_F(CoreCacheTest, LruEvictsByCountAndMemory) {
  CacheOptions options;
  options.max_entries = 2;
  SkeletonCache cache(options);
  bool already = false;
  auto add = [&](const Skeleton& s) {
    auto model = CompileSkeleton(s);
    EXPECT_TRUE(model.ok());
    auto e = cache.Insert(*model, "", &already);
    EXPECT_TRUE(e.ok());
    return (*e)->id();
  };
  const std::string a = add(samples::PlanarTwoLink());
  const std::string b = add(samples::PlanarThreeLink());
  ASSERT_TRUE(cache.Find(a).ok());  // a is now the most recently used
  const std::string c = add(samples::Ur5Dh());
  EXPECT_TRUE(cache.Find(a).ok());
  EXPECT_EQ(cache.Find(b).status().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(cache.Find(c).ok());
  EXPECT_EQ(cache.stats().evictions, 1u);
  // Memory bound: room for two entries of this size evicts the least recently used third.
  {
    auto m1 = CompileSkeleton(samples::PlanarTwoLink(1.0, 1.0));
    ASSERT_TRUE(m1.ok());
    const size_t one = SkeletonEntry("x", *m1, CacheOptions{}.max_idle_scratch).bytes();
    CacheOptions bounded;
    bounded.max_bytes = one * 5 / 2;
    SkeletonCache by_memory(bounded);
    std::vector<std::string> ids;
    for (double l : {1.0, 1.1, 1.2}) {
      auto m = CompileSkeleton(samples::PlanarTwoLink(l, 1.0));
      ASSERT_TRUE(m.ok());
      auto e = by_memory.Insert(*m, "", &already);
      ASSERT_TRUE(e.ok()) << e.status();
      ids.push_back((*e)->id());
    }
    EXPECT_EQ(by_memory.Find(ids[0]).status().code(), absl::StatusCode::kNotFound);
    EXPECT_TRUE(by_memory.Find(ids[1]).ok());
    EXPECT_TRUE(by_memory.Find(ids[2]).ok());
    EXPECT_LE(by_memory.stats().bytes, bounded.max_bytes);
  }
  // A cache smaller than one entry refuses it.
  CacheOptions tiny;
  tiny.max_bytes = 1024;
  SkeletonCache small(tiny);
  auto model = CompileSkeleton(samples::Iiwa14Dh());
  ASSERT_TRUE(model.ok());
  EXPECT_EQ(small.Insert(*model, "", &already).status().code(),
            absl::StatusCode::kResourceExhausted);
}

}  // namespace
}  // namespace kin::server
