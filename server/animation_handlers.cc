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
    return absl::ResourceExhaustedError(absl::StrCat(
        "keyframes: ", req.keyframes_size(),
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
      return absl::InvalidArgumentError(absl::StrCat(
          "keyframes[", i, "].time: ", FormatDouble(k.time()), " s is not at least ",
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
      return absl::InvalidArgumentError(absl::StrCat(
          "rate_hz: ", req.rate_hz(), " given together with ", req.sample_times_size(),
          " sample_times; give one of them"));
    }
    if (req.sample_times_size() > max_batch) {
      return absl::ResourceExhaustedError(absl::StrCat(
          "sample_times: ", req.sample_times_size(),
          " samples, more than the server's limit --max_batch = ", max_batch));
    }
    std::vector<double> times(req.sample_times().begin(), req.sample_times().end());
    for (size_t i = 0; i < times.size(); ++i) {
      if (!(times[i] >= t0 && times[i] <= t1)) {
        return absl::InvalidArgumentError(absl::StrCat(
            "sample_times[", i, "]: ", times[i], " s is outside the keys' time range [", t0,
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
    return absl::ResourceExhaustedError(absl::StrCat(
        "rate_hz: ", rate, " Hz over [", t0, ", ", t1, "] s gives about ", estimate,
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
      first_violation = c0 == 0 ? traj->first_violation
                                : absl::StrCat("(in the samples from ", c0, ") ",
                                               traj->first_violation);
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
    return absl::ResourceExhaustedError(absl::StrCat(
        "sample_times: the answer (", count, " samples x (1 + ", nq, " + 2 x ", nv,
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
  EntryPtr entry;
  if (absl::Status s = Resolve(req, cc, &entry); !s.ok()) return s;
  const Model& model = entry->model();
  const int nq = model.nq;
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
    if (absl::Status s = Resolve(req, cc, &entry); !s.ok()) return s;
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
  absl::StatusOr<int64_t> out_values =
      PoseAnswerValues(*selection, played, options_.max_message_bytes, "frames", "motion frames",
                       "ask for fewer frames or use a stride");
  if (!out_values.ok()) return out_values.status();
  resp->mutable_poses()->Resize(static_cast<int>(*out_values), 0.0);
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
      out = WritePoses(*selection, ws, out);
      resp->add_motion_frames(static_cast<int32_t>(k));
    }
  }
  for (const FrameIndex f : selection->frames) resp->add_frames(model.frame_names[f.value]);
  resp->set_skeleton_id(entry->id());
  resp->set_frame_time(frame_time);
  resp->set_clip_frames(static_cast<int32_t>(clip_frames));
  resp->set_pose_size(selection->pose_size);
  resp->set_nq(nq);
  return absl::OkStatus();
}

}  // namespace kin::server
