// SPDX-License-Identifier: Apache-2.0
// File: server/http_gateway.cc

#include "server/http_gateway.h"

#include <httplib.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <future>
#include <thread>
#include <utility>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/message.h>
#include <google/protobuf/util/json_util.h>
#include <grpcpp/generic/generic_stub.h>

#include "absl/status/status.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "kinematics/text.h"
#include "server/call_interceptor.h"
#include "server/log.h"

namespace kin::server {
namespace {

namespace pb = ::google::protobuf;
constexpr char kService[] = "kinematics.v1.Kinematics";
constexpr char kJson[] = "application/json";

// The google.rpc.Status JSON of an error: {"code": N, "message": "...", "status": "NAME"}.
std::string ErrorJson(grpc::StatusCode code, absl::string_view message) {
  return absl::StrCat("{\"code\":", static_cast<int>(code), ",\"message\":\"", JsonEscape(message),
                      "\",\"status\":\"",
                      absl::StatusCodeToString(static_cast<absl::StatusCode>(code)), "\"}");
}

void SetError(httplib::Response& res, grpc::StatusCode code, absl::string_view message) {
  res.status = HttpStatusOf(code);
  res.set_content(ErrorJson(code, message), kJson);
}

// The call's timeout: grpc-timeout header, else ?timeout= or a timeout header (an absl
// duration: 250ms, 2s), else `fallback`; kInvalidArgument when not positive or over `max` (a
// call holds one of the port's worker threads).
absl::StatusOr<absl::Duration> TimeoutOf(const httplib::Request& req, absl::Duration fallback,
                                         absl::Duration max) {
  absl::Duration timeout = fallback;
  if (req.has_header("grpc-timeout")) {
    absl::StatusOr<absl::Duration> t = ParseGrpcTimeout(req.get_header_value("grpc-timeout"));
    if (!t.ok()) return t.status();
    timeout = *t;
  } else if (req.has_param("timeout") || req.has_header("timeout")) {
    const std::string value =
        req.has_param("timeout") ? req.get_param_value("timeout") : req.get_header_value("timeout");
    if (!absl::ParseDuration(value, &timeout) || timeout <= absl::ZeroDuration()) {
      return absl::InvalidArgumentError(
          absl::StrCat("timeout=", Echo(value), " is not a positive duration (e.g. 250ms, 2s)"));
    }
  }
  if (timeout <= absl::ZeroDuration()) {
    return absl::InvalidArgumentError("grpc-timeout: the timeout must be positive");
  }
  if (timeout > max) {
    return absl::InvalidArgumentError(absl::StrCat("the timeout ", absl::FormatDuration(timeout),
                                                   " is over the HTTP port's maximum of ",
                                                   absl::FormatDuration(max)));
  }
  return timeout;
}

// RefuseUnsafe: what cpp-httplib 0.11 (Debian's) would mishandle, answered before anything is
// read or served: its body limit applies to Content-Length only (a chunked or compressed body
// is read whole), and it copies an answer once per byte range asked.
httplib::Server::HandlerResponse RefuseUnsafe(const httplib::Request& req, httplib::Response& res) {
  if (req.has_header("Transfer-Encoding")) {
    res.status = 411;
    res.set_content(ErrorJson(grpc::StatusCode::INVALID_ARGUMENT,
                              absl::StrCat("Transfer-Encoding: ",
                                           Echo(req.get_header_value("Transfer-Encoding")),
                                           ": send the body with a Content-Length")),
                    kJson);
    return httplib::Server::HandlerResponse::Handled;
  }
  if (req.has_header("Content-Encoding")) {
    res.status = 415;
    res.set_content(
        ErrorJson(grpc::StatusCode::INVALID_ARGUMENT,
                  absl::StrCat("Content-Encoding: ", Echo(req.get_header_value("Content-Encoding")),
                               ": compressed bodies are not accepted")),
        kJson);
    return httplib::Server::HandlerResponse::Handled;
  }
  if (req.has_header("Range") && req.get_header_value("Range").find(',') != std::string::npos) {
    res.status = 416;
    res.set_content(ErrorJson(grpc::StatusCode::OUT_OF_RANGE,
                              absl::StrCat("Range: ", Echo(req.get_header_value("Range")),
                                           ": one byte range at most")),
                    kJson);
    return httplib::Server::HandlerResponse::Handled;
  }
  return httplib::Server::HandlerResponse::Unhandled;
}

}  // namespace

int HttpStatusOf(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK: return 200;
    case grpc::StatusCode::CANCELLED: return 499;
    case grpc::StatusCode::UNKNOWN: return 500;
    case grpc::StatusCode::INVALID_ARGUMENT: return 400;
    case grpc::StatusCode::DEADLINE_EXCEEDED: return 504;
    case grpc::StatusCode::NOT_FOUND: return 404;
    case grpc::StatusCode::ALREADY_EXISTS: return 409;
    case grpc::StatusCode::PERMISSION_DENIED: return 403;
    case grpc::StatusCode::RESOURCE_EXHAUSTED: return 429;
    case grpc::StatusCode::FAILED_PRECONDITION: return 400;
    case grpc::StatusCode::ABORTED: return 409;
    case grpc::StatusCode::OUT_OF_RANGE: return 400;
    case grpc::StatusCode::UNIMPLEMENTED: return 501;
    case grpc::StatusCode::INTERNAL: return 500;
    case grpc::StatusCode::UNAVAILABLE: return 503;
    case grpc::StatusCode::DATA_LOSS: return 500;
    case grpc::StatusCode::UNAUTHENTICATED: return 401;
    default: return 500;
  }
}

