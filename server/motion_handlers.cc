// SPDX-License-Identifier: Apache-2.0
// Motion tools (issue 18): EditMotion (resample, cut, loop, crossfade, mirror, root motion),
// DetectContacts, SolveMotion, RetargetMotion and ExportBvh. Each converts its request to the
// library's types (kinematics/motion.h, motion_ik.h, bvh_export.h), runs the library function
// and writes the answer; the clip of every request is resolved once by ResolveMotion.

#include <algorithm>
#include <cmath>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "kinematics/bvh.h"
#include "kinematics/bvh_export.h"
#include "kinematics/motion.h"
#include "kinematics/motion_ik.h"
#include "kinematics/rotation.h"
#include "kinematics/text.h"
#include "server/convert.h"
#include "server/core.h"
#include "server/ik_convert.h"

namespace kin::server {
namespace {

// An Axis field: UNSPECIFIED gives `unspecified` (0 x, 1 y, 2 z).
absl::StatusOr<int> AxisFromProto(v1::Axis axis, int unspecified, absl::string_view field) {
  switch (axis) {
    case v1::AXIS_UNSPECIFIED: return unspecified;
    case v1::AXIS_X: return 0;
    case v1::AXIS_Y: return 1;
    case v1::AXIS_Z: return 2;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat(field, ": ", static_cast<int>(axis), " is not an Axis value"));
  }
}

v1::Axis AxisToProto(int axis) {
  return axis == 0 ? v1::AXIS_X : axis == 1 ? v1::AXIS_Y : v1::AXIS_Z;
}

std::vector<std::pair<std::string, std::string>> PairsFromProto(
    const google::protobuf::RepeatedPtrField<v1::FramePair>& pairs) {
  std::vector<std::pair<std::string, std::string>> out;
  out.reserve(pairs.size());
  for (const v1::FramePair& p : pairs) out.emplace_back(p.first(), p.second());
  return out;
}

void PairsToProto(const std::vector<std::pair<std::string, std::string>>& pairs,
                  google::protobuf::RepeatedPtrField<v1::FramePair>* out) {
  for (const auto& [first, second] : pairs) {
    v1::FramePair* p = out->Add();
    p->set_first(first);
    p->set_second(second);
  }
}

void VectorToProto(const Eigen::Vector3d& v, v1::Vector3* out) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}

absl::StatusOr<ContactOptions> ContactOptionsFromProto(const v1::ContactOptions& o,
                                                       absl::string_view field) {
  ContactOptions options;
  absl::StatusOr<int> up = AxisFromProto(o.up_axis(), 1, absl::StrCat(field, ".up_axis"));
  if (!up.ok()) return up.status();
  options.up_axis = *up;
  if (o.height_threshold() != 0) options.height_threshold = o.height_threshold();
  if (o.speed_threshold() != 0) options.speed_threshold = o.speed_threshold();
  if (o.has_ground_height()) options.ground_height = o.ground_height().value();
  if (o.min_frames() != 0) options.min_frames = o.min_frames();
  // Ranges (negative thresholds, NaN) are the library's to refuse, naming the field.
  return options;
}

void ContactsToProto(const std::vector<Contact>& contacts,
                     google::protobuf::RepeatedPtrField<v1::Contact>* out) {
  for (const Contact& c : contacts) {
    v1::Contact* p = out->Add();
    p->set_frame(c.frame);
    p->set_first_frame(c.first_frame);
    p->set_frame_count(c.frame_count);
    VectorToProto(c.position, p->mutable_position());
  }
}

v1::StopReason StopReasonToProto(StopReason stop) {
  IkResult result;
  result.stop_reason = stop;
  v1::IkResult proto;
  IkResultToProto(result, &proto);
  return proto.stop_reason();
}

void FrameResultsToProto(const std::vector<MotionFrameResult>& frames,
                         google::protobuf::RepeatedPtrField<v1::MotionFrameResult>* out) {
  out->Reserve(static_cast<int>(frames.size()));
  for (const MotionFrameResult& f : frames) {
    v1::MotionFrameResult* p = out->Add();
    p->set_converged(f.converged);
    p->set_position_error(f.position_error);
    p->set_orientation_error(f.orientation_error);
    p->set_joint_step(f.joint_step);
    p->set_clip_deviation(f.clip_deviation);
    p->set_iterations(f.iterations);
    p->set_stop_reason(StopReasonToProto(f.stop));
  }
}

