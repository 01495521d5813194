// SPDX-License-Identifier: Apache-2.0
// File: server/raw_codec.cc

#include "server/raw_codec.h"

#include <algorithm>
#include <cstdio>
#include <string>

#include <google/protobuf/stubs/logging.h>
#include <grpcpp/impl/codegen/proto_utils.h>
#include <grpcpp/support/proto_buffer_reader.h>
#include <grpcpp/support/proto_buffer_writer.h>

#include "absl/strings/str_cat.h"

namespace kin::server {
namespace {

// Protobuf reports *why* a parse failed (e.g. which string field is not UTF-8) only through its
// global log handler. While ParseRaw runs on a thread, that thread's messages are captured into
// the error; everything else goes to stderr as protobuf's default handler would print it.
thread_local std::string* parse_log = nullptr;

void ProtobufLogHandler(google::protobuf::LogLevel level, const char* filename, int line,
                        const std::string& message) {
  if (parse_log != nullptr) {
    if (!parse_log->empty()) parse_log->append("; ");
    parse_log->append(message);
    return;
  }
  static const char* const kLevels[] = {"INFO", "WARNING", "ERROR", "FATAL"};
  const int index = std::clamp(static_cast<int>(level), 0, 3);
  std::fprintf(stderr, "[libprotobuf %s %s:%d] %s\n", kLevels[index], filename, line,
               message.c_str());
}

}  // namespace

// Installed once, from the service's constructor (SetLogHandler is not thread-safe; a server
// constructs its service before it serves).
void InstallParseLogHandler() {
  static const bool installed = [] {
    google::protobuf::SetLogHandler(&ProtobufLogHandler);
    return true;
  }();
  (void)installed;
}

absl::Status ParseRaw(const grpc::ByteBuffer& raw, absl::string_view what,
                      google::protobuf::Message* message) {
  InstallParseLogHandler();
  grpc::ByteBuffer shared(raw);  // shares the slices: no copy of the bytes
  grpc::ProtoBufferReader reader(&shared);
  std::string why;
  bool ok = reader.status().ok();
  if (ok) {
    parse_log = &why;
    ok = message->ParseFromZeroCopyStream(&reader);
    parse_log = nullptr;
  }
  if (ok) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(
      what, " (", raw.Length(), " bytes) does not decode as a ", message->GetTypeName(), ": ",
      why.empty() ? "malformed protobuf wire format" : why));
}

absl::Status SerializeRaw(const google::protobuf::Message& message, grpc::ByteBuffer* raw) {
  bool own_buffer = false;
  raw->Clear();  // gRPC's writer wants an empty buffer (a session reuses its buffer)
  const grpc::Status status =
      grpc::GenericSerialize<grpc::ProtoBufferWriter, google::protobuf::Message>(message, raw,
                                                                                 &own_buffer);
  if (status.ok()) return absl::OkStatus();
  return absl::InternalError(absl::StrCat("could not serialize the ", message.GetTypeName(),
                                          " response (", message.ByteSizeLong(),
                                          " bytes): ", status.error_message()));
}

}  // namespace kin::server
