// SPDX-License-Identifier: Apache-2.0
// File: tests/integration/http_test.cc
//
// The HTTP port of the real server (--http_listen): /metrics counts what gRPC calls did (by
// method and code, latency histogram), POST /v1/<Method> answers the same as gRPC (FK against
// the closed form, errors with the gRPC code's HTTP status and a JSON body), and
// --log_format=json writes one JSON object per line carrying the caller's x-request-id,
// traceparent and the call's skeleton; --channelz serves grpc.channelz.v1 (and only then).

#include <google/protobuf/unknown_field_set.h>
#include <google/protobuf/util/json_util.h>
#include <grpcpp/generic/generic_stub.h>
#include <gtest/gtest.h>
#include <httplib.h>

#include <cmath>
#include <csignal>
#include <future>
#include <map>
#include <string>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "kinematics/client.h"
#include "tests/support/files.h"
#include "tests/support/server_process.h"

namespace kin {
namespace {

namespace v1 = ::kinematics::v1;
using testing::ServerProcess;

// A server with its HTTP port on a free loopback port.
std::unique_ptr<ServerProcess> HttpServer(std::vector<std::string> flags) {
  testing::ServerOptions options = testing::WithFlags(std::move(flags));
  options.http = true;
  return std::make_unique<ServerProcess>(options);
}

// ParseFlatJsonObject: a JSON object whose values are strings or numbers (a log line) into
// `out` (strings unescaped, numbers as written); false for anything else. Written here rather
// than parsed into google.protobuf.Struct: libprotobuf's Struct, compiled without
// ThreadSanitizer, crashed when its map was read from this test's TSan build.
bool ParseFlatJsonObject(absl::string_view s, std::map<std::string, std::string>* out) {
  size_t i = 0;
  const auto skip_space = [&] {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
  };
  const auto read_string = [&](std::string* value) {
    if (i >= s.size() || s[i] != '"') return false;
    for (++i; i < s.size(); ++i) {
      const char c = s[i];
      if (c == '"') {
        ++i;
        return true;
      }
      if (static_cast<unsigned char>(c) < 0x20) return false;
      if (c != '\\') {
        value->push_back(c);
        continue;
      }
      if (++i >= s.size()) return false;
      switch (s[i]) {
        case '"':
        case '\\':
        case '/': value->push_back(s[i]); break;
        case 'n': value->push_back('\n'); break;
        case 't': value->push_back('\t'); break;
        case 'r': value->push_back('\r'); break;
        case 'b': value->push_back('\b'); break;
        case 'f': value->push_back('\f'); break;
        case 'u': {
          uint32_t code = 0;
          if (i + 4 >= s.size()) return false;
          for (int k = 1; k <= 4; ++k) {
            const char h = s[i + k];
            if (!absl::ascii_isxdigit(h)) return false;
            code =
                code * 16 + (absl::ascii_isdigit(h) ? h - '0' : absl::ascii_tolower(h) - 'a' + 10);
          }
          i += 4;
          if (code >= 0x80) return false;  // the log escapes only control characters this way
          value->push_back(static_cast<char>(code));
          break;
        }
        default: return false;
      }
    }
    return false;
  };
  skip_space();
  if (i >= s.size() || s[i++] != '{') return false;
  for (bool first = true;; first = false) {
    skip_space();
    if (i < s.size() && s[i] == '}' && first) {
      ++i;
      skip_space();
      return i == s.size();
    }
    std::string key, value;
    if (!read_string(&key)) return false;
    skip_space();
    if (i >= s.size() || s[i++] != ':') return false;
    skip_space();
    if (i < s.size() && s[i] == '"') {
      if (!read_string(&value)) return false;
    } else {
      const size_t start = i;
      while (i < s.size() && (absl::ascii_isdigit(s[i]) || s[i] == '-' || s[i] == '+' ||
                              s[i] == '.' || s[i] == 'e' || s[i] == 'E')) {
        ++i;
      }
      double number;
      value = std::string(s.substr(start, i - start));
      if (!absl::SimpleAtod(value, &number)) return false;
    }
    if (!out->emplace(std::move(key), std::move(value)).second) return false;  // no duplicates
    skip_space();
    if (i < s.size() && s[i] == ',') {
      ++i;
      continue;
    }
    if (i < s.size() && s[i] == '}') {
      ++i;
      skip_space();
      return i == s.size();
    }
    return false;
  }
}

constexpr char kTwoLink[] =
    R"({"urdf": "<robot name='h'><link name='b'/><link name='u'/><link name='t'/><joint name='j1' type='continuous'><parent link='b'/><child link='u'/><axis xyz='0 0 1'/></joint><joint name='j2' type='fixed'><parent link='u'/><child link='t'/><origin xyz='0.7 0 0'/></joint></robot>"})";

TEST(HttpTest, MetricsCountGrpcCallsByMethodAndCode) {
  auto s = HttpServer({"--preload_samples=false"});
  ASSERT_TRUE(s->ok()) << s->log();
  ASSERT_GT(s->http_port(), 0) << s->log();
  client::KinematicsClient client(s->address());
  v1::SkeletonSource source;
  source.set_urdf(testing::ReadFileOrEmpty(KIN_SAMPLES_DIR "/planar_2link.urdf"));
  absl::StatusOr<v1::RegisterSkeletonResponse> reg = client.Register(source);
  ASSERT_TRUE(reg.ok()) << reg.status();
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(client.ForwardKinematics(reg->info().skeleton_id(), {0.1, 0.2}).ok());
  }
  EXPECT_EQ(client.ForwardKinematics(reg->info().skeleton_id(), {0.1, 0.2, 0.3}).status().code(),
            absl::StatusCode::kInvalidArgument);