absl::StatusOr<MotionGoal> GoalFromProto(const v1::MotionGoal& g, absl::string_view where) {
  MotionGoal goal;
  switch (g.kind()) {
    case v1::MOTION_GOAL_KIND_UNSPECIFIED:
    case v1::MOTION_GOAL_KIND_FOLLOW_CLIP: goal.kind = MotionGoalKind::kFollowClip; break;
    case v1::MOTION_GOAL_KIND_OFFSET: goal.kind = MotionGoalKind::kOffset; break;
    case v1::MOTION_GOAL_KIND_FIXED_POSITION: goal.kind = MotionGoalKind::kFixedPosition; break;
    case v1::MOTION_GOAL_KIND_LOOK_AT: goal.kind = MotionGoalKind::kLookAt; break;
    default:
      return absl::InvalidArgumentError(absl::StrCat(where, ".kind: ", static_cast<int>(g.kind()),
                                                     " is not a MotionGoalKind value"));
  }
  goal.frame = g.frame();
  const auto vector = [&](bool has, const v1::Vector3& v, const char* name,
                          Eigen::Vector3d* out) -> absl::Status {
    if (!has) return absl::OkStatus();
    absl::StatusOr<Eigen::Vector3d> value =
        FiniteVectorFromProto(v, absl::StrCat(where, ".", name));
    if (!value.ok()) return value.status();
    *out = *value;
    return absl::OkStatus();
  };
  if (absl::Status s = vector(g.has_point(), g.point(), "point", &goal.point_in_frame); !s.ok())
    return s;
  if (absl::Status s = vector(g.has_offset(), g.offset(), "offset", &goal.offset); !s.ok())
    return s;
  if (absl::Status s = vector(g.has_position(), g.position(), "position", &goal.position); !s.ok())
    return s;
  if (goal.kind == MotionGoalKind::kFixedPosition && !g.has_position()) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ".position: not set (a FIXED_POSITION goal needs it)"));
  }
  if (goal.kind == MotionGoalKind::kLookAt) {
    if (!g.has_look_at()) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ".look_at: not set (a LOOK_AT goal needs it)"));
    }
    absl::StatusOr<IkLookAt> look_at = LookAtFromProto(g.look_at(), where);
    if (!look_at.ok()) return look_at.status();
    goal.look_at = *look_at;
  }
  goal.first_frame = g.first_frame();
  goal.frame_count = g.frame_count();
  goal.orientation = g.orientation();
  if (g.position_weight() != 0) goal.position_weight = g.position_weight();
  if (g.orientation_weight() != 0) goal.orientation_weight = g.orientation_weight();
  goal.priority = g.priority();
  return goal;
}

// posture_weight: unset 1e-3, else as given (the library refuses a negative or NaN one).
double PostureWeight(bool has, const google::protobuf::DoubleValue& value) {
  return has ? value.value() : 1e-3;
}

}  // namespace

