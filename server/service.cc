// File: server/service.cc

#include "server/service.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include "absl/container/inlined_vector.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "kinematics/bvh.h"
#include "kinematics/cartesian_path.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/interpolation.h"
#include "kinematics/jacobian.h"
#include "kinematics/text.h"
#include "server/convert.h"
#include "server/log.h"
#include "server/status_mapping.h"

#include <google/protobuf/stubs/logging.h>
#include <grpcpp/support/proto_buffer_reader.h>
#include <grpcpp/support/proto_buffer_writer.h>
#if defined(__SANITIZE_THREAD__)
#include <sanitizer/tsan_interface.h>
#endif

namespace kin::server {
namespace {

// Prefixes `field` to a library status, keeping its code.
absl::Status Prefixed(const absl::Status& s, absl::string_view field) {
  if (s.ok()) return s;
  return absl::Status(s.code(), absl::StrCat(field, ": ", s.message()));
}

absl::StatusOr<FrameIndex> LookupFrame(const Model& model, const std::string& name,
                                       absl::string_view field) {
  auto it = model.frame_by_name.find(name);
  if (it == model.frame_by_name.end()) {
    return absl::NotFoundError(absl::StrCat(field, ": ", Echo(name),
                                            " is not a frame of skeleton ",
                                            Echo(model.skeleton.name)));
  }
  return FrameIndex(it->second);
}

int PoseSize(v1::PoseLayout layout) { return layout == v1::POSE_LAYOUT_MATRIX_4X4 ? 16 : 7; }

// PoseSelection: which frames' poses an answer holds, relative to which frame, in which layout
// (the `layout`, `frames` and `reference_frame` fields ForwardKinematics and PlayMotion share).
struct PoseSelection {
  absl::InlinedVector<FrameIndex, 8> frames;  // empty request field: every frame
  FrameIndex reference = kRootFrame;
  int pose_size = 7;
};

template <typename Request>
absl::StatusOr<PoseSelection> SelectPoses(const Model& model, const Request& req) {
  switch (req.layout()) {
    case v1::POSE_LAYOUT_UNSPECIFIED:
    case v1::POSE_LAYOUT_POSITION_QUATERNION:
    case v1::POSE_LAYOUT_MATRIX_4X4:
      break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("layout: unknown PoseLayout value ", static_cast<int>(req.layout())));
  }
  PoseSelection selection;
  if (req.frames().empty()) {
    selection.frames.reserve(model.num_frames());
    for (int i = 0; i < model.num_frames(); ++i) selection.frames.push_back(FrameIndex(i));
  } else {
    for (int i = 0; i < req.frames_size(); ++i) {
      absl::StatusOr<FrameIndex> f =
          LookupFrame(model, req.frames(i), absl::StrCat("frames[", i, "]"));
      if (!f.ok()) return f.status();
      selection.frames.push_back(*f);
    }
  }
  if (!req.reference_frame().empty()) {
    absl::StatusOr<FrameIndex> f = LookupFrame(model, req.reference_frame(), "reference_frame");
    if (!f.ok()) return f.status();
    selection.reference = *f;
  }
  selection.pose_size = PoseSize(req.layout());
  return selection;
}

// Writes reference_T_frame in the layout of `pose_size` values.
inline void WritePose(const Pose& p, int pose_size, double* out) {
  if (pose_size == 7) {
    out[0] = p.translation.x();
    out[1] = p.translation.y();
    out[2] = p.translation.z();
    Eigen::Quaterniond q(p.rotation);
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    out[3] = q.w();
    out[4] = q.x();
    out[5] = q.y();
    out[6] = q.z();
    return;
  }
  for (int r = 0; r < 3; ++r) {
    out[4 * r + 0] = p.rotation(r, 0);
    out[4 * r + 1] = p.rotation(r, 1);
    out[4 * r + 2] = p.rotation(r, 2);
    out[4 * r + 3] = p.translation[r];
  }
  out[12] = 0.0;
  out[13] = 0.0;
  out[14] = 0.0;
  out[15] = 1.0;
}

std::string SourceKey(const v1::SkeletonSource& source) {
  std::string bytes;
  {
    google::protobuf::io::StringOutputStream stream(&bytes);
    google::protobuf::io::CodedOutputStream coded(&stream);
    coded.SetSerializationDeterministic(true);
    source.SerializeToCodedStream(&coded);
  }
  return Sha256Hex(bytes);
}

}  // namespace

absl::Status CallContext::Check(absl::string_view what) const {
  if (Cancelled()) return absl::CancelledError(absl::StrCat(what, ": the call was cancelled"));
  if (deadline != absl::InfiniteFuture() && absl::Now() >= deadline) {
    return absl::DeadlineExceededError(
        absl::StrCat(what, ": the call's deadline passed before the work was done"));
  }
  return absl::OkStatus();
}

CallContext MakeCallContext(const grpc::ServerContextBase* ctx) {
  CallContext cc;
  cc.grpc_context = ctx;
  const auto deadline = ctx->deadline();
  const auto now = std::chrono::system_clock::now();
  // gRPC reports "no deadline" as a far-future time point.
  if (deadline < now + std::chrono::hours(24 * 365)) {
    cc.deadline = absl::FromChrono(deadline);
  }
  return cc;
}

// ---------------------------------------------------------------------------------------------
// KinematicsCore
// ---------------------------------------------------------------------------------------------

absl::StatusOr<EntryPtr> KinematicsCore::RegisterSkeleton(const Skeleton& skeleton,
                                                          absl::string_view field, bool* already) {
  absl::StatusOr<std::shared_ptr<const Model>> model = CompileChecked(skeleton, field);
  if (!model.ok()) return model.status();
  return cache_->Insert(*std::move(model), /*source_key=*/"", already);
}

absl::StatusOr<EntryPtr> KinematicsCore::Register(const v1::SkeletonSource& source,
                                                  absl::string_view field, bool* already,
                                                  const CallContext* cc) {
  const auto live = [&](absl::string_view phase) {
    return cc == nullptr ? absl::OkStatus() : cc->Check(absl::StrCat(field, ": ", phase));
  };
  // One parse + compile per distinct source, also when many clients send the same inline
  // skeleton at once (their first requests wait for the one build).
  return cache_->FindOrBuildBySource(
      SourceKey(source),
      [&]() -> absl::StatusOr<std::shared_ptr<const Model>> {
        if (absl::Status s = live("before parsing"); !s.ok()) return s;
        if (options_.testing_register_stall > absl::ZeroDuration()) {
          absl::SleepFor(options_.testing_register_stall);
        }
        absl::StatusOr<Skeleton> parsed = SkeletonFromSource(source, field, options_.max_frames);
        if (!parsed.ok()) return parsed.status();
        if (absl::Status s = live("after parsing, before compiling"); !s.ok()) return s;
        absl::StatusOr<std::shared_ptr<const Model>> model = CompileChecked(*parsed, field);
        if (!model.ok()) return model.status();
        if (absl::Status s = live("after compiling"); !s.ok()) return s;
        return model;
      },
      already, cc == nullptr ? absl::InfiniteFuture() : cc->deadline);
}

