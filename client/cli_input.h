// SPDX-License-Identifier: Apache-2.0
// File: client/cli_input.h
//
// How kinematics-cli turns its flags and files into request messages: JSON flags through protobuf's
// JSON mapping, number lists, skeleton files (.urdf, .bvh, .json) and the IK options. Every error
// is kInvalidArgument naming the flag (or file) and what is wrong, except a file that cannot be
// read (kin::ReadFile's codes).

#ifndef KINEMATICS_CLIENT_CLI_INPUT_H_
#define KINEMATICS_CLIENT_CLI_INPUT_H_

#include <google/protobuf/message.h>
#include <google/protobuf/repeated_field.h>

#include <string>

#include "absl/flags/flag.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "client/cli_flags.h"
#include "kinematics/v1/kinematics.pb.h"
#include "proto/skeleton_file.h"

namespace kin::cli {

// ParseJson: `json` into `message`; kInvalidArgument naming `what`.
[[nodiscard]] absl::Status ParseJson(const std::string& json, google::protobuf::Message* message,
                                     absl::string_view what);

// ParseNumbers: a JSON number array, or array of arrays, flattened and appended to `out`.
[[nodiscard]] absl::Status ParseNumbers(const std::string& json, absl::string_view flag,
                                        google::protobuf::RepeatedField<double>* out);

// NumbersFlag: replaces `out` with the numbers of a JSON-list flag when the flag is given.
[[nodiscard]] absl::Status NumbersFlag(const absl::Flag<std::string>& flag, absl::string_view name,
                                       google::protobuf::RepeatedField<double>* out);

// PointFlag: sets `out` from --point ([x, y, z]) when it is given.
[[nodiscard]] absl::Status PointFlag(v1::Vector3* out);

// ParseRepeated: a JSON array appended to the repeated message field `field` of `request`.
[[nodiscard]] absl::Status ParseRepeated(const std::string& json, const std::string& field,
                                         absl::string_view flag,
                                         google::protobuf::Message* request);

// ParseRequest: --request into `request` when it is given.
[[nodiscard]] absl::Status ParseRequest(google::protobuf::Message* request);

// ParseOptions: --options, then --method, into `options`.
[[nodiscard]] absl::Status ParseOptions(v1::IkOptions* options);

// SetSkeletonRef
//
// The skeleton of a request from --skeleton_id, else --skeleton (sent inline), else what --request
// gave; kInvalidArgument when there is none.
template <typename Request>
[[nodiscard]] absl::Status SetSkeletonRef(Request* request) {
  const std::string id = absl::GetFlag(FLAGS_skeleton_id);
  const std::string file = absl::GetFlag(FLAGS_skeleton);
  if (!id.empty()) {
    request->set_skeleton_id(id);
  } else if (!file.empty()) {
    absl::StatusOr<v1::SkeletonSource> source = SkeletonSourceFromFile(file);
    if (!source.ok()) return source.status();
    *request->mutable_inline_skeleton() = *std::move(source);
  } else if (request->skeleton_id().empty() && !request->has_inline_skeleton()) {
    return absl::InvalidArgumentError(
        "give --skeleton_id=ID (printed by `kinematics-cli register FILE`) or --skeleton=FILE");
  }
  return absl::OkStatus();
}

}  // namespace kin::cli

#endif  // KINEMATICS_CLIENT_CLI_INPUT_H_