absl::StatusOr<KinematicsCore::ResolvedMotion> KinematicsCore::ResolveMotion(
    const v1::Motion& m, absl::string_view field, const CallContext& cc, const EntryPtr* same_as) {
  ResolvedMotion out;
  const bool has_ref = m.skeleton_ref_case() != v1::Motion::SKELETON_REF_NOT_SET;
  if (!has_ref && same_as != nullptr) {
    out.entry = *same_as;
  } else {
    if (!has_ref || (m.has_skeleton_id() && m.skeleton_id().empty())) {
      return absl::InvalidArgumentError(
          absl::StrCat(field,
                       ".skeleton_id: empty; give a registered skeleton_id or an "
                       "inline_skeleton"));
    }
    absl::StatusOr<EntryPtr> entry =
        Resolve(m.has_inline_skeleton() ? &m.inline_skeleton() : nullptr, m.skeleton_id(), cc);
    if (!entry.ok()) return Prefixed(entry.status(), field);
    out.entry = *std::move(entry);
  }
  const Model& model = out.entry->model();
  const int nq = model.nq;
  if (!std::isfinite(m.frame_time()) || m.frame_time() < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ".frame_time: ", m.frame_time(), " s must be finite and > 0"));
  }
  if (m.frames().empty() && m.has_inline_skeleton() && m.inline_skeleton().has_bvh()) {
    // The BVH file's own MOTION, parsed with the options its skeleton was registered with.
    const v1::SkeletonSource& source = m.inline_skeleton();
    absl::StatusOr<BvhOptions> options =
        BvhOptionsFromProto(source.bvh_scale(), source.has_bvh_options(), source.bvh_options(),
                            absl::StrCat(field, ".inline_skeleton"), options_.max_frames);
    if (!options.ok()) return options.status();
    absl::StatusOr<BvhClip> clip = ParseBvh(source.bvh(), *options);
    if (!clip.ok()) return Prefixed(clip.status(), absl::StrCat(field, ".inline_skeleton.bvh"));
    if (clip->frame_count > options_.max_batch) {
      return absl::ResourceExhaustedError(
          absl::StrCat(field, ".inline_skeleton.bvh: ", clip->frame_count,
                       " frames, more than the server's limit --max_batch = ", options_.max_batch));
    }
    out.motion.frames = std::move(clip->frames);
    out.motion.frame_time = m.frame_time() > 0 ? m.frame_time() : clip->frame_time;
  } else {
    if (nq == 0 || m.frames().empty() || m.frames_size() % nq != 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          field, ".frames: ", m.frames_size(), " values is not a positive multiple of nq = ", nq,
          " (skeleton ", Echo(model.skeleton.name), ")"));
    }
    const int count = m.frames_size() / nq;
    if (count > options_.max_batch) {
      return absl::ResourceExhaustedError(
          absl::StrCat(field, ".frames: ", count,
                       " frames, more than the server's limit --max_batch = ", options_.max_batch));
    }
    if (m.frame_time() == 0) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ".frame_time: 0 s; give the seconds between frames (> 0)"));
    }
    out.motion.frames = Eigen::Map<const Eigen::MatrixXd>(m.frames().data(), nq, count);
    out.motion.frame_time = m.frame_time();
  }
  if (absl::Status s = CheckMotion(model, out.motion); !s.ok()) return Prefixed(s, field);
  return out;
}

absl::Status KinematicsCore::MotionToProto(const Motion& motion, const SkeletonEntry& entry,
                                           absl::string_view field, v1::MotionClip* out) const {
  const int64_t values = static_cast<int64_t>(motion.frames.size());
  if (values * static_cast<int64_t>(sizeof(double)) >
      static_cast<int64_t>(options_.max_message_bytes)) {
    return absl::ResourceExhaustedError(absl::StrCat(
        field, ": the answer's ", motion.frame_count(), " frames x ", motion.frames.rows(),
        " values would exceed the server's message limit "
        "--max_message_mb = ",
        options_.max_message_bytes >> 20));
  }
  out->set_skeleton_id(entry.id());
  out->set_nq(static_cast<int32_t>(motion.frames.rows()));
  out->set_frame_count(motion.frame_count());
  out->set_frame_time(motion.frame_time);
  out->mutable_frames()->Assign(motion.frames.data(), motion.frames.data() + values);
  return absl::OkStatus();
}