absl::StatusOr<std::shared_ptr<const Model>> KinematicsCore::CompileChecked(
    const Skeleton& skeleton, absl::string_view field) const {
  // --max_frames counts frames (links, bones, BVH channels and end sites), not joints.
  if (skeleton.frames.size() > static_cast<size_t>(options_.max_frames)) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ": skeleton ", Echo(skeleton.name), " has ", skeleton.frames.size(),
        " frames, more than the server's limit --max_frames = ", options_.max_frames));
  }
  ValidationOptions validation;
  validation.max_joints = options_.max_frames;
  absl::StatusOr<std::shared_ptr<const Model>> model = CompileSkeleton(skeleton, validation);
  if (!model.ok()) return Prefixed(model.status(), field);
  if ((*model)->nv > options_.max_dof) {
    return absl::ResourceExhaustedError(absl::StrCat(
        field, ": skeleton '", skeleton.name, "' has ", (*model)->nv,
        " degrees of freedom, more than the server's limit --max_dof = ", options_.max_dof));
  }
  return model;
}

template <typename Request>
absl::StatusOr<EntryPtr> KinematicsCore::Resolve(const Request& req, const CallContext& cc) {
  if (req.has_inline_skeleton()) {
    bool already = false;
    return Register(req.inline_skeleton(), "inline_skeleton", &already, &cc);
  }
  if (req.skeleton_id().empty()) {
    return absl::InvalidArgumentError(
        "skeleton_id: empty; give a registered skeleton_id or an inline_skeleton");
  }
  return cache_->Find(req.skeleton_id());
}

absl::Status KinematicsCore::RegisterSkeleton(const v1::RegisterSkeletonRequest& req,
                                              v1::RegisterSkeletonResponse* resp,
                                              const CallContext& cc) {
  if (!req.has_source()) {
    return absl::InvalidArgumentError("source: not set; give a skeleton, urdf or bvh");
  }
  bool already = false;
  absl::StatusOr<EntryPtr> entry = Register(req.source(), "source", &already, &cc);
  if (!entry.ok()) return entry.status();
  FillSkeletonInfo((*entry)->model(), (*entry)->id(), resp->mutable_info());
  resp->set_already_registered(already);
  return absl::OkStatus();
}

absl::Status KinematicsCore::GetSkeleton(const v1::GetSkeletonRequest& req,
                                         v1::GetSkeletonResponse* resp, const CallContext& /*cc*/) {
  if (req.skeleton_id().empty()) return absl::InvalidArgumentError("skeleton_id: empty");
  absl::StatusOr<EntryPtr> entry = cache_->Find(req.skeleton_id());
  if (!entry.ok()) return entry.status();
  SkeletonToProto((*entry)->model().skeleton, resp->mutable_skeleton());
  FillSkeletonInfo((*entry)->model(), (*entry)->id(), resp->mutable_info());
  return absl::OkStatus();
}

absl::Status KinematicsCore::ForwardKinematics(const v1::ForwardKinematicsRequest& req,
                                               v1::ForwardKinematicsResponse* resp,
                                               const CallContext& cc) {
  absl::StatusOr<EntryPtr> entry_or = Resolve(req, cc);
  if (!entry_or.ok()) return entry_or.status();
  const EntryPtr entry = *std::move(entry_or);
  const Model& model = entry->model();
  const int nq = model.nq;
  const int values = req.configurations_size();
  int64_t n = 0;
  if (nq == 0) {
    if (values != 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "configurations: ", values, " values given but skeleton '", model.skeleton.name,
          "' has nq = 0 (give none)"));
    }
    n = 1;
  } else {
    if (values == 0 || values % nq != 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "configurations: ", values, " values is not a positive multiple of nq = ", nq,
          " (skeleton '", model.skeleton.name, "')"));
    }
    n = values / nq;
  }
  if (n > options_.max_batch) {
    return absl::ResourceExhaustedError(absl::StrCat("configurations: ", n,
                                                     " configurations, more than the server's "
                                                     "limit --max_batch = ",
                                                     options_.max_batch));
  }
  absl::StatusOr<PoseSelection> selection = SelectPoses(model, req);
  if (!selection.ok()) return selection.status();
  const auto& frames = selection->frames;
  const FrameIndex reference = selection->reference;
  const int pose_size = selection->pose_size;
  const int64_t num_frames = static_cast<int64_t>(frames.size());
  const int64_t out_values = n * num_frames * pose_size;
  if (out_values * static_cast<int64_t>(sizeof(double)) >
      static_cast<int64_t>(options_.max_message_bytes)) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "configurations: the answer (", n, " configurations x ", num_frames, " frames x ",
        pose_size, " values) would exceed the server's message limit --max_message_mb = ",
        options_.max_message_bytes >> 20, "; ask for fewer frames or split the batch"));
  }
  google::protobuf::RepeatedField<double>* poses = resp->mutable_poses();
  poses->Resize(static_cast<int>(out_values), 0.0);
  double* out = poses->mutable_data();
  const double* q = req.configurations().data();

  // FK of configurations [k0, k1) with `ws`, into their slots of `out`.
  const int64_t stride = num_frames * pose_size;
  auto process = [&](int64_t k0, int64_t k1, Workspace& ws) -> absl::Status {
    double* o = out + k0 * stride;
    for (int64_t k = k0; k < k1; ++k) {
      absl::Status s =
          kin::ForwardKinematics(model, ws, Eigen::Map<const Eigen::VectorXd>(q + k * nq, nq));
      if (!s.ok()) {
        return Prefixed(s, absl::StrCat("configurations[", k, "] (values ", k * nq, "..",
                                        k * nq + nq - 1, ")"));
      }
      if (reference == kRootFrame) {
        for (const FrameIndex f : frames) {
          WritePose(ws.world_T_frame[f.value], pose_size, o);
          o += pose_size;
        }
      } else {
        const Pose reference_T_world = ws.world_T_frame[reference.value].Inverse();
        for (const FrameIndex f : frames) {
          WritePose(reference_T_world * ws.world_T_frame[f.value], pose_size, o);
          o += pose_size;
        }
      }
    }
    return absl::OkStatus();
  };
  constexpr int64_t kChunk = 2048;  // configurations per chunk (deadline checked between)
  if (pool_ == nullptr || n < 2 * kChunk || pool_->num_threads() < 2) {
    SkeletonEntry::Lease lease = entry->Acquire();
    for (int64_t k0 = 0; k0 < n; k0 += kChunk) {
      if (k0 > 0) {
        if (absl::Status s = cc.Check("ForwardKinematics"); !s.ok()) return s;
      }
      if (absl::Status s = process(k0, std::min(n, k0 + kChunk), lease->ws); !s.ok()) return s;
    }
  } else {
    // A large batch is split in chunks that this thread and idle pool workers claim in turn.
    // A helper that starts after the work is done returns at once; this thread waits only for
    // helpers busy with a claimed chunk, so a full queue cannot deadlock it.
    struct Job {
      std::atomic<int64_t> next{0};
      std::mutex mu;
      std::condition_variable cv;
      bool done = false;
      int active = 0;
      int64_t error_at = INT64_MAX;
      absl::Status error;
    };
    auto job = std::make_shared<Job>();
    auto run = [&, job](bool helper) {
      if (helper) {
        std::lock_guard<std::mutex> lock(job->mu);
        if (job->done) return;
        ++job->active;
      }
      {
        SkeletonEntry::Lease lease = entry->Acquire();
        for (;;) {
          const int64_t k0 = job->next.fetch_add(kChunk);
          if (k0 >= n) break;
          absl::Status s = cc.Check("ForwardKinematics");
          if (s.ok()) s = process(k0, std::min(n, k0 + kChunk), lease->ws);
          if (!s.ok()) {
            std::lock_guard<std::mutex> lock(job->mu);
            if (k0 < job->error_at) {
              job->error_at = k0;
              job->error = std::move(s);  // moved, never shared between threads
            }
            job->next.store(n);  // stop everyone
            break;
          }
        }
      }
      if (helper) {
        std::lock_guard<std::mutex> lock(job->mu);
        if (--job->active == 0) job->cv.notify_all();
      }
    };
    const int helpers =
        static_cast<int>(std::min<int64_t>(pool_->num_threads() - 1, n / kChunk - 1));
    for (int h = 0; h < helpers; ++h) {
      // `run` refers to this frame's locals: safe because this thread waits below for every
      // helper that got past the `done` check.
      // Optional help: when the queue is full the owner does the work alone.
      (void)pool_->TrySubmit([run]() mutable { run(true); });
    }
    run(false);
    std::unique_lock<std::mutex> lock(job->mu);
    job->done = true;
    job->cv.wait(lock, [&] { return job->active == 0; });
    if (!job->error.ok()) return std::move(job->error);
  }
  for (const FrameIndex f : frames) resp->add_frames(model.frame_names[f.value]);
  resp->set_num_configurations(static_cast<int32_t>(n));
  resp->set_pose_size(pose_size);
  if (req.has_inline_skeleton()) resp->set_skeleton_id(entry->id());
  return absl::OkStatus();
}

