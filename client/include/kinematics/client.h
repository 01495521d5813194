// SPDX-License-Identifier: Apache-2.0
// File: kinematics/client.h (client/include/kinematics/client.h; installed as
// include/kinematics/client.h)
//
// KinematicsClient: the C++ client of the kinematics.v1.Kinematics service over one channel.
// Typed methods return absl::StatusOr (gRPC codes mapped to absl codes one to one); every call
// carries a deadline (the client's default unless the call gives one); credentials are a
// parameter (insecure by default, TLS / mutual TLS via MakeTlsCredentials). The client
// remembers the source of every skeleton it registered: when the server answers NOT_FOUND for
// such an id (evicted, or a restarted / different replica), it registers the skeleton again and
// retries the call once, transparently. IkSessionClient wraps the bidirectional IkSession.
//
// Thread-safe: one client may be shared by many threads (an IkSessionClient may not).

#ifndef KINEMATICS_CLIENT_H_
#define KINEMATICS_CLIENT_H_

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "absl/base/thread_annotations.h"
#include "absl/container/flat_hash_map.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "absl/types/span.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "kinematics/v1/kinematics.grpc.pb.h"

namespace kin::client {

namespace v1 = ::kinematics::v1;

// FromGrpcStatus
//
// The absl::Status of a gRPC status (same code, same message).
absl::Status FromGrpcStatus(const grpc::Status& status);

// TlsOptions: PEM file paths for MakeTlsCredentials.
struct TlsOptions {
  std::string ca_file;    // CA bundle trusted for the server certificate (empty: system roots)
  std::string cert_file;  // client certificate chain, for mutual TLS (optional)
  std::string key_file;   // its private key
};

// MakeTlsCredentials
//
// TLS channel credentials from PEM files. kNotFound when a file cannot be read.
[[nodiscard]] absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> MakeTlsCredentials(
    const TlsOptions& tls);

// ClientOptions
struct ClientOptions {
  // Deadline of every call that does not give its own (sessions: see OpenIkSession).
  absl::Duration default_deadline = absl::Seconds(10);
  // Channel credentials; null means plaintext (grpc::InsecureChannelCredentials()).
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  // Re-register remembered skeletons on NOT_FOUND and retry once.
  bool reregister = true;
  // Largest message accepted from the server, bytes.
  int max_receive_message_bytes = 64 << 20;
  // gRPC service config (JSON) of the channel made from a target: load balancing (e.g.
  // round_robin over a headless DNS name), retry policies, per-method timeouts; see
  // docs/deploy.md. Empty: gRPC's defaults. Check it first with ValidateServiceConfig: gRPC
  // answers every call of a channel with an invalid one with an error. Not used by the
  // constructor that takes a channel.
  std::string service_config_json;
};

// ValidateServiceConfig
//
// OK when `json` is a service config gRPC accepts (or empty); otherwise kInvalidArgument with
// gRPC's reason.
[[nodiscard]] absl::Status ValidateServiceConfig(const std::string& json);

// CallOptions: per-call settings.
struct CallOptions {
  absl::Duration deadline = absl::ZeroDuration();  // 0: the client's default
};

class IkSessionClient;

// KinematicsClient
class KinematicsClient {
 public:
  // Connects (lazily, like every gRPC channel) to `target`, e.g. "127.0.0.1:50051".
  KinematicsClient(const std::string& target, ClientOptions options = {});
  // Uses an existing channel.
  KinematicsClient(std::shared_ptr<grpc::Channel> channel, ClientOptions options = {});

  // Register
  //
  // Registers a skeleton (message, URDF or BVH text) and remembers its source under the
  // returned id. INVALID_ARGUMENT / RESOURCE_EXHAUSTED from the server as is.
  [[nodiscard]] absl::StatusOr<v1::RegisterSkeletonResponse> Register(
      const v1::SkeletonSource& source, const CallOptions& call = {});
  [[nodiscard]] absl::StatusOr<v1::RegisterSkeletonResponse> RegisterUrdf(
      std::string urdf_text, const CallOptions& call = {});
  [[nodiscard]] absl::StatusOr<v1::RegisterSkeletonResponse> RegisterSkeleton(
      const v1::Skeleton& skeleton, const CallOptions& call = {});

  // GetSkeleton (re-registers remembered ids transparently).
  [[nodiscard]] absl::StatusOr<v1::GetSkeletonResponse> GetSkeleton(const std::string& skeleton_id,
                                                                    const CallOptions& call = {});

