// SPDX-License-Identifier: Apache-2.0
// File: server/metrics.cc

#include "server/metrics.h"

#include <google/protobuf/descriptor.h>

#include <unistd.h>

#include <cstdio>
#include <utility>
#include <vector>

#include <prometheus/collectable.h>
#include <prometheus/metric_family.h>
#include <prometheus/text_serializer.h>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"

namespace kin::server {
namespace {

// The canonical gRPC status code names (grpc/status.h order).
constexpr std::array<const char*, 17> kCodeNames = {
    "OK",        "CANCELLED",      "UNKNOWN",           "INVALID_ARGUMENT",   "DEADLINE_EXCEEDED",
    "NOT_FOUND", "ALREADY_EXISTS", "PERMISSION_DENIED", "RESOURCE_EXHAUSTED", "FAILED_PRECONDITION",
    "ABORTED",   "OUT_OF_RANGE",   "UNIMPLEMENTED",     "INTERNAL",           "UNAVAILABLE",
    "DATA_LOSS", "UNAUTHENTICATED"};

// Latency buckets, seconds: 10 µs to 10 s, 1-2.5-5 per decade (fits FK at microseconds and a
// whole-clip SolveMotion at seconds).
prometheus::Histogram::BucketBoundaries LatencyBuckets() {
  prometheus::Histogram::BucketBoundaries b;
  for (double decade = 1e-5; decade < 10; decade *= 10) {
    b.push_back(decade);
    b.push_back(2.5 * decade);
    b.push_back(5 * decade);
  }
  b.push_back(10);
  return b;
}

// Resident set size of this process, bytes (/proc/self/statm); 0 when unreadable.
double ResidentBytes() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return 0;
  long pages_total = 0, pages_resident = 0;
  const int read = std::fscanf(f, "%ld %ld", &pages_total, &pages_resident);
  std::fclose(f);
  return read == 2 ? static_cast<double>(pages_resident) * sysconf(_SC_PAGESIZE) : 0;
}

prometheus::MetricFamily Family(const char* name, const char* help, prometheus::MetricType type,
                                double value,
                                std::vector<prometheus::ClientMetric::Label> labels = {}) {
  prometheus::ClientMetric metric;
  metric.label = std::move(labels);
  if (type == prometheus::MetricType::Counter) {
    metric.counter.value = value;
  } else {
    metric.gauge.value = value;
  }
  return prometheus::MetricFamily{name, help, type, {metric}};
}

// StateCollector: the figures of a ServerStateSource (and the process' memory, the build), as
// gauges and counters made at scrape time.
class StateCollector final : public prometheus::Collectable {
 public:
  StateCollector(std::string version, ServerStateSource state)
      : version_(std::move(version)), state_(std::move(state)) {}

  std::vector<prometheus::MetricFamily> Collect() const override {
    using prometheus::MetricType;
    std::vector<prometheus::MetricFamily> out;
    out.push_back(Family("kin_build_info", "The server's version (label); always 1.",
                         MetricType::Gauge, 1, {{"version", version_}}));
    out.push_back(Family("kin_process_resident_memory_bytes", "Resident set size of the server.",
                         MetricType::Gauge, ResidentBytes()));
    if (!state_) return out;
    const ServerState s = state_();
    const auto d = [](auto v) { return static_cast<double>(v); };
    out.push_back(Family("kin_calls_in_flight", "gRPC and HTTP calls being handled now.",
                         MetricType::Gauge, d(s.calls_in_flight)));
    out.push_back(Family("kin_cpu_queue_depth", "Calls waiting for a CPU worker (--max_queue).",
                         MetricType::Gauge, d(s.cpu_queue_depth)));
    out.push_back(Family("kin_cpu_workers",
                         "CPU worker threads alive (demoted long tasks included).",
                         MetricType::Gauge, d(s.cpu_workers)));
    out.push_back(Family("kin_ik_sessions_open", "IkSession streams open (--max_sessions).",
                         MetricType::Gauge, d(s.ik_sessions_open)));
    out.push_back(Family("kin_cache_skeletons", "Skeletons in the cache (--max_skeletons).",
                         MetricType::Gauge, d(s.cache_entries)));
    out.push_back(Family("kin_cache_bytes", "Approximate memory of the cache (--max_cache_mb).",
                         MetricType::Gauge, d(s.cache_bytes)));
    out.push_back(Family("kin_cache_hits_total",
                         "Lookups (by id or by source) that found a skeleton.", MetricType::Counter,
                         d(s.cache_hits)));
    out.push_back(Family("kin_cache_misses_total", "Lookups that found nothing.",
                         MetricType::Counter, d(s.cache_misses)));
    out.push_back(Family("kin_cache_compiles_total", "Skeletons compiled and inserted.",
                         MetricType::Counter, d(s.cache_compiles)));
    out.push_back(Family("kin_cache_builds_total",
                         "Models built from a source (one per distinct source).",
                         MetricType::Counter, d(s.cache_builds)));
    out.push_back(Family("kin_cache_shared_builds_total",
                         "Registrations that waited for another call's build of the same source.",
                         MetricType::Counter, d(s.cache_shared_builds)));
    out.push_back(Family("kin_cache_evictions_total", "Skeletons evicted (least recently used).",
                         MetricType::Counter, d(s.cache_evictions)));
    return out;
  }