absl::Status KinematicsCore::ComputeJacobian(const v1::ComputeJacobianRequest& req,
                                             v1::ComputeJacobianResponse* resp,
                                             const CallContext& cc) {
  absl::StatusOr<EntryPtr> entry_or = Resolve(req, cc);
  if (!entry_or.ok()) return entry_or.status();
  const EntryPtr entry = *std::move(entry_or);
  const Model& model = entry->model();
  if (req.configuration_size() != model.nq) {
    return absl::InvalidArgumentError(absl::StrCat("configuration: ", req.configuration_size(),
                                                   " values, expected nq = ", model.nq,
                                                   " (skeleton '", model.skeleton.name, "')"));
  }
  if (req.frame().empty()) return absl::InvalidArgumentError("frame: empty, name a frame");
  absl::StatusOr<FrameIndex> frame = LookupFrame(model, req.frame(), "frame");
  if (!frame.ok()) return frame.status();
  FrameIndex expressed_in = kRootFrame;
  if (!req.expressed_in().empty()) {
    absl::StatusOr<FrameIndex> f = LookupFrame(model, req.expressed_in(), "expressed_in");
    if (!f.ok()) return f.status();
    expressed_in = *f;
  }
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  if (req.has_point()) {
    point = Eigen::Vector3d(req.point().x(), req.point().y(), req.point().z());
    if (!point.allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat("point: non-finite value (", point.x(),
                                                     ", ", point.y(), ", ", point.z(), ")"));
    }
  }
  SkeletonEntry::Lease lease = entry->Acquire();
  absl::Status s = kin::ComputeJacobian(
      model, lease->ws,
      Eigen::Map<const Eigen::VectorXd>(req.configuration().data(), model.nq), *frame, point,
      expressed_in, lease->jacobian);
  if (!s.ok()) return Prefixed(s, "configuration");
  const int nv = model.nv;
  resp->set_rows(6);
  resp->set_cols(nv);
  google::protobuf::RepeatedField<double>* j = resp->mutable_jacobian();
  j->Resize(6 * nv, 0.0);
  double* out = j->mutable_data();
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < nv; ++c) *out++ = lease->jacobian(r, c);
  }
  if (req.has_inline_skeleton()) resp->set_skeleton_id(entry->id());
  return absl::OkStatus();
}

void KinematicsCore::DecayingPeak::Observe(absl::Duration sample) {
  const absl::Time now = absl::Now();
  std::lock_guard<std::mutex> lock(mu_);
  const absl::Duration decayed =
      at_ == absl::InfinitePast() ? absl::ZeroDuration()
                                  : peak_ * std::exp2(-absl::ToDoubleSeconds(now - at_));
  peak_ = std::max(sample, decayed);
  at_ = now;
}

absl::Duration KinematicsCore::DecayingPeak::Get() const {
  const absl::Time now = absl::Now();
  std::lock_guard<std::mutex> lock(mu_);
  if (at_ == absl::InfinitePast()) return absl::ZeroDuration();
  return peak_ * std::exp2(-absl::ToDoubleSeconds(now - at_));
}

void KinematicsCore::ObserveSchedulingDelay(absl::Duration delay) { delay_peak_.Observe(delay); }

void KinematicsCore::ObserveIkOvershoot(absl::Duration overshoot) {
  overshoot_peak_.Observe(overshoot);
}

absl::Duration KinematicsCore::IkMargin(absl::Duration remaining) const {
  const absl::Duration load = 2 * std::max(delay_peak_.Get(), overshoot_peak_.Get());
  const absl::Duration margin = std::max({options_.ik_deadline_margin, load, remaining / 10});
  return std::min(margin, remaining / 2);
}

absl::StatusOr<absl::Time> KinematicsCore::IkDeadline(absl::Duration budget,
                                                      const CallContext& cc) const {
  const absl::Time now = absl::Now();
  absl::Time deadline = now + budget;
  if (cc.deadline != absl::InfiniteFuture()) {
    const absl::Duration remaining = cc.deadline - now;
    if (remaining <= absl::ZeroDuration()) {
      return absl::DeadlineExceededError("the call's deadline passed before IK could start");
    }
    // Leave time to send the answer (and for the solver's coarse deadline checks).
    deadline = std::min(deadline, cc.deadline - IkMargin(remaining));
  }
  return deadline;
}

absl::Status KinematicsCore::SolveIk(const v1::SolveIkRequest& req, v1::SolveIkResponse* resp,
                                     const CallContext& cc) {
  absl::StatusOr<EntryPtr> entry_or = Resolve(req, cc);
  if (!entry_or.ok()) return entry_or.status();
  const EntryPtr entry = *std::move(entry_or);
  const Model& model = entry->model();
  if (req.problems().empty()) {
    return absl::InvalidArgumentError("problems: empty, give at least one IK problem");
  }
  if (req.problems_size() > options_.max_batch) {
    return absl::ResourceExhaustedError(absl::StrCat("problems: ", req.problems_size(),
                                                     " problems, more than the server's limit "
                                                     "--max_batch = ",
                                                     options_.max_batch));
  }
  SkeletonEntry::Lease lease = entry->Acquire();
  IkRequest& ik = lease->ik.request;
  absl::Duration budget;
  if (absl::Status s =
          IkOptionsFromProto(req.options(), /*session=*/false, options_.ik, "options", &ik, &budget);
      !s.ok())
    return s;
  for (int i = 0; i < req.problems_size(); ++i) {
    const v1::IkProblem& problem = req.problems(i);
    const std::string field = absl::StrCat("problems[", i, "]");
    if (absl::Status s = SeedFromProto(model, problem.seed(), absl::StrCat(field, ".seed"), &ik);
        !s.ok())
      return s;
    if (absl::Status s = IkTargetsFromProto(problem.targets(), absl::StrCat(field, ".targets"), &ik);
        !s.ok())
      return s;
    absl::StatusOr<absl::Time> deadline = IkDeadline(budget, cc);
    if (!deadline.ok()) return Prefixed(deadline.status(), field);
    if (cc.Cancelled()) return absl::CancelledError(absl::StrCat(field, ": call cancelled"));
    ik.deadline = *deadline;
    // The solve polls the call's cancellation with its clock; the pooled request must not keep
    // a reference to this call afterwards.
    ik.cancelled = [&cc] { return cc.Cancelled(); };
    absl::StatusOr<IkResult> result = kin::SolveIk(model, lease->ik.ws, ik);
    ik.cancelled = nullptr;
    // Ran to its stop time (stopped for it, or cancelled past it): the transport measures how
    // late the answer leaves.
    if (absl::Now() > ik.deadline) cc.ik_stop = ik.deadline;
    if (cc.Cancelled()) return absl::CancelledError(absl::StrCat(field, ": call cancelled"));
    if (!result.ok()) return Prefixed(result.status(), field);
    IkResultToProto(*result, resp->add_results());
  }
  if (req.has_inline_skeleton()) resp->set_skeleton_id(entry->id());
  return absl::OkStatus();
}

