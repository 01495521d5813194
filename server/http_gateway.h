// SPDX-License-Identifier: Apache-2.0
// File: server/http_gateway.h
//
// HttpGateway: the server's HTTP port (--http_listen; cpp-httplib from Debian):
//   GET  /metrics       Prometheus text format (ServiceMetrics)
//   GET  /healthz       200 "SERVING" or 503 "NOT_SERVING" (the gRPC health status)
//   POST /v1/<Method>   a unary kinematics.v1 RPC with its request as protobuf JSON; the answer as
//                       JSON (the canonical mapping, field names as in the .proto), errors as
//                       the standard gRPC -> HTTP status with a body {"code", "message"}
//   GET  /...           static files of the viewer (--http_static_dir), "/" is index.html
// POST /v1/<Method> adds no implementation of any RPC: the JSON is converted to the binary
// request and sent through the gRPC server's own in-process channel, so the call meets the same
// handlers, limits, deadlines, cache, interceptor (metrics, logs) as a gRPC call. Deadline: the
// `grpc-timeout` header (gRPC's format: "250m", "2S") or the `timeout` query parameter (a
// duration: "250ms", "2s"); none means the gateway's default. IkSession (a bidirectional
// stream) is answered 501: use gRPC.

#ifndef KINEMATICS_SERVER_HTTP_GATEWAY_H_
#define KINEMATICS_SERVER_HTTP_GATEWAY_H_

#include <functional>
#include <memory>
#include <string>
#include <thread>

#include <grpcpp/grpcpp.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "server/metrics.h"

namespace httplib {
class Server;
struct Request;
struct Response;
}  // namespace httplib

namespace kin::server {

struct HttpGatewayOptions {
  std::string host = "127.0.0.1";
  int port = 0;            // 0: a free port
  std::string static_dir;  // "": no static files
  size_t max_body_bytes = size_t{64} << 20;
  absl::Duration default_timeout = absl::Seconds(30);
  absl::Duration max_timeout = absl::Minutes(10);
  int threads = 8;  // HTTP worker threads (each waits for its call)
};

// HttpStatusOf: the HTTP status of a gRPC code (google.rpc.Code's documented mapping).
int HttpStatusOf(grpc::StatusCode code);

// ParseGrpcTimeout: a grpc-timeout header value ("100m", "2S", "1H": at most 8 digits and one of
// H M S m u n) as a duration; kInvalidArgument naming the value otherwise.
absl::StatusOr<absl::Duration> ParseGrpcTimeout(absl::string_view value);

class HttpGateway {
 public:
  // `channel`: the gRPC server's in-process channel. `metrics` may be null. `serving`: the
  // health status for /healthz.
  HttpGateway(std::shared_ptr<grpc::Channel> channel, ServiceMetrics* metrics,
              std::function<bool()> serving, HttpGatewayOptions options);
  ~HttpGateway();
  HttpGateway(const HttpGateway&) = delete;
  HttpGateway& operator=(const HttpGateway&) = delete;

  // Binds and starts serving on a thread; the port bound (kUnavailable when it cannot bind,
  // kNotFound for a static_dir that is not a directory).
  absl::StatusOr<int> Start();
  // Stops accepting and waits for the serving thread.
  void Stop();

 private:
  void Route();
  // POST /v1/<Method>: the JSON request as the method's message, through the in-process
  // channel, the answer (or the error) as JSON.
  void Call(const httplib::Request& req, httplib::Response& res);
  // The serialized request `bytes` of method `name` through the in-process channel within
  // `timeout` (request id and traceparent passed on, the answer's request id set on `res`);
  // the answer's bytes in `answer`.
  grpc::Status Forward(const httplib::Request& req, const std::string& name,
                       const std::string& bytes, absl::Duration timeout, std::string* answer,
                       httplib::Response& res);

  std::shared_ptr<grpc::Channel> channel_;
  ServiceMetrics* metrics_;
  std::function<bool()> serving_;
  HttpGatewayOptions options_;
  std::unique_ptr<httplib::Server> http_;
  std::thread thread_;
};

}  // namespace kin::server

#endif  // KINEMATICS_SERVER_HTTP_GATEWAY_H_