absl::Status KinematicsCore::EditMotion(const v1::EditMotionRequest& req,
                                        v1::EditMotionResponse* resp, const CallContext& cc) {
  absl::StatusOr<ResolvedMotion> in = ResolveMotion(req.motion(), "motion", cc);
  if (!in.ok()) return in.status();
  const Model& model = in->entry->model();
  absl::StatusOr<Motion> out = absl::InvalidArgumentError(
      "edit: not set (give resample, cut, loop, crossfade, mirror or root_motion)");
  switch (req.edit_case()) {
    case v1::EditMotionRequest::kResample: {
      const v1::ResampleEdit& e = req.resample();
      InterpolationOptions options;
      absl::StatusOr<ScalarInterpolation> scalar = ScalarInterpolationFromProto(e.scalar());
      if (!scalar.ok()) return Prefixed(scalar.status(), "resample");
      absl::StatusOr<RotationInterpolation> rotation = RotationInterpolationFromProto(e.rotation());
      if (!rotation.ok()) return Prefixed(rotation.status(), "resample");
      options.scalar = *scalar;
      options.rotation = *rotation;
      const double duration = (in->motion.frame_count() - 1) * in->motion.frame_time;
      if (std::isfinite(e.rate_hz()) && e.rate_hz() > 0 &&
          duration * e.rate_hz() + 1 > options_.max_batch) {
        return absl::ResourceExhaustedError(absl::StrCat("resample.rate_hz: ", e.rate_hz(),
                                                         " Hz over ", duration,
                                                         " s gives more than the "
                                                         "server's limit --max_batch = ",
                                                         options_.max_batch, " frames"));
      }
      out = ResampleMotion(model, in->motion, e.rate_hz(), options);
      break;
    }
    case v1::EditMotionRequest::kCut:
      out = CutMotion(in->motion, req.cut().first_frame(), req.cut().frame_count());
      break;
    case v1::EditMotionRequest::kLoop:
      out = LoopMotion(model, in->motion, req.loop().blend_frames());
      break;
    case v1::EditMotionRequest::kCrossfade: {
      absl::StatusOr<ResolvedMotion> next =
          ResolveMotion(req.crossfade().next(), "crossfade.next", cc, &in->entry);
      if (!next.ok()) return next.status();
      if (next->entry->id() != in->entry->id()) {
        return absl::InvalidArgumentError(absl::StrCat(
            "crossfade.next: its skeleton ", next->entry->id(), " is not the motion's ",
            in->entry->id(), " (crossfade blends two clips of one skeleton)"));
      }
      out = CrossfadeMotions(model, in->motion, next->motion, req.crossfade().blend_frames());
      break;
    }
    case v1::EditMotionRequest::kMirror: {
      MirrorOptions options;
      absl::StatusOr<int> axis = AxisFromProto(req.mirror().axis(), 0, "mirror.axis");
      if (!axis.ok()) return axis.status();
      options.axis = *axis;
      options.pairs = PairsFromProto(req.mirror().pairs());
      out = MirrorMotion(model, in->motion, options);
      break;
    }
    case v1::EditMotionRequest::kRootMotion: {
      absl::StatusOr<int> up = AxisFromProto(req.root_motion().up_axis(), 1, "root_motion.up_axis");
      if (!up.ok()) return up.status();
      absl::StatusOr<RootMotionResult> root = ExtractRootMotion(model, in->motion, *up);
      if (!root.ok()) return root.status();
      v1::RootTrajectory* t = resp->mutable_root_trajectory();
      t->set_root_frame(root->root_frame);
      t->set_up_axis(AxisToProto(root->trajectory.up_axis));
      const Eigen::Matrix3Xd& p = root->trajectory.position;
      t->mutable_positions()->Assign(p.data(), p.data() + p.size());
      t->mutable_headings()->Assign(root->trajectory.heading.begin(),
                                    root->trajectory.heading.end());
      out = std::move(root->in_place);
      break;
    }
    case v1::EditMotionRequest::EDIT_NOT_SET: break;
  }
  if (!out.ok()) return out.status();
  return MotionToProto(*out, *in->entry, "motion", resp->mutable_motion());
}

absl::Status KinematicsCore::DetectContacts(const v1::DetectContactsRequest& req,
                                            v1::DetectContactsResponse* resp,
                                            const CallContext& cc) {
  absl::StatusOr<ResolvedMotion> in = ResolveMotion(req.motion(), "motion", cc);
  if (!in.ok()) return in.status();
  if (req.frames().empty()) {
    return absl::InvalidArgumentError(
        "frames: empty; name the frames that touch the ground (toes, heels)");
  }
  absl::StatusOr<ContactOptions> options = ContactOptionsFromProto(req.options(), "options");
  if (!options.ok()) return options.status();
  const std::vector<std::string> frames(req.frames().begin(), req.frames().end());
  absl::StatusOr<std::vector<Contact>> contacts =
      kin::DetectContacts(in->entry->model(), in->motion, frames, *options);
  if (!contacts.ok()) return contacts.status();
  ContactsToProto(*contacts, resp->mutable_contacts());
  resp->set_skeleton_id(in->entry->id());
  return absl::OkStatus();
}

absl::Status KinematicsCore::MotionIkFromProto(const v1::IkOptions& ik_options, int threads,
                                               const CallContext& cc, IkRequest* ik) const {
  absl::Duration budget;
  if (absl::Status s =
          WholeCallIkOptionsFromProto(ik_options, options_.ik, "a motion tool", ik, &budget);
      !s.ok())
    return s;
  absl::StatusOr<absl::Time> deadline = IkDeadline(budget, cc);
  if (!deadline.ok()) return deadline.status();
  ik->deadline = *deadline;
  ik->cancelled = [&cc] { return cc.Cancelled(); };
  const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  if (threads < 0 || threads > cores) {
    return absl::InvalidArgumentError(absl::StrCat("threads: ", threads, " must be in [0, ", cores,
                                                   "] (the server's cores; 0: 1)"));
  }
  return absl::OkStatus();
}