absl::Status KinematicsCore::Session::Handle(const v1::IkSessionRequest& req,
                                             v1::IkSessionResponse* resp,
                                             const CallContext& cc) {
  const ServiceOptions& options = core_->options_;
  if (req.kind_case() == v1::IkSessionRequest::kOpen) {
    if (is_open()) {
      return absl::FailedPreconditionError("open: the session is already open; send targets");
    }
    const v1::IkSessionOpen& open = req.open();
    absl::StatusOr<EntryPtr> entry = core_->Resolve(open, cc);
    if (!entry.ok()) return Prefixed(entry.status(), "open");
    SkeletonEntry::Lease lease = (*entry)->Acquire();
    IkRequest& ik = lease->ik.request;
    if (absl::Status s =
            IkOptionsFromProto(open.options(), /*session=*/true, options.ik, "open.options", &ik,
                               &budget_);
        !s.ok())
      return s;
    const Model& model = (*entry)->model();
    if (absl::Status s = SeedFromProto(model, open.seed(), "open.seed", &ik); !s.ok()) return s;
    q_ = ik.seed.size() == 0 ? MidRangeConfiguration(model) : ik.seed;
    if (ik.seed.size() != 0) {
      if (absl::Status s = CheckConfiguration(model, q_); !s.ok()) return Prefixed(s, "open.seed");
    }
    entry_ = *std::move(entry);
    lease_.emplace(std::move(lease));
    FillSkeletonInfo(model, entry_->id(), resp->mutable_opened());
    return absl::OkStatus();
  }
  if (req.kind_case() != v1::IkSessionRequest::kTargets) {
    return absl::InvalidArgumentError("kind: neither open nor targets is set");
  }
  if (!is_open()) {
    return absl::FailedPreconditionError(
        "targets: the session is not open; the first message must be 'open'");
  }
  const v1::IkSessionTargets& step = req.targets();
  const Model& model = entry_->model();
  IkRequest& ik = (*lease_)->ik.request;
  if (!step.reseed().empty()) {
    if (absl::Status s = SeedFromProto(model, step.reseed(), "targets.reseed", &ik); !s.ok())
      return s;
    if (absl::Status s = CheckConfiguration(model, ik.seed); !s.ok())
      return Prefixed(s, "targets.reseed");
  } else {
    ik.seed = q_;  // warm start from the previous solution (no reallocation: same size)
  }
  if (absl::Status s = IkTargetsFromProto(step.targets(), "targets.targets", &ik); !s.ok())
    return s;
  absl::StatusOr<absl::Time> deadline = core_->IkDeadline(budget_, cc);
  if (!deadline.ok()) return deadline.status();
  ik.deadline = *deadline;
  ik.cancelled = [&cc] { return cc.Cancelled(); };
  absl::StatusOr<IkResult> result = kin::SolveIk(model, (*lease_)->ik.ws, ik);
  ik.cancelled = nullptr;
  if (!result.ok()) return Prefixed(result.status(), "targets");
  if (absl::Now() > ik.deadline) cc.ik_stop = ik.deadline;
  // Continuity across 2 pi: the solver compares unbounded revolute joints modulo 2 pi, so a
  // solution may come back wound by whole turns; bring each to the turn nearest the previous
  // value (same poses, no jump in the joint trajectory).
  for (const int32_t frame : model.actuated_frames) {
    if (model.joint_type[frame] != JointType::kRevolute) continue;
    const int v = model.idx_v[frame];
    if (std::isfinite(model.lower[v]) || std::isfinite(model.upper[v])) continue;
    const int qi = model.idx_q[frame];
    const double previous = ik.seed[qi];
    result->q[qi] = previous + std::remainder(result->q[qi] - previous, 2.0 * M_PI);
  }
  q_ = result->q;
  ++steps_;
  IkResultToProto(*result, resp->mutable_result());
  resp->set_sequence(step.sequence());
  (void)options;
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------------------------
// Animation: Interpolate, ComputeCartesianPath, PlayMotion
// ---------------------------------------------------------------------------------------------

absl::Status KinematicsCore::Interpolate(const v1::InterpolateRequest& req,
                                         v1::InterpolateResponse* resp, const CallContext& cc) {
  absl::StatusOr<EntryPtr> entry_or = Resolve(req, cc);
  if (!entry_or.ok()) return entry_or.status();
  const EntryPtr entry = *std::move(entry_or);
  const Model& model = entry->model();
  const int nq = model.nq;
  const int nv = model.nv;
  if (req.keyframes().empty()) {
    return absl::InvalidArgumentError("keyframes: empty, give at least one keyframe");
  }
  if (req.keyframes_size() > options_.max_batch) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "keyframes: ", req.keyframes_size(),
        " keyframes, more than the server's limit --max_batch = ", options_.max_batch));
  }
  std::vector<Keyframe> keys(req.keyframes_size());
  for (int i = 0; i < req.keyframes_size(); ++i) {
    const v1::Keyframe& k = req.keyframes(i);
    if (!std::isfinite(k.time())) {
      return absl::InvalidArgumentError(
          absl::StrCat("keyframes[", i, "].time: ", k.time(), " is not finite"));
    }
    if (i > 0 && !(k.time() - keys[i - 1].time >= kMinKeySpacing)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "keyframes[", i, "].time: ", FormatDouble(k.time()), " s is not at least ",
          FormatDouble(kMinKeySpacing), " s after keyframes[", i - 1,
          "].time = ", FormatDouble(keys[i - 1].time), " s (times must increase)"));
    }
    if (k.configuration_size() != nq) {
      return absl::InvalidArgumentError(absl::StrCat(
          "keyframes[", i, "].configuration: ", k.configuration_size(),
          " values, expected nq = ", nq, " (skeleton '", model.skeleton.name, "')"));
    }
    keys[i].time = k.time();
    keys[i].q = Eigen::Map<const Eigen::VectorXd>(k.configuration().data(), nq);
    if (absl::Status s = CheckConfiguration(model, keys[i].q); !s.ok()) {
      return Prefixed(s, absl::StrCat("keyframes[", i, "].configuration"));
    }
  }
  InterpolationOptions options;
  switch (req.scalar()) {
    case v1::SCALAR_INTERPOLATION_UNSPECIFIED:
    case v1::SCALAR_INTERPOLATION_LINEAR:
      options.scalar = ScalarInterpolation::kLinear;
      break;
    case v1::SCALAR_INTERPOLATION_CUBIC:
      options.scalar = ScalarInterpolation::kCubic;
      break;
    default:
      return absl::InvalidArgumentError(absl::StrCat(
          "scalar: unknown ScalarInterpolation value ", static_cast<int>(req.scalar())));
  }
  switch (req.rotation()) {
    case v1::ROTATION_INTERPOLATION_UNSPECIFIED:
    case v1::ROTATION_INTERPOLATION_SLERP:
      options.rotation = RotationInterpolation::kSlerp;
      break;
    case v1::ROTATION_INTERPOLATION_SQUAD:
      options.rotation = RotationInterpolation::kSquad;
      break;
    default:
      return absl::InvalidArgumentError(absl::StrCat(
          "rotation: unknown RotationInterpolation value ", static_cast<int>(req.rotation())));
  }
  options.clamp_to_limits = req.clamp_to_limits();
  const double t0 = keys.front().time;
  const double t1 = keys.back().time;
  std::vector<double> times;
  if (!req.sample_times().empty()) {
    if (req.rate_hz() != 0.0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "rate_hz: ", req.rate_hz(), " given together with ", req.sample_times_size(),
          " sample_times; give one of them"));
    }
    if (req.sample_times_size() > options_.max_batch) {
      return absl::ResourceExhaustedError(absl::StrCat(
          "sample_times: ", req.sample_times_size(),
          " samples, more than the server's limit --max_batch = ", options_.max_batch));
    }
    times.assign(req.sample_times().begin(), req.sample_times().end());
    for (size_t i = 0; i < times.size(); ++i) {
      if (!(times[i] >= t0 && times[i] <= t1)) {
        return absl::InvalidArgumentError(absl::StrCat(
            "sample_times[", i, "]: ", times[i], " s is outside the keys' time range [", t0,
            ", ", t1, "] s"));
      }
    }
  } else {
    const double rate = req.rate_hz();
    if (!std::isfinite(rate) || rate <= 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "rate_hz: ", rate, " must be finite and > 0 when sample_times is empty"));
    }
    const double estimate = (t1 - t0) * rate + 1.0;
    if (!(estimate <= static_cast<double>(options_.max_batch) + 1.0)) {
      return absl::ResourceExhaustedError(absl::StrCat(
          "rate_hz: ", rate, " Hz over [", t0, ", ", t1, "] s gives about ", estimate,
          " samples, more than the server's limit --max_batch = ", options_.max_batch));
    }
    absl::StatusOr<std::vector<double>> sampled =
        SampleTimes(t0, t1, rate, options_.max_batch);
    if (!sampled.ok()) return Prefixed(sampled.status(), "rate_hz");
    times = *std::move(sampled);
  }
  const int64_t count = static_cast<int64_t>(times.size());
  if (count * (1 + nq + 2 * nv) * static_cast<int64_t>(sizeof(double)) >
      static_cast<int64_t>(options_.max_message_bytes)) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "sample_times: the answer (", count, " samples x (1 + ", nq, " + 2 x ", nv,
        ") values) would exceed the server's message limit --max_message_mb = ",
        options_.max_message_bytes >> 20));
  }
  resp->mutable_positions()->Resize(static_cast<int>(count * nq), 0.0);
  resp->mutable_velocities()->Resize(static_cast<int>(count * nv), 0.0);
  resp->mutable_accelerations()->Resize(static_cast<int>(count * nv), 0.0);
  double* pos = resp->mutable_positions()->mutable_data();
  double* vel = resp->mutable_velocities()->mutable_data();
  double* acc = resp->mutable_accelerations()->mutable_data();
  int violations = 0;
  std::string first_violation;
  // Chunks of samples, the deadline checked between them (the curve depends on the keys only,
  // so chunking changes nothing in the values).
  constexpr int64_t kChunk = 4096;
  for (int64_t c0 = 0; c0 < count; c0 += kChunk) {
    if (c0 > 0) {
      if (absl::Status s = cc.Check("Interpolate"); !s.ok()) return s;
    }
    const int64_t len = std::min(kChunk, count - c0);
    absl::StatusOr<Trajectory> traj = InterpolateKeyframes(
        model, keys, absl::MakeConstSpan(times.data() + c0, static_cast<size_t>(len)), options);
    if (!traj.ok()) return Prefixed(traj.status(), "keyframes");
    for (int64_t k = 0; k < len; ++k) {
      for (int i = 0; i < nq; ++i) pos[(c0 + k) * nq + i] = traj->positions(i, k);
      for (int i = 0; i < nv; ++i) {
        vel[(c0 + k) * nv + i] = traj->velocities(i, k);
        acc[(c0 + k) * nv + i] = traj->accelerations(i, k);
      }
    }
    if (traj->limit_violations > 0 && first_violation.empty()) {
      first_violation = c0 == 0 ? traj->first_violation
                                : absl::StrCat("(in the samples from ", c0, ") ",
                                               traj->first_violation);
    }
    violations += traj->limit_violations;
  }
  resp->set_count(static_cast<int32_t>(count));
  resp->set_nq(nq);
  resp->set_nv(nv);
  resp->mutable_times()->Assign(times.begin(), times.end());
  resp->set_limit_violations(violations);
  resp->set_first_violation(first_violation);
  if (req.has_inline_skeleton()) resp->set_skeleton_id(entry->id());
  return absl::OkStatus();
}

