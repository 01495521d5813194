// SPDX-License-Identifier: Apache-2.0
// File: server/animation_handlers.cc
//
// Animation (issue 7): the Interpolate (keyframe interpolation), ComputeCartesianPath (IK
// along straight lines between poses) and PlayMotion (FK of a whole clip) handlers.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "kinematics/bvh.h"
#include "kinematics/cartesian_path.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/interpolation.h"
#include "kinematics/text.h"
#include "server/convert.h"
#include "server/core.h"
#include "server/ik_convert.h"
#include "server/pose_output.h"

namespace kin::server {

namespace {

// Interpolate's phases.

// The request's keyframes: finite, increasing times at least kMinKeySpacing apart, each with a
// valid configuration of `model`; at most `max_batch` of them.
absl::StatusOr<std::vector<Keyframe>> KeyframesFromProto(const v1::InterpolateRequest& req,
                                                         const Model& model, int max_batch) {
  if (req.keyframes().empty()) {
    return absl::InvalidArgumentError("keyframes: empty, give at least one keyframe");
  }
  if (req.keyframes_size() > max_batch) {
    return absl::ResourceExhaustedError(
        absl::StrCat("keyframes: ", req.keyframes_size(),
                     " keyframes, more than the server's limit --max_batch = ", max_batch));
  }
  std::vector<Keyframe> keys(req.keyframes_size());
  for (int i = 0; i < req.keyframes_size(); ++i) {
    const v1::Keyframe& k = req.keyframes(i);
    if (!std::isfinite(k.time())) {
      return absl::InvalidArgumentError(
          absl::StrCat("keyframes[", i, "].time: ", k.time(), " is not finite"));
    }
    if (i > 0 && !(k.time() - keys[i - 1].time >= kMinKeySpacing)) {
      return absl::InvalidArgumentError(
          absl::StrCat("keyframes[", i, "].time: ", FormatDouble(k.time()), " s is not at least ",
                       FormatDouble(kMinKeySpacing), " s after keyframes[", i - 1,
                       "].time = ", FormatDouble(keys[i - 1].time), " s (times must increase)"));
    }
    if (absl::Status s = CheckConfigurationSize(model, k.configuration_size(),
                                                absl::StrCat("keyframes[", i, "].configuration"));
        !s.ok()) {
      return s;
    }
    keys[i].time = k.time();
    keys[i].q = Eigen::Map<const Eigen::VectorXd>(k.configuration().data(), model.nq);
    if (absl::Status s = CheckConfiguration(model, keys[i].q); !s.ok()) {
      return Prefixed(s, absl::StrCat("keyframes[", i, "].configuration"));
    }
  }
  return keys;
}

absl::StatusOr<InterpolationOptions> InterpolationOptionsFromProto(
    const v1::InterpolateRequest& req) {
  InterpolationOptions options;
  absl::StatusOr<ScalarInterpolation> scalar = ScalarInterpolationFromProto(req.scalar());
  if (!scalar.ok()) return scalar.status();
  options.scalar = *scalar;
  absl::StatusOr<RotationInterpolation> rotation = RotationInterpolationFromProto(req.rotation());
  if (!rotation.ok()) return rotation.status();
  options.rotation = *rotation;
  options.clamp_to_limits = req.clamp_to_limits();
  return options;
}

// The sample times: the request's own (inside [t0, t1]) or `rate_hz` over [t0, t1]; one of the
// two, at most `max_batch` samples.
absl::StatusOr<std::vector<double>> SampleTimesFromProto(const v1::InterpolateRequest& req,
                                                         double t0, double t1, int max_batch) {
  if (!req.sample_times().empty()) {
    if (req.rate_hz() != 0.0) {
      return absl::InvalidArgumentError(
          absl::StrCat("rate_hz: ", req.rate_hz(), " given together with ", req.sample_times_size(),
                       " sample_times; give one of them"));
    }
    if (req.sample_times_size() > max_batch) {
      return absl::ResourceExhaustedError(
          absl::StrCat("sample_times: ", req.sample_times_size(),
                       " samples, more than the server's limit --max_batch = ", max_batch));
    }
    std::vector<double> times(req.sample_times().begin(), req.sample_times().end());
    for (size_t i = 0; i < times.size(); ++i) {
      if (!(times[i] >= t0 && times[i] <= t1)) {
        return absl::InvalidArgumentError(absl::StrCat("sample_times[", i, "]: ", times[i],
                                                       " s is outside the keys' time range [", t0,
                                                       ", ", t1, "] s"));
      }
    }
    return times;
  }
  const double rate = req.rate_hz();
  if (!std::isfinite(rate) || rate <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("rate_hz: ", rate, " must be finite and > 0 when sample_times is empty"));
  }
  const double estimate = (t1 - t0) * rate + 1.0;
  if (!(estimate <= static_cast<double>(max_batch) + 1.0)) {
    return absl::ResourceExhaustedError(
        absl::StrCat("rate_hz: ", rate, " Hz over [", t0, ", ", t1, "] s gives about ", estimate,
                     " samples, more than the server's limit --max_batch = ", max_batch));
  }
  absl::StatusOr<std::vector<double>> sampled = SampleTimes(t0, t1, rate, max_batch);
  if (!sampled.ok()) return Prefixed(sampled.status(), "rate_hz");
  return sampled;
}

// Samples the curve in chunks, the deadline checked between them (the curve depends on the
// keys only, so chunking changes nothing in the values); positions, velocities, accelerations
// and the limit violations into `resp`.
absl::Status WriteTrajectory(const Model& model, const std::vector<Keyframe>& keys,
                             const std::vector<double>& times, const InterpolationOptions& options,
                             const CallContext& cc, v1::InterpolateResponse* resp) {
  const int nq = model.nq;
  const int nv = model.nv;
  const int64_t count = static_cast<int64_t>(times.size());
  resp->mutable_positions()->Resize(static_cast<int>(count * nq), 0.0);
  resp->mutable_velocities()->Resize(static_cast<int>(count * nv), 0.0);
  resp->mutable_accelerations()->Resize(static_cast<int>(count * nv), 0.0);
  double* pos = resp->mutable_positions()->mutable_data();
  double* vel = resp->mutable_velocities()->mutable_data();
  double* acc = resp->mutable_accelerations()->mutable_data();
  int violations = 0;
  std::string first_violation;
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
      first_violation =
          c0 == 0 ? traj->first_violation
                  : absl::StrCat("(in the samples from ", c0, ") ", traj->first_violation);
    }
    violations += traj->limit_violations;
  }
  resp->set_limit_violations(violations);
  resp->set_first_violation(first_violation);
  return absl::OkStatus();
}

}  // namespace

