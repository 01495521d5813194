// SPDX-License-Identifier: Apache-2.0
// File: server/service.cc
//
// KinematicsService, the transport: each unary RPC goes through Dispatch (draining, deadline,
// ParseRaw, inline or on the pool, UnaryCall finishing with ToGrpcStatus). The IkSession stream
// is in session_reactor.cc; the handlers are KinematicsCore's (core.h).

#include "server/service.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "kinematics/text.h"
#include "server/call_interceptor.h"
#include "server/log.h"
#include "server/status_mapping.h"
#include "server/tsan_annotations.h"

namespace kin::server {

KinematicsService::KinematicsService(SkeletonCache* cache, CpuPool* pool,
                                     const ServiceOptions& options)
    : core_(cache, options), pool_(pool) {
  core_.set_pool(pool);
  InstallParseLogHandler();
}

void KinematicsService::LogFailure(const char* method, const absl::Status& status) const {
  if (!core_.options().log_errors) return;
  LogLine(absl::StrCat("error ", method, ": ", absl::StatusCodeToString(status.code()), ": ",
                       BoundedMessage(status.message())));
}

bool KinematicsService::Pooled(bool heavy) const {
  const Offload offload = core_.options().offload;
  return offload == Offload::kAlways || (offload == Offload::kAuto && heavy);
}

absl::Status KinematicsService::Overloaded(absl::string_view method) {
  return absl::ResourceExhaustedError(absl::StrCat(
      method, ": the server's CPU queue is full (--max_queue); retry later or elsewhere"));
}

absl::Status KinematicsService::ShuttingDown() {
  return absl::UnavailableError("the server is shutting down; retry on another replica");
}

bool KinematicsService::WaitIdle(absl::Duration timeout) const {
  const absl::Time until = absl::Now() + timeout;
  while (in_flight_.load() > 0) {
    if (absl::Now() >= until) return false;
    absl::SleepFor(absl::Milliseconds(2));
  }
  return true;
}

// UnaryCall: the reactor of one unary call, owning its parsed request and its response.
template <typename Req, typename Resp>
class KinematicsService::UnaryCall final : public grpc::ServerUnaryReactor {
 public:
  UnaryCall(grpc::CallbackServerContext* ctx, Raw* raw_response, bool annotate)
      : ctx_(ctx), raw_response_(raw_response), annotate_(annotate) {}

  // Serializes the response when `status` is OK, then finishes the call.
  void Complete(absl::Status status) {
    if (annotate_) {
      std::string id = SkeletonIdIn(request, 1);
      if (id.empty() && status.ok()) id = SkeletonIdIn(response, 1);
      if (!id.empty()) ctx_->AddTrailingMetadata(kSkeletonIdTrailer, id);
    }
    if (status.ok()) status = SerializeRaw(response, raw_response_);
    HandOff(this);
    Finish(ToGrpcStatus(status));
  }
  void OnDone() override {
    TakeOver(this);
    delete this;
  }

  Req request;
  Resp response;