namespace {

v1::CartesianPathStop CartesianStopToProto(CartesianPathStop stop) {
  switch (stop) {
    case CartesianPathStop::kCompleted:
      return v1::CARTESIAN_PATH_STOP_COMPLETED;
    case CartesianPathStop::kIkFailed:
      return v1::CARTESIAN_PATH_STOP_IK_FAILED;
    case CartesianPathStop::kJump:
      return v1::CARTESIAN_PATH_STOP_JUMP;
    case CartesianPathStop::kDeadline:
      return v1::CARTESIAN_PATH_STOP_DEADLINE;
  }
  return v1::CARTESIAN_PATH_STOP_UNSPECIFIED;
}

// A step size / threshold: 0 means `fallback`; otherwise finite and > 0.
absl::StatusOr<double> PositiveOr(double value, double fallback, absl::string_view field) {
  if (value == 0.0) return fallback;
  if (!std::isfinite(value) || value < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": ", value, " must be finite and > 0 (0: ", fallback, ")"));
  }
  return value;
}

}  // namespace

absl::Status KinematicsCore::ComputeCartesianPath(const v1::ComputeCartesianPathRequest& req,
                                                  v1::ComputeCartesianPathResponse* resp,
                                                  const CallContext& cc) {
  absl::StatusOr<EntryPtr> entry_or = Resolve(req, cc);
  if (!entry_or.ok()) return entry_or.status();
  const EntryPtr entry = *std::move(entry_or);
  const Model& model = entry->model();
  const int nq = model.nq;
  if (req.start_size() != nq) {
    return absl::InvalidArgumentError(absl::StrCat("start: ", req.start_size(),
                                                   " values, expected nq = ", nq,
                                                   " (skeleton '", model.skeleton.name, "')"));
  }
  if (req.frame().empty()) {
    return absl::InvalidArgumentError("frame: empty, name the frame that moves");
  }
  if (absl::StatusOr<FrameIndex> f = LookupFrame(model, req.frame(), "frame"); !f.ok()) {
    return f.status();
  }
  if (req.waypoints().empty()) {
    return absl::InvalidArgumentError("waypoints: empty, give at least one pose");
  }
  if (req.waypoints_size() > options_.max_batch) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "waypoints: ", req.waypoints_size(),
        " poses, more than the server's limit --max_batch = ", options_.max_batch));
  }
  CartesianPathRequest path;
  path.start = Eigen::Map<const Eigen::VectorXd>(req.start().data(), nq);
  if (absl::Status s = CheckConfiguration(model, path.start); !s.ok()) return Prefixed(s, "start");
  path.frame = req.frame();
  if (req.has_point()) {
    path.point_in_frame = Eigen::Vector3d(req.point().x(), req.point().y(), req.point().z());
    if (!path.point_in_frame.allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "point: non-finite value (", path.point_in_frame.x(), ", ", path.point_in_frame.y(),
          ", ", path.point_in_frame.z(), ")"));
    }
  }
  path.waypoints.resize(req.waypoints_size());
  for (int i = 0; i < req.waypoints_size(); ++i) {
    const v1::Pose& w = req.waypoints(i);
    const std::string field = absl::StrCat("waypoints[", i, "]");
    if (!w.has_position()) {
      return absl::InvalidArgumentError(absl::StrCat(field, ".position: not set"));
    }
    const Eigen::Vector3d p(w.position().x(), w.position().y(), w.position().z());
    if (!p.allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat(field, ".position: non-finite value (",
                                                     p.x(), ", ", p.y(), ", ", p.z(), ")"));
    }
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    if (w.has_orientation()) {
      q = Eigen::Quaterniond(w.orientation().w(), w.orientation().x(), w.orientation().y(),
                             w.orientation().z());
      const double norm = q.norm();
      if (!q.coeffs().allFinite() || std::abs(norm - 1.0) > 1e-6) {
        return absl::InvalidArgumentError(absl::StrCat(
            field, ".orientation: (", q.w(), ", ", q.x(), ", ", q.y(), ", ", q.z(),
            ") is not a unit quaternion (norm ", norm, ")"));
      }
      q.normalize();
    }
    path.waypoints[i].position = p;
    path.waypoints[i].orientation = q;
  }
  path.constrain_orientation =
      req.has_constrain_orientation() ? req.constrain_orientation().value() : true;
  {
    absl::StatusOr<double> v = PositiveOr(req.max_step_m(), 0.01, "max_step_m");
    if (!v.ok()) return v.status();
    path.max_step_m = *v;
    v = PositiveOr(req.max_step_rad(), 0.05, "max_step_rad");
    if (!v.ok()) return v.status();
    path.max_step_rad = *v;
    v = PositiveOr(req.jump_threshold(), 0.5, "jump_threshold");
    if (!v.ok()) return v.status();
    path.jump_threshold = *v;
  }
  SkeletonEntry::Lease lease = entry->Acquire();
  absl::Duration budget;
  if (absl::Status s = IkOptionsFromProto(req.ik_options(), /*session=*/false, options_.ik,
                                          "ik_options", &lease->ik.request, &budget);
      !s.ok())
    return s;
  // timeout_ms bounds the whole path here; 0 means the server's largest IK budget.
  if (req.ik_options().timeout_ms() == 0.0) {
    budget = absl::Milliseconds(options_.ik.max_timeout_ms);
  }
  path.ik = lease->ik.request;
  absl::StatusOr<absl::Time> deadline = IkDeadline(budget, cc);
  if (!deadline.ok()) return deadline.status();
  path.ik.deadline = *deadline;
  // Every step's solve polls the call's cancellation (the request must not keep it after).
  path.ik.cancelled = [&cc] { return cc.Cancelled(); };
  absl::StatusOr<CartesianPathResult> result = kin::ComputeCartesianPath(model, lease->ik.ws, path);
  path.ik.cancelled = nullptr;
  if (cc.Cancelled()) return absl::CancelledError("ComputeCartesianPath: call cancelled");
  if (!result.ok()) return result.status();
  const int count = static_cast<int>(result->configurations.size());
  if (static_cast<int64_t>(count) * nq * static_cast<int64_t>(sizeof(double)) >
      static_cast<int64_t>(options_.max_message_bytes)) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "max_step_m: the path's ", count, " configurations would exceed the server's message "
        "limit --max_message_mb = ", options_.max_message_bytes >> 20, "; use larger steps"));
  }
  resp->set_count(count);
  resp->set_nq(nq);
  resp->mutable_configurations()->Reserve(count * nq);
  for (const Eigen::VectorXd& q : result->configurations) {
    for (int i = 0; i < nq; ++i) resp->add_configurations(q[i]);
  }
  resp->mutable_path_parameter()->Assign(result->path_parameter.begin(),
                                         result->path_parameter.end());
  resp->set_fraction(result->fraction);
  resp->set_total_steps(result->total_steps);
  resp->set_stop(CartesianStopToProto(result->stop));
  resp->set_detail(result->detail);
  if (req.has_inline_skeleton()) resp->set_skeleton_id(entry->id());
  return absl::OkStatus();
}