absl::Status KinematicsCore::Interpolate(const v1::InterpolateRequest& req,
                                         v1::InterpolateResponse* resp, const CallContext& cc) {
  EntryPtr entry;
  if (absl::Status s = Resolve(req, cc, &entry); !s.ok()) return s;
  const Model& model = entry->model();
  absl::StatusOr<std::vector<Keyframe>> keys = KeyframesFromProto(req, model, options_.max_batch);
  if (!keys.ok()) return keys.status();
  absl::StatusOr<InterpolationOptions> options = InterpolationOptionsFromProto(req);
  if (!options.ok()) return options.status();
  absl::StatusOr<std::vector<double>> times =
      SampleTimesFromProto(req, keys->front().time, keys->back().time, options_.max_batch);
  if (!times.ok()) return times.status();
  const int nq = model.nq;
  const int nv = model.nv;
  const int64_t count = static_cast<int64_t>(times->size());
  if (count * (1 + nq + 2 * nv) * static_cast<int64_t>(sizeof(double)) >
      static_cast<int64_t>(options_.max_message_bytes)) {
    return absl::ResourceExhaustedError(
        absl::StrCat("sample_times: the answer (", count, " samples x (1 + ", nq, " + 2 x ", nv,
                     ") values) would exceed the server's message limit --max_message_mb = ",
                     options_.max_message_bytes >> 20));
  }
  if (absl::Status s = WriteTrajectory(model, *keys, *times, *options, cc, resp); !s.ok()) {
    return s;
  }
  resp->set_count(static_cast<int32_t>(count));
  resp->set_nq(nq);
  resp->set_nv(nv);
  resp->mutable_times()->Assign(times->begin(), times->end());
  if (req.has_inline_skeleton()) resp->set_skeleton_id(entry->id());
  return absl::OkStatus();
}