  httplib::Client http("127.0.0.1", s->http_port());
  httplib::Result r = http.Get("/metrics");
  ASSERT_TRUE(r) << "no answer from /metrics";
  ASSERT_EQ(r->status, 200);
  const std::string labels =
      "grpc_code=\"%s\",grpc_method=\"ForwardKinematics\",grpc_service=\"kinematics.v1."
      "Kinematics\","
      "grpc_type=\"unary\"";
  const auto handled = [&](const char* code) {
    std::string l = labels;
    l.replace(l.find("%s"), 2, code);
    return testing::PrometheusSample(r->body, absl::StrCat("grpc_server_handled_total{", l, "}"));
  };
  EXPECT_EQ(handled("OK"), 3) << r->body;
  EXPECT_EQ(handled("INVALID_ARGUMENT"), 1) << r->body;
  EXPECT_EQ(testing::PrometheusSample(
                r->body,
                "grpc_server_handling_seconds_count{grpc_method=\"ForwardKinematics\","
                "grpc_service=\"kinematics.v1.Kinematics\",grpc_type=\"unary\"}"),
            4)
      << r->body;
  EXPECT_EQ(testing::PrometheusSample(r->body, "kin_cache_skeletons"), 1) << r->body;
  EXPECT_GT(testing::PrometheusSample(r->body, "kin_process_resident_memory_bytes"), 1e6)
      << r->body;
  EXPECT_TRUE(absl::StrContains(r->body, "kin_build_info{version=\"")) << r->body;
}

TEST(HttpTest, JsonApiAnswersAsGrpcWithHttpStatusesForErrors) {
  auto s = HttpServer({"--preload_samples=false"});
  ASSERT_TRUE(s->ok()) << s->log();
  httplib::Client http("127.0.0.1", s->http_port());
  httplib::Result reg = http.Post("/v1/RegisterSkeleton",
                                  absl::StrCat("{\"source\": ", kTwoLink, "}"), "application/json");
  ASSERT_TRUE(reg);
  ASSERT_EQ(reg->status, 200) << reg->body;
  v1::RegisterSkeletonResponse registered;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(reg->body, &registered).ok())
      << reg->body;
  const std::string id = registered.info().skeleton_id();
  ASSERT_EQ(id.size(), 64u) << reg->body;