  // ForwardKinematics: the full request, or the common case (id, configurations row-major
  // [N][nq], frames: empty for all).
  [[nodiscard]] absl::StatusOr<v1::ForwardKinematicsResponse> ForwardKinematics(
      const v1::ForwardKinematicsRequest& request, const CallOptions& call = {});
  [[nodiscard]] absl::StatusOr<v1::ForwardKinematicsResponse> ForwardKinematics(
      const std::string& skeleton_id, absl::Span<const double> configurations,
      const std::vector<std::string>& frames = {}, const CallOptions& call = {});

  // ComputeJacobian: the full request, or (id, q, frame).
  [[nodiscard]] absl::StatusOr<v1::ComputeJacobianResponse> ComputeJacobian(
      const v1::ComputeJacobianRequest& request, const CallOptions& call = {});
  [[nodiscard]] absl::StatusOr<v1::ComputeJacobianResponse> ComputeJacobian(
      const std::string& skeleton_id, absl::Span<const double> configuration,
      const std::string& frame, const CallOptions& call = {});

  // SolveIk
  [[nodiscard]] absl::StatusOr<v1::SolveIkResponse> SolveIk(const v1::SolveIkRequest& request,
                                                            const CallOptions& call = {});

  // DescribeChain: the closed form IK_METHOD_ANALYTIC would use for a chain (geometry class,
  // joints, redundancy joint, solutions per pose, or the reason there is none): the full
  // request, or (id, base (empty: the root), tip) at the zero configuration. Re-registers
  // remembered ids.
  [[nodiscard]] absl::StatusOr<v1::DescribeChainResponse> DescribeChain(
      const v1::DescribeChainRequest& request, const CallOptions& call = {});
  [[nodiscard]] absl::StatusOr<v1::DescribeChainResponse> DescribeChain(
      const std::string& skeleton_id, const std::string& base, const std::string& tip,
      const CallOptions& call = {});

  // Interpolate: keyframes sampled at given times or a rate (re-registers remembered ids).
  [[nodiscard]] absl::StatusOr<v1::InterpolateResponse> Interpolate(
      const v1::InterpolateRequest& request, const CallOptions& call = {});

  // ComputeCartesianPath: a frame moved through world poses with per-step IK.
  [[nodiscard]] absl::StatusOr<v1::ComputeCartesianPathResponse> ComputeCartesianPath(
      const v1::ComputeCartesianPathRequest& request, const CallOptions& call = {});

  // PlayMotion: FK over a motion clip: the full request, or a whole BVH file's text with the
  // frames wanted (empty: all) and a stride over the clip's frames (0 or 1: every frame). The
  // id the BVH skeleton is cached under is remembered (its source is the BVH text), so later
  // calls by id re-register it transparently.
  [[nodiscard]] absl::StatusOr<v1::PlayMotionResponse> PlayMotion(
      const v1::PlayMotionRequest& request, const CallOptions& call = {});
  [[nodiscard]] absl::StatusOr<v1::PlayMotionResponse> PlayBvh(
      std::string bvh_text, const std::vector<std::string>& frames = {}, int stride = 1,
      double bvh_scale = 0.0, const CallOptions& call = {});

  // The motion tools (issue 18): clip utilities, foot contacts, a clip re-solved with goals,
  // retargeting onto another skeleton, BVH export. Each takes the full request; on NOT_FOUND
  // for a skeleton id this client registered (the motion's, a crossfade's next clip's, a
  // retarget's target), it registers it again and retries once.
  [[nodiscard]] absl::StatusOr<v1::EditMotionResponse> EditMotion(
      const v1::EditMotionRequest& request, const CallOptions& call = {});
  [[nodiscard]] absl::StatusOr<v1::DetectContactsResponse> DetectContacts(
      const v1::DetectContactsRequest& request, const CallOptions& call = {});
  [[nodiscard]] absl::StatusOr<v1::SolveMotionResponse> SolveMotion(
      const v1::SolveMotionRequest& request, const CallOptions& call = {});
  [[nodiscard]] absl::StatusOr<v1::RetargetMotionResponse> RetargetMotion(
      const v1::RetargetMotionRequest& request, const CallOptions& call = {});
  [[nodiscard]] absl::StatusOr<v1::ExportBvhResponse> ExportBvh(const v1::ExportBvhRequest& request,
                                                                const CallOptions& call = {});

