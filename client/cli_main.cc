// File: client/cli_main.cc
//
// kinematics-cli: command-line client of the kinematics service. JSON in, JSON out (protobuf's
// JSON mapping of kinematics.v1 messages, snake_case field names). Exit status 0 on success;
// on error the status code and message on stderr and a non-zero status (the gRPC code, or 1).
//
//   kinematics-cli [--server=HOST:PORT] <command> [flags]
//     health [--service=NAME]                 grpc.health.v1 status of the server (or of one
//                                             service, e.g. kinematics.v1.Kinematics)
//     register FILE                           .urdf, .bvh or .json (kinematics.v1.Skeleton)
//     get --skeleton_id=ID                    the normalized skeleton
//     fk --skeleton_id=ID|--skeleton=FILE --q='[..]' | --q='[[..],[..]]' [--frames=a,b]
//        [--reference=FRAME] [--layout=matrix]
//     jacobian --skeleton_id=ID --q='[..]' --frame=F [--point='[x,y,z]'] [--expressed_in=F]
//     ik --skeleton_id=ID --target='{"frame":"tip","position":{"x":1,"y":1}}' [--seed='[..]']
//        [--method=ccd] [--options='{IkOptions JSON}']
//     session --skeleton_id=ID [--seed='[..]'] [--options='{..}']
//        then one JSON per stdin line: an IkSessionTargets ({"targets":[..]}) or an IkTarget;
//        one IkSessionResponse JSON per stdout line.
//     interpolate --skeleton_id=ID|--skeleton=FILE
//        --keys='[{"time":0,"configuration":[..]},{"time":1,"configuration":[..]}]'
//        (--times='[..]' | --rate=HZ) [--scalar=linear|cubic] [--rotation=slerp|squad] [--clamp]
//     motion --bvh=FILE [--scale=0.01] [--frames=Hips,LeftFoot] [--every=N] [--first=K]
//        [--count=N] [--reference=FRAME] [--layout=matrix]      FK of a BVH clip's frames
//        (or --skeleton_id=ID|--skeleton=FILE --motion='[[..],..]' [--frame_time=S])
//     cartesian-path --skeleton_id=ID|--skeleton=FILE --start='[..]' --frame=F
//        --waypoints='[{"position":{"x":..},"orientation":{"w":1}}, ..]' [--point='[x,y,z]']
//        [--max_step_m=M] [--max_step_rad=R] [--jump_threshold=J] [--free_orientation]
//        [--method=..] [--options='{IkOptions JSON}']
//   Any command also takes --request='{full request JSON}' (fields given by flags win), and
//   --service_config='{gRPC service config JSON}' or --service_config=@FILE for the channel
//   (load balancing, retries, per-method timeouts).

#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/flags/usage.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "client/kinematics_client.h"

ABSL_FLAG(std::string, server, "127.0.0.1:50051", "Server address host:port.");
ABSL_FLAG(int, deadline_ms, 10000, "Deadline of each call, ms.");
ABSL_FLAG(std::string, tls_ca, "", "PEM CA bundle: use TLS and trust this CA.");
ABSL_FLAG(std::string, tls_cert, "", "PEM client certificate (mutual TLS).");
ABSL_FLAG(std::string, tls_key, "", "PEM client key (mutual TLS).");
ABSL_FLAG(bool, tls, false, "Use TLS with the system roots (implied by --tls_ca).");
ABSL_FLAG(std::string, service_config, "",
          "gRPC service config of the channel: JSON text, or @FILE to read it from a file.");
ABSL_FLAG(std::string, service, "", "health: the service asked about (\"\": the whole server).");
ABSL_FLAG(std::string, skeleton_id, "", "Registered skeleton id.");
ABSL_FLAG(std::string, skeleton, "", "Skeleton file sent inline (.urdf, .bvh, .json).");
ABSL_FLAG(std::string, q, "", "Configuration(s) as JSON: [..] or [[..], ..].");
ABSL_FLAG(std::string, seed, "", "IK seed configuration as JSON [..].");
ABSL_FLAG(std::vector<std::string>, frames, {}, "FK: frames wanted (comma-separated).");
ABSL_FLAG(std::string, reference, "", "FK: reference frame (default world).");
ABSL_FLAG(std::string, layout, "", "FK: 'quaternion' (default) or 'matrix' (4x4 row-major).");
ABSL_FLAG(std::string, frame, "", "Jacobian: frame.");
ABSL_FLAG(std::string, point, "", "Jacobian: point in the frame as JSON [x,y,z] (m).");
ABSL_FLAG(std::string, expressed_in, "", "Jacobian: frame whose axes express the result.");
ABSL_FLAG(std::string, target, "",
          "IK: target(s) as IkTarget JSON; several separated by ';'.");