absl::StatusOr<absl::Duration> ParseGrpcTimeout(absl::string_view value) {
  const auto bad = [&] {
    return absl::InvalidArgumentError(absl::StrCat(
        "grpc-timeout: ", Echo(value), " is not 1-8 digits and a unit (H, M, S, m, u or n)"));
  };
  if (value.size() < 2 || value.size() > 9) return bad();
  int64_t amount = 0;
  for (const char c : value.substr(0, value.size() - 1)) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return bad();
    amount = amount * 10 + (c - '0');
  }
  switch (value.back()) {
    case 'H': return absl::Hours(amount);
    case 'M': return absl::Minutes(amount);
    case 'S': return absl::Seconds(amount);
    case 'm': return absl::Milliseconds(amount);
    case 'u': return absl::Microseconds(amount);
    case 'n': return absl::Nanoseconds(amount);
    default: return bad();
  }
}

HttpGateway::HttpGateway(std::shared_ptr<grpc::Channel> channel, ServiceMetrics* metrics,
                         std::function<bool()> serving, HttpGatewayOptions options)
    : channel_(std::move(channel)),
      metrics_(metrics),
      serving_(std::move(serving)),
      options_(std::move(options)),
      http_(std::make_unique<httplib::Server>()) {}

HttpGateway::~HttpGateway() { Stop(); }