namespace {

// ComputeCartesianPath's phases.

// A step size / threshold: 0 means `fallback`; otherwise finite and > 0.
absl::StatusOr<double> PositiveOr(double value, double fallback, absl::string_view field) {
  if (value == 0.0) return fallback;
  if (!std::isfinite(value) || value < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": ", value, " must be finite and > 0 (0: ", fallback, ")"));
  }
  return value;
}

// The request's start (a configuration of `model`), frame (one of `model`'s) and waypoints (at
// least one, at most `max_batch`), checked in that order before any is converted.
absl::Status CheckPathShape(const v1::ComputeCartesianPathRequest& req, const Model& model,
                            int max_batch) {
  if (absl::Status s = CheckConfigurationSize(model, req.start_size(), "start"); !s.ok()) {
    return s;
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
  if (req.waypoints_size() > max_batch) {
    return absl::ResourceExhaustedError(
        absl::StrCat("waypoints: ", req.waypoints_size(),
                     " poses, more than the server's limit --max_batch = ", max_batch));
  }
  return absl::OkStatus();
}

// max_step_m, max_step_rad and jump_threshold into `path` (0: 0.01 m, 0.05 rad, 0.5).
absl::Status StepSizesFromProto(const v1::ComputeCartesianPathRequest& req,
                                CartesianPathRequest* path) {
  absl::StatusOr<double> v = PositiveOr(req.max_step_m(), 0.01, "max_step_m");
  if (!v.ok()) return v.status();
  path->max_step_m = *v;
  v = PositiveOr(req.max_step_rad(), 0.05, "max_step_rad");
  if (!v.ok()) return v.status();
  path->max_step_rad = *v;
  v = PositiveOr(req.jump_threshold(), 0.5, "jump_threshold");
  if (!v.ok()) return v.status();
  path->jump_threshold = *v;
  return absl::OkStatus();
}

// The library's path request (everything but `ik`) from the request, at most `max_batch`
// waypoints.
absl::StatusOr<CartesianPathRequest> CartesianPathFromProto(
    const v1::ComputeCartesianPathRequest& req, const Model& model, int max_batch) {
  if (absl::Status s = CheckPathShape(req, model, max_batch); !s.ok()) return s;
  CartesianPathRequest path;
  path.start = Eigen::Map<const Eigen::VectorXd>(req.start().data(), model.nq);
  if (absl::Status s = CheckConfiguration(model, path.start); !s.ok()) return Prefixed(s, "start");
  path.frame = req.frame();
  if (req.has_point()) {
    absl::StatusOr<Eigen::Vector3d> point = FiniteVectorFromProto(req.point(), "point");
    if (!point.ok()) return point.status();
    path.point_in_frame = *point;
  }
  path.waypoints.resize(req.waypoints_size());
  for (int i = 0; i < req.waypoints_size(); ++i) {
    absl::StatusOr<CartesianWaypoint> waypoint =
        WaypointFromProto(req.waypoints(i), absl::StrCat("waypoints[", i, "]"));
    if (!waypoint.ok()) return waypoint.status();
    path.waypoints[i] = *waypoint;
  }
  path.constrain_orientation =
      req.has_constrain_orientation() ? req.constrain_orientation().value() : true;
  if (absl::Status s = StepSizesFromProto(req, &path); !s.ok()) return s;
  return path;
}

// Runs the path; every step's solve polls the call's cancellation (the request does not keep
// it after). kCancelled when the call was cancelled, whatever the path's outcome.
absl::StatusOr<CartesianPathResult> RunCartesianPath(const Model& model, IkWorkspace& ws,
                                                     CartesianPathRequest* path,
                                                     const CallContext& cc) {
  path->ik.cancelled = [&cc] { return cc.Cancelled(); };
  absl::StatusOr<CartesianPathResult> result = kin::ComputeCartesianPath(model, ws, *path);
  path->ik.cancelled = nullptr;
  if (cc.Cancelled()) return absl::CancelledError("ComputeCartesianPath: call cancelled");
  return result;
}

// The path's configurations (nq values each) and outcome into `resp`; kResourceExhausted when
// they would not fit in `max_message_bytes`.
absl::Status WriteCartesianPath(const CartesianPathResult& result, int nq, size_t max_message_bytes,
                                v1::ComputeCartesianPathResponse* resp) {
  const int count = static_cast<int>(result.configurations.size());
  if (static_cast<int64_t>(count) * nq * static_cast<int64_t>(sizeof(double)) >
      static_cast<int64_t>(max_message_bytes)) {
    return absl::ResourceExhaustedError(
        absl::StrCat("max_step_m: the path's ", count,
                     " configurations would exceed the server's message "
                     "limit --max_message_mb = ",
                     max_message_bytes >> 20, "; use larger steps"));
  }
  resp->set_count(count);
  resp->set_nq(nq);
  resp->mutable_configurations()->Reserve(count * nq);
  for (const Eigen::VectorXd& q : result.configurations) {
    for (int i = 0; i < nq; ++i) resp->add_configurations(q[i]);
  }
  resp->mutable_path_parameter()->Assign(result.path_parameter.begin(),
                                         result.path_parameter.end());
  resp->set_fraction(result.fraction);
  resp->set_total_steps(result.total_steps);
  resp->set_stop(CartesianStopToProto(result.stop));
  resp->set_detail(result.detail);
  return absl::OkStatus();
}

}  // namespace