ABSL_FLAG(std::string, method, "", "IK: method name, e.g. damped_least_squares, ccd.");
ABSL_FLAG(std::string, options, "", "IK: IkOptions as JSON.");
ABSL_FLAG(std::string, request, "", "The whole request message as JSON.");
ABSL_FLAG(std::string, keys, "",
          "interpolate: keyframes as a JSON array of {\"time\": s, \"configuration\": [..]}.");
ABSL_FLAG(std::string, times, "", "interpolate: sample times as JSON [..] (s).");
ABSL_FLAG(double, rate, 0.0, "interpolate: samples per second (instead of --times).");
ABSL_FLAG(std::string, scalar, "", "interpolate: linear (default) or cubic.");
ABSL_FLAG(std::string, rotation, "", "interpolate: slerp (default) or squad.");
ABSL_FLAG(bool, clamp, false, "interpolate: clamp samples into the joint limits.");
ABSL_FLAG(std::string, bvh, "", "motion: BVH clip file (HIERARCHY + MOTION).");
ABSL_FLAG(double, scale, 0.0, "motion: BVH scale (e.g. 0.01 for cm -> m); 0 means 1.");
ABSL_FLAG(std::string, motion, "", "motion: frames as JSON [[..], ..] (with --skeleton_id).");
ABSL_FLAG(double, frame_time, 0.0, "motion: seconds between --motion frames.");
ABSL_FLAG(int, every, 1, "motion: play every N-th clip frame.");
ABSL_FLAG(int, first, 0, "motion: first clip frame played.");
ABSL_FLAG(int, count, 0, "motion: clip frames from --first (0: to the end).");
ABSL_FLAG(std::string, start, "", "cartesian-path: start configuration as JSON [..].");
ABSL_FLAG(std::string, waypoints, "",
          "cartesian-path: world poses as a JSON array of {\"position\":{..}, "
          "\"orientation\":{..}}.");
ABSL_FLAG(double, max_step_m, 0.0, "cartesian-path: longest step, m (0: 0.01).");
ABSL_FLAG(double, max_step_rad, 0.0, "cartesian-path: largest step rotation, rad (0: 0.05).");
ABSL_FLAG(double, jump_threshold, 0.0, "cartesian-path: largest joint step (0: 0.5).");
ABSL_FLAG(bool, free_orientation, false, "cartesian-path: only the position follows the path.");
ABSL_FLAG(bool, compact, false, "Print JSON on one line (session always does).");

namespace {

namespace v1 = ::kinematics::v1;
using kin::client::KinematicsClient;

// CliError: a status with the exit code to use.
int Fail(const absl::Status& status) {
  std::cerr << "error: " << absl::StatusCodeToString(status.code()) << ": " << status.message()
            << "\n";
  const int code = static_cast<int>(status.code());
  return code == 0 ? 1 : code;
}

absl::StatusOr<std::string> ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot read file '", path, "'"));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

absl::Status ParseJson(const std::string& json, google::protobuf::Message* message,
                       absl::string_view what) {
  google::protobuf::util::JsonParseOptions options;
  google::protobuf::util::Status s =
      google::protobuf::util::JsonStringToMessage(json, message, options);
  if (!s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(what, ": not valid JSON for ",
                                                   message->GetTypeName(), ": ",
                                                   s.message().as_string()));
  }
  return absl::OkStatus();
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

// Index of the first byte that is not part of well-formed UTF-8, or npos. Protobuf string
// fields must hold UTF-8: a binary or corrupted file would otherwise fail in serialization
// (and reach the server as an undecodable message) instead of giving a clear error here.
size_t FirstInvalidUtf8(absl::string_view text) {
  size_t i = 0;
  while (i < text.size()) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    int continuation;
    if (c < 0x80) {
      continuation = 0;
    } else if (c >= 0xC2 && c <= 0xDF) {
      continuation = 1;
    } else if (c >= 0xE0 && c <= 0xEF) {
      continuation = 2;
    } else if (c >= 0xF0 && c <= 0xF4) {
      continuation = 3;
    } else {
      return i;
    }
    if (i + continuation >= text.size() && continuation > 0) return i;
    for (int k = 1; k <= continuation; ++k) {
      if ((static_cast<unsigned char>(text[i + k]) & 0xC0) != 0x80) return i;
    }
    i += continuation + 1;
  }
  return absl::string_view::npos;
}

