// SPDX-License-Identifier: Apache-2.0
// File: tests/reliability/soak_main.cc
//
// kin-soak: a bounded soak of the kinematics service on loopback. Starts its own
// kinematics-server (or uses --server=HOST:PORT), then runs --streams concurrent client streams
// (threads sharing --channels channels) of mixed calls for --duration_s seconds: single and
// batch FK, Jacobians, SolveIk, short IkSessions, GetSkeleton, and registrations of fresh
// skeletons — many more than the cache holds, so the server evicts all the time and the client
// library re-registers evicted ids transparently. While it runs, the server's resident memory
// is sampled from /proc/PID/status (VmRSS, and VmHWM at the end).
//
// Passes (exit 0) when: no call failed (every status OK; IK that does not converge is OK), the
// server is still SERVING, and its peak resident memory stays under
//   bound = baseline RSS (after start-up and warm-up) + 2 x --max_cache_mb + --rss_slack_mb
// (the cache is bounded by --max_cache_mb; the slack covers gRPC's per-stream buffers and the
// allocator's retained pages). Under sanitizers the memory bound is reported, not enforced.
//
// Prints QPS, latency percentiles overall and per call kind, errors, evictions seen through
// re-registrations, and memory. The full run (docs/reliability.md):
//   build/bin/kin-soak --streams=64 --duration_s=60

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "kinematics/client.h"
#include "tests/reliability/rel_support.h"

ABSL_FLAG(std::string, server, "", "Server HOST:PORT; empty: start kinematics-server here.");
ABSL_FLAG(int, streams, 64, "Concurrent client streams (threads).");
ABSL_FLAG(int, channels, 4, "gRPC channels the streams share.");
ABSL_FLAG(double, duration_s, 60, "Duration of the run, seconds.");
ABSL_FLAG(int, max_skeletons, 32, "--max_skeletons of the server started here.");
ABSL_FLAG(int, max_cache_mb, 8, "--max_cache_mb of the server started here.");
ABSL_FLAG(int, threads, 2, "--threads of the server started here.");
ABSL_FLAG(int, deadline_ms, 10000, "Deadline of every call, ms.");
ABSL_FLAG(int, rss_slack_mb, 64, "Memory bound slack above baseline + 2 x cache, MiB.");
ABSL_FLAG(uint64_t, seed, 20261212, "Random seed (each stream derives its own).");

namespace {

namespace v1 = ::kinematics::v1;
using kin::client::CallOptions;
using kin::client::KinematicsClient;
using kin::reliability::ChainSkeleton;

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

enum Op { kFk, kBatchFk, kJacobian, kIk, kSession, kGet, kRegister, kNumOps };
const char* kOpNames[kNumOps] = {"fk",      "batch_fk", "jacobian",    "solve_ik",
                                 "session", "get",      "register|old"};
// Relative weights of the call kinds.
const int kWeights[kNumOps] = {30, 8, 20, 15, 7, 8, 12};

struct Base {
  std::string id;
  int nq;
};

struct StreamStats {
  std::vector<int64_t> latency_us[kNumOps];
  int64_t errors = 0;
  int64_t registrations = 0;
  std::vector<std::string> first_errors;
  std::vector<std::pair<std::string, int>> history;  // (id, nq) of skeletons registered
};

double Percentile(std::vector<int64_t>& v, double p) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return static_cast<double>(v[k]) / 1000.0;  // ms
}

