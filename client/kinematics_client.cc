// SPDX-License-Identifier: Apache-2.0
// File: client/kinematics_client.cc

#include "kinematics/client.h"

#include <chrono>
#include <type_traits>

#include <grpcpp/support/validate_service_config.h>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "kinematics/file.h"

namespace kin::client {
namespace {

// True when a NOT_FOUND is about the skeleton id (the server's message starts "skeleton_id '").
bool IsUnknownSkeleton(const grpc::Status& s) {
  return s.error_code() == grpc::StatusCode::NOT_FOUND &&
         absl::StrContains(s.error_message(), "is not registered");
}

}  // namespace

absl::Status FromGrpcStatus(const grpc::Status& status) {
  if (status.ok()) return absl::OkStatus();
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()), status.error_message());
}

absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> MakeTlsCredentials(
    const TlsOptions& tls) {
  grpc::SslCredentialsOptions ssl;
  if (!tls.ca_file.empty()) {
    absl::StatusOr<std::string> ca = kin::ReadFile(tls.ca_file);
    if (!ca.ok()) return ca.status();
    ssl.pem_root_certs = *ca;
  }
  if (!tls.cert_file.empty() || !tls.key_file.empty()) {
    absl::StatusOr<std::string> cert = kin::ReadFile(tls.cert_file);
    if (!cert.ok()) return cert.status();
    absl::StatusOr<std::string> key = kin::ReadFile(tls.key_file);
    if (!key.ok()) return key.status();
    ssl.pem_cert_chain = *cert;
    ssl.pem_private_key = *key;
  }
  return grpc::SslCredentials(ssl);
}

absl::Status ValidateServiceConfig(const std::string& json) {
  if (json.empty()) return absl::OkStatus();
  const std::string error = grpc::experimental::ValidateServiceConfigJSON(json);
  if (error.empty()) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat("service config: ", error));
}

KinematicsClient::KinematicsClient(const std::string& target, ClientOptions options)
    : options_(std::move(options)) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(options_.max_receive_message_bytes);
  args.SetMaxSendMessageSize(options_.max_receive_message_bytes);
  args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, 30000);
  args.SetInt(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 10000);
  if (!options_.service_config_json.empty()) {
    args.SetServiceConfigJSON(options_.service_config_json);
  }
  channel_ = grpc::CreateCustomChannel(
      target,
      options_.credentials != nullptr ? options_.credentials : grpc::InsecureChannelCredentials(),
      args);
  stub_ = v1::Kinematics::NewStub(channel_);
  health_stub_ = grpc::health::v1::Health::NewStub(channel_);
}

KinematicsClient::KinematicsClient(std::shared_ptr<grpc::Channel> channel, ClientOptions options)
    : options_(std::move(options)), channel_(std::move(channel)) {
  stub_ = v1::Kinematics::NewStub(channel_);
  health_stub_ = grpc::health::v1::Health::NewStub(channel_);
}

void KinematicsClient::SetDeadline(grpc::ClientContext* ctx, const CallOptions& call) const {
  const absl::Duration d =
      call.deadline > absl::ZeroDuration() ? call.deadline : options_.default_deadline;
  if (d > absl::ZeroDuration() && d != absl::InfiniteDuration()) {
    ctx->set_deadline(std::chrono::system_clock::now() + absl::ToChronoMicroseconds(d));
  }
}

absl::StatusOr<v1::RegisterSkeletonResponse> KinematicsClient::Register(
    const v1::SkeletonSource& source, const CallOptions& call) {
  v1::RegisterSkeletonRequest request;
  *request.mutable_source() = source;
  grpc::ClientContext ctx;
  SetDeadline(&ctx, call);
  v1::RegisterSkeletonResponse response;
  grpc::Status s = stub_->RegisterSkeleton(&ctx, request, &response);
  if (!s.ok()) return FromGrpcStatus(s);
  std::lock_guard<std::mutex> lock(mu_);
  sources_.insert_or_assign(response.info().skeleton_id(), source);
  return response;
}