absl::StatusOr<v1::SkeletonSource> SourceFromFile(const std::string& path) {
  absl::StatusOr<std::string> text = ReadFile(path);
  if (!text.ok()) return text.status();
  if (const size_t bad = FirstInvalidUtf8(*text); bad != absl::string_view::npos) {
    return absl::InvalidArgumentError(absl::StrCat(
        path, ": byte ", bad, " is not UTF-8 text (a binary or corrupted file?)"));
  }
  v1::SkeletonSource source;
  if (absl::EndsWithIgnoreCase(path, ".urdf") || absl::EndsWithIgnoreCase(path, ".xml")) {
    source.set_urdf(*std::move(text));
  } else if (absl::EndsWithIgnoreCase(path, ".bvh")) {
    source.set_bvh(*std::move(text));
  } else if (absl::EndsWithIgnoreCase(path, ".json")) {
    if (absl::Status s = ParseJson(*text, source.mutable_skeleton(), path); !s.ok()) return s;
  } else {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": unknown skeleton file type (expected .urdf, .bvh or .json)"));
  }
  return source;
}

// Flattens a JSON number array, or array of arrays, into `out`.
absl::Status ParseNumbers(const std::string& json, absl::string_view flag,
                          google::protobuf::RepeatedField<double>* out) {
  google::protobuf::ListValue list;
  if (absl::Status s = ParseJson(json, &list, flag); !s.ok()) return s;
  for (const google::protobuf::Value& v : list.values()) {
    if (v.has_list_value()) {
      for (const google::protobuf::Value& w : v.list_value().values()) {
        if (w.kind_case() != google::protobuf::Value::kNumberValue) {
          return absl::InvalidArgumentError(absl::StrCat(flag, ": not a number in ", json));
        }
        out->Add(w.number_value());
      }
    } else if (v.kind_case() == google::protobuf::Value::kNumberValue) {
      out->Add(v.number_value());
    } else {
      return absl::InvalidArgumentError(absl::StrCat(flag, ": not a number in ", json));
    }
  }
  return absl::OkStatus();
}

// Replaces `out` with the numbers of a JSON-list flag when the flag is given.
absl::Status NumbersFlag(const absl::Flag<std::string>& flag, absl::string_view name,
                         google::protobuf::RepeatedField<double>* out) {
  const std::string json = absl::GetFlag(flag);
  if (json.empty()) return absl::OkStatus();
  out->Clear();
  return ParseNumbers(json, name, out);
}

// Sets `out` from --point ([x, y, z]) when it is given.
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

// Sets the skeleton reference of a request from --skeleton_id / --skeleton.
template <typename Request>
absl::Status SetSkeletonRef(Request* request) {
  const std::string id = absl::GetFlag(FLAGS_skeleton_id);
  const std::string file = absl::GetFlag(FLAGS_skeleton);
  if (!id.empty()) {
    request->set_skeleton_id(id);
  } else if (!file.empty()) {
    absl::StatusOr<v1::SkeletonSource> source = SourceFromFile(file);
    if (!source.ok()) return source.status();
    *request->mutable_inline_skeleton() = *std::move(source);
  } else if (request->skeleton_id().empty() && !request->has_inline_skeleton()) {
    return absl::InvalidArgumentError("give --skeleton_id=ID or --skeleton=FILE");
  }
  return absl::OkStatus();
}

absl::Status ParseRequest(google::protobuf::Message* request) {
  const std::string json = absl::GetFlag(FLAGS_request);
  if (json.empty()) return absl::OkStatus();
  return ParseJson(json, request, "--request");
}

