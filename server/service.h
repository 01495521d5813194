// SPDX-License-Identifier: Apache-2.0
// File: server/service.h
//
// The Kinematics gRPC service (callback API): KinematicsService. Each RPC runs its handler
// either inline on the gRPC thread that delivered it (cheap calls: single FK, Jacobian,
// GetSkeleton) or on the CPU pool (compilation, batch FK, IK, session steps), then finishes the
// call with ToGrpcStatus(status) — the one place codes are mapped. The handlers themselves are
// KinematicsCore (core.h), transport-free.
//
// Where each RPC's code lives (server/):
//   RegisterSkeleton, GetSkeleton     skeleton_handlers.cc (also Register, Resolve,
//                                     CompileChecked: how every handler finds its skeleton)
//   ForwardKinematics, ComputeJacobian  fk_handlers.cc (batch FK: CpuPool::ParallelFor,
//                                     cpu_pool.cc; pose answers: pose_output.cc)
//   SolveIk, IkSession, DescribeChain  ik_handlers.cc (SolveIk, Session::Handle, DescribeChain,
//                                     IkDeadline, IkMargin); the stream: session_reactor.cc
//   Interpolate, ComputeCartesianPath, PlayMotion  animation_handlers.cc
//   EditMotion, DetectContacts, SolveMotion, RetargetMotion, ExportBvh  motion_handlers.cc
//   GetServerInfo                     server_info.cc
// The transport, shared by all: service.cc (Dispatch, UnaryCall, Run / Pooled, draining),
// raw_codec.cc (ParseRaw / SerializeRaw), tsan_annotations.h (HandOff / TakeOver); proto <->
// library conversions: convert.cc, ik_convert.cc; status codes: status_mapping.cc.
//
// Threading model and its measurements: docs/service.md ("Threading").

#ifndef KINEMATICS_SERVER_SERVICE_H_
#define KINEMATICS_SERVER_SERVICE_H_

#include <atomic>
#include <utility>

#include <grpcpp/grpcpp.h>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "kinematics/v1/kinematics.grpc.pb.h"
#include "server/core.h"
#include "server/cpu_pool.h"
#include "server/raw_codec.h"
#include "server/skeleton_cache.h"

namespace kin::server {

// RawKinematicsService: every method of kinematics.v1.Kinematics on the callback API with raw
// ByteBuffer payloads. gRPC's typed callback handlers answer a request that does not parse with
// UNIMPLEMENTED and an empty message, before any handler runs; with raw payloads the service
// parses the bytes itself and answers INVALID_ARGUMENT naming the method and message type.
using RawMotionMethods = ::kinematics::v1::Kinematics::WithRawCallbackMethod_EditMotion<
    ::kinematics::v1::Kinematics::WithRawCallbackMethod_DetectContacts<
        ::kinematics::v1::Kinematics::WithRawCallbackMethod_SolveMotion<
            ::kinematics::v1::Kinematics::WithRawCallbackMethod_RetargetMotion<
                ::kinematics::v1::Kinematics::WithRawCallbackMethod_ExportBvh<
                    ::kinematics::v1::Kinematics::WithRawCallbackMethod_GetServerInfo<
                        ::kinematics::v1::Kinematics::Service>>>>>>;
using RawKinematicsService = ::kinematics::v1::Kinematics::WithRawCallbackMethod_RegisterSkeleton<
    ::kinematics::v1::Kinematics::WithRawCallbackMethod_GetSkeleton<
        ::kinematics::v1::Kinematics::WithRawCallbackMethod_ForwardKinematics<
            ::kinematics::v1::Kinematics::WithRawCallbackMethod_ComputeJacobian<
                ::kinematics::v1::Kinematics::WithRawCallbackMethod_SolveIk<
                    ::kinematics::v1::Kinematics::WithRawCallbackMethod_IkSession<
                        ::kinematics::v1::Kinematics::WithRawCallbackMethod_Interpolate<
                            ::kinematics::v1::Kinematics::
                                WithRawCallbackMethod_ComputeCartesianPath<
                                    ::kinematics::v1::Kinematics::WithRawCallbackMethod_PlayMotion<
                                        ::kinematics::v1::Kinematics::
                                            WithRawCallbackMethod_DescribeChain<
                                                RawMotionMethods>>>>>>>>>>;

// KinematicsService
//
// The gRPC service (callback API). Each RPC parses its request, then runs its handler either
// inline on the gRPC thread that delivered it (cheap calls) or on the CPU pool, and finishes
// with ToGrpcStatus(status). (A synchronous-API variant was measured against it and removed:
// docs/service.md, "Threading".)
class KinematicsService final : public RawKinematicsService {
 public:
  KinematicsService(SkeletonCache* cache, CpuPool* pool, const ServiceOptions& options);

