// SPDX-License-Identifier: Apache-2.0
// File: server/call_interceptor.cc

#include "server/call_interceptor.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>
#include <grpcpp/grpcpp.h>

#include <random>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "server/log.h"

namespace kin::server {
namespace {

using grpc::experimental::InterceptionHookPoints;

bool IsLowerHex(absl::string_view s) {
  for (const char c : s) {
    if (!absl::ascii_isdigit(c) && (c < 'a' || c > 'f')) return false;
  }
  return true;
}

std::string RandomHex128() {
  thread_local std::mt19937_64 rng(std::random_device{}());
  return absl::StrFormat("%016x%016x", rng(), rng());
}

const char* TypeName(grpc::experimental::ServerRpcInfo::Type type) {
  switch (type) {
    case grpc::experimental::ServerRpcInfo::Type::UNARY: return "unary";
    case grpc::experimental::ServerRpcInfo::Type::CLIENT_STREAMING: return "client_stream";
    case grpc::experimental::ServerRpcInfo::Type::SERVER_STREAMING: return "server_stream";
    case grpc::experimental::ServerRpcInfo::Type::BIDI_STREAMING: return "bidi_stream";
  }
  return "unknown";
}

// The log level of a finished call: errors of the server's own making are "error", refusals
// of a request "warning", the rest "info".
const char* LevelOf(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK: return "info";
    case grpc::StatusCode::UNKNOWN:
    case grpc::StatusCode::INTERNAL:
    case grpc::StatusCode::DATA_LOSS: return "error";
    default: return "warning";
  }
}

std::string Metadata(const std::multimap<grpc::string_ref, grpc::string_ref>& md,
                     absl::string_view key) {
  auto it = md.find(grpc::string_ref(key.data(), key.size()));
  return it == md.end() ? "" : std::string(it->second.data(), it->second.size());
}

// At most 128 bytes of a caller's text in a log field (a skeleton id is 64), its length named.
std::string Bounded(const std::string& text) {
  constexpr size_t kMax = 128;
  if (text.size() <= kMax) return text;
  return absl::StrCat(text.substr(0, kMax), "... (", text.size(), " bytes)");
}

class CallObserver final : public grpc::experimental::Interceptor {
 public:
  CallObserver(grpc::experimental::ServerRpcInfo* info, ServiceMetrics* metrics, CallLogOptions log)
      : info_(info), metrics_(metrics), log_(log), start_(absl::Now()) {
    if (metrics_ != nullptr) metrics_->CallStarted(info_->method(), TypeName(info_->type()));
  }

  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(InterceptionHookPoints::POST_RECV_INITIAL_METADATA)) {
      const auto* md = methods->GetRecvInitialMetadata();
      if (md != nullptr) {
        request_id_ = RequestIdFrom(Metadata(*md, kRequestIdKey));
        trace_id_ = TraceIdOf(Metadata(*md, kTraceparentKey));
        forwarded_for_ = Metadata(*md, kForwardedForKey);
        from_gateway_ = Metadata(*md, kGatewayTokenKey) == GatewayToken();
      }
    }
    if (methods->QueryInterceptionHookPoint(InterceptionHookPoints::PRE_SEND_INITIAL_METADATA)) {
      if (request_id_.empty()) request_id_ = RequestIdFrom("");
      auto* md = methods->GetSendInitialMetadata();
      if (md != nullptr) md->emplace(kRequestIdKey, request_id_);
    }
    if (methods->QueryInterceptionHookPoint(InterceptionHookPoints::PRE_SEND_STATUS)) {
      auto* trailers = methods->GetSendTrailingMetadata();
      if (trailers != nullptr) {
        auto it = trailers->find(kSkeletonIdTrailer);
        if (it != trailers->end()) {
          skeleton_id_ = std::move(it->second);
          trailers->erase(it);
        }
      }
      Finished(methods->GetSendStatus());
    }
    methods->Proceed();
  }

 private:
  void Finished(const grpc::Status& status) {
    const absl::Duration latency = absl::Now() - start_;
    if (metrics_ != nullptr) {
      metrics_->CallHandled(info_->method(), TypeName(info_->type()),
                            static_cast<int>(status.error_code()), latency);
    }
    if (!log_.json) return;
    if (request_id_.empty()) request_id_ = RequestIdFrom("");
    JsonLine line(LevelOf(status.error_code()));
    absl::string_view rpc = info_->method();
    if (!rpc.empty() && rpc.front() == '/') rpc.remove_prefix(1);
    line.Str("rpc", rpc)
        .Str("code", CodeName(status.error_code()))
        .Num("latency_ms", absl::ToDoubleMilliseconds(latency))
        .Str("request_id", request_id_);
    // The gateway's x-forwarded-for names the HTTP client; from anyone else it is only a claim.
    const std::string peer = info_->server_context()->peer();
    if (!forwarded_for_.empty() && from_gateway_) {
      line.Str("peer", forwarded_for_);
    } else {
      line.Str("peer", peer);
      if (!forwarded_for_.empty()) line.Str("forwarded_for", Bounded(forwarded_for_));
    }
    if (!skeleton_id_.empty()) line.Str("skeleton_id", Bounded(skeleton_id_));
    if (!trace_id_.empty()) line.Str("trace_id", trace_id_);
    if (!status.ok()) line.Str("msg", status.error_message());
    line.Write();
  }

  static std::string CodeName(grpc::StatusCode code) {
    return absl::StatusCodeToString(static_cast<absl::StatusCode>(code));
  }

  grpc::experimental::ServerRpcInfo* const info_;
  ServiceMetrics* const metrics_;
  const CallLogOptions log_;
  const absl::Time start_;
  std::string skeleton_id_;
  std::string request_id_;
  std::string trace_id_;
  std::string forwarded_for_;
  bool from_gateway_ = false;
};

}  // namespace