absl::Status ParseOptions(v1::IkOptions* options) {
  if (!absl::GetFlag(FLAGS_options).empty()) {
    if (absl::Status s = ParseJson(absl::GetFlag(FLAGS_options), options, "--options"); !s.ok())
      return s;
  }
  std::string method = absl::AsciiStrToUpper(absl::GetFlag(FLAGS_method));
  if (!method.empty()) {
    if (!absl::StartsWith(method, "IK_METHOD_")) method = "IK_METHOD_" + method;
    v1::IkMethod m;
    if (!v1::IkMethod_Parse(method, &m)) {
      return absl::InvalidArgumentError(
          absl::StrCat("--method: unknown method '", absl::GetFlag(FLAGS_method), "'"));
    }
    options->set_method(m);
  }
  return absl::OkStatus();
}

int Print(const google::protobuf::Message& m) {
  std::cout << ToJson(m, absl::GetFlag(FLAGS_compact)) << "\n";
  return 0;
}

int RunSession(KinematicsClient& client) {
  v1::IkSessionOpen open;
  if (absl::Status s = SetSkeletonRef(&open); !s.ok()) return Fail(s);
  if (absl::Status s = ParseOptions(open.mutable_options()); !s.ok()) return Fail(s);
  if (absl::Status s = NumbersFlag(FLAGS_seed, "--seed", open.mutable_seed()); !s.ok()) {
    return Fail(s);
  }
  absl::StatusOr<std::unique_ptr<kin::client::IkSessionClient>> session =
      client.OpenIkSession(open);
  if (!session.ok()) return Fail(session.status());
  std::string line;
  uint64_t sequence = 0;
  while (std::getline(std::cin, line)) {
    if (absl::StripAsciiWhitespace(line).empty()) continue;
    v1::IkSessionTargets targets;
    if (!absl::StrContains(line, "\"targets\"")) {
      if (absl::Status s = ParseJson(line, targets.add_targets(), "stdin line"); !s.ok())
        return Fail(s);
    } else if (absl::Status s = ParseJson(line, &targets, "stdin line"); !s.ok()) {
      return Fail(s);
    }
    if (targets.sequence() == 0) targets.set_sequence(++sequence);
    absl::StatusOr<v1::IkResult> result = (*session)->Solve(targets);
    if (!result.ok()) return Fail(result.status());
    v1::IkSessionResponse response;
    *response.mutable_result() = *std::move(result);
    response.set_sequence(targets.sequence());
    std::cout << ToJson(response, /*compact=*/true) << std::endl;
  }
  if (absl::Status s = (*session)->Close(); !s.ok()) return Fail(s);
  return 0;
}

// Parses a JSON array into the repeated message field `field` of `request` (appending).
absl::Status ParseRepeated(const std::string& json, const std::string& field,
                           absl::string_view flag, google::protobuf::Message* request) {
  std::unique_ptr<google::protobuf::Message> holder(request->New());
  if (absl::Status s =
          ParseJson(absl::StrCat("{\"", field, "\": ", json, "}"), holder.get(), flag);
      !s.ok())
    return s;
  request->MergeFrom(*holder);
  return absl::OkStatus();
}

// Parses an enum flag value (case-insensitive, with or without the enum's prefix).
template <typename Enum, typename ParseFn>
absl::Status ParseEnumFlag(const std::string& value, const std::string& prefix,
                           absl::string_view flag, ParseFn parse, Enum* out) {
  if (value.empty()) return absl::OkStatus();
  std::string name = absl::AsciiStrToUpper(value);
  if (!absl::StartsWith(name, prefix)) name = prefix + name;
  if (!parse(name, out)) {
    return absl::InvalidArgumentError(absl::StrCat(flag, ": unknown value '", value, "'"));
  }
  return absl::OkStatus();
}