absl::StatusOr<v1::RegisterSkeletonResponse> KinematicsClient::RegisterUrdf(
    std::string urdf_text, const CallOptions& call) {
  v1::SkeletonSource source;
  source.set_urdf(std::move(urdf_text));
  return Register(source, call);
}

absl::StatusOr<v1::RegisterSkeletonResponse> KinematicsClient::RegisterSkeleton(
    const v1::Skeleton& skeleton, const CallOptions& call) {
  v1::SkeletonSource source;
  *source.mutable_skeleton() = skeleton;
  return Register(source, call);
}

absl::Status KinematicsClient::Reregister(const std::string& skeleton_id) {
  v1::SkeletonSource source;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = sources_.find(skeleton_id);
    if (it == sources_.end()) {
      return absl::NotFoundError(
          absl::StrCat("skeleton_id '", skeleton_id, "' was not registered by this client"));
    }
    source = it->second;
  }
  absl::StatusOr<v1::RegisterSkeletonResponse> r = Register(source);
  if (!r.ok()) return r.status();
  if (r->info().skeleton_id() != skeleton_id) {
    return absl::InternalError(absl::StrCat("re-registration of '", skeleton_id,
                                            "' returned another id '", r->info().skeleton_id(),
                                            "' (server version mismatch?)"));
  }
  ++reregistrations_;
  return absl::OkStatus();
}

bool KinematicsClient::InlineSource(const std::string& skeleton_id, bool after_miss,
                                    v1::SkeletonSource* source) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = sources_.find(skeleton_id);
  if (it == sources_.end()) return false;
  if (after_miss) {
    inline_calls_left_[skeleton_id] = kInlineWindow;
  } else {
    auto left = inline_calls_left_.find(skeleton_id);
    if (left == inline_calls_left_.end()) return false;
    if (--left->second <= 0) inline_calls_left_.erase(left);
  }
  *source = it->second;
  return true;
}

template <typename Request, typename Response, typename Method>
absl::StatusOr<Response> KinematicsClient::CallWithSkeleton(const Request& request, Method method,
                                                            const CallOptions& call) {
  // GetSkeletonRequest cannot carry its skeleton: re-register, then retry.
  constexpr bool kCanInline = !std::is_same_v<Request, v1::GetSkeletonRequest>;
  for (int attempt = 0;; ++attempt) {
    grpc::ClientContext ctx;
    SetDeadline(&ctx, call);
    Response response;
    const Request* to_send = &request;
    Request with_source;  // `request` with its remembered skeleton inline
    if constexpr (kCanInline) {
      v1::SkeletonSource source;
      if (options_.reregister && !request.skeleton_id().empty() &&
          InlineSource(request.skeleton_id(), /*after_miss=*/attempt > 0, &source)) {
        with_source = request;
        *with_source.mutable_inline_skeleton() = std::move(source);
        to_send = &with_source;
      }
    }
    grpc::Status s = ((*stub_).*method)(&ctx, *to_send, &response);
    if (s.ok()) {
      if constexpr (kCanInline) {
        if (to_send != &request && response.skeleton_id() != request.skeleton_id()) {
          return absl::InternalError(
              absl::StrCat("skeleton_id '", request.skeleton_id(), "' sent inline was cached as '",
                           response.skeleton_id(), "' (server version mismatch?)"));
        }
      }
      if (attempt > 0 && kCanInline) ++reregistrations_;
      return response;
    }
    if (attempt == 0 && options_.reregister && IsUnknownSkeleton(s) &&
        !request.skeleton_id().empty()) {
      if constexpr (kCanInline) {
        bool remembered;
        {
          std::lock_guard<std::mutex> lock(mu_);
          remembered = sources_.contains(request.skeleton_id());
        }
        if (remembered) continue;
      } else {
        if (Reregister(request.skeleton_id()).ok()) continue;
      }
    }
    return FromGrpcStatus(s);
  }
}