absl::Status KinematicsCore::PlayMotion(const v1::PlayMotionRequest& req,
                                        v1::PlayMotionResponse* resp, const CallContext& cc) {
  EntryPtr entry;
  std::optional<BvhClip> clip;
  const double* motion = nullptr;  // clip_frames columns of nq values, contiguous
  int64_t clip_frames = 0;
  double frame_time = 0.0;
  if (!req.bvh().empty()) {
    if (req.skeleton_ref_case() != v1::PlayMotionRequest::SKELETON_REF_NOT_SET) {
      return absl::InvalidArgumentError(
          "bvh: given together with skeleton_id / inline_skeleton; give one of them");
    }
    if (!req.motion().empty()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "motion: ", req.motion_size(), " values given with bvh (the clip's MOTION is played)"));
    }
    if (!std::isfinite(req.bvh_scale()) || req.bvh_scale() < 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "bvh_scale: ", req.bvh_scale(), " must be finite and >= 0 (0: 1)"));
    }
    BvhOptions bvh_options;
    bvh_options.scale = req.bvh_scale() == 0 ? 1.0 : req.bvh_scale();
    bvh_options.max_joints = options_.max_frames;
    absl::StatusOr<BvhClip> parsed = ParseBvh(req.bvh(), bvh_options);
    if (!parsed.ok()) return Prefixed(parsed.status(), "bvh");
    clip.emplace(*std::move(parsed));
    // Registered (or found in the cache) exactly as RegisterSkeleton would with this source.
    v1::SkeletonSource source;
    source.set_bvh(req.bvh());
    source.set_bvh_scale(req.bvh_scale());
    bool already = false;
    absl::StatusOr<EntryPtr> registered = Register(source, "bvh", &already, &cc);
    if (!registered.ok()) return registered.status();
    entry = *std::move(registered);
    if (clip->frames.rows() != entry->model().nq) {
      return absl::InternalError(absl::StrCat("bvh: the clip has ", clip->frames.rows(),
                                              " channels but its skeleton nq = ",
                                              entry->model().nq));
    }
    clip_frames = clip->frame_count;
    motion = clip->frames.data();
    frame_time = clip->frame_time;
  } else {
    if (req.skeleton_ref_case() == v1::PlayMotionRequest::SKELETON_REF_NOT_SET ||
        (req.has_skeleton_id() && req.skeleton_id().empty())) {
      return absl::InvalidArgumentError(
          "skeleton_id: empty; give bvh, a registered skeleton_id or an inline_skeleton");
    }
    absl::StatusOr<EntryPtr> entry_or = Resolve(req, cc);
    if (!entry_or.ok()) return entry_or.status();
    entry = *std::move(entry_or);
    const int nq = entry->model().nq;
    if (nq == 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "skeleton_id: skeleton '", entry->model().skeleton.name, "' has nq = 0, no motion"));
    }
    if (req.motion().empty() || req.motion_size() % nq != 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "motion: ", req.motion_size(), " values is not a positive multiple of nq = ", nq,
          " (skeleton '", entry->model().skeleton.name, "')"));
    }
    if (!std::isfinite(req.frame_time()) || req.frame_time() < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("frame_time: ", req.frame_time(), " s must be finite and >= 0"));
    }
    clip_frames = req.motion_size() / nq;
    motion = req.motion().data();
    frame_time = req.frame_time();
  }
  const Model& model = entry->model();
  const int nq = model.nq;
  if (clip_frames == 0) {
    return absl::InvalidArgumentError("bvh: the clip has no MOTION frames to play");
  }
  if (req.first_frame() < 0 || req.first_frame() >= clip_frames) {
    return absl::InvalidArgumentError(absl::StrCat("first_frame: ", req.first_frame(),
                                                   " is outside the clip's frames [0, ",
                                                   clip_frames, ")"));
  }
  if (req.frame_count() < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("frame_count: ", req.frame_count(), " must be >= 0 (0: to the end)"));
  }
  if (req.stride() < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("stride: ", req.stride(), " must be >= 0 (0: 1)"));
  }
  const int64_t first = req.first_frame();
  if (req.frame_count() > 0 && first + req.frame_count() > clip_frames) {
    return absl::InvalidArgumentError(absl::StrCat(
        "frame_count: first_frame + frame_count = ", first + req.frame_count(),
        " exceeds the clip's ", clip_frames, " frames"));
  }
  const int64_t end = req.frame_count() == 0 ? clip_frames : first + req.frame_count();
  const int64_t stride = req.stride() == 0 ? 1 : req.stride();
  const int64_t played = (end - first + stride - 1) / stride;
  if (played > options_.max_batch) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "frame_count: ", played, " motion frames to play, more than the server's limit "
        "--max_batch = ", options_.max_batch, "; use first_frame / frame_count / stride"));
  }
  absl::StatusOr<PoseSelection> selection = SelectPoses(model, req);
  if (!selection.ok()) return selection.status();
  const auto& frames = selection->frames;
  const FrameIndex reference = selection->reference;
  const int pose_size = selection->pose_size;
  const int64_t num_frames = static_cast<int64_t>(frames.size());
  const int64_t out_values = played * num_frames * pose_size;
  if (out_values * static_cast<int64_t>(sizeof(double)) >
      static_cast<int64_t>(options_.max_message_bytes)) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "frames: the answer (", played, " motion frames x ", num_frames, " frames x ",
        pose_size, " values) would exceed the server's message limit --max_message_mb = ",
        options_.max_message_bytes >> 20, "; ask for fewer frames or use a stride"));
  }
  resp->mutable_poses()->Resize(static_cast<int>(out_values), 0.0);
  double* out = resp->mutable_poses()->mutable_data();
  resp->mutable_motion_frames()->Reserve(static_cast<int>(played));
  {
    SkeletonEntry::Lease lease = entry->Acquire();
    Workspace& ws = lease->ws;
    int64_t done = 0;
    for (int64_t k = first; k < end; k += stride, ++done) {
      if (done > 0 && done % 256 == 0) {
        if (absl::Status s = cc.Check("PlayMotion"); !s.ok()) return s;
      }
      absl::Status s =
          kin::ForwardKinematics(model, ws, Eigen::Map<const Eigen::VectorXd>(motion + k * nq, nq));
      if (!s.ok()) return Prefixed(s, absl::StrCat("motion frame ", k));
      if (reference == kRootFrame) {
        for (const FrameIndex f : frames) {
          WritePose(ws.world_T_frame[f.value], pose_size, out);
          out += pose_size;
        }
      } else {
        const Pose reference_T_world = ws.world_T_frame[reference.value].Inverse();
        for (const FrameIndex f : frames) {
          WritePose(reference_T_world * ws.world_T_frame[f.value], pose_size, out);
          out += pose_size;
        }
      }
      resp->add_motion_frames(static_cast<int32_t>(k));
    }
  }
  for (const FrameIndex f : frames) resp->add_frames(model.frame_names[f.value]);
  resp->set_skeleton_id(entry->id());
  resp->set_frame_time(frame_time);
  resp->set_clip_frames(static_cast<int32_t>(clip_frames));
  resp->set_pose_size(pose_size);
  resp->set_nq(nq);
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------------------------
// KinematicsService
// ---------------------------------------------------------------------------------------------