absl::Status KinematicsCore::ComputeCartesianPath(const v1::ComputeCartesianPathRequest& req,
                                                  v1::ComputeCartesianPathResponse* resp,
                                                  const CallContext& cc) {
  EntryPtr entry;
  if (absl::Status s = Resolve(req, cc, &entry); !s.ok()) return s;
  const Model& model = entry->model();
  absl::StatusOr<CartesianPathRequest> path =
      CartesianPathFromProto(req, model, options_.max_batch);
  if (!path.ok()) return path.status();
  SkeletonEntry::Lease lease = entry->Acquire();
  absl::Duration budget;
  if (absl::Status s = WholeCallIkOptionsFromProto(req.ik_options(), options_.ik,
                                                   "a Cartesian path", &lease->ik.request, &budget);
      !s.ok())
    return s;
  path->ik = lease->ik.request;
  absl::StatusOr<absl::Time> deadline = IkDeadline(budget, cc);
  if (!deadline.ok()) return deadline.status();
  path->ik.deadline = *deadline;
  absl::StatusOr<CartesianPathResult> result = RunCartesianPath(model, lease->ik.ws, &*path, cc);
  if (!result.ok()) return result.status();
  if (absl::Status s = WriteCartesianPath(*result, model.nq, options_.max_message_bytes, resp);
      !s.ok())
    return s;
  if (req.has_inline_skeleton()) resp->set_skeleton_id(entry->id());
  return absl::OkStatus();
}

namespace {

// PlayMotion's phases.

// The motion PlayMotion plays: `frames` columns of nq values at `values`, contiguous.
struct PlayedMotion {
  std::optional<BvhClip> clip;     // owns `values` when they come from the request's bvh
  const double* values = nullptr;  // the clip's frames or the request's motion
  int64_t frames = 0;
  double frame_time = 0.0;  // s
};

// The request's bvh clip (the skeleton comes with it: no skeleton_id / inline_skeleton, no
// motion), parsed at `bvh_scale` with at most `max_joints` joints.
absl::StatusOr<BvhClip> BvhClipFromProto(const v1::PlayMotionRequest& req, int max_joints) {
  if (req.skeleton_ref_case() != v1::PlayMotionRequest::SKELETON_REF_NOT_SET) {
    return absl::InvalidArgumentError(
        "bvh: given together with skeleton_id / inline_skeleton; give one of them");
  }
  if (!req.motion().empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "motion: ", req.motion_size(), " values given with bvh (the clip's MOTION is played)"));
  }
  absl::StatusOr<BvhOptions> bvh_options = BvhOptionsFromProto(
      req.bvh_scale(), req.has_bvh_options(), req.bvh_options(), "", max_joints);
  if (!bvh_options.ok()) return bvh_options.status();
  absl::StatusOr<BvhClip> parsed = ParseBvh(req.bvh(), *bvh_options);
  if (!parsed.ok()) return Prefixed(parsed.status(), "bvh");
  return parsed;
}

