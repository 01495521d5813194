// SPDX-License-Identifier: Apache-2.0
// File: server/http_start.h
//
// StartHttpPort: kinematics-server's HTTP port as its flags configure it (--http_listen,
// --http_static_dir, defined in http_start.cc): the address checked (a reachable one needs
// --plaintext: this port has no TLS), the viewer's directory found, the gateway started on the
// gRPC server's in-process channel, one log line. Part of the server's main, not of kin_server.
#ifndef KINEMATICS_SERVER_HTTP_START_H_
#define KINEMATICS_SERVER_HTTP_START_H_

#include <cstddef>
#include <functional>
#include <memory>

#include <grpcpp/grpcpp.h>

#include "absl/status/statusor.h"
#include "server/http_gateway.h"
#include "server/metrics.h"

namespace kin::server {

struct HttpPort {
  std::unique_ptr<HttpGateway> gateway;  // null when --http_listen is empty
  int port = 0;                          // the port bound; 0 when off
};

// The port of --http_listen forwarding to `server`, its bodies bounded by `max_message_bytes`.
// kInvalidArgument for an address that does not parse or is reachable without `plaintext`, or
// a --http_static_dir without an index.html; kUnavailable when it cannot listen.
absl::StatusOr<HttpPort> StartHttpPort(grpc::Server& server, size_t max_message_bytes,
                                       bool plaintext, ServiceMetrics* metrics,
                                       std::function<bool()> serving);

}  // namespace kin::server

#endif  // KINEMATICS_SERVER_HTTP_START_H_
