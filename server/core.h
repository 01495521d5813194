// SPDX-License-Identifier: Apache-2.0
// File: server/core.h
//
// KinematicsCore: the request handlers as plain functions from a request message to a
// response message and an absl::Status — skeleton resolution through the cache, proto <->
// library conversion, limits, deadlines. No gRPC transport types besides the optional context
// used for cancellation, so fuzzers and tests can drive it in-process. The gRPC service that
// runs these handlers is in service.h, which also says in which file each handler lives.

#ifndef KINEMATICS_SERVER_CORE_H_
#define KINEMATICS_SERVER_CORE_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <grpcpp/server_context.h>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "kinematics/model.h"
#include "kinematics/motion.h"
#include "kinematics/skeleton.h"
#include "kinematics/v1/kinematics.pb.h"
#include "server/cpu_pool.h"
#include "server/ik_convert.h"
#include "server/skeleton_cache.h"

namespace kin::server {

// Offload: where RPC handlers run.
enum class Offload {
  kAuto,    // heavy calls on the CPU pool, cheap ones inline on the gRPC thread (default)
  kAlways,  // every call on the CPU pool
  kNever,   // every call inline on the gRPC thread
};

// ServiceOptions: the server's limits (each a flag of kinematics-server).
struct ServiceOptions {
  int max_dof = 512;                            // DOF (nv) of a skeleton; RESOURCE_EXHAUSTED beyond
  int max_frames = 4096;                        // frames of a skeleton; INVALID_ARGUMENT beyond
  int max_batch = 1 << 20;                      // configurations per FK call, problems per SolveIk
  size_t max_message_bytes = size_t{64} << 20;  // request and response size
  int max_sessions = 1024;                      // concurrent IkSession streams
  IkLimits ik;
  // IK under a call deadline stops early enough for its answer to arrive in time: this long
  // before the deadline at least, more under load (twice the recent peak of the CPU pool's
  // scheduling delay and of the solves' overshoot past their stop time, and at least a tenth
  // of the time left), at most half the time left.
  absl::Duration ik_deadline_margin = absl::Milliseconds(20);
  Offload offload = Offload::kAuto;
  // kAuto: FK calls with at most this many configuration values (e.g. 18 Panda configurations
  // of 7) run inline.
  int inline_max_values = 128;
  bool log_errors = true;  // one stderr line per failed call
  // Each unary call tells the call interceptor (for the JSON access log) which skeleton it was
  // about, through the trailing metadata key kSkeletonIdTrailer, which the interceptor removes
  // before the answer leaves. Off: no cost.
  bool annotate_skeleton_id = false;
  // What GetServerInfo reports beyond the limits above (the server's main() fills them from
  // its flags; the service itself does not use them).
  struct Reported {
    int max_skeletons = 0;
    int64_t max_cache_bytes = 0;
    int cpu_threads = 0;
    int max_queue = 0;
    bool tls = false;
  } reported;
  // Fault injection, for tests only: every registration's parse first sleeps this long,
  // deaf to deadlines, cancellation and shutdown (to exercise the hard stop after
  // --grace_period_ms). Zero in production.
  absl::Duration testing_register_stall = absl::ZeroDuration();
};

// CallContext: the deadline and cancellation of the call being handled.
struct CallContext {
  absl::Time deadline = absl::InfiniteFuture();
  const grpc::ServerContextBase* grpc_context = nullptr;  // may be null (in-process use)
  bool Cancelled() const { return grpc_context != nullptr && grpc_context->IsCancelled(); }
  // Set by an IK handler whose solve stopped for the call's deadline: the time it was told to
  // stop. The transport measures from it how late the answer left (ObserveIkOvershoot).
  mutable absl::Time ik_stop = absl::InfinitePast();
  // kDeadlineExceeded / kCancelled when the call should stop now; `what` names the work.
  absl::Status Check(absl::string_view what) const;
};

// MakeCallContext: deadline and cancellation of a gRPC call.
CallContext MakeCallContext(const grpc::ServerContextBase* ctx);

// KinematicsCore
class KinematicsCore {
 public:
  KinematicsCore(SkeletonCache* cache, const ServiceOptions& options)
      : cache_(cache), options_(options) {}

  const ServiceOptions& options() const { return options_; }
  SkeletonCache& cache() { return *cache_; }
  // Optional: lets a large batch FK use idle pool workers too.
  void set_pool(CpuPool* pool) { pool_ = pool; }
  // Optional: told the stop reason of every IK solve (SolveIk problems, session steps), for
  // the metrics. Set before serving.
  void set_ik_stop_observer(std::function<void(v1::StopReason)> observer) {
    ik_stop_observer_ = std::move(observer);
  }
  void ObserveIkStop(v1::StopReason reason) const {
    if (ik_stop_observer_) ik_stop_observer_(reason);
  }