template <typename Request, typename Response, typename Method>
absl::StatusOr<Response> KinematicsClient::CallReregistering(const Request& request, Method method,
                                                             const CallOptions& call,
                                                             const std::vector<std::string>& ids) {
  for (int attempt = 0;; ++attempt) {
    grpc::ClientContext ctx;
    SetDeadline(&ctx, call);
    Response response;
    grpc::Status s = ((*stub_).*method)(&ctx, request, &response);
    if (s.ok()) return response;
    if (attempt == 0 && options_.reregister && IsUnknownSkeleton(s)) {
      bool again = false;
      for (const std::string& id : ids) {
        if (!id.empty() && Reregister(id).ok()) again = true;
      }
      if (again) continue;
    }
    return FromGrpcStatus(s);
  }
}

absl::StatusOr<v1::EditMotionResponse> KinematicsClient::EditMotion(
    const v1::EditMotionRequest& request, const CallOptions& call) {
  return CallReregistering<v1::EditMotionRequest, v1::EditMotionResponse>(
      request, &v1::Kinematics::Stub::EditMotion, call,
      {request.motion().skeleton_id(), request.crossfade().next().skeleton_id()});
}

absl::StatusOr<v1::DetectContactsResponse> KinematicsClient::DetectContacts(
    const v1::DetectContactsRequest& request, const CallOptions& call) {
  return CallReregistering<v1::DetectContactsRequest, v1::DetectContactsResponse>(
      request, &v1::Kinematics::Stub::DetectContacts, call, {request.motion().skeleton_id()});
}

absl::StatusOr<v1::SolveMotionResponse> KinematicsClient::SolveMotion(
    const v1::SolveMotionRequest& request, const CallOptions& call) {
  return CallReregistering<v1::SolveMotionRequest, v1::SolveMotionResponse>(
      request, &v1::Kinematics::Stub::SolveMotion, call, {request.motion().skeleton_id()});
}

absl::StatusOr<v1::RetargetMotionResponse> KinematicsClient::RetargetMotion(
    const v1::RetargetMotionRequest& request, const CallOptions& call) {
  return CallReregistering<v1::RetargetMotionRequest, v1::RetargetMotionResponse>(
      request, &v1::Kinematics::Stub::RetargetMotion, call,
      {request.source().skeleton_id(), request.target_skeleton_id()});
}

absl::StatusOr<v1::ExportBvhResponse> KinematicsClient::ExportBvh(
    const v1::ExportBvhRequest& request, const CallOptions& call) {
  return CallReregistering<v1::ExportBvhRequest, v1::ExportBvhResponse>(
      request, &v1::Kinematics::Stub::ExportBvh, call, {request.motion().skeleton_id()});
}

absl::StatusOr<v1::GetSkeletonResponse> KinematicsClient::GetSkeleton(
    const std::string& skeleton_id, const CallOptions& call) {
  v1::GetSkeletonRequest request;
  request.set_skeleton_id(skeleton_id);
  return CallWithSkeleton<v1::GetSkeletonRequest, v1::GetSkeletonResponse>(
      request, &v1::Kinematics::Stub::GetSkeleton, call);
}

absl::StatusOr<v1::ForwardKinematicsResponse> KinematicsClient::ForwardKinematics(
    const v1::ForwardKinematicsRequest& request, const CallOptions& call) {
  return CallWithSkeleton<v1::ForwardKinematicsRequest, v1::ForwardKinematicsResponse>(
      request, &v1::Kinematics::Stub::ForwardKinematics, call);
}

absl::StatusOr<v1::ForwardKinematicsResponse> KinematicsClient::ForwardKinematics(
    const std::string& skeleton_id, absl::Span<const double> configurations,
    const std::vector<std::string>& frames, const CallOptions& call) {
  v1::ForwardKinematicsRequest request;
  request.set_skeleton_id(skeleton_id);
  request.mutable_configurations()->Assign(configurations.begin(), configurations.end());
  for (const std::string& f : frames) request.add_frames(f);
  return ForwardKinematics(request, call);
}

