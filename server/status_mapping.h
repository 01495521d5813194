// SPDX-License-Identifier: Apache-2.0
// File: server/status_mapping.h
//
// The one place where the library's absl::Status becomes the wire's grpc::Status. Every handler
// of the service computes an absl::Status and finishes its call through ToGrpcStatus, so codes
// and messages reach the client unchanged.

#ifndef KINEMATICS_SERVER_STATUS_MAPPING_H_
#define KINEMATICS_SERVER_STATUS_MAPPING_H_

#include <grpcpp/support/status.h>

#include <cstddef>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace kin::server {

// ToGrpcStatus
//
// Canonical code for canonical code (absl and gRPC share the numbering), the message kept as
// is up to kMaxStatusMessageBytes (BoundedMessage). An unknown absl code becomes UNKNOWN.
grpc::Status ToGrpcStatus(const absl::Status& status);

// kMaxStatusMessageBytes
//
// Longest message a client receives or a log line carries. gRPC sends the message as trailing
// metadata, which clients limit (8 KiB by default): a longer one would turn the documented code
// into RESOURCE_EXHAUSTED on the client.
inline constexpr size_t kMaxStatusMessageBytes = 2048;

// BoundedMessage
//
// `message` as valid UTF-8 (bytes that are not, and control characters, written
// as \xNN) and at most about `max` bytes: a longer one is cut at a character boundary and ends
// with "… (N bytes in all)". Handlers echo user text through kin::Echo already; this is the
// net under every message.
std::string BoundedMessage(absl::string_view message, size_t max = kMaxStatusMessageBytes);

}  // namespace kin::server

#endif  // KINEMATICS_SERVER_STATUS_MAPPING_H_
