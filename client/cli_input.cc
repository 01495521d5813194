// SPDX-License-Identifier: Apache-2.0
// File: client/cli_input.cc

#include "client/cli_input.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <memory>
#include <utility>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "kinematics/file.h"
#include "kinematics/text.h"

namespace kin::cli {

absl::Status ParseJson(const std::string& json, google::protobuf::Message* message,
                       absl::string_view what) {
  google::protobuf::util::JsonParseOptions options;
  google::protobuf::util::Status s =
      google::protobuf::util::JsonStringToMessage(json, message, options);
  if (!s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(
        what, ": not valid JSON for ", message->GetTypeName(), ": ", s.message().as_string()));
  }
  return absl::OkStatus();
}

absl::Status ParseNumbers(const std::string& json, absl::string_view flag,
                          google::protobuf::RepeatedField<double>* out) {
  google::protobuf::ListValue list;
  if (absl::Status s = ParseJson(json, &list, flag); !s.ok()) return s;
  const auto add = [&](const google::protobuf::Value& v) {
    if (v.kind_case() != google::protobuf::Value::kNumberValue) {
      return absl::InvalidArgumentError(absl::StrCat(flag, ": not a number in ", json));
    }
    out->Add(v.number_value());
    return absl::OkStatus();
  };
  for (const google::protobuf::Value& v : list.values()) {
    if (v.has_list_value()) {
      for (const google::protobuf::Value& w : v.list_value().values()) {
        if (absl::Status s = add(w); !s.ok()) return s;
      }
    } else if (absl::Status s = add(v); !s.ok()) {
      return s;
    }
  }
  return absl::OkStatus();
}

absl::Status NumbersFlag(const absl::Flag<std::string>& flag, absl::string_view name,
                         google::protobuf::RepeatedField<double>* out) {
  const std::string json = absl::GetFlag(flag);
  if (json.empty()) return absl::OkStatus();
  out->Clear();
  return ParseNumbers(json, name, out);
}

absl::Status PointFlag(v1::Vector3* out) {
  const std::string json = absl::GetFlag(FLAGS_point);
  if (json.empty()) return absl::OkStatus();
  google::protobuf::RepeatedField<double> p;
  if (absl::Status s = ParseNumbers(json, "--point", &p); !s.ok()) return s;
  if (p.size() != 3) return absl::InvalidArgumentError("--point: need [x, y, z]");
  out->set_x(p[0]);
  out->set_y(p[1]);
  out->set_z(p[2]);
  return absl::OkStatus();
}

absl::Status ParseRepeated(const std::string& json, const std::string& field,
                           absl::string_view flag, google::protobuf::Message* request) {
  std::unique_ptr<google::protobuf::Message> holder(request->New());
  if (absl::Status s = ParseJson(absl::StrCat("{\"", field, "\": ", json, "}"), holder.get(), flag);
      !s.ok())
    return s;
  request->MergeFrom(*holder);
  return absl::OkStatus();
}

absl::Status ParseRequest(google::protobuf::Message* request) {
  const std::string json = absl::GetFlag(FLAGS_request);
  if (json.empty()) return absl::OkStatus();
  return ParseJson(json, request, "--request");
}

absl::Status ParseOptions(v1::IkOptions* options) {
  const std::string json = absl::GetFlag(FLAGS_options);
  if (!json.empty()) {
    if (absl::Status s = ParseJson(json, options, "--options"); !s.ok()) return s;
  }
  if (std::optional<v1::IkMethod> method = Method(); method.has_value()) {
    options->set_method(*method);
  }
  return absl::OkStatus();
}

}  // namespace kin::cli