  // Health
  //
  // The grpc.health.v1 status of `service` ("" for the whole server).
  [[nodiscard]] absl::StatusOr<grpc::health::v1::HealthCheckResponse::ServingStatus> Health(
      const std::string& service = "", const CallOptions& call = {});

  // GetServerInfo
  //
  // The server's version, build and limits (kinematics.v1 GetServerInfo).
  [[nodiscard]] absl::StatusOr<v1::GetServerInfoResponse> GetServerInfo(
      const CallOptions& call = {});

  // OpenIkSession
  //
  // Opens an IkSession stream with `open` and waits for the server's answer. `deadline` bounds
  // the whole session (zero: none). Re-registers a remembered skeleton on NOT_FOUND.
  [[nodiscard]] absl::StatusOr<std::unique_ptr<IkSessionClient>> OpenIkSession(
      const v1::IkSessionOpen& open, absl::Duration deadline = absl::ZeroDuration());

  // Number of transparent re-registrations done so far.
  int reregistrations() const { return reregistrations_.load(); }
  const std::shared_ptr<grpc::Channel>& channel() const { return channel_; }
  v1::Kinematics::Stub& stub() { return *stub_; }

 private:
  void SetDeadline(grpc::ClientContext* ctx, const CallOptions& call) const;
  // Registers again the remembered source of `skeleton_id`. kNotFound when not remembered.
  absl::Status Reregister(const std::string& skeleton_id);
  // Behind a load balancer each call may land on another replica, so re-registering through
  // the channel may reach another replica than the one that missed (with round_robin and one
  // caller: never the one that missed). Instead, after a NOT_FOUND for a remembered id, the
  // retry and the next kInlineWindow calls for that id carry the skeleton inline: whichever
  // replica serves them caches it under the same id. InlineSource copies the remembered source
  // of `skeleton_id` into `source` when the call should carry it (after_miss: a NOT_FOUND was
  // just seen; opens the window). False when not remembered or outside the window.
  static constexpr int kInlineWindow = 16;
  bool InlineSource(const std::string& skeleton_id, bool after_miss, v1::SkeletonSource* source);
  // `method` with `request`; after a NOT_FOUND for one of `ids` (the skeleton ids the request
  // names) that this client registered, re-registers those and retries once.
  template <typename Request, typename Response, typename Method>
  absl::StatusOr<Response> CallReregistering(const Request& request, Method method,
                                             const CallOptions& call,
                                             const std::vector<std::string>& ids);
  template <typename Request, typename Response, typename Method>
  absl::StatusOr<Response> CallWithSkeleton(const Request& request, Method method,
                                            const CallOptions& call);

  ClientOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Kinematics::Stub> stub_;
  std::unique_ptr<grpc::health::v1::Health::Stub> health_stub_;
  std::mutex mu_;  // guards both maps (calls run concurrently on one client)
  // id -> what registered it
  absl::flat_hash_map<std::string, v1::SkeletonSource> sources_ ABSL_GUARDED_BY(mu_);
  // id -> calls still sent inline
  absl::flat_hash_map<std::string, int> inline_calls_left_ ABSL_GUARDED_BY(mu_);
  std::atomic<int> reregistrations_{0};
};

// IkSessionClient
//
// One open IkSession: Solve() sends targets and returns the solution (warm-started from the
// previous one by the server). Not thread-safe. Close() ends the stream cleanly.
class IkSessionClient {
 public:
  ~IkSessionClient();
  const v1::SkeletonInfo& info() const { return info_; }

  // Solve
  //
  // Sends one IkSessionTargets and waits for its IkResult. After an error the session is over
  // (the server's status is returned).
  [[nodiscard]] absl::StatusOr<v1::IkResult> Solve(const v1::IkSessionTargets& targets);
  // Convenience: one target.
  [[nodiscard]] absl::StatusOr<v1::IkResult> Solve(const v1::IkTarget& target);

  // Close
  //
  // Half-closes and returns the server's final status.
  absl::Status Close();

 private:
  friend class KinematicsClient;
  IkSessionClient() = default;
  absl::Status FinishWithError();

  std::unique_ptr<grpc::ClientContext> context_;
  std::unique_ptr<grpc::ClientReaderWriter<v1::IkSessionRequest, v1::IkSessionResponse>> stream_;
  v1::SkeletonInfo info_;
  v1::IkSessionRequest request_;
  v1::IkSessionResponse response_;
  uint64_t sequence_ = 0;
  bool done_ = false;
};

}  // namespace kin::client

#endif  // KINEMATICS_CLIENT_H_
