// SPDX-License-Identifier: Apache-2.0
// File: client/cli_output.cc

#include "client/cli_output.h"

#include <google/protobuf/util/json_util.h>

#include <iostream>

#include "absl/flags/flag.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "client/cli_flags.h"

namespace kin::cli {
namespace {

std::string& ErrorCommand() {
  static std::string* command = new std::string;
  return *command;
}

bool Mentions(absl::string_view message, std::initializer_list<absl::string_view> words) {
  for (absl::string_view w : words) {
    if (absl::StrContains(absl::AsciiStrToLower(message), w)) return true;
  }
  return false;
}

// What to do next after `status`; empty when there is nothing useful to add.
std::string Hint(const absl::Status& status) {
  const std::string server = absl::GetFlag(FLAGS_server);
  const absl::string_view m = status.message();
  const std::string help = ErrorCommand().empty()
                               ? std::string("kinematics-cli --help")
                               : absl::StrCat("kinematics-cli help ", ErrorCommand());
  switch (status.code()) {
    case absl::StatusCode::kUnavailable:
      if (Mentions(m, {"ssl", "handshake", "certificate", "tls"})) {
        return "check --tls_ca / --tls_cert / --tls_key against the server's certificate "
               "(a plaintext server needs none of them)";
      }
      if (Mentions(m, {"connect", "refused", "dns", "resolve", "unreachable"})) {
        return absl::StrCat("cannot connect to ", server,
                            ": is the server running? start it with `kinematics-server --listen=",
                            server, "`, or point --server=HOST:PORT at a running one");
      }
      return "the server is not taking calls (shutting down or overloaded): retry in a moment";
    case absl::StatusCode::kDeadlineExceeded:
      return absl::StrCat("no answer within --deadline_ms=", absl::GetFlag(FLAGS_deadline_ms),
                          ": raise --deadline_ms, or check whether the server is overloaded");
    case absl::StatusCode::kNotFound:
      if (absl::StrContains(m, "is not registered")) {
        return "register the skeleton with `kinematics-cli register FILE` and use the id it "
               "prints, or send it inline with --skeleton=FILE";
      }
      if (absl::StrContains(m, "cannot read")) return "check the path";
      if (Mentions(m, {"frame", "joint"})) {
        const std::string id = absl::GetFlag(FLAGS_skeleton_id);
        return absl::StrCat(
            "list the skeleton's frames and joints with `kinematics-cli get "
            "--skeleton_id=",
            id.empty() ? "ID" : id, " --output=table`");
      }
      return "";
    case absl::StatusCode::kPermissionDenied:
      return "check the file's permissions, or run as a user who may read it";
    case absl::StatusCode::kInvalidArgument:
      return absl::StrCat("see `", help, "` for the flags and an example");
    case absl::StatusCode::kResourceExhausted:
      return "the request is over a limit named in the message: split it (fewer "
             "configurations, frames or targets per call) or raise that limit";
    case absl::StatusCode::kUnauthenticated:
      return "the server wants a client certificate: give --tls_cert and --tls_key";
    default: return "";
  }
}

void PrintError(const absl::Status& status) {
  std::cerr << "error: " << absl::StatusCodeToString(status.code()) << ": " << status.message()
            << "\n";
  if (const std::string hint = Hint(status); !hint.empty()) std::cerr << "hint: " << hint << "\n";
}

}  // namespace

void SetErrorContext(absl::string_view command) { ErrorCommand() = std::string(command); }

int Fail(const absl::Status& status) {
  PrintError(status);
  const int code = static_cast<int>(status.code());
  return code == 0 ? 1 : code;
}

int FailUsage(const absl::Status& status) {
  PrintError(status);
  return kUsageExit;
}

std::string ToJson(const google::protobuf::Message& message, bool compact) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = !compact;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = true;
  std::string out;
  (void)google::protobuf::util::MessageToJsonString(message, &out, options);
  return out;
}

int PrintJson(const google::protobuf::Message& message) {
  std::cout << ToJson(message, absl::GetFlag(FLAGS_compact)) << "\n";
  return 0;
}

namespace {

// The suffixes of one joint's values: configuration values (`config`) or degrees of freedom.
std::vector<std::string> Suffixes(v1::JointType type, bool config) {
  switch (type) {
    case v1::JOINT_TYPE_BALL:
      if (config) return {".qw", ".qx", ".qy", ".qz"};
      return {".rx", ".ry", ".rz"};
    case v1::JOINT_TYPE_FREE:
      if (config) return {".x", ".y", ".z", ".qw", ".qx", ".qy", ".qz"};
      return {".x", ".y", ".z", ".rx", ".ry", ".rz"};
    default: return {""};
  }
}

std::vector<std::string> Names(const std::optional<v1::SkeletonInfo>& info, int size, bool config) {
  std::vector<std::string> out;
  if (info.has_value() && info->joint_types_size() == info->joint_names_size()) {
    for (int j = 0; j < info->joint_names_size(); ++j) {
      for (const std::string& s : Suffixes(info->joint_types(j), config)) {
        out.push_back(info->joint_names(j) + s);
      }
    }
  }
  if (static_cast<int>(out.size()) == size) return out;
  out.clear();
  for (int i = 0; i < size; ++i) out.push_back(absl::StrCat(config ? "q[" : "dof[", i, "]"));
  return out;
}

}  // namespace

std::vector<std::string> ConfigurationNames(const std::optional<v1::SkeletonInfo>& info, int size) {
  return Names(info, size, /*config=*/true);
}

std::vector<std::string> DofNames(const std::optional<v1::SkeletonInfo>& info, int size) {
  return Names(info, size, /*config=*/false);
}

}  // namespace kin::cli