 private:
  const std::string version_;
  const ServerStateSource state_;
};

}  // namespace

struct ServiceMetrics::Method {
  prometheus::Counter* started = nullptr;
  prometheus::Histogram* seconds = nullptr;
  std::array<prometheus::Counter*, kCodeNames.size()> handled{};
  std::map<std::string, std::string> labels;  // grpc_service, grpc_method, grpc_type
};

ServiceMetrics::ServiceMetrics(absl::string_view version, ServerStateSource state)
    : registry_(std::make_shared<prometheus::Registry>()),
      state_collector_(std::make_shared<StateCollector>(std::string(version), std::move(state))) {
  started_ = &prometheus::BuildCounter()
                  .Name("grpc_server_started_total")
                  .Help("RPCs started, by service, method and type.")
                  .Register(*registry_);
  handled_ = &prometheus::BuildCounter()
                  .Name("grpc_server_handled_total")
                  .Help("RPCs completed, by service, method, type and status code.")
                  .Register(*registry_);
  handling_seconds_ = &prometheus::BuildHistogram()
                           .Name("grpc_server_handling_seconds")
                           .Help("Time from an RPC's start to its status (a stream: its lifetime).")
                           .Register(*registry_);
  ik_stops_ = &prometheus::BuildCounter()
                   .Name("kin_ik_solves_total")
                   .Help("IK solves (SolveIk problems, session steps), by stop reason.")
                   .Register(*registry_);
  http_answers_ = &prometheus::BuildCounter()
                       .Name("kin_http_responses_total")
                       .Help("Answers of the HTTP port, by HTTP status code.")
                       .Register(*registry_);
}

ServiceMetrics::~ServiceMetrics() = default;

ServiceMetrics::Method& ServiceMetrics::MethodFor(absl::string_view full_method,
                                                  absl::string_view type) {
  // "/kinematics.v1.Kinematics/SolveIk" -> service "kinematics.v1.Kinematics", method "SolveIk".
  // A method the process does not serve (any path a client sends is answered UNIMPLEMENTED,
  // and seen here first) counts under "unknown": its label values are the caller's text.
  {
    // The hot path: a method seen before (the descriptor lookup below runs once per method).
    std::lock_guard<std::mutex> lock(mu_);
    auto it = methods_.find(full_method);
    if (it != methods_.end()) return *it->second;
  }
  absl::string_view path = absl::StripPrefix(full_method, "/");
  const size_t slash = path.rfind('/');
  const bool known =
      slash != absl::string_view::npos &&
      google::protobuf::DescriptorPool::generated_pool()->FindMethodByName(
          absl::StrCat(path.substr(0, slash), ".", path.substr(slash + 1))) != nullptr;
  const absl::string_view key = known ? full_method : absl::string_view("unknown");
  std::lock_guard<std::mutex> lock(mu_);
  std::unique_ptr<Method>& m = methods_[key];
  if (m == nullptr) {
    m = std::make_unique<Method>();
    const std::string service(known ? path.substr(0, slash) : "unknown");
    const std::string method(known ? path.substr(slash + 1) : "unknown");
    m->labels = {
        {"grpc_service", service}, {"grpc_method", method}, {"grpc_type", std::string(type)}};
    m->started = &started_->Add(m->labels);
    m->seconds = &handling_seconds_->Add(m->labels, LatencyBuckets());
  }
  return *m;
}

void ServiceMetrics::CallStarted(absl::string_view full_method, absl::string_view type) {
  MethodFor(full_method, type).started->Increment();
}

void ServiceMetrics::CallHandled(absl::string_view full_method, absl::string_view type, int code,
                                 absl::Duration latency) {
  Method& m = MethodFor(full_method, type);
  const size_t c = code >= 0 && code < static_cast<int>(kCodeNames.size()) ? code : 2;  // UNKNOWN
  prometheus::Counter* counter;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (m.handled[c] == nullptr) {
      std::map<std::string, std::string> labels = m.labels;
      labels["grpc_code"] = kCodeNames[c];
      m.handled[c] = &handled_->Add(labels);
    }
    counter = m.handled[c];
  }
  counter->Increment();
  m.seconds->Observe(absl::ToDoubleSeconds(latency));
}

void ServiceMetrics::IkStopped(absl::string_view reason) {
  ik_stops_->Add({{"stop_reason", absl::AsciiStrToLower(reason)}}).Increment();
}

void ServiceMetrics::HttpAnswered(int status) {
  http_answers_->Add({{"code", std::to_string(status)}}).Increment();
}

std::string ServiceMetrics::Scrape() const {
  std::vector<prometheus::MetricFamily> families = registry_->Collect();
  std::vector<prometheus::MetricFamily> state = state_collector_->Collect();
  families.insert(families.end(), std::make_move_iterator(state.begin()),
                  std::make_move_iterator(state.end()));
  return prometheus::TextSerializer().Serialize(families);
}

}  // namespace kin::server
