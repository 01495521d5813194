// File: server/status_mapping.h
//
// The one place where the library's absl::Status becomes the wire's grpc::Status. Every handler
// of the service computes an absl::Status and finishes its call through ToGrpcStatus, so codes
// and messages reach the client unchanged.

#ifndef KINEMATICS_SERVER_STATUS_MAPPING_H_
#define KINEMATICS_SERVER_STATUS_MAPPING_H_

#include <grpcpp/support/status.h>

#include "absl/status/status.h"

namespace kin::server {

// ToGrpcStatus
//
// Canonical code for canonical code (absl and gRPC share the numbering), the message kept as
// is. An unknown absl code becomes UNKNOWN.
grpc::Status ToGrpcStatus(const absl::Status& status);

}  // namespace kin::server

#endif  // KINEMATICS_SERVER_STATUS_MAPPING_H_