void HttpGateway::Route() {
  httplib::Server& http = *http_;
  const int threads = std::max(1, options_.threads);
  http.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  http.set_payload_max_length(options_.max_body_bytes);
  // Nagle's algorithm would hold a small answer's body behind its headers for the client's
  // delayed ACK (~40 ms per call, measured with the viewer); accepted sockets inherit it.
  http.set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
    setsockopt(sock, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof(yes));
  });
  http.set_pre_routing_handler(RefuseUnsafe);
  // Idle or trickling connections must not hold the workers (health checks and scrapes share
  // them): short read / keep-alive timeouts.
  http.set_read_timeout(10, 0);
  http.set_write_timeout(10, 0);
  http.set_keep_alive_timeout(2);
  http.set_keep_alive_max_count(100);
  http.set_logger([this](const httplib::Request&, const httplib::Response& res) {
    if (metrics_ != nullptr) metrics_->HttpAnswered(res.status);
  });
  const size_t max_body = options_.max_body_bytes;
  http.set_error_handler([max_body](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    if (res.status == 413 &&
        absl::StartsWith(req.get_header_value("Content-Type"), "application/x-www-form")) {
      // cpp-httplib caps form bodies at 8 KiB whatever the limit (curl -d sends this type).
      res.status = 415;
      res.set_content(ErrorJson(grpc::StatusCode::INVALID_ARGUMENT,
                                "the body is sent as a form (Content-Type: "
                                "application/x-www-form-urlencoded): send it as "
                                "Content-Type: application/json"),
                      kJson);
    } else if (res.status == 413) {
      SetError(
          res, grpc::StatusCode::RESOURCE_EXHAUSTED,
          absl::StrCat("the request body (Content-Length ",
                       Echo(req.get_header_value("Content-Length")),
                       ") is larger than the server's --max_message_mb (", max_body, " bytes)"));
    } else if (res.status == 404) {
      SetError(res, grpc::StatusCode::NOT_FOUND,
               absl::StrCat(Echo(req.path), " is not served here"));
    }
  });
  http.Get("/metrics", [this](const httplib::Request&, httplib::Response& res) {
    if (metrics_ == nullptr) {
      SetError(res, grpc::StatusCode::UNIMPLEMENTED, "metrics are off");
      return;
    }
    res.set_content(metrics_->Scrape(), "text/plain; version=0.0.4; charset=utf-8");
  });
  http.Get("/healthz", [this](const httplib::Request&, httplib::Response& res) {
    const bool serving = !serving_ || serving_();
    res.status = serving ? 200 : 503;
    res.set_content(serving ? "SERVING\n" : "NOT_SERVING\n", "text/plain");
  });
  http.Get(R"(/v1/([^/]+))", [](const httplib::Request& req, httplib::Response& res) {
    res.status = 405;
    res.set_header("Allow", "POST");
    res.set_content(ErrorJson(grpc::StatusCode::UNIMPLEMENTED,
                              absl::StrCat("GET ", Echo(req.path),
                                           ": the JSON API takes POST with the request as JSON")),
                    kJson);
  });
  http.Post(R"(/v1/([^/]+))",
            [this](const httplib::Request& req, httplib::Response& res) { Call(req, res); });
  if (!options_.static_dir.empty()) http.set_mount_point("/", options_.static_dir);
}

grpc::Status HttpGateway::Forward(const httplib::Request& req, const std::string& name,
                                  const std::string& bytes, absl::Duration timeout,
                                  std::string* answer, httplib::Response& res) {
  grpc::Slice slice(bytes);
  grpc::ByteBuffer request_buffer(&slice, 1);
  grpc::ByteBuffer response_buffer;
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() +
                   std::chrono::duration_cast<std::chrono::system_clock::duration>(
                       absl::ToChronoNanoseconds(timeout)));
  for (const char* key : {kRequestIdKey, kTraceparentKey}) {
    if (req.has_header(key)) ctx.AddMetadata(key, req.get_header_value(key));
  }
  ctx.AddMetadata(kForwardedForKey, absl::StrCat("http:", req.remote_addr, ":", req.remote_port));
  ctx.AddMetadata(kGatewayTokenKey, GatewayToken());
  std::promise<grpc::Status> done;
  grpc::GenericStub stub(channel_);
  stub.UnaryCall(&ctx, absl::StrCat("/", kService, "/", name), grpc::StubOptions(), &request_buffer,
                 &response_buffer, [&done](grpc::Status s) { done.set_value(std::move(s)); });
  grpc::Status status = done.get_future().get();
  const auto& server_md = ctx.GetServerInitialMetadata();
  if (auto it = server_md.find(kRequestIdKey); it != server_md.end()) {
    res.set_header(kRequestIdKey, std::string(it->second.data(), it->second.size()));
  }
  if (!status.ok()) return status;
  std::vector<grpc::Slice> slices;
  if (!response_buffer.Dump(&slices).ok()) {
    return grpc::Status(grpc::StatusCode::INTERNAL, name + ": the answer could not be read");
  }
  for (const grpc::Slice& s : slices) {
    answer->append(reinterpret_cast<const char*>(s.begin()), s.size());
  }
  return grpc::Status::OK;
}