void RunStream(int index, KinematicsClient* client, const std::vector<Base>& bases, absl::Time end,
               uint64_t seed, StreamStats* stats) {
  std::mt19937_64 rng(seed * 1000003 + index);
  std::uniform_real_distribution<double> angle(-2.0, 2.0);
  std::discrete_distribution<int> pick(std::begin(kWeights), std::end(kWeights));
  const CallOptions call{absl::Seconds(20)};
  int64_t fresh = 0;
  auto fail = [&](Op op, const absl::Status& s) {
    ++stats->errors;
    if (stats->first_errors.size() < 5) {
      stats->first_errors.push_back(absl::StrCat(kOpNames[op], ": ", s.ToString()));
    }
  };
  auto random_q = [&](int nq) {
    std::vector<double> q(nq);
    for (double& v : q) v = angle(rng);
    return q;
  };
  while (absl::Now() < end) {
    const Op op = static_cast<Op>(pick(rng));
    const Base& base = bases[rng() % bases.size()];
    const absl::Time start = absl::Now();
    absl::Status status;
    switch (op) {
      case kFk: {
        status = client->ForwardKinematics(base.id, random_q(base.nq), {"tip"}, call).status();
        break;
      }
      case kBatchFk: {
        v1::ForwardKinematicsRequest r;
        r.set_skeleton_id(base.id);
        for (int k = 0; k < 256 * base.nq; ++k) r.add_configurations(angle(rng));
        status = client->ForwardKinematics(r, call).status();
        break;
      }
      case kJacobian: {
        status = client->ComputeJacobian(base.id, random_q(base.nq), "tip", call).status();
        break;
      }
      case kIk: {
        // A reachable target: the tip pose of a random configuration.
        auto fk = client->ForwardKinematics(base.id, random_q(base.nq), {"tip"}, call);
        if (!fk.ok()) {
          status = fk.status();
          break;
        }
        v1::SolveIkRequest r;
        r.set_skeleton_id(base.id);
        r.mutable_options()->set_timeout_ms(5);
        r.mutable_options()->set_random_seed(rng());
        v1::IkTarget* t = r.add_problems()->add_targets();
        t->set_frame("tip");
        t->mutable_position()->set_x(fk->poses(0));
        t->mutable_position()->set_y(fk->poses(1));
        t->mutable_position()->set_z(fk->poses(2));
        status = client->SolveIk(r, call).status();
        break;
      }
      case kSession: {
        v1::IkSessionOpen open;
        open.set_skeleton_id(base.id);
        open.mutable_options()->set_timeout_ms(5);
        auto session = client->OpenIkSession(open, absl::Seconds(30));
        if (!session.ok()) {
          status = session.status();
          break;
        }
        auto fk = client->ForwardKinematics(base.id, random_q(base.nq), {"tip"}, call);
        if (!fk.ok()) {
          status = fk.status();
          break;
        }
        for (int k = 0; k < 8 && status.ok(); ++k) {
          v1::IkTarget t;
          t.set_frame("tip");
          t.mutable_position()->set_x(fk->poses(0) * (1.0 - 0.01 * k));
          t.mutable_position()->set_y(fk->poses(1) * (1.0 - 0.01 * k));
          t.mutable_position()->set_z(fk->poses(2));
          status = (*session)->Solve(t).status();
        }
        if (status.ok()) status = (*session)->Close();
        break;
      }
      case kGet: {
        status = client->GetSkeleton(base.id, call).status();
        break;
      }
      case kRegister: {
        // Half the time: an FK on a skeleton this stream registered earlier, which the other
        // streams' registrations have most likely evicted by now (the client library
        // re-registers it transparently).
        if (!stats->history.empty() && rng() % 2 == 0) {
          const auto& [old_id, old_n] = stats->history[rng() % stats->history.size()];
          status = client->ForwardKinematics(old_id, random_q(old_n), {"tip"}, call).status();
          break;
        }
        // A skeleton nobody registered before: 3..12 links of random lengths.
        const int n = 3 + static_cast<int>(rng() % 10);
        v1::Skeleton s = ChainSkeleton(n, 0.05 + 0.3 * std::abs(angle(rng)) / 2.0,
                                       absl::StrCat("soak_", index, "_", fresh++));
        auto r = client->RegisterSkeleton(s, call);
        if (!r.ok()) {
          status = r.status();
          break;
        }
        ++stats->registrations;
        if (stats->history.size() < 64) stats->history.emplace_back(r->info().skeleton_id(), n);
        // Use it at once (it may already be evicted by the other streams: then the client
        // library re-registers it transparently).
        status =
            client->ForwardKinematics(r->info().skeleton_id(), random_q(n), {"tip"}, call).status();
        break;
      }
      case kNumOps: break;
    }
    const int64_t us = absl::ToInt64Microseconds(absl::Now() - start);
    if (status.ok()) {
      stats->latency_us[op].push_back(us);
    } else {
      fail(op, status);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  absl::ParseCommandLine(argc, argv);
  const int streams = std::max(1, absl::GetFlag(FLAGS_streams));
  const int channels = std::max(1, absl::GetFlag(FLAGS_channels));
  const double duration_s = absl::GetFlag(FLAGS_duration_s);
  const int cache_mb = absl::GetFlag(FLAGS_max_cache_mb);

  // Watchdog: the soak stops by itself whatever happens.
  std::thread([duration_s] {
    absl::SleepFor(absl::Seconds(duration_s + 120));
    std::fprintf(stderr, "kin-soak: watchdog: still running %g s after the end, aborting\n", 120.0);
    _exit(3);
  }).detach();

  std::unique_ptr<kin::reliability::ServerProcess> server;
  std::string address = absl::GetFlag(FLAGS_server);
  if (address.empty()) {
    kin::reliability::ServerOptions options;
    options.flags = {absl::StrCat("--max_skeletons=", absl::GetFlag(FLAGS_max_skeletons)),
                     absl::StrCat("--max_cache_mb=", cache_mb),
                     absl::StrCat("--threads=", absl::GetFlag(FLAGS_threads)),
                     "--log_errors=false"};
    server = std::make_unique<kin::reliability::ServerProcess>(options);
    if (!server->ok()) {
      std::fprintf(stderr, "kin-soak: the server did not start:\n%s\n", server->log().c_str());
      return 2;
    }
    address = server->address();
  }

  std::vector<std::unique_ptr<KinematicsClient>> clients;
  for (int c = 0; c < channels; ++c) {
    grpc::ChannelArguments args;
    args.SetInt("kin_soak_channel", c);  // distinct channels (no subchannel sharing)
    kin::client::ClientOptions client_options;
    client_options.default_deadline = absl::Milliseconds(absl::GetFlag(FLAGS_deadline_ms));
    clients.push_back(std::make_unique<KinematicsClient>(
        grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args),
        client_options));
  }
  std::vector<Base> bases;
  for (int n : {2, 6, 7}) {
    auto r = clients[0]->RegisterSkeleton(ChainSkeleton(n, 0.25, absl::StrCat("soak_base", n)));
    if (!r.ok()) {
      std::fprintf(stderr, "kin-soak: registering the base skeletons: %s\n",
                   r.status().ToString().c_str());
      return 2;
    }
    bases.push_back({r->info().skeleton_id(), r->info().nq()});
  }
  // The base ids are known to every client (for transparent re-registration after eviction).
  for (auto& c : clients) {
    for (int n : {2, 6, 7}) {
      (void)c->RegisterSkeleton(ChainSkeleton(n, 0.25, absl::StrCat("soak_base", n)));
    }
  }
  // Warm-up (one second of the same mix on a few streams), then the baseline memory.
  {
    std::vector<StreamStats> warm(4);
    std::vector<std::thread> t;
    const absl::Time end = absl::Now() + absl::Seconds(1);
    for (int i = 0; i < 4; ++i) {
      t.emplace_back(RunStream, 1000 + i, clients[i % channels].get(), std::cref(bases), end,
                     absl::GetFlag(FLAGS_seed), &warm[i]);
    }
    for (auto& th : t) th.join();
  }
  const long baseline_kb = server ? server->VmRssKb() : -1;

  std::atomic<bool> done{false};
  std::atomic<long> peak_rss_kb{baseline_kb};
  std::thread sampler([&] {
    while (!done.load() && server) {
      const long kb = server->VmRssKb();
      long prev = peak_rss_kb.load();
      while (kb > prev && !peak_rss_kb.compare_exchange_weak(prev, kb)) {
      }
      absl::SleepFor(absl::Milliseconds(100));
    }
  });

  std::vector<StreamStats> stats(streams);
  std::vector<std::thread> threads;
  const absl::Time start = absl::Now();
  const absl::Time end = start + absl::Seconds(duration_s);
  for (int i = 0; i < streams; ++i) {
    threads.emplace_back(RunStream, i, clients[i % channels].get(), std::cref(bases), end,
                         absl::GetFlag(FLAGS_seed), &stats[i]);
  }
  for (auto& t : threads) t.join();
  const double elapsed_s = absl::ToDoubleSeconds(absl::Now() - start);
  done = true;
  sampler.join();

  // Summary.
  std::vector<int64_t> all;
  int64_t errors = 0, registrations = 0;
  std::vector<std::string> first_errors;
  std::printf("kin-soak: %d streams over %d channels, %.1f s, server %s\n", streams, channels,
              elapsed_s, address.c_str());
  for (int op = 0; op < kNumOps; ++op) {
    std::vector<int64_t> v;
    for (StreamStats& s : stats)
      v.insert(v.end(), s.latency_us[op].begin(), s.latency_us[op].end());
    all.insert(all.end(), v.begin(), v.end());
    const size_t n = v.size();
    const double p50 = Percentile(v, 0.50), p99 = Percentile(v, 0.99);
    std::printf("  %-12s %9zu calls  %8.1f/s  p50 %7.2f ms  p99 %7.2f ms\n", kOpNames[op], n,
                n / elapsed_s, p50, p99);
  }
  for (StreamStats& s : stats) {
    errors += s.errors;
    registrations += s.registrations;
    for (auto& e : s.first_errors) {
      if (first_errors.size() < 10) first_errors.push_back(e);
    }
  }
  int reregistrations = 0;
  for (auto& c : clients) reregistrations += c->reregistrations();
  const size_t total = all.size();
  const double p50 = Percentile(all, 0.50), p99 = Percentile(all, 0.99),
               p999 = Percentile(all, 0.999);
  std::printf("  total        %9zu calls  QPS %.0f  p50 %.2f ms  p99 %.2f ms  p99.9 %.2f ms\n",
              total, total / elapsed_s, p50, p99, p999);
  std::printf(
      "  unexpected errors: %lld; fresh registrations: %lld (cache: %d skeletons / %d "
      "MiB); transparent re-registrations: %d\n",
      static_cast<long long>(errors), static_cast<long long>(registrations),
      absl::GetFlag(FLAGS_max_skeletons), cache_mb, reregistrations);
  for (const std::string& e : first_errors) std::printf("    error: %s\n", e.c_str());

  bool ok = errors == 0 && total > 0;
  auto health = clients[0]->Health("", CallOptions{absl::Seconds(10)});
  const bool serving = health.ok() && *health == grpc::health::v1::HealthCheckResponse::SERVING;
  std::printf("  server still SERVING: %s\n", serving ? "yes" : "NO");
  ok = ok && serving;
  if (server) {
    const long hwm_kb = server->VmHwmKb();
    const long bound_kb =
        baseline_kb + 2L * cache_mb * 1024 + absl::GetFlag(FLAGS_rss_slack_mb) * 1024L;
    std::printf(
        "  server memory: baseline RSS %.1f MiB, peak RSS %.1f MiB, VmHWM %.1f MiB, "
        "bound %.1f MiB (baseline + 2 x %d MiB cache + %d MiB slack)%s\n",
        baseline_kb / 1024.0, peak_rss_kb.load() / 1024.0, hwm_kb / 1024.0, bound_kb / 1024.0,
        cache_mb, absl::GetFlag(FLAGS_rss_slack_mb),
        kSanitized ? " [sanitizer build: not enforced]" : "");
    if (!kSanitized && (peak_rss_kb.load() > bound_kb || hwm_kb > bound_kb)) {
      std::printf("  FAIL: server memory above the bound\n");
      ok = false;
    }
    server->Signal(SIGTERM);
    const int exit_status = server->Wait(absl::Seconds(30));
    std::printf("  server exit status after SIGTERM: %d\n", exit_status);
    ok = ok && exit_status == 0;
  }
  std::printf("kin-soak: %s\n", ok ? "PASS" : "FAIL");
  std::fflush(stdout);
  _exit(ok ? 0 : 1);  // skip destructors of the detached watchdog's statics
}