  const double q = 0.6;
  httplib::Result fk =
      http.Post("/v1/ForwardKinematics",
                absl::StrCat("{\"skeleton_id\": \"", id, "\", \"configurations\": [", q,
                             "], \"frames\": [\"t\"]}"),
                "application/json");
  ASSERT_TRUE(fk);
  ASSERT_EQ(fk->status, 200) << fk->body;
  v1::ForwardKinematicsResponse poses;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(fk->body, &poses).ok()) << fk->body;
  ASSERT_GE(poses.poses_size(), 3);
  EXPECT_NEAR(poses.poses(0), 0.7 * std::cos(q), 1e-12);
  EXPECT_NEAR(poses.poses(1), 0.7 * std::sin(q), 1e-12);
  EXPECT_TRUE(fk->has_header("x-request-id"));

  // A configuration value that is not finite: INVALID_ARGUMENT (from the handler) -> 400 with
  // the gRPC code in the body.
  httplib::Result bad =
      http.Post("/v1/ForwardKinematics",
                absl::StrCat("{\"skeleton_id\": \"", id, "\", \"configurations\": [\"NaN\"]}"),
                "application/json");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  EXPECT_TRUE(absl::StrContains(bad->body, "\"code\":3")) << bad->body;
  // Unknown id: 404; unknown field: 400 naming it; unknown method and a stream: 501.
  httplib::Result missing =
      http.Post("/v1/GetSkeleton", "{\"skeleton_id\": \"00\"}", "application/json");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404) << missing->body;
  httplib::Result unknown_field =
      http.Post("/v1/GetSkeleton", "{\"skeletonn\": 1}", "application/json");
  ASSERT_TRUE(unknown_field);
  EXPECT_EQ(unknown_field->status, 400);
  EXPECT_TRUE(absl::StrContains(unknown_field->body, "skeletonn")) << unknown_field->body;
  httplib::Result no_method = http.Post("/v1/Teleport", "{}", "application/json");
  ASSERT_TRUE(no_method);
  EXPECT_EQ(no_method->status, 501);  // UNIMPLEMENTED, as over gRPC
  EXPECT_TRUE(absl::StrContains(no_method->body, "\"code\":12")) << no_method->body;
  httplib::Result stream = http.Post("/v1/IkSession", "{}", "application/json");
  ASSERT_TRUE(stream);
  EXPECT_EQ(stream->status, 501);
  // A timeout that does not parse: 400 naming it.
  httplib::Result timeout = http.Post("/v1/GetServerInfo?timeout=soon", "{}", "application/json");
  ASSERT_TRUE(timeout);
  EXPECT_EQ(timeout->status, 400);
  EXPECT_TRUE(absl::StrContains(timeout->body, "timeout='soon'")) << timeout->body;
  httplib::Result health = http.Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
}