 private:
  grpc::CallbackServerContext* const ctx_;
  Raw* raw_response_;
  const bool annotate_;
};

namespace {
struct AlwaysHeavy {
  template <typename Req>
  bool operator()(const Req&) const {
    return true;
  }
};
struct NeverHeavy {
  template <typename Req>
  bool operator()(const Req&) const {
    return false;
  }
};
}  // namespace

template <typename Req, typename Resp, typename Heavy>
grpc::ServerUnaryReactor* KinematicsService::Dispatch(
    grpc::CallbackServerContext* ctx, const char* method, const Raw* raw, Raw* raw_response,
    absl::Status (KinematicsCore::*handler)(const Req&, Resp*, const CallContext&), Heavy heavy) {
  auto* call = new UnaryCall<Req, Resp>(ctx, raw_response, core_.options().annotate_skeleton_id);
  if (draining_.load()) {
    call->Complete(ShuttingDown());
    return call;
  }
  // A call already past its deadline (or cancelled) is not even parsed: a late batch can be
  // many megabytes.
  if (absl::Status live = MakeCallContext(ctx).Check(method); !live.ok()) {
    LogFailure(method, live);
    call->Complete(live);
    return call;
  }
  absl::Status parsed;
  if (!raw->Valid()) {
    // No request message at all (an empty message is a valid, zero-length buffer): the client
    // cancelled or reset the stream before its request arrived. The cancellation may not have
    // reached the context yet, so this is not left to ctx->IsCancelled().
    parsed = absl::CancelledError(absl::StrCat(
        method, ": the call was cancelled before its request arrived (no request message)"));
  } else {
    parsed = ParseRaw(*raw, absl::StrCat(method, ": the request"), &call->request);
    if (!parsed.ok() && ctx->IsCancelled()) {
      parsed = absl::CancelledError(absl::StrCat(method, ": the call was cancelled"));
    }
  }
  if (!parsed.ok()) {
    LogFailure(method, parsed);
    call->Complete(parsed);
    return call;
  }
  ++in_flight_;
  const bool pooled = Pooled(heavy(call->request));
  const absl::Time queued_at = pooled ? absl::Now() : absl::InfinitePast();
  const bool queued = Run(pooled, [this, ctx, call, method, handler, pooled, queued_at]() {
    if (pooled) core_.ObserveSchedulingDelay(absl::Now() - queued_at);
    const CallContext cc = MakeCallContext(ctx);
    absl::Status status = cc.Check(method);
    if (status.ok()) status = (core_.*handler)(call->request, &call->response, cc);
    if (!status.ok()) LogFailure(method, status);
    call->Complete(status);
    if (cc.ik_stop != absl::InfinitePast()) core_.ObserveIkOvershoot(absl::Now() - cc.ik_stop);
    --in_flight_;
  });
  if (!queued) {
    const absl::Status status = Overloaded(method);
    LogFailure(method, status);
    call->Complete(status);
    --in_flight_;
  }
  return call;
}

grpc::ServerUnaryReactor* KinematicsService::RegisterSkeleton(grpc::CallbackServerContext* ctx,
                                                              const Raw* req, Raw* resp) {
  return Dispatch(ctx, "RegisterSkeleton", req, resp, &KinematicsCore::RegisterSkeleton,
                  AlwaysHeavy());
}

grpc::ServerUnaryReactor* KinematicsService::GetSkeleton(grpc::CallbackServerContext* ctx,
                                                         const Raw* req, Raw* resp) {
  return Dispatch(ctx, "GetSkeleton", req, resp, &KinematicsCore::GetSkeleton, NeverHeavy());
}

grpc::ServerUnaryReactor* KinematicsService::ForwardKinematics(grpc::CallbackServerContext* ctx,
                                                               const Raw* req, Raw* resp) {
  const int inline_max = core_.options().inline_max_values;
  return Dispatch(ctx, "ForwardKinematics", req, resp, &KinematicsCore::ForwardKinematics,
                  [inline_max](const v1::ForwardKinematicsRequest& r) {
                    return r.has_inline_skeleton() || r.configurations_size() > inline_max;
                  });
}

grpc::ServerUnaryReactor* KinematicsService::ComputeJacobian(grpc::CallbackServerContext* ctx,
                                                             const Raw* req, Raw* resp) {
  return Dispatch(ctx, "ComputeJacobian", req, resp, &KinematicsCore::ComputeJacobian,
                  [](const v1::ComputeJacobianRequest& r) { return r.has_inline_skeleton(); });
}

grpc::ServerUnaryReactor* KinematicsService::SolveIk(grpc::CallbackServerContext* ctx,
                                                     const Raw* req, Raw* resp) {
  return Dispatch(ctx, "SolveIk", req, resp, &KinematicsCore::SolveIk, AlwaysHeavy());
}

grpc::ServerUnaryReactor* KinematicsService::DescribeChain(grpc::CallbackServerContext* ctx,
                                                           const Raw* req, Raw* resp) {
  // Reading a chain's geometry costs microseconds: inline, unless the skeleton comes inline.
  return Dispatch(ctx, "DescribeChain", req, resp, &KinematicsCore::DescribeChain,
                  [](const v1::DescribeChainRequest& r) { return r.has_inline_skeleton(); });
}

grpc::ServerUnaryReactor* KinematicsService::Interpolate(grpc::CallbackServerContext* ctx,
                                                         const Raw* req, Raw* resp) {
  return Dispatch(ctx, "Interpolate", req, resp, &KinematicsCore::Interpolate, AlwaysHeavy());
}

grpc::ServerUnaryReactor* KinematicsService::ComputeCartesianPath(grpc::CallbackServerContext* ctx,
                                                                  const Raw* req, Raw* resp) {
  return Dispatch(ctx, "ComputeCartesianPath", req, resp, &KinematicsCore::ComputeCartesianPath,
                  AlwaysHeavy());
}

grpc::ServerUnaryReactor* KinematicsService::PlayMotion(grpc::CallbackServerContext* ctx,
                                                        const Raw* req, Raw* resp) {
  return Dispatch(ctx, "PlayMotion", req, resp, &KinematicsCore::PlayMotion, AlwaysHeavy());
}

grpc::ServerUnaryReactor* KinematicsService::EditMotion(grpc::CallbackServerContext* ctx,
                                                        const Raw* req, Raw* resp) {
  return Dispatch(ctx, "EditMotion", req, resp, &KinematicsCore::EditMotion, AlwaysHeavy());
}

grpc::ServerUnaryReactor* KinematicsService::DetectContacts(grpc::CallbackServerContext* ctx,
                                                            const Raw* req, Raw* resp) {
  return Dispatch(ctx, "DetectContacts", req, resp, &KinematicsCore::DetectContacts, AlwaysHeavy());
}

grpc::ServerUnaryReactor* KinematicsService::SolveMotion(grpc::CallbackServerContext* ctx,
                                                         const Raw* req, Raw* resp) {
  return Dispatch(ctx, "SolveMotion", req, resp, &KinematicsCore::SolveMotion, AlwaysHeavy());
}

grpc::ServerUnaryReactor* KinematicsService::RetargetMotion(grpc::CallbackServerContext* ctx,
                                                            const Raw* req, Raw* resp) {
  return Dispatch(ctx, "RetargetMotion", req, resp, &KinematicsCore::RetargetMotion, AlwaysHeavy());
}

grpc::ServerUnaryReactor* KinematicsService::ExportBvh(grpc::CallbackServerContext* ctx,
                                                       const Raw* req, Raw* resp) {
  return Dispatch(ctx, "ExportBvh", req, resp, &KinematicsCore::ExportBvh, AlwaysHeavy());
}

grpc::ServerUnaryReactor* KinematicsService::GetServerInfo(grpc::CallbackServerContext* ctx,
                                                           const Raw* req, Raw* resp) {
  return Dispatch(ctx, "GetServerInfo", req, resp, &KinematicsCore::GetServerInfo, NeverHeavy());
}

}  // namespace kin::server
