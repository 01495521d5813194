// SPDX-License-Identifier: Apache-2.0
// File: server/metrics.h
//
// ServiceMetrics: what an operator scrapes at /metrics (Prometheus text format, prometheus-cpp).
// Per-RPC counts and latencies come from one place, the call interceptor
// (call_interceptor.h), which sees every call of the gRPC server — including those the HTTP
// gateway forwards in process; the server's state (calls in flight, the CPU pool's queue, IK
// sessions, the skeleton cache, the process' memory) is read at scrape time from a
// ServerStateSource. Names follow the conventions of the Go gRPC middleware
// (grpc_server_started_total, grpc_server_handled_total, grpc_server_handling_seconds), so
// existing dashboards read them; the service's own are prefixed kin_. docs/operations.md lists
// each one.

#ifndef KINEMATICS_SERVER_METRICS_H_
#define KINEMATICS_SERVER_METRICS_H_

#include <array>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include <prometheus/counter.h>
#include <prometheus/family.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"

namespace kin::server {

// ServerState: the figures read at every scrape.
struct ServerState {
  int calls_in_flight = 0;
  size_t cpu_queue_depth = 0;
  int cpu_workers = 0;
  int ik_sessions_open = 0;
  size_t cache_entries = 0;
  size_t cache_bytes = 0;
  uint64_t cache_hits = 0;
  uint64_t cache_misses = 0;
  uint64_t cache_compiles = 0;
  uint64_t cache_builds = 0;
  uint64_t cache_shared_builds = 0;
  uint64_t cache_evictions = 0;
};
using ServerStateSource = std::function<ServerState()>;

class ServiceMetrics {
 public:
  // `version`: the build_info label. `state`: called at each scrape (may be empty).
  ServiceMetrics(absl::string_view version, ServerStateSource state);
  ~ServiceMetrics();
  ServiceMetrics(const ServiceMetrics&) = delete;
  ServiceMetrics& operator=(const ServiceMetrics&) = delete;

  // A call of `full_method` ("/kinematics.v1.Kinematics/SolveIk"; `type` "unary",
  // "client_stream", "server_stream" or "bidi_stream") started / ended with `code` (a
  // grpc::StatusCode number) after `latency`.
  void CallStarted(absl::string_view full_method, absl::string_view type);
  void CallHandled(absl::string_view full_method, absl::string_view type, int code,
                   absl::Duration latency);
  // An IK solve stopped for `reason` (the StopReason enum's name without its prefix, e.g.
  // "CONVERGED").
  void IkStopped(absl::string_view reason);
  // The HTTP port answered a request with `status` (JSON API, /metrics, /healthz, files):
  // counts what never became a gRPC call too (bad JSON, unknown paths, oversized bodies).
  void HttpAnswered(int status);

  // The text exposition of every metric (content type "text/plain; version=0.0.4").
  std::string Scrape() const;

 private:
  struct Method;
  Method& MethodFor(absl::string_view full_method, absl::string_view type);

  std::shared_ptr<prometheus::Registry> registry_;
  std::shared_ptr<prometheus::Collectable> state_collector_;
  prometheus::Family<prometheus::Counter>* started_;
  prometheus::Family<prometheus::Counter>* handled_;
  prometheus::Family<prometheus::Histogram>* handling_seconds_;
  prometheus::Family<prometheus::Counter>* ik_stops_;
  prometheus::Family<prometheus::Counter>* http_answers_;
  // Per method, created on first use (the label values are fixed per method).
  mutable std::mutex mu_;
  absl::flat_hash_map<std::string, std::unique_ptr<Method>> methods_;
};

}  // namespace kin::server

#endif  // KINEMATICS_SERVER_METRICS_H_