absl::Status KinematicsCore::SolveMotion(const v1::SolveMotionRequest& req,
                                         v1::SolveMotionResponse* resp, const CallContext& cc) {
  absl::StatusOr<ResolvedMotion> in = ResolveMotion(req.motion(), "motion", cc);
  if (!in.ok()) return in.status();
  SolveMotionOptions options;
  if (absl::Status s = MotionIkFromProto(req.ik_options(), req.threads(), cc, &options.ik); !s.ok())
    return s;
  options.threads = std::max(1, req.threads());
  for (int i = 0; i < req.goals_size(); ++i) {
    absl::StatusOr<MotionGoal> goal = GoalFromProto(req.goals(i), absl::StrCat("goals[", i, "]"));
    if (!goal.ok()) return goal.status();
    options.goals.push_back(*std::move(goal));
  }
  options.contact_frames.assign(req.contact_frames().begin(), req.contact_frames().end());
  absl::StatusOr<ContactOptions> contacts = ContactOptionsFromProto(req.contacts(), "contacts");
  if (!contacts.ok()) return contacts.status();
  options.contacts = *contacts;
  options.posture_weight = PostureWeight(req.has_posture_weight(), req.posture_weight());
  absl::StatusOr<SolveMotionResult> result =
      kin::SolveMotion(in->entry->model(), in->motion, options);
  if (cc.Cancelled()) return absl::CancelledError("SolveMotion: call cancelled");
  if (!result.ok()) return result.status();
  if (absl::Status s = MotionToProto(result->motion, *in->entry, "motion", resp->mutable_motion());
      !s.ok())
    return s;
  FrameResultsToProto(result->frames, resp->mutable_frames());
  ContactsToProto(result->contacts, resp->mutable_contacts());
  resp->set_frames_converged(result->frames_converged);
  resp->set_max_joint_step(result->max_joint_step);
  resp->set_max_joint_step_frame(result->max_joint_step_frame);
  resp->set_clip_max_joint_step(result->clip_max_joint_step);
  resp->set_max_position_error(result->max_position_error);
  resp->set_max_orientation_error(result->max_orientation_error);
  resp->mutable_chunk_starts()->Assign(result->chunk_starts.begin(), result->chunk_starts.end());
  return absl::OkStatus();
}