int RunInterpolate(KinematicsClient& client) {
  v1::InterpolateRequest request;
  if (absl::Status s = ParseRequest(&request); !s.ok()) return Fail(s);
  if (absl::Status s = SetSkeletonRef(&request); !s.ok()) return Fail(s);
  if (!absl::GetFlag(FLAGS_keys).empty()) {
    request.clear_keyframes();
    if (absl::Status s = ParseRepeated(absl::GetFlag(FLAGS_keys), "keyframes", "--keys", &request);
        !s.ok())
      return Fail(s);
  }
  if (!absl::GetFlag(FLAGS_times).empty()) {
    request.clear_sample_times();
    if (absl::Status s = ParseNumbers(absl::GetFlag(FLAGS_times), "--times",
                                      request.mutable_sample_times());
        !s.ok())
      return Fail(s);
  }
  if (absl::GetFlag(FLAGS_rate) != 0.0) request.set_rate_hz(absl::GetFlag(FLAGS_rate));
  v1::ScalarInterpolation scalar = request.scalar();
  if (absl::Status s = ParseEnumFlag(absl::GetFlag(FLAGS_scalar), "SCALAR_INTERPOLATION_",
                                     "--scalar", v1::ScalarInterpolation_Parse, &scalar);
      !s.ok())
    return Fail(s);
  request.set_scalar(scalar);
  v1::RotationInterpolation rotation = request.rotation();
  if (absl::Status s = ParseEnumFlag(absl::GetFlag(FLAGS_rotation), "ROTATION_INTERPOLATION_",
                                     "--rotation", v1::RotationInterpolation_Parse, &rotation);
      !s.ok())
    return Fail(s);
  request.set_rotation(rotation);
  if (absl::GetFlag(FLAGS_clamp)) request.set_clamp_to_limits(true);
  absl::StatusOr<v1::InterpolateResponse> r = client.Interpolate(request);
  if (!r.ok()) return Fail(r.status());
  return Print(*r);
}

int RunMotion(KinematicsClient& client) {
  v1::PlayMotionRequest request;
  if (absl::Status s = ParseRequest(&request); !s.ok()) return Fail(s);
  const std::string bvh = absl::GetFlag(FLAGS_bvh);
  if (!bvh.empty()) {
    absl::StatusOr<std::string> text = ReadFile(bvh);
    if (!text.ok()) return Fail(text.status());
    request.set_bvh(*std::move(text));
  } else if (request.bvh().empty()) {
    if (absl::Status s = SetSkeletonRef(&request); !s.ok()) {
      return Fail(absl::InvalidArgumentError("give --bvh=FILE, or --skeleton_id=ID|"
                                             "--skeleton=FILE with --motion"));
    }
    if (!absl::GetFlag(FLAGS_motion).empty()) {
      request.clear_motion();
      if (absl::Status s = ParseNumbers(absl::GetFlag(FLAGS_motion), "--motion",
                                        request.mutable_motion());
          !s.ok())
        return Fail(s);
    }
    if (absl::GetFlag(FLAGS_frame_time) != 0.0) {
      request.set_frame_time(absl::GetFlag(FLAGS_frame_time));
    }
  }
  if (absl::GetFlag(FLAGS_scale) != 0.0) request.set_bvh_scale(absl::GetFlag(FLAGS_scale));
  for (const std::string& f : absl::GetFlag(FLAGS_frames)) request.add_frames(f);
  if (absl::GetFlag(FLAGS_every) != 1) request.set_stride(absl::GetFlag(FLAGS_every));
  if (absl::GetFlag(FLAGS_first) != 0) request.set_first_frame(absl::GetFlag(FLAGS_first));
  if (absl::GetFlag(FLAGS_count) != 0) request.set_frame_count(absl::GetFlag(FLAGS_count));
  if (!absl::GetFlag(FLAGS_reference).empty()) {
    request.set_reference_frame(absl::GetFlag(FLAGS_reference));
  }
  if (absl::GetFlag(FLAGS_layout) == "matrix") request.set_layout(v1::POSE_LAYOUT_MATRIX_4X4);
  absl::StatusOr<v1::PlayMotionResponse> r = client.PlayMotion(request);
  if (!r.ok()) return Fail(r.status());
  return Print(*r);
}