absl::StatusOr<v1::ComputeJacobianResponse> KinematicsClient::ComputeJacobian(
    const v1::ComputeJacobianRequest& request, const CallOptions& call) {
  return CallWithSkeleton<v1::ComputeJacobianRequest, v1::ComputeJacobianResponse>(
      request, &v1::Kinematics::Stub::ComputeJacobian, call);
}

absl::StatusOr<v1::ComputeJacobianResponse> KinematicsClient::ComputeJacobian(
    const std::string& skeleton_id, absl::Span<const double> configuration,
    const std::string& frame, const CallOptions& call) {
  v1::ComputeJacobianRequest request;
  request.set_skeleton_id(skeleton_id);
  request.mutable_configuration()->Assign(configuration.begin(), configuration.end());
  request.set_frame(frame);
  return ComputeJacobian(request, call);
}

absl::StatusOr<v1::SolveIkResponse> KinematicsClient::SolveIk(const v1::SolveIkRequest& request,
                                                              const CallOptions& call) {
  return CallWithSkeleton<v1::SolveIkRequest, v1::SolveIkResponse>(
      request, &v1::Kinematics::Stub::SolveIk, call);
}

absl::StatusOr<v1::DescribeChainResponse> KinematicsClient::DescribeChain(
    const v1::DescribeChainRequest& request, const CallOptions& call) {
  return CallWithSkeleton<v1::DescribeChainRequest, v1::DescribeChainResponse>(
      request, &v1::Kinematics::Stub::DescribeChain, call);
}

absl::StatusOr<v1::DescribeChainResponse> KinematicsClient::DescribeChain(
    const std::string& skeleton_id, const std::string& base, const std::string& tip,
    const CallOptions& call) {
  v1::DescribeChainRequest request;
  request.set_skeleton_id(skeleton_id);
  request.set_base(base);
  request.set_tip(tip);
  return DescribeChain(request, call);
}

absl::StatusOr<v1::InterpolateResponse> KinematicsClient::Interpolate(
    const v1::InterpolateRequest& request, const CallOptions& call) {
  return CallWithSkeleton<v1::InterpolateRequest, v1::InterpolateResponse>(
      request, &v1::Kinematics::Stub::Interpolate, call);
}

absl::StatusOr<v1::ComputeCartesianPathResponse> KinematicsClient::ComputeCartesianPath(
    const v1::ComputeCartesianPathRequest& request, const CallOptions& call) {
  return CallWithSkeleton<v1::ComputeCartesianPathRequest, v1::ComputeCartesianPathResponse>(
      request, &v1::Kinematics::Stub::ComputeCartesianPath, call);
}

absl::StatusOr<v1::PlayMotionResponse> KinematicsClient::PlayMotion(
    const v1::PlayMotionRequest& request, const CallOptions& call) {
  absl::StatusOr<v1::PlayMotionResponse> response =
      CallWithSkeleton<v1::PlayMotionRequest, v1::PlayMotionResponse>(
          request, &v1::Kinematics::Stub::PlayMotion, call);
  if (response.ok() && !request.bvh().empty() && !response->skeleton_id().empty()) {
    // The server registered the clip's skeleton from this text: remember it like Register.
    v1::SkeletonSource source;
    source.set_bvh(request.bvh());
    source.set_bvh_scale(request.bvh_scale());
    std::lock_guard<std::mutex> lock(mu_);
    if (!sources_.contains(response->skeleton_id())) {
      sources_.emplace(response->skeleton_id(), std::move(source));
    }
  }
  return response;
}

absl::StatusOr<v1::PlayMotionResponse> KinematicsClient::PlayBvh(
    std::string bvh_text, const std::vector<std::string>& frames, int stride, double bvh_scale,
    const CallOptions& call) {
  v1::PlayMotionRequest request;
  request.set_bvh(std::move(bvh_text));
  request.set_bvh_scale(bvh_scale);
  for (const std::string& f : frames) request.add_frames(f);
  request.set_stride(stride);
  return PlayMotion(request, call);
}