namespace {
void InstallParseLogHandler();
}  // namespace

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

template <typename Fn>
bool KinematicsService::Run(bool pooled, Fn&& fn) {
  if (pooled) return pool_->TrySubmit(std::forward<Fn>(fn));
  fn();
  return true;
}

namespace {
absl::Status Overloaded(absl::string_view method) {
  return absl::ResourceExhaustedError(absl::StrCat(
      method, ": the server's CPU queue is full (--max_queue); retry later or elsewhere"));
}
}  // namespace

bool KinematicsService::WaitIdle(absl::Duration timeout) const {
  const absl::Time until = absl::Now() + timeout;
  while (in_flight_.load() > 0) {
    if (absl::Now() >= until) return false;
    absl::SleepFor(absl::Milliseconds(2));
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// Raw payloads
// ---------------------------------------------------------------------------------------------

namespace {
// Protobuf reports *why* a parse failed (e.g. which string field is not UTF-8) only through its
// global log handler. While ParseRaw runs on a thread, that thread's messages are captured into
// the error; everything else goes to stderr as protobuf's default handler would print it.
thread_local std::string* parse_log = nullptr;

void ProtobufLogHandler(google::protobuf::LogLevel level, const char* filename, int line,
                        const std::string& message) {
  if (parse_log != nullptr) {
    if (!parse_log->empty()) parse_log->append("; ");
    parse_log->append(message);
    return;
  }
  static const char* const kLevels[] = {"INFO", "WARNING", "ERROR", "FATAL"};
  const int index = std::clamp(static_cast<int>(level), 0, 3);
  std::fprintf(stderr, "[libprotobuf %s %s:%d] %s\n", kLevels[index], filename, line,
               message.c_str());
}

// Installed once, from the service's constructor (SetLogHandler is not thread-safe; a server
// constructs its service before it serves).
void InstallParseLogHandler() {
  static const bool installed = [] {
    google::protobuf::SetLogHandler(&ProtobufLogHandler);
    return true;
  }();
  (void)installed;
}
}  // namespace

absl::Status ParseRaw(const grpc::ByteBuffer& raw, absl::string_view what,
                      google::protobuf::Message* message) {
  InstallParseLogHandler();
  grpc::ByteBuffer shared(raw);  // shares the slices: no copy of the bytes
  grpc::ProtoBufferReader reader(&shared);
  std::string why;
  bool ok = reader.status().ok();
  if (ok) {
    parse_log = &why;
    ok = message->ParseFromZeroCopyStream(&reader);
    parse_log = nullptr;
  }
  if (ok) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(
      what, " (", raw.Length(), " bytes) does not decode as a ", message->GetTypeName(), ": ",
      why.empty() ? "malformed protobuf wire format" : why));
}

absl::Status SerializeRaw(const google::protobuf::Message& message, grpc::ByteBuffer* raw) {
  bool own_buffer = false;
  raw->Clear();  // gRPC's writer wants an empty buffer (a session reuses its buffer)
  const grpc::Status status =
      grpc::GenericSerialize<grpc::ProtoBufferWriter, google::protobuf::Message>(message, raw,
                                                                                &own_buffer);
  if (status.ok()) return absl::OkStatus();
  return absl::InternalError(absl::StrCat("could not serialize the ", message.GetTypeName(),
                                          " response (", message.ByteSizeLong(),
                                          " bytes): ", status.error_message()));
}

// HandOff / TakeOver: the happens-before that gRPC guarantees between starting an operation
// (StartRead, StartWrite, Finish) on one thread and its reaction (OnReadDone, OnWriteDone,
// OnDone) on another, told to ThreadSanitizer, which cannot see it inside Debian's
// uninstrumented libgrpc. No-ops in other builds.
namespace {
#if defined(__SANITIZE_THREAD__)
void HandOff(void* reactor) { __tsan_release(reactor); }
void TakeOver(void* reactor) { __tsan_acquire(reactor); }
#else
void HandOff(void*) {}
void TakeOver(void*) {}
#endif
}  // namespace

// UnaryCall: the reactor of one unary call, owning its parsed request and its response.
template <typename Req, typename Resp>
class KinematicsService::UnaryCall final : public grpc::ServerUnaryReactor {
 public:
  explicit UnaryCall(Raw* raw_response) : raw_response_(raw_response) {}

  // Serializes the response when `status` is OK, then finishes the call.
  void Complete(absl::Status status) {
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
  Raw* raw_response_;
};

namespace {
struct AlwaysHeavy {
  template <typename Req>
  bool operator()(const Req&) const { return true; }
};
struct NeverHeavy {
  template <typename Req>
  bool operator()(const Req&) const { return false; }
};
}  // namespace

template <typename Req, typename Resp, typename Heavy>
grpc::ServerUnaryReactor* KinematicsService::Dispatch(
    grpc::CallbackServerContext* ctx, const char* method, const Raw* raw, Raw* raw_response,
    absl::Status (KinematicsCore::*handler)(const Req&, Resp*, const CallContext&),
    Heavy heavy) {
  auto* call = new UnaryCall<Req, Resp>(raw_response);
  if (draining_.load()) {
    call->Complete(absl::UnavailableError("the server is shutting down; retry on another replica"));
    return call;
  }
  // A call already past its deadline (or cancelled) is not even parsed: a late batch can be
  // many megabytes.
  if (absl::Status live = MakeCallContext(ctx).Check(method); !live.ok()) {
    LogFailure(method, live);
    call->Complete(live);
    return call;
  }
  absl::Status parsed = ParseRaw(*raw, absl::StrCat(method, ": the request"), &call->request);
  if (!parsed.ok() && ctx->IsCancelled()) {
    // A call cancelled before its request arrived has no bytes to decode: say so.
    parsed = absl::CancelledError(absl::StrCat(method, ": the call was cancelled"));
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

grpc::ServerUnaryReactor* KinematicsService::Interpolate(grpc::CallbackServerContext* ctx,
                                                         const Raw* req, Raw* resp) {
  return Dispatch(ctx, "Interpolate", req, resp, &KinematicsCore::Interpolate, AlwaysHeavy());
}

grpc::ServerUnaryReactor* KinematicsService::ComputeCartesianPath(
    grpc::CallbackServerContext* ctx, const Raw* req, Raw* resp) {
  return Dispatch(ctx, "ComputeCartesianPath", req, resp, &KinematicsCore::ComputeCartesianPath,
                  AlwaysHeavy());
}

grpc::ServerUnaryReactor* KinematicsService::PlayMotion(grpc::CallbackServerContext* ctx,
                                                        const Raw* req, Raw* resp) {
  return Dispatch(ctx, "PlayMotion", req, resp, &KinematicsCore::PlayMotion, AlwaysHeavy());
}

// SessionReactor: one IkSession stream. At most one read or one write is outstanding at any
// time (read -> solve on the pool -> write -> read ...), which is gRPC's flow control: a client
// that stops reading stops the session.
class KinematicsService::SessionReactor final : public grpc::ServerBidiReactor<Raw, Raw> {
 public:
  SessionReactor(KinematicsService* service, grpc::CallbackServerContext* ctx)
      : service_(service), ctx_(ctx), session_(&service->core_) {
    ++service_->in_flight_;
    if (service_->draining_.load()) {
      Finish(ToGrpcStatus(
          absl::UnavailableError("the server is shutting down; retry on another replica")));
      return;
    }
    // Only admitted sessions count, so refused ones never inflate the number in the message.
    const int max_sessions = service_->core_.options().max_sessions;
    int open = service_->sessions_.load();
    do {
      if (open >= max_sessions) {
        const absl::Status status = absl::ResourceExhaustedError(absl::StrCat(
            "IkSession: ", open, " sessions are open, the server's limit --max_sessions = ",
            max_sessions, "; close one or retry later"));
        service_->LogFailure("IkSession", status);
        Finish(ToGrpcStatus(status));
        return;
      }
    } while (!service_->sessions_.compare_exchange_weak(open, open + 1));
    admitted_ = true;
    HandOff(this);
    StartRead(&raw_request_);
  }

  void OnReadDone(bool ok) override {
    TakeOver(this);
    if (!ok) {  // the client closed its side (or the call ended)
      Finish(ToGrpcStatus(absl::OkStatus()));
      return;
    }
    ++messages_;
    const absl::Status parsed = ParseRaw(
        raw_request_, absl::StrCat("IkSession: message ", messages_, " of the stream"),
        &request_);
    if (!parsed.ok()) {
      service_->LogFailure("IkSession", parsed);
      Finish(ToGrpcStatus(parsed));
      return;
    }
    const absl::Time queued_at = absl::Now();
    if (!service_->Run(service_->Pooled(/*heavy=*/true), [this, queued_at] {
          service_->core_.ObserveSchedulingDelay(absl::Now() - queued_at);
          Step();
        })) {
      const absl::Status status = Overloaded("IkSession");
      service_->LogFailure("IkSession", status);
      Finish(ToGrpcStatus(status));
    }
  }

  void OnWriteDone(bool ok) override {
    TakeOver(this);
    if (!ok) {
      Finish(ToGrpcStatus(absl::CancelledError("IkSession: write failed")));
      return;
    }
    HandOff(this);
    StartRead(&raw_request_);
  }

  void OnDone() override {
    TakeOver(this);
    if (admitted_) --service_->sessions_;
    --service_->in_flight_;
    delete this;
  }

 private:
  void Step() {
    response_.Clear();
    const CallContext cc = MakeCallContext(ctx_);
    absl::Status status = cc.Check("IkSession");
    if (status.ok()) status = session_.Handle(request_, &response_, cc);
    if (status.ok()) status = SerializeRaw(response_, &raw_response_);
    if (cc.ik_stop != absl::InfinitePast()) {
      service_->core_.ObserveIkOvershoot(absl::Now() - cc.ik_stop);
    }
    HandOff(this);
    if (!status.ok()) {
      service_->LogFailure("IkSession", status);
      Finish(ToGrpcStatus(status));
      return;
    }
    StartWrite(&raw_response_);
  }

  KinematicsService* service_;
  grpc::CallbackServerContext* ctx_;
  KinematicsCore::Session session_;
  int64_t messages_ = 0;
  bool admitted_ = false;  // counted in sessions_
  Raw raw_request_;
  Raw raw_response_;
  v1::IkSessionRequest request_;
  v1::IkSessionResponse response_;
};

grpc::ServerBidiReactor<KinematicsService::Raw, KinematicsService::Raw>*
KinematicsService::IkSession(grpc::CallbackServerContext* ctx) {
  return new SessionReactor(this, ctx);
}

}  // namespace kin::server
