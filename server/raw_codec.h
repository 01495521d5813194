// SPDX-License-Identifier: Apache-2.0
// File: server/raw_codec.h
//
// The raw codec: the service receives and sends gRPC ByteBuffers (service.h says why) and
// converts them to and from protobuf messages here. Protobuf tells why a parse failed only
// through its global log handler, so this file also owns that hook.

#ifndef KINEMATICS_SERVER_RAW_CODEC_H_
#define KINEMATICS_SERVER_RAW_CODEC_H_

#include <grpcpp/support/byte_buffer.h>

#include <google/protobuf/message.h>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace kin::server {

// ParseRaw / SerializeRaw: protobuf <-> gRPC byte buffers. ParseRaw's error is
// kInvalidArgument naming `what` and the message type.
absl::Status ParseRaw(const grpc::ByteBuffer& raw, absl::string_view what,
                      google::protobuf::Message* message);
absl::Status SerializeRaw(const google::protobuf::Message& message, grpc::ByteBuffer* raw);

// InstallParseLogHandler
//
// Installs, once per process, the protobuf log handler through which ParseRaw learns why a
// parse failed (later calls do nothing; ParseRaw calls it too, for in-process users).
void InstallParseLogHandler();

}  // namespace kin::server

#endif  // KINEMATICS_SERVER_RAW_CODEC_H_