TEST(HttpTest, JsonLogsOneObjectPerLineWithRequestIdAndTraceId) {
  auto s = HttpServer({"--preload_samples=false", "--log_format=json"});
  ASSERT_TRUE(s->ok()) << s->log();
  httplib::Client http("127.0.0.1", s->http_port());
  httplib::Headers headers = {
      {"x-request-id", "req-42"},
      {"traceparent", "00-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01"}};
  httplib::Result info = http.Post("/v1/GetServerInfo", headers, "{}", "application/json");
  ASSERT_TRUE(info);
  ASSERT_EQ(info->status, 200) << info->body;
  EXPECT_EQ(info->get_header_value("x-request-id"), "req-42");
  // The skeleton a call was about: from the answer (RegisterSkeleton), the request (an FK, an
  // unknown id refused).
  httplib::Result reg = http.Post("/v1/RegisterSkeleton",
                                  absl::StrCat("{\"source\": ", kTwoLink, "}"), "application/json");
  ASSERT_TRUE(reg);
  ASSERT_EQ(reg->status, 200) << reg->body;
  v1::RegisterSkeletonResponse registered;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(reg->body, &registered).ok());
  const std::string id = registered.info().skeleton_id();
  httplib::Result fk =
      http.Post("/v1/ForwardKinematics",
                absl::StrCat("{\"skeleton_id\": \"", id, "\", \"configurations\": [0.3]}"),
                "application/json");
  ASSERT_TRUE(fk);
  ASSERT_EQ(fk->status, 200) << fk->body;
  {
    // The service's note to the access log never reaches a gRPC caller.
    auto stub = v1::Kinematics::NewStub(
        grpc::CreateChannel(s->address(), grpc::InsecureChannelCredentials()));
    grpc::ClientContext ctx;
    v1::GetSkeletonRequest req;
    req.set_skeleton_id(id);
    v1::GetSkeletonResponse resp;
    ASSERT_TRUE(stub->GetSkeleton(&ctx, req, &resp).ok());
    EXPECT_EQ(ctx.GetServerTrailingMetadata().count("kin-internal-skeleton-id"), 0u);
  }
  httplib::Result unknown =
      http.Post("/v1/GetSkeleton", "{\"skeleton_id\": \"00ff\"}", "application/json");
  ASSERT_TRUE(unknown);
  EXPECT_EQ(unknown->status, 404) << unknown->body;
  s->Stop();
  std::map<std::string, std::string> skeleton_of;  // rpc -> skeleton_id of its log line
  bool found = false;
  for (absl::string_view line : absl::StrSplit(s->log(), '\n', absl::SkipEmpty())) {
    std::map<std::string, std::string> f;
    ASSERT_TRUE(ParseFlatJsonObject(line, &f)) << "not a flat JSON object: " << line;
    ASSERT_TRUE(f.count("time") && f.count("level")) << line;
    if (f.count("rpc") && f.at("rpc") == "kinematics.v1.Kinematics/GetServerInfo") {
      found = true;
      EXPECT_EQ(f.at("code"), "OK") << line;
      EXPECT_EQ(f.at("request_id"), "req-42") << line;
      EXPECT_EQ(f.at("trace_id"), "4bf92f3577b34da6a3ce929d0e0e4736") << line;
      EXPECT_TRUE(absl::StartsWith(f.at("peer"), "http:127.0.0.1:")) << line;
      double latency_ms = -1;
      EXPECT_TRUE(absl::SimpleAtod(f.at("latency_ms"), &latency_ms) && latency_ms >= 0) << line;
      EXPECT_EQ(f.count("skeleton_id"), 0) << line;  // a call about no skeleton names none
    }
    if (f.count("rpc") && f.count("skeleton_id")) skeleton_of[f.at("rpc")] = f.at("skeleton_id");
  }
  EXPECT_TRUE(found) << s->log();
  EXPECT_EQ(skeleton_of["kinematics.v1.Kinematics/RegisterSkeleton"], id) << s->log();
  EXPECT_EQ(skeleton_of["kinematics.v1.Kinematics/ForwardKinematics"], id) << s->log();
  EXPECT_EQ(skeleton_of["kinematics.v1.Kinematics/GetSkeleton"], "00ff") << s->log();
}

}  // namespace
}  // namespace kin