  // ObserveSchedulingDelay
  //
  // Reports how long a call waited for a CPU worker. The recent peak (halving every second)
  // widens the IK deadline margin under load.
  void ObserveSchedulingDelay(absl::Duration delay);
  // ObserveIkOvershoot
  //
  // Reports how long after its stop time an IK solve stopped for its deadline actually came
  // back (a loaded machine deschedules the solving thread). Its recent peak widens the margin.
  void ObserveIkOvershoot(absl::Duration overshoot);
  // IkMargin: how long before the call's deadline an IK solve stops, `remaining` before it.
  absl::Duration IkMargin(absl::Duration remaining) const;

  // Register
  //
  // The cache entry of `source` (parsed, compiled and inserted unless an identical source or
  // an identical normalized skeleton is already cached). `field` prefixes messages. With `cc`,
  // each phase (parse, compile, waiting for another call's build of the same source) stops at
  // the call's deadline or cancellation.
  [[nodiscard]] absl::StatusOr<EntryPtr> Register(const v1::SkeletonSource& source,
                                                  absl::string_view field, bool* already,
                                                  const CallContext* cc = nullptr);
  // RegisterSkeleton (library form, for preloading).
  [[nodiscard]] absl::StatusOr<EntryPtr> RegisterSkeleton(const Skeleton& skeleton,
                                                          absl::string_view field, bool* already);

  // The handlers (skeleton_handlers.cc, fk_handlers.cc, ik_handlers.cc, animation_handlers.cc).
  absl::Status RegisterSkeleton(const v1::RegisterSkeletonRequest& req,
                                v1::RegisterSkeletonResponse* resp, const CallContext& cc);
  absl::Status GetSkeleton(const v1::GetSkeletonRequest& req, v1::GetSkeletonResponse* resp,
                           const CallContext& cc);
  absl::Status ForwardKinematics(const v1::ForwardKinematicsRequest& req,
                                 v1::ForwardKinematicsResponse* resp, const CallContext& cc);
  absl::Status ComputeJacobian(const v1::ComputeJacobianRequest& req,
                               v1::ComputeJacobianResponse* resp, const CallContext& cc);
  absl::Status SolveIk(const v1::SolveIkRequest& req, v1::SolveIkResponse* resp,
                       const CallContext& cc);
  // DescribeChain: the closed form SolveIk's ANALYTIC method would use for base -> tip (the
  // library's DescribeChain, kinematics/ik/analytic.h); a chain without one is an OK answer
  // (geometry NONE and the reason). kNotFound for an unknown frame or joint, kInvalidArgument
  // for an empty tip, a base that is not an ancestor of the tip or a bad configuration.
  absl::Status DescribeChain(const v1::DescribeChainRequest& req, v1::DescribeChainResponse* resp,
                             const CallContext& cc);
  // Animation (issue 7): keyframe interpolation, Cartesian paths, motion playback (FK of a
  // whole clip). --max_batch bounds samples / keys / played motion frames.
  absl::Status Interpolate(const v1::InterpolateRequest& req, v1::InterpolateResponse* resp,
                           const CallContext& cc);
  absl::Status ComputeCartesianPath(const v1::ComputeCartesianPathRequest& req,
                                    v1::ComputeCartesianPathResponse* resp, const CallContext& cc);
  absl::Status PlayMotion(const v1::PlayMotionRequest& req, v1::PlayMotionResponse* resp,
                          const CallContext& cc);
  // Motion tools (issue 18, motion_handlers.cc): clip utilities, contacts, solving a clip with
  // goals, retargeting, BVH export. --max_batch bounds the frames of a clip (in and out),
  // --max_message_mb the answer; IK work is bounded by ik_options.timeout_ms for the whole call
  // (0: --max_ik_timeout_ms) and the call's deadline.
  absl::Status EditMotion(const v1::EditMotionRequest& req, v1::EditMotionResponse* resp,
                          const CallContext& cc);
  absl::Status DetectContacts(const v1::DetectContactsRequest& req,
                              v1::DetectContactsResponse* resp, const CallContext& cc);
  absl::Status SolveMotion(const v1::SolveMotionRequest& req, v1::SolveMotionResponse* resp,
                           const CallContext& cc);
  absl::Status RetargetMotion(const v1::RetargetMotionRequest& req,
                              v1::RetargetMotionResponse* resp, const CallContext& cc);
  absl::Status ExportBvh(const v1::ExportBvhRequest& req, v1::ExportBvhResponse* resp,
                         const CallContext& cc);
  // server_info.cc: the version, the build and the limits (ServiceOptions).
  absl::Status GetServerInfo(const v1::GetServerInfoRequest& req, v1::GetServerInfoResponse* resp,
                             const CallContext& cc);

