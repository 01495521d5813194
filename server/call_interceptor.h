// SPDX-License-Identifier: Apache-2.0
// File: server/call_interceptor.h
//
// CallObserverFactory: one gRPC server interceptor that sees every call (the kinematics
// service, health, reflection, and the HTTP gateway's calls forwarded in process) and feeds
// what operators read: the per-RPC metrics (ServiceMetrics: started, handled by code, latency)
// and, with --log_format=json, one access-log line per call. It also carries request ids: the
// caller's `x-request-id` metadata (or a fresh one) is returned in the response's initial
// metadata and logged, with the trace id of a W3C `traceparent` header when one came in.

#ifndef KINEMATICS_SERVER_CALL_INTERCEPTOR_H_
#define KINEMATICS_SERVER_CALL_INTERCEPTOR_H_

#include <grpcpp/support/server_interceptor.h>

#include <string>

#include <google/protobuf/message.h>

#include "absl/strings/string_view.h"
#include "server/metrics.h"

namespace kin::server {

// The metadata keys the interceptor reads and writes.
inline constexpr char kRequestIdKey[] = "x-request-id";
inline constexpr char kTraceparentKey[] = "traceparent";
// Set by the HTTP gateway on the calls it forwards: the HTTP client's address, trusted (logged
// as the peer) only next to kGatewayTokenKey carrying GatewayToken().
inline constexpr char kForwardedForKey[] = "x-forwarded-for";
inline constexpr char kGatewayTokenKey[] = "kin-internal-gateway";

// A random token made once per process: what the in-process HTTP gateway proves itself with.
const std::string& GatewayToken();
// Trailing metadata the service sets (ServiceOptions::annotate_skeleton_id) for the access log:
// the skeleton the call was about. The interceptor removes it: it never reaches the caller.
inline constexpr char kSkeletonIdTrailer[] = "kin-internal-skeleton-id";

// SkeletonIdIn: the first non-empty string field named skeleton_id set in `message`, or in a
// message field of it set `depth` levels down (requests name it at the top or in their
// `skeleton` oneof; answers in `info`); empty when none.
std::string SkeletonIdIn(const google::protobuf::Message& message, int depth);

// TraceIdOf: the trace id (32 lowercase hex digits, not all zero) of a W3C traceparent value
// "00-<trace id>-<parent id>-<flags>"; "" when the value is not one.
std::string TraceIdOf(absl::string_view traceparent);

// A request id: the caller's when it is 1-128 printable ASCII characters without spaces,
// otherwise a fresh random one (32 hex digits).
std::string RequestIdFrom(absl::string_view given);

struct CallLogOptions {
  bool json = false;         // one JSON line per call (--log_format=json)
  bool log_failures = true;  // text format: one line per failed call is logged by the service
};

class CallObserverFactory final : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  // `metrics` may be null (no metrics); it must outlive the server.
  CallObserverFactory(ServiceMetrics* metrics, CallLogOptions log) : metrics_(metrics), log_(log) {}
  grpc::experimental::Interceptor* CreateServerInterceptor(
      grpc::experimental::ServerRpcInfo* info) override;

 private:
  ServiceMetrics* const metrics_;
  const CallLogOptions log_;
};

}  // namespace kin::server

#endif  // KINEMATICS_SERVER_CALL_INTERCEPTOR_H_