int RunCartesianPath(KinematicsClient& client) {
  v1::ComputeCartesianPathRequest request;
  if (absl::Status s = ParseRequest(&request); !s.ok()) return Fail(s);
  if (absl::Status s = SetSkeletonRef(&request); !s.ok()) return Fail(s);
  if (absl::Status s = ParseOptions(request.mutable_ik_options()); !s.ok()) return Fail(s);
  if (absl::Status s = NumbersFlag(FLAGS_start, "--start", request.mutable_start()); !s.ok()) {
    return Fail(s);
  }
  if (!absl::GetFlag(FLAGS_frame).empty()) request.set_frame(absl::GetFlag(FLAGS_frame));
  if (absl::Status s = PointFlag(request.mutable_point()); !s.ok()) return Fail(s);
  if (!absl::GetFlag(FLAGS_waypoints).empty()) {
    request.clear_waypoints();
    if (absl::Status s = ParseRepeated(absl::GetFlag(FLAGS_waypoints), "waypoints",
                                       "--waypoints", &request);
        !s.ok())
      return Fail(s);
  }
  if (absl::GetFlag(FLAGS_max_step_m) != 0.0) request.set_max_step_m(absl::GetFlag(FLAGS_max_step_m));
  if (absl::GetFlag(FLAGS_max_step_rad) != 0.0) {
    request.set_max_step_rad(absl::GetFlag(FLAGS_max_step_rad));
  }
  if (absl::GetFlag(FLAGS_jump_threshold) != 0.0) {
    request.set_jump_threshold(absl::GetFlag(FLAGS_jump_threshold));
  }
  if (absl::GetFlag(FLAGS_free_orientation)) {
    request.mutable_constrain_orientation()->set_value(false);
  }
  absl::StatusOr<v1::ComputeCartesianPathResponse> r = client.ComputeCartesianPath(request);
  if (!r.ok()) return Fail(r.status());
  return Print(*r);
}

}  // namespace