// The request's bvh clip into `*motion` and its skeleton, registered (or found in the cache)
// exactly as RegisterSkeleton would with this source, into `*entry`.
absl::Status BvhMotionFromProto(const v1::PlayMotionRequest& req, KinematicsCore& core,
                                const CallContext& cc, EntryPtr* entry, PlayedMotion* motion) {
  absl::StatusOr<BvhClip> parsed = BvhClipFromProto(req, core.options().max_frames);
  if (!parsed.ok()) return parsed.status();
  motion->clip.emplace(*std::move(parsed));
  v1::SkeletonSource source;
  source.set_bvh(req.bvh());
  source.set_bvh_scale(req.bvh_scale());
  if (req.has_bvh_options()) *source.mutable_bvh_options() = req.bvh_options();
  bool already = false;
  absl::StatusOr<EntryPtr> registered = core.Register(source, "bvh", &already, &cc);
  if (!registered.ok()) return registered.status();
  *entry = *std::move(registered);
  const BvhClip& clip = *motion->clip;
  if (clip.frames.rows() != (*entry)->model().nq) {
    return absl::InternalError(
        absl::StrCat("bvh: the clip has ", clip.frames.rows(),
                     " channels but its skeleton nq = ", (*entry)->model().nq));
  }
  motion->frames = clip.frame_count;
  motion->values = clip.frames.data();
  motion->frame_time = clip.frame_time;
  return absl::OkStatus();
}

// Without bvh, the request names its skeleton (skeleton_id or inline_skeleton).
absl::Status CheckSkeletonRef(const v1::PlayMotionRequest& req) {
  if (req.skeleton_ref_case() == v1::PlayMotionRequest::SKELETON_REF_NOT_SET ||
      (req.has_skeleton_id() && req.skeleton_id().empty())) {
    return absl::InvalidArgumentError(
        "skeleton_id: empty; give bvh, a registered skeleton_id or an inline_skeleton");
  }
  return absl::OkStatus();
}

// The request's own motion (a positive multiple of nq values) and frame_time into `*motion`.
absl::Status RequestMotionFromProto(const v1::PlayMotionRequest& req, const Model& model,
                                    PlayedMotion* motion) {
  const int nq = model.nq;
  if (nq == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("skeleton_id: skeleton '", model.skeleton.name, "' has nq = 0, no motion"));
  }
  if (req.motion().empty() || req.motion_size() % nq != 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "motion: ", req.motion_size(), " values is not a positive multiple of nq = ", nq,
        " (skeleton '", model.skeleton.name, "')"));
  }
  if (!std::isfinite(req.frame_time()) || req.frame_time() < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("frame_time: ", req.frame_time(), " s must be finite and >= 0"));
  }
  motion->frames = req.motion_size() / nq;
  motion->values = req.motion().data();
  motion->frame_time = req.frame_time();
  return absl::OkStatus();
}

// The motion frames to play: first, first + stride, ... before end; `played` of them.
struct FrameRange {
  int64_t first = 0;
  int64_t end = 0;
  int64_t stride = 1;
  int64_t played = 0;
};