  KinematicsCore& core() { return core_; }
  int active_sessions() const { return sessions_.load(); }

  // StartDraining
  //
  // Graceful shutdown, step 1: from now on new calls are answered UNAVAILABLE ("shutting
  // down") while the calls in flight go on. (gRPC's own Server::Shutdown(deadline) also waits
  // for idle client connections to go away, i.e. always the whole grace period; draining first
  // lets main() call Shutdown only once the work is done.)
  void StartDraining() { draining_.store(true); }
  // WaitIdle
  //
  // Step 2: waits until no call is in flight or `timeout` passes; true when idle.
  bool WaitIdle(absl::Duration timeout) const;
  int in_flight() const { return in_flight_.load(); }

  using Raw = grpc::ByteBuffer;
  grpc::ServerUnaryReactor* RegisterSkeleton(grpc::CallbackServerContext* ctx, const Raw* req,
                                             Raw* resp) override;
  grpc::ServerUnaryReactor* GetSkeleton(grpc::CallbackServerContext* ctx, const Raw* req,
                                        Raw* resp) override;
  grpc::ServerUnaryReactor* ForwardKinematics(grpc::CallbackServerContext* ctx, const Raw* req,
                                              Raw* resp) override;
  grpc::ServerUnaryReactor* ComputeJacobian(grpc::CallbackServerContext* ctx, const Raw* req,
                                            Raw* resp) override;
  grpc::ServerUnaryReactor* SolveIk(grpc::CallbackServerContext* ctx, const Raw* req,
                                    Raw* resp) override;
  grpc::ServerBidiReactor<Raw, Raw>* IkSession(grpc::CallbackServerContext* ctx) override;
  grpc::ServerUnaryReactor* Interpolate(grpc::CallbackServerContext* ctx, const Raw* req,
                                        Raw* resp) override;
  grpc::ServerUnaryReactor* ComputeCartesianPath(grpc::CallbackServerContext* ctx, const Raw* req,
                                                 Raw* resp) override;
  grpc::ServerUnaryReactor* PlayMotion(grpc::CallbackServerContext* ctx, const Raw* req,
                                       Raw* resp) override;
  grpc::ServerUnaryReactor* DescribeChain(grpc::CallbackServerContext* ctx, const Raw* req,
                                          Raw* resp) override;
  grpc::ServerUnaryReactor* EditMotion(grpc::CallbackServerContext* ctx, const Raw* req,
                                       Raw* resp) override;
  grpc::ServerUnaryReactor* DetectContacts(grpc::CallbackServerContext* ctx, const Raw* req,
                                           Raw* resp) override;
  grpc::ServerUnaryReactor* SolveMotion(grpc::CallbackServerContext* ctx, const Raw* req,
                                        Raw* resp) override;
  grpc::ServerUnaryReactor* RetargetMotion(grpc::CallbackServerContext* ctx, const Raw* req,
                                           Raw* resp) override;
  grpc::ServerUnaryReactor* ExportBvh(grpc::CallbackServerContext* ctx, const Raw* req,
                                      Raw* resp) override;
  grpc::ServerUnaryReactor* GetServerInfo(grpc::CallbackServerContext* ctx, const Raw* req,
                                          Raw* resp) override;

 private:
  class SessionReactor;
  template <typename Req, typename Resp>
  class UnaryCall;
  // Parses `raw` as a Req, then runs core_.*handler inline or on the pool (heavy(request) per
  // the offload policy), serializes its response into `raw_response` and finishes the call.
  template <typename Req, typename Resp, typename Heavy>
  grpc::ServerUnaryReactor* Dispatch(
      grpc::CallbackServerContext* ctx, const char* method, const Raw* raw, Raw* raw_response,
      absl::Status (KinematicsCore::*handler)(const Req&, Resp*, const CallContext&), Heavy heavy);
  // Whether a call runs on the pool: `heavy` per the offload policy.
  bool Pooled(bool heavy) const;
  // Runs `fn` on the pool when `pooled`, else inline. False when the pool's queue is full
  // (`fn` not run).
  template <typename Fn>
  [[nodiscard]] bool Run(bool pooled, Fn&& fn) {
    if (pooled) return pool_->TrySubmit(std::forward<Fn>(fn));
    fn();
    return true;
  }
  void LogFailure(const char* method, const absl::Status& status) const;
  // The answers to a call refused while draining, and when the pool's queue is full.
  static absl::Status ShuttingDown();
  static absl::Status Overloaded(absl::string_view method);

  KinematicsCore core_;
  CpuPool* pool_;
  std::atomic<int> sessions_{0};
  std::atomic<int> in_flight_{0};  // unary calls being handled + open sessions
  std::atomic<bool> draining_{false};
};

}  // namespace kin::server

#endif  // KINEMATICS_SERVER_SERVICE_H_