namespace kin {
namespace {

// The length-delimited / varint fields numbered `number` of a wire-format message, decoded
// without its schema (channelz's .proto is not in Debian's gRPC headers). Copies: an
// UnknownField's bytes belong to its set.
template <typename Value, typename Get>
std::vector<Value> FieldsOf(const std::string& bytes, int number,
                            google::protobuf::UnknownField::Type type, Get get) {
  google::protobuf::UnknownFieldSet set;
  std::vector<Value> out;
  if (!set.ParseFromString(bytes)) return out;
  for (int i = 0; i < set.field_count(); ++i) {
    const google::protobuf::UnknownField& f = set.field(i);
    if (f.number() == number && f.type() == type) out.push_back(get(f));
  }
  return out;
}
std::vector<std::string> BytesFields(const std::string& bytes, int number) {
  return FieldsOf<std::string>(bytes, number, google::protobuf::UnknownField::TYPE_LENGTH_DELIMITED,
                               [](const auto& f) { return f.length_delimited(); });
}
std::vector<uint64_t> VarintFields(const std::string& bytes, int number) {
  return FieldsOf<uint64_t>(bytes, number, google::protobuf::UnknownField::TYPE_VARINT,
                            [](const auto& f) { return f.varint(); });
}

// grpc.channelz.v1.Channelz/GetServers with an empty request, through a generic stub.
grpc::Status GetServers(const std::string& address, std::string* answer) {
  grpc::GenericStub stub(grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
  grpc::ClientContext ctx;
  ctx.set_deadline(testing::DeadlineIn(absl::Seconds(10)));
  grpc::ByteBuffer request, response;
  grpc::Slice empty("");
  request = grpc::ByteBuffer(&empty, 1);
  std::promise<grpc::Status> done;
  stub.UnaryCall(&ctx, "/grpc.channelz.v1.Channelz/GetServers", grpc::StubOptions(), &request,
                 &response, [&done](grpc::Status s) { done.set_value(std::move(s)); });
  grpc::Status status = done.get_future().get();
  std::vector<grpc::Slice> slices;
  if (status.ok() && response.Dump(&slices).ok()) {
    for (const grpc::Slice& s : slices) {
      answer->append(reinterpret_cast<const char*>(s.begin()), s.size());
    }
  }
  return status;
}

TEST(ChannelzTest, ServedOnlyBehindItsFlagAndCountsCalls) {
  {
    ServerProcess plain({"--preload_samples=false"});
    ASSERT_TRUE(plain.ok()) << plain.log();
    std::string answer;
    EXPECT_EQ(GetServers(plain.address(), &answer).error_code(), grpc::StatusCode::UNIMPLEMENTED);
  }
  ServerProcess server({"--preload_samples=false", "--channelz"});
  ASSERT_TRUE(server.ok()) << server.log();
  client::KinematicsClient client(server.address());
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(client.Health().ok());
  std::string answer;
  ASSERT_TRUE(GetServers(server.address(), &answer).ok());
  // GetServersResponse.server (1) -> Server.data (2) -> ServerData.calls_started (2).
  const std::vector<std::string> servers = BytesFields(answer, 1);
  ASSERT_EQ(servers.size(), 1u) << "one gRPC server in the process";
  const std::vector<std::string> data = BytesFields(servers[0], 2);
  ASSERT_EQ(data.size(), 1u);
  const std::vector<uint64_t> started = VarintFields(data[0], 2);
  ASSERT_EQ(started.size(), 1u);
  // The start-up probe's health checks, these three, and GetServers itself at least.
  EXPECT_GE(started[0], 4u);
}

}  // namespace
}  // namespace kin

namespace kin {
namespace {

// What a hostile HTTP or gRPC client can send: refused with a code naming the part, the server
// alive after each, the metrics bounded.
TEST(HttpHostileTest, RefusedWithTheirCodesAndTheServerStaysUp) {
  // The server answers a refused body without reading it and closes: the client's write of the
  // rest may meet a closed socket (EPIPE), which must not end this test process.
  std::signal(SIGPIPE, SIG_IGN);
  auto s = HttpServer({"--preload_samples=false"});
  ASSERT_TRUE(s->ok()) << s->log();
  httplib::Client http("127.0.0.1", s->http_port());
  // Header values gRPC metadata cannot carry (used to abort the server inside gRPC).
  for (const char* value : {"a\tb", "caf\xc3\xa9"}) {
    httplib::Result r =
        http.Post("/v1/GetServerInfo", {{"x-request-id", value}}, "{}", "application/json");
    ASSERT_TRUE(r) << "no answer: the server died?";
    EXPECT_EQ(r->status, 400) << r->body;
    EXPECT_TRUE(absl::StrContains(r->body, "x-request-id")) << r->body;
  }
  httplib::Result r =
      http.Post("/v1/GetServerInfo", {{"traceparent", "00-\x01"}}, "{}", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400) << r->body;
  // Many byte ranges of a file (cpp-httplib 0.11 copies the answer per range).
  r = http.Get("/", {{"Range", "bytes=0-,0-,0-,0-"}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 416) << r->body;
  r = http.Get("/", {{"Range", "bytes=0-9"}});  // one range is served
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 206);
  EXPECT_EQ(r->body.size(), 10u);
  // A chunked body (no Content-Length: the body limit would not apply) and a compressed one.
  r = http.Post(
      "/v1/GetServerInfo",
      [](size_t offset, httplib::DataSink& sink) {
        if (offset == 0) sink.write("{}", 2);
        sink.done();
        return true;
      },
      "application/json");
  // Refused before its body is read, the connection closed: the client may meet the closed
  // socket before it reads the 411 (an HTTP race no server avoids without reading the body).
  if (r) EXPECT_EQ(r->status, 411) << r->body;
  r = http.Post("/v1/GetServerInfo", {{"Content-Encoding", "gzip"}}, "{}", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 415) << r->body;
  // Timeouts that are not positive or over the port's maximum.
  r = http.Post("/v1/GetServerInfo", {{"grpc-timeout", "0m"}}, "{}", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400) << r->body;
  r = http.Post("/v1/GetServerInfo?timeout=11m", "{}", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400) << r->body;
  EXPECT_TRUE(absl::StrContains(r->body, "maximum")) << r->body;
  // Unknown gRPC methods are counted under one "unknown" label, not one series per name.
  for (const char* method : {"/x.Y/Random1", "/x.Y/Random2", "/nonsense"}) {
    grpc::GenericStub stub(grpc::CreateChannel(s->address(), grpc::InsecureChannelCredentials()));
    grpc::ClientContext ctx;
    ctx.set_deadline(testing::DeadlineIn(absl::Seconds(10)));
    grpc::Slice empty("");
    grpc::ByteBuffer request(&empty, 1), response;
    std::promise<grpc::Status> done;
    stub.UnaryCall(&ctx, method, grpc::StubOptions(), &request, &response,
                   [&done](grpc::Status st) { done.set_value(std::move(st)); });
    EXPECT_EQ(done.get_future().get().error_code(), grpc::StatusCode::UNIMPLEMENTED) << method;
  }
  const std::string metrics = testing::HttpGetOrEmpty(s->http_port(), "/metrics");
  // None of the refused requests above became a call.
  EXPECT_EQ(testing::PrometheusSample(
                metrics,
                "grpc_server_started_total{grpc_method=\"GetServerInfo\",grpc_service=\"kinematics."
                "v1.Kinematics\",grpc_type=\"unary\"}"),
            -1)
      << metrics;
  EXPECT_FALSE(absl::StrContains(metrics, "Random1")) << metrics;
  EXPECT_FALSE(absl::StrContains(metrics, "nonsense")) << metrics;
  EXPECT_TRUE(absl::StrContains(metrics, "grpc_method=\"unknown\"")) << metrics;
  httplib::Result health = http.Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  EXPECT_EQ(s->Stop(), 0);
}

// A gRPC caller's own x-forwarded-for is logged as what it is, not as the peer.
TEST(HttpHostileTest, ForwardedForFromAGrpcCallerIsNotThePeer) {
  auto s = HttpServer({"--preload_samples=false", "--log_format=json"});
  ASSERT_TRUE(s->ok()) << s->log();
  auto stub = v1::Kinematics::NewStub(
      grpc::CreateChannel(s->address(), grpc::InsecureChannelCredentials()));
  grpc::ClientContext ctx;
  ctx.AddMetadata("x-forwarded-for", "http:10.9.8.7:1");
  v1::GetServerInfoRequest req;
  v1::GetServerInfoResponse resp;
  ASSERT_TRUE(stub->GetServerInfo(&ctx, req, &resp).ok());
  s->Stop();
  bool found = false;
  for (absl::string_view line : absl::StrSplit(s->log(), '\n', absl::SkipEmpty())) {
    std::map<std::string, std::string> f;
    ASSERT_TRUE(ParseFlatJsonObject(line, &f)) << line;
    if (f["rpc"] != "kinematics.v1.Kinematics/GetServerInfo") continue;
    found = true;
    EXPECT_TRUE(absl::StartsWith(f["peer"], "ipv4:127.0.0.1:")) << line;
    EXPECT_EQ(f["forwarded_for"], "http:10.9.8.7:1") << line;
  }
  EXPECT_TRUE(found) << s->log();
}

}  // namespace
}  // namespace kin