int main(int argc, char** argv) {
  absl::SetProgramUsageMessage(
      "kinematics-cli [--server=HOST:PORT] health|register FILE|get|fk|jacobian|ik|session|"
      "interpolate|motion|cartesian-path "
      "[flags]; see docs/service.md");
  std::vector<char*> args = absl::ParseCommandLine(argc, argv);
  if (args.size() < 2) {
    return Fail(absl::InvalidArgumentError(
        "missing command: health, register, get, fk, jacobian, ik, session, interpolate, motion "
        "or cartesian-path"));
  }
  const std::string command = args[1];

  kin::client::ClientOptions options;
  options.default_deadline = absl::Milliseconds(absl::GetFlag(FLAGS_deadline_ms));
  if (!absl::GetFlag(FLAGS_tls_ca).empty() || absl::GetFlag(FLAGS_tls) ||
      !absl::GetFlag(FLAGS_tls_cert).empty()) {
    kin::client::TlsOptions tls{absl::GetFlag(FLAGS_tls_ca), absl::GetFlag(FLAGS_tls_cert),
                                absl::GetFlag(FLAGS_tls_key)};
    absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> creds =
        kin::client::MakeTlsCredentials(tls);
    if (!creds.ok()) return Fail(creds.status());
    options.credentials = *creds;
  }
  std::string service_config = absl::GetFlag(FLAGS_service_config);
  if (absl::StartsWith(service_config, "@")) {
    absl::StatusOr<std::string> text = ReadFile(service_config.substr(1));
    if (!text.ok()) return Fail(text.status());
    service_config = *std::move(text);
  }
  if (absl::Status s = kin::client::ValidateServiceConfig(service_config); !s.ok()) {
    return Fail(absl::InvalidArgumentError(
        absl::StrCat("--service_config=", absl::GetFlag(FLAGS_service_config), ": ", s.message())));
  }
  options.service_config_json = service_config;
  KinematicsClient client(absl::GetFlag(FLAGS_server), options);

  if (command == "health") {
    absl::StatusOr<grpc::health::v1::HealthCheckResponse::ServingStatus> status =
        client.Health(absl::GetFlag(FLAGS_service));
    if (!status.ok()) return Fail(status.status());
    grpc::health::v1::HealthCheckResponse response;
    response.set_status(*status);
    Print(response);
    return *status == grpc::health::v1::HealthCheckResponse::SERVING ? 0 : 1;
  }
  if (command == "register") {
    if (args.size() < 3) return Fail(absl::InvalidArgumentError("register: give a FILE"));
    absl::StatusOr<v1::SkeletonSource> source = SourceFromFile(args[2]);
    if (!source.ok()) return Fail(source.status());
    absl::StatusOr<v1::RegisterSkeletonResponse> r = client.Register(*source);
    if (!r.ok()) return Fail(r.status());
    return Print(*r);
  }
  if (command == "get") {
    absl::StatusOr<v1::GetSkeletonResponse> r =
        client.GetSkeleton(absl::GetFlag(FLAGS_skeleton_id));
    if (!r.ok()) return Fail(r.status());
    return Print(*r);
  }
  if (command == "fk") {
    v1::ForwardKinematicsRequest request;
    if (absl::Status s = ParseRequest(&request); !s.ok()) return Fail(s);
    if (absl::Status s = SetSkeletonRef(&request); !s.ok()) return Fail(s);
    if (absl::Status s = NumbersFlag(FLAGS_q, "--q", request.mutable_configurations());
        !s.ok()) {
      return Fail(s);
    }
    for (const std::string& f : absl::GetFlag(FLAGS_frames)) request.add_frames(f);
    if (!absl::GetFlag(FLAGS_reference).empty()) {
      request.set_reference_frame(absl::GetFlag(FLAGS_reference));
    }
    if (absl::GetFlag(FLAGS_layout) == "matrix") request.set_layout(v1::POSE_LAYOUT_MATRIX_4X4);
    absl::StatusOr<v1::ForwardKinematicsResponse> r = client.ForwardKinematics(request);
    if (!r.ok()) return Fail(r.status());
    return Print(*r);
  }
  if (command == "jacobian") {
    v1::ComputeJacobianRequest request;
    if (absl::Status s = ParseRequest(&request); !s.ok()) return Fail(s);
    if (absl::Status s = SetSkeletonRef(&request); !s.ok()) return Fail(s);
    if (absl::Status s = NumbersFlag(FLAGS_q, "--q", request.mutable_configuration());
        !s.ok()) {
      return Fail(s);
    }
    if (!absl::GetFlag(FLAGS_frame).empty()) request.set_frame(absl::GetFlag(FLAGS_frame));
    if (absl::Status s = PointFlag(request.mutable_point()); !s.ok()) return Fail(s);
    if (!absl::GetFlag(FLAGS_expressed_in).empty()) {
      request.set_expressed_in(absl::GetFlag(FLAGS_expressed_in));
    }
    absl::StatusOr<v1::ComputeJacobianResponse> r = client.ComputeJacobian(request);
    if (!r.ok()) return Fail(r.status());
    return Print(*r);
  }
  if (command == "ik") {
    v1::SolveIkRequest request;
    if (absl::Status s = ParseRequest(&request); !s.ok()) return Fail(s);
    if (absl::Status s = SetSkeletonRef(&request); !s.ok()) return Fail(s);
    if (absl::Status s = ParseOptions(request.mutable_options()); !s.ok()) return Fail(s);
    const std::string joined = absl::GetFlag(FLAGS_target);
    if (!joined.empty() || !absl::GetFlag(FLAGS_seed).empty()) {
      if (request.problems().empty()) request.add_problems();
      v1::IkProblem* problem = request.mutable_problems(0);
      if (!joined.empty()) {
        problem->clear_targets();
        for (absl::string_view t : absl::StrSplit(joined, ';', absl::SkipWhitespace())) {
          if (absl::Status s = ParseJson(std::string(t), problem->add_targets(), "--target");
              !s.ok())
            return Fail(s);
        }
      }
      if (absl::Status s = NumbersFlag(FLAGS_seed, "--seed", problem->mutable_seed());
          !s.ok()) {
        return Fail(s);
      }
    }
    absl::StatusOr<v1::SolveIkResponse> r = client.SolveIk(request);
    if (!r.ok()) return Fail(r.status());
    return Print(*r);
  }
  if (command == "session") return RunSession(client);
  if (command == "interpolate") return RunInterpolate(client);
  if (command == "motion") return RunMotion(client);
  if (command == "cartesian-path") return RunCartesianPath(client);
  return Fail(absl::InvalidArgumentError(absl::StrCat("unknown command '", command, "'")));
}