void HttpGateway::Call(const httplib::Request& req, httplib::Response& res) {
  // gRPC metadata values are printable ASCII; anything else would abort the process inside
  // gRPC when forwarded (not merely fail the call), so it is refused here, naming the header.
  for (const char* key : {kRequestIdKey, kTraceparentKey}) {
    if (!req.has_header(key)) continue;
    const std::string value = req.get_header_value(key);
    const bool printable =
        value.size() <= 512 &&
        std::all_of(value.begin(), value.end(), [](char c) { return c >= 0x20 && c <= 0x7e; });
    if (!printable) {
      SetError(res, grpc::StatusCode::INVALID_ARGUMENT,
               absl::StrCat(key, ": ", Echo(value),
                            " is not a header value gRPC can carry (printable ASCII, at most "
                            "512 bytes)"));
      return;
    }
  }
  const std::string name = req.matches[1];
  const pb::ServiceDescriptor* service =
      pb::DescriptorPool::generated_pool()->FindServiceByName(kService);
  const pb::MethodDescriptor* method =
      service == nullptr ? nullptr : service->FindMethodByName(name);
  if (method == nullptr) {
    // As gRPC answers an unknown method.
    SetError(res, grpc::StatusCode::UNIMPLEMENTED,
             absl::StrCat("/v1/", Echo(name), ": ", kService, " has no such method"));
    return;
  }
  if (method->client_streaming() || method->server_streaming()) {
    SetError(res, grpc::StatusCode::UNIMPLEMENTED,
             absl::StrCat(name,
                          " is a stream: call it over gRPC (the HTTP/JSON interface "
                          "serves the unary RPCs)"));
    return;
  }
  absl::StatusOr<absl::Duration> timeout =
      TimeoutOf(req, options_.default_timeout, options_.max_timeout);
  if (!timeout.ok()) {
    SetError(res, grpc::StatusCode::INVALID_ARGUMENT, timeout.status().message());
    return;
  }
  const pb::Message* prototype =
      pb::MessageFactory::generated_factory()->GetPrototype(method->input_type());
  std::unique_ptr<pb::Message> request(prototype->New());
  if (!req.body.empty()) {
    pb::util::JsonParseOptions parse;
    parse.ignore_unknown_fields = false;
    const pb::util::Status parsed = pb::util::JsonStringToMessage(req.body, request.get(), parse);
    if (!parsed.ok()) {
      SetError(res, grpc::StatusCode::INVALID_ARGUMENT,
               absl::StrCat(name, ": the request is not a ", method->input_type()->full_name(),
                            " in protobuf JSON: ", Echo(std::string(parsed.message()))));
      return;
    }
  }
  std::string bytes;
  request->SerializeToString(&bytes);
  std::string answer;
  const grpc::Status status = Forward(req, name, bytes, *timeout, &answer, res);
  if (!status.ok()) {
    SetError(res, status.error_code(), status.error_message());
    return;
  }
  std::unique_ptr<pb::Message> response(
      pb::MessageFactory::generated_factory()->GetPrototype(method->output_type())->New());
  if (!response->ParseFromString(answer)) {
    SetError(res, grpc::StatusCode::INTERNAL, absl::StrCat(name, ": the answer did not parse"));
    return;
  }
  pb::util::JsonPrintOptions print;
  print.always_print_primitive_fields = true;
  print.preserve_proto_field_names = true;
  std::string json;
  if (!pb::util::MessageToJsonString(*response, &json, print).ok()) {
    SetError(res, grpc::StatusCode::INTERNAL,
             absl::StrCat(name, ": the answer could not be written as JSON"));
    return;
  }
  res.set_content(json, kJson);
}

absl::StatusOr<int> HttpGateway::Start() {
  if (!options_.static_dir.empty()) {
    struct stat st {};
    if (stat(options_.static_dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
      return absl::NotFoundError(
          absl::StrCat("--http_static_dir=", Echo(options_.static_dir), " is not a directory"));
    }
  }
  Route();
  int port = options_.port;
  if (port == 0) {
    port = http_->bind_to_any_port(options_.host);
  } else if (!http_->bind_to_port(options_.host, port)) {
    port = -1;
  }
  if (port <= 0) {
    return absl::UnavailableError(absl::StrCat("--http_listen: cannot listen on ", options_.host,
                                               ":", options_.port, " (address in use?)"));
  }
  thread_ = std::thread([this] { http_->listen_after_bind(); });
  // stop() is a no-op until the listening loop runs: a Stop() right after Start() (the server
  // failing at start-up) would otherwise wait for the thread forever. Bounded: 10 s.
  for (int i = 0; i < 10000 && !http_->is_running(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return port;
}

void HttpGateway::Stop() {
  if (http_ != nullptr) http_->stop();
  if (thread_.joinable()) thread_.join();
}

}  // namespace kin::server