std::string TraceIdOf(absl::string_view traceparent) {
  const std::vector<absl::string_view> parts = absl::StrSplit(traceparent, '-');
  if (parts.size() < 4 || parts[0].size() != 2 || parts[1].size() != 32 || parts[2].size() != 16 ||
      parts[3].size() != 2 || !IsLowerHex(parts[0]) || !IsLowerHex(parts[1]) ||
      !IsLowerHex(parts[2]) || !IsLowerHex(parts[3]) || parts[0] == "ff" ||
      parts[1] == std::string(32, '0')) {
    return "";
  }
  return std::string(parts[1]);
}

std::string SkeletonIdIn(const google::protobuf::Message& m, int depth) {
  const google::protobuf::Reflection* reflection = m.GetReflection();
  std::vector<const google::protobuf::FieldDescriptor*> fields;
  reflection->ListFields(m, &fields);
  for (const google::protobuf::FieldDescriptor* f : fields) {
    if (f->name() == "skeleton_id" && !f->is_repeated() &&
        f->type() == google::protobuf::FieldDescriptor::TYPE_STRING) {
      std::string id = reflection->GetString(m, f);
      if (!id.empty()) return id;
    }
  }
  if (depth == 0) return "";
  for (const google::protobuf::FieldDescriptor* f : fields) {
    if (f->type() == google::protobuf::FieldDescriptor::TYPE_MESSAGE && !f->is_repeated()) {
      std::string id = SkeletonIdIn(reflection->GetMessage(m, f), depth - 1);
      if (!id.empty()) return id;
    }
  }
  return "";
}

const std::string& GatewayToken() {
  static const std::string* const token = new std::string(RandomHex128());
  return *token;
}

std::string RequestIdFrom(absl::string_view given) {
  bool ok = !given.empty() && given.size() <= 128;
  for (const char c : given) {
    if (c <= ' ' || c > '~') ok = false;
  }
  return ok ? std::string(given) : RandomHex128();
}

grpc::experimental::Interceptor* CallObserverFactory::CreateServerInterceptor(
    grpc::experimental::ServerRpcInfo* info) {
  return new CallObserver(info, metrics_, log_);
}

}  // namespace kin::server