// first_frame / frame_count / stride inside a clip of `clip_frames` frames, at most
// `max_batch` frames played.
absl::StatusOr<FrameRange> FrameRangeFromProto(const v1::PlayMotionRequest& req,
                                               int64_t clip_frames, int max_batch) {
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
  FrameRange range;
  range.first = req.first_frame();
  if (req.frame_count() > 0 && range.first + req.frame_count() > clip_frames) {
    return absl::InvalidArgumentError(
        absl::StrCat("frame_count: first_frame + frame_count = ", range.first + req.frame_count(),
                     " exceeds the clip's ", clip_frames, " frames"));
  }
  range.end = req.frame_count() == 0 ? clip_frames : range.first + req.frame_count();
  range.stride = req.stride() == 0 ? 1 : req.stride();
  range.played = (range.end - range.first + range.stride - 1) / range.stride;
  if (range.played > max_batch) {
    return absl::ResourceExhaustedError(
        absl::StrCat("frame_count: ", range.played,
                     " motion frames to play, more than the server's limit "
                     "--max_batch = ",
                     max_batch, "; use first_frame / frame_count / stride"));
  }
  return range;
}

// FK of each frame of `range`, the selected poses (`out_values` values in all) and the frame
// numbers into `resp`; the deadline and cancellation checked every 256 frames.
absl::Status PlayFrames(const Model& model, SkeletonEntry& entry, const PlayedMotion& motion,
                        const FrameRange& range, const PoseSelection& selection, int64_t out_values,
                        const CallContext& cc, v1::PlayMotionResponse* resp) {
  const int nq = model.nq;
  resp->mutable_poses()->Resize(static_cast<int>(out_values), 0.0);
  double* out = resp->mutable_poses()->mutable_data();
  resp->mutable_motion_frames()->Reserve(static_cast<int>(range.played));
  SkeletonEntry::Lease lease = entry.Acquire();
  Workspace& ws = lease->ws;
  int64_t done = 0;
  for (int64_t k = range.first; k < range.end; k += range.stride, ++done) {
    if (done > 0 && done % 256 == 0) {
      if (absl::Status s = cc.Check("PlayMotion"); !s.ok()) return s;
    }
    absl::Status s = kin::ForwardKinematics(
        model, ws, Eigen::Map<const Eigen::VectorXd>(motion.values + k * nq, nq));
    if (!s.ok()) return Prefixed(s, absl::StrCat("motion frame ", k));
    out = WritePoses(selection, ws, out);
    resp->add_motion_frames(static_cast<int32_t>(k));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status KinematicsCore::PlayMotion(const v1::PlayMotionRequest& req,
                                        v1::PlayMotionResponse* resp, const CallContext& cc) {
  EntryPtr entry;
  PlayedMotion motion;
  if (!req.bvh().empty()) {
    if (absl::Status s = BvhMotionFromProto(req, *this, cc, &entry, &motion); !s.ok()) return s;
  } else {
    if (req.has_bvh_options()) {
      return absl::InvalidArgumentError("bvh_options: given without bvh (they import a BVH clip)");
    }
    if (absl::Status s = CheckSkeletonRef(req); !s.ok()) return s;
    if (absl::Status s = Resolve(req, cc, &entry); !s.ok()) return s;
    if (absl::Status s = RequestMotionFromProto(req, entry->model(), &motion); !s.ok()) return s;
  }
  const Model& model = entry->model();
  absl::StatusOr<FrameRange> range = FrameRangeFromProto(req, motion.frames, options_.max_batch);
  if (!range.ok()) return range.status();
  absl::StatusOr<PoseSelection> selection = SelectPoses(model, req);
  if (!selection.ok()) return selection.status();
  absl::StatusOr<int64_t> out_values =
      PoseAnswerValues(*selection, range->played, options_.max_message_bytes, "frames",
                       "motion frames", "ask for fewer frames or use a stride");
  if (!out_values.ok()) return out_values.status();
  if (absl::Status s = PlayFrames(model, *entry, motion, *range, *selection, *out_values, cc, resp);
      !s.ok())
    return s;
  for (const FrameIndex f : selection->frames) resp->add_frames(model.frame_names[f.value]);
  resp->set_skeleton_id(entry->id());
  resp->set_frame_time(motion.frame_time);
  resp->set_clip_frames(static_cast<int32_t>(motion.frames));
  resp->set_pose_size(selection->pose_size);
  resp->set_nq(model.nq);
  return absl::OkStatus();
}

}  // namespace kin::server