absl::StatusOr<grpc::health::v1::HealthCheckResponse::ServingStatus> KinematicsClient::Health(
    const std::string& service, const CallOptions& call) {
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse response;
  grpc::ClientContext ctx;
  SetDeadline(&ctx, call);
  grpc::Status s = health_stub_->Check(&ctx, request, &response);
  if (!s.ok()) return FromGrpcStatus(s);
  return response.status();
}

absl::StatusOr<v1::GetServerInfoResponse> KinematicsClient::GetServerInfo(const CallOptions& call) {
  grpc::ClientContext ctx;
  SetDeadline(&ctx, call);
  v1::GetServerInfoResponse response;
  grpc::Status s = stub_->GetServerInfo(&ctx, v1::GetServerInfoRequest(), &response);
  if (!s.ok()) return FromGrpcStatus(s);
  return response;
}

absl::StatusOr<std::unique_ptr<IkSessionClient>> KinematicsClient::OpenIkSession(
    const v1::IkSessionOpen& open, absl::Duration deadline) {
  for (int attempt = 0;; ++attempt) {
    std::unique_ptr<IkSessionClient> session(new IkSessionClient());
    session->context_ = std::make_unique<grpc::ClientContext>();
    if (deadline > absl::ZeroDuration() && deadline != absl::InfiniteDuration()) {
      session->context_->set_deadline(std::chrono::system_clock::now() +
                                      absl::ToChronoMicroseconds(deadline));
    }
    session->stream_ = stub_->IkSession(session->context_.get());
    *session->request_.mutable_open() = open;
    if (attempt > 0) {
      v1::SkeletonSource source;
      if (!InlineSource(open.skeleton_id(), /*after_miss=*/true, &source)) {
        return absl::NotFoundError(absl::StrCat("skeleton_id '", open.skeleton_id(),
                                                "' was not registered by this client"));
      }
      *session->request_.mutable_open()->mutable_inline_skeleton() = std::move(source);
      ++reregistrations_;
    }
    if (session->stream_->Write(session->request_) && session->stream_->Read(&session->response_)) {
      session->info_ = session->response_.opened();
      return session;
    }
    session->stream_->WritesDone();
    grpc::Status s = session->stream_->Finish();
    session->done_ = true;
    if (s.ok()) s = grpc::Status(grpc::StatusCode::INTERNAL, "IkSession ended at open");
    if (attempt == 0 && options_.reregister && IsUnknownSkeleton(s) &&
        !open.skeleton_id().empty()) {
      continue;
    }
    return FromGrpcStatus(s);
  }
}

IkSessionClient::~IkSessionClient() {
  if (!done_) {
    context_->TryCancel();
    stream_->Finish().IgnoreError();
  }
}

absl::Status IkSessionClient::FinishWithError() {
  done_ = true;
  grpc::Status s = stream_->Finish();
  if (s.ok()) return absl::InternalError("IkSession: the server closed the stream");
  return FromGrpcStatus(s);
}

absl::StatusOr<v1::IkResult> IkSessionClient::Solve(const v1::IkSessionTargets& targets) {
  if (done_) return absl::FailedPreconditionError("IkSession: the session is closed");
  *request_.mutable_targets() = targets;
  if (targets.sequence() == 0) request_.mutable_targets()->set_sequence(++sequence_);
  if (!stream_->Write(request_)) return FinishWithError();
  if (!stream_->Read(&response_)) return FinishWithError();
  return std::move(*response_.mutable_result());
}

absl::StatusOr<v1::IkResult> IkSessionClient::Solve(const v1::IkTarget& target) {
  v1::IkSessionTargets targets;
  *targets.add_targets() = target;
  return Solve(targets);
}

absl::Status IkSessionClient::Close() {
  if (done_) return absl::OkStatus();
  done_ = true;
  stream_->WritesDone();
  return FromGrpcStatus(stream_->Finish());
}

}  // namespace kin::client