absl::Status KinematicsCore::RetargetMotion(const v1::RetargetMotionRequest& req,
                                            v1::RetargetMotionResponse* resp,
                                            const CallContext& cc) {
  absl::StatusOr<ResolvedMotion> in = ResolveMotion(req.source(), "source", cc);
  if (!in.ok()) return in.status();
  if (req.target_ref_case() == v1::RetargetMotionRequest::TARGET_REF_NOT_SET ||
      (req.has_target_skeleton_id() && req.target_skeleton_id().empty())) {
    return absl::InvalidArgumentError(
        "target_skeleton_id: empty; give the target as a registered id or an inline skeleton");
  }
  absl::StatusOr<EntryPtr> target =
      Resolve(req.has_target_inline_skeleton() ? &req.target_inline_skeleton() : nullptr,
              req.target_skeleton_id(), cc);
  if (!target.ok()) {
    return Prefixed(target.status(), req.has_target_inline_skeleton() ? "target_inline_skeleton"
                                                                      : "target_skeleton_id");
  }
  const Model& target_model = (*target)->model();
  RetargetOptions options;
  if (absl::Status s = MotionIkFromProto(req.ik_options(), 1, cc, &options.ik); !s.ok()) return s;
  options.frame_map = PairsFromProto(req.frame_map());
  options.end_effectors.assign(req.end_effectors().begin(), req.end_effectors().end());
  options.scale = req.scale();
  options.source_root = req.source_root();
  options.target_root = req.target_root();
  if (req.has_source_to_target()) {
    const v1::Quaternion& q = req.source_to_target();
    const Eigen::Quaterniond rotation(q.w(), q.x(), q.y(), q.z());
    if (!IsUnitQuaternion(rotation)) {
      return absl::InvalidArgumentError(
          absl::StrCat("source_to_target: (", q.w(), ", ", q.x(), ", ", q.y(), ", ", q.z(),
                       ") is not a unit quaternion (norm ", rotation.norm(), ")"));
    }
    options.source_to_target = rotation.normalized();
  }
  options.contact_frames.assign(req.contact_frames().begin(), req.contact_frames().end());
  absl::StatusOr<ContactOptions> contacts = ContactOptionsFromProto(req.contacts(), "contacts");
  if (!contacts.ok()) return contacts.status();
  options.contacts = *contacts;
  options.posture_weight = PostureWeight(req.has_posture_weight(), req.posture_weight());
  if (!req.seed().empty()) {
    if (req.seed_size() != target_model.nq) {
      return absl::InvalidArgumentError(
          absl::StrCat("seed: ", req.seed_size(), " values, the target's nq is ", target_model.nq));
    }
    options.seed = Eigen::Map<const Eigen::VectorXd>(req.seed().data(), target_model.nq);
  }
  absl::StatusOr<RetargetResult> result =
      kin::RetargetMotion(in->entry->model(), in->motion, target_model, options);
  if (cc.Cancelled()) return absl::CancelledError("RetargetMotion: call cancelled");
  if (!result.ok()) return result.status();
  if (absl::Status s = MotionToProto(result->motion, **target, "motion", resp->mutable_motion());
      !s.ok())
    return s;
  FrameResultsToProto(result->frames, resp->mutable_frames());
  resp->mutable_tracking_error()->Assign(result->tracking_error.begin(),
                                         result->tracking_error.end());
  resp->set_scale(result->scale);
  PairsToProto(result->frame_map_used, resp->mutable_frame_map_used());
  PairsToProto(result->end_effectors_used, resp->mutable_end_effectors_used());
  resp->set_source_root_used(result->source_root_used);
  resp->set_target_root_used(result->target_root_used);
  resp->set_root_moving(result->root_moving);
  const Eigen::Matrix3Xd& p = result->root_positions;
  resp->mutable_root_positions()->Assign(p.data(), p.data() + p.size());
  for (const Eigen::Quaterniond& q : result->root_orientations) {
    v1::Quaternion* out = resp->add_root_orientations();
    out->set_w(q.w());
    out->set_x(q.x());
    out->set_y(q.y());
    out->set_z(q.z());
  }
  ContactsToProto(result->contacts, resp->mutable_contacts());
  resp->set_frames_converged(result->frames_converged);
  resp->set_max_joint_step(result->max_joint_step);
  resp->set_max_joint_step_frame(result->max_joint_step_frame);
  return absl::OkStatus();
}

absl::Status KinematicsCore::ExportBvh(const v1::ExportBvhRequest& req, v1::ExportBvhResponse* resp,
                                       const CallContext& cc) {
  absl::StatusOr<ResolvedMotion> in = ResolveMotion(req.motion(), "motion", cc);
  if (!in.ok()) return in.status();
  BvhExportOptions options;
  if (req.scale() != 0) options.scale = req.scale();
  if (req.precision() != 0) options.precision = req.precision();
  // Each value takes at least precision + 2 characters (digits, sign or point, separator):
  // refused before the text is built when that alone exceeds the answer's limit (a hostile clip
  // would otherwise make a string many times its request's size first).
  const int64_t at_least =
      static_cast<int64_t>(in->motion.frames.size()) * (std::max(options.precision, 1) + 2);
  if (at_least > static_cast<int64_t>(options_.max_message_bytes)) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "motion: ", in->motion.frame_count(), " frames x ", in->motion.frames.rows(),
        " values at precision ", options.precision, " need at least ", at_least,
        " bytes of BVH text, more than the server's message limit --max_message_mb = ",
        options_.max_message_bytes >> 20, "; export fewer frames or a lower precision"));
  }
  absl::StatusOr<std::string> text = WriteBvh(in->entry->model(), in->motion, options);
  if (!text.ok()) return text.status();
  if (text->size() > options_.max_message_bytes) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "motion: the BVH text (", text->size(),
        " bytes) would exceed the server's message limit "
        "--max_message_mb = ",
        options_.max_message_bytes >> 20, "; export fewer frames or a lower precision"));
  }
  resp->set_bvh(*std::move(text));
  resp->set_skeleton_id(in->entry->id());
  return absl::OkStatus();
}

}  // namespace kin::server