  // Session
  //
  // The state of one IkSession stream: the skeleton, a leased scratch (held for the whole
  // session) and the previous solution, which seeds the next solve.
  class Session {
   public:
    explicit Session(KinematicsCore* core) : core_(core) {}
    bool is_open() const { return entry_ != nullptr; }
    // Handles one message of the stream, filling `resp`.
    absl::Status Handle(const v1::IkSessionRequest& req, v1::IkSessionResponse* resp,
                        const CallContext& cc);

   private:
    KinematicsCore* core_;
    EntryPtr entry_;
    std::optional<SkeletonEntry::Lease> lease_;
    absl::Duration budget_;
    Eigen::VectorXd q_;  // previous solution (or the opening seed)
    IkResult result_;
    uint64_t steps_ = 0;
  };

 private:
  // Resolve
  //
  // Sets `*entry` to the entry of the request's inline_skeleton (registered) or skeleton_id
  // (found); the first step of every handler but GetSkeleton.
  template <typename Request>
  absl::Status Resolve(const Request& req, const CallContext& cc, EntryPtr* entry) {
    absl::StatusOr<EntryPtr> found = Resolve(
        req.has_inline_skeleton() ? &req.inline_skeleton() : nullptr, req.skeleton_id(), cc);
    if (!found.ok()) return found.status();
    *entry = *std::move(found);
    return absl::OkStatus();
  }
  absl::StatusOr<EntryPtr> Resolve(const v1::SkeletonSource* inline_skeleton,
                                   const std::string& skeleton_id, const CallContext& cc);
  // CompileSkeleton within --max_frames and --max_dof; errors prefixed with `field`.
  absl::StatusOr<std::shared_ptr<const Model>> CompileChecked(const Skeleton& skeleton,
                                                              absl::string_view field) const;
  // A request's clip: its skeleton entry (resolved as every handler does; `same_as` when the
  // message names none and may share another clip's) and its frames (the message's, or an
  // inline BVH's own MOTION), checked (CheckMotion) within --max_batch frames. Errors are
  // prefixed with `field`.
  struct ResolvedMotion {
    EntryPtr entry;
    Motion motion;
  };
  absl::StatusOr<ResolvedMotion> ResolveMotion(const v1::Motion& m, absl::string_view field,
                                               const CallContext& cc,
                                               const EntryPtr* same_as = nullptr);
  // A clip into an answer; kResourceExhausted beyond --max_message_mb.
  absl::Status MotionToProto(const Motion& motion, const SkeletonEntry& entry,
                             absl::string_view field, v1::MotionClip* out) const;
  // The per-frame IK template of SolveMotion / RetargetMotion (WholeCallIkOptionsFromProto,
  // the call's deadline and cancellation); `threads` checked within the machine's cores.
  absl::Status MotionIkFromProto(const v1::IkOptions& ik_options, int threads,
                                 const CallContext& cc, IkRequest* ik) const;
  // Deadline for an IK solve starting now with `budget`, inside the call's deadline.
  absl::StatusOr<absl::Time> IkDeadline(absl::Duration budget, const CallContext& cc) const;

  SkeletonCache* cache_;
  const ServiceOptions options_;
  CpuPool* pool_ = nullptr;
  std::function<void(v1::StopReason)> ik_stop_observer_;
  // Recent peaks (halving every second) of the pool's scheduling delay and of IK overshoot.
  class DecayingPeak {
   public:
    void Observe(absl::Duration sample);
    absl::Duration Get() const;

   private:
    mutable std::mutex mu_;                     // guards both fields
    absl::Duration peak_ ABSL_GUARDED_BY(mu_);  // as of `at_`
    absl::Time at_ ABSL_GUARDED_BY(mu_) = absl::InfinitePast();
  };
  DecayingPeak delay_peak_;
  DecayingPeak overshoot_peak_;
};

// Prefixed: `s` with `field` prefixed to its message, keeping its code (OK stays OK).
absl::Status Prefixed(const absl::Status& s, absl::string_view field);

// CheckConfigurationSize
//
// kInvalidArgument "<field>: N values, expected nq = M (skeleton 'name')" unless `size` is
// model.nq: the size check of a request's single configuration.
absl::Status CheckConfigurationSize(const Model& model, int size, absl::string_view field);

// LookupFrame
//
// The frame of `model` named `name`; kNotFound naming `field`, the name and the skeleton.
absl::StatusOr<FrameIndex> LookupFrame(const Model& model, const std::string& name,
                                       absl::string_view field);

}  // namespace kin::server

#endif  // KINEMATICS_SERVER_CORE_H_
