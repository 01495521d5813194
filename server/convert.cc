// SPDX-License-Identifier: Apache-2.0
// File: server/convert.cc

#include "server/convert.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "kinematics/bvh.h"
#include "kinematics/rotation.h"
#include "kinematics/text.h"
#include "kinematics/urdf.h"

namespace kin::server {
namespace {

Eigen::Vector3d FromProto(const v1::Vector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }

void ToProto(const Eigen::Vector3d& v, v1::Vector3* out) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}

}  // namespace

v1::JointType JointTypeToProto(JointType type) {
  switch (type) {
    case JointType::kFixed: return v1::JOINT_TYPE_FIXED;
    case JointType::kRevolute: return v1::JOINT_TYPE_REVOLUTE;
    case JointType::kPrismatic: return v1::JOINT_TYPE_PRISMATIC;
    case JointType::kBall: return v1::JOINT_TYPE_BALL;
    case JointType::kFree: return v1::JOINT_TYPE_FREE;
  }
  return v1::JOINT_TYPE_UNSPECIFIED;
}

absl::StatusOr<Skeleton> SkeletonFromProto(const v1::Skeleton& proto, absl::string_view field) {
  // Names are checked before they are copied (ValidateSkeleton checks them again, with the
  // same rule): a 10 MB name then costs no further copies.
  if (absl::Status s = CheckName(proto.name(), absl::StrCat(field, ".name")); !s.ok()) return s;
  for (int i = 0; i < proto.frames_size(); ++i) {
    const v1::Frame& f = proto.frames(i);
    const std::string at = absl::StrCat(field, ".frames[", i, "].");
    for (const auto& [name, value] : {std::pair<const char*, const std::string*>{"name", &f.name()},
                                      {"parent", &f.parent()},
                                      {"joint_name", &f.joint_name()},
                                      {"mimic.leader", &f.mimic().leader()}}) {
      if (absl::Status s = CheckName(*value, absl::StrCat(at, name)); !s.ok()) return s;
    }
  }
  Skeleton skeleton;
  skeleton.name = proto.name();
  if (proto.frames_size() == 0) {
    return absl::InvalidArgumentError(absl::StrCat(field,
                                                   ".frames: empty, a skeleton needs at "
                                                   "least a root frame"));
  }
  skeleton.frames.reserve(proto.frames_size());
  for (int i = 0; i < proto.frames_size(); ++i) {
    const v1::Frame& f = proto.frames(i);
    const std::string where = absl::StrCat(field, ".frames[", i, "] (", Echo(f.name()), ")");
    FrameSpec spec;
    spec.name = f.name();
    spec.parent = f.parent();
    spec.joint_name = f.joint_name();
    switch (f.type()) {
      case v1::JOINT_TYPE_UNSPECIFIED:
        if (!f.parent().empty()) {
          return absl::InvalidArgumentError(absl::StrCat(
              where, ".type: JOINT_TYPE_UNSPECIFIED (0) is only allowed on the root frame"));
        }
        spec.type = JointType::kFixed;
        break;
      case v1::JOINT_TYPE_FIXED: spec.type = JointType::kFixed; break;
      case v1::JOINT_TYPE_REVOLUTE: spec.type = JointType::kRevolute; break;
      case v1::JOINT_TYPE_PRISMATIC: spec.type = JointType::kPrismatic; break;
      case v1::JOINT_TYPE_BALL: spec.type = JointType::kBall; break;
      case v1::JOINT_TYPE_FREE: spec.type = JointType::kFree; break;
      default:
        return absl::InvalidArgumentError(
            absl::StrCat(where, ".type: unknown joint type value ", static_cast<int>(f.type())));
    }
    if (f.has_position()) spec.position = FromProto(f.position());
    if (f.has_orientation()) {
      const v1::Quaternion& q = f.orientation();
      spec.orientation = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z());
    }
    if (f.has_axis()) spec.axis = FromProto(f.axis());
    spec.lower.assign(f.lower().begin(), f.lower().end());
    spec.upper.assign(f.upper().begin(), f.upper().end());
    if (f.has_mimic()) {
      Mimic m;
      m.leader = f.mimic().leader();
      m.multiplier = f.mimic().multiplier();
      m.offset = f.mimic().offset();
      spec.mimic = m;
    }
    skeleton.frames.push_back(std::move(spec));
  }
  return skeleton;
}

absl::StatusOr<BvhOptions> BvhOptionsFromProto(double bvh_scale, bool has_options,
                                               const v1::BvhImportOptions& o,
                                               absl::string_view field, int max_joints) {
  const std::string at = field.empty() ? "" : absl::StrCat(field, ".");
  if (!std::isfinite(bvh_scale) || bvh_scale < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(at, "bvh_scale: ", bvh_scale, " must be finite and >= 0 (0: 1)"));
  }
  BvhOptions options;
  options.scale = bvh_scale == 0 ? 1.0 : bvh_scale;
  options.max_joints = max_joints;
  if (!has_options) return options;
  switch (o.joints()) {
    case v1::BVH_JOINTS_UNSPECIFIED:
    case v1::BVH_JOINTS_CHANNELS: options.joints = BvhJoints::kChannels; break;
    case v1::BVH_JOINTS_BALL: options.joints = BvhJoints::kBall; break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat(at, "bvh_options.joints: ", o.joints(), " is not a BvhJoints value"));
  }
  switch (o.channel_order()) {
    case v1::BVH_CHANNEL_ORDER_UNSPECIFIED:
    case v1::BVH_CHANNEL_ORDER_POSITIONS_FIRST:
      options.channel_order = BvhChannelOrder::kPositionsFirst;
      break;
    case v1::BVH_CHANNEL_ORDER_FILE: options.channel_order = BvhChannelOrder::kFileOrder; break;
    default:
      return absl::InvalidArgumentError(absl::StrCat(
          at, "bvh_options.channel_order: ", o.channel_order(), " is not a BvhChannelOrder value"));
  }
  options.unwrap_euler = !o.keep_euler_flips();
  options.limits = o.limits();
  return options;
}

absl::StatusOr<Skeleton> SkeletonFromSource(const v1::SkeletonSource& source,
                                            absl::string_view field, int max_frames) {
  if (source.has_bvh_options() && source.kind_case() != v1::SkeletonSource::kBvh) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ".bvh_options: given for a source that is not bvh"));
  }
  switch (source.kind_case()) {
    case v1::SkeletonSource::kSkeleton:
      // Refused before anything is converted (a limit checked late costs what it guards).
      if (source.skeleton().frames_size() > max_frames) {
        return absl::InvalidArgumentError(
            absl::StrCat(field, ".skeleton.frames: ", source.skeleton().frames_size(),
                         " frames, more than the server's limit --max_frames = ", max_frames));
      }
      return SkeletonFromProto(source.skeleton(), absl::StrCat(field, ".skeleton"));
    case v1::SkeletonSource::kUrdf: {
      if (source.urdf().empty()) {
        return absl::InvalidArgumentError(absl::StrCat(field, ".urdf: empty text"));
      }
      UrdfOptions urdf_options;
      urdf_options.max_frames = max_frames;  // counted while scanning, before any parse
      absl::StatusOr<Skeleton> skeleton = SkeletonFromUrdf(source.urdf(), urdf_options);
      if (!skeleton.ok()) {
        return absl::Status(skeleton.status().code(),
                            absl::StrCat(field, ".urdf: ", skeleton.status().message()));
      }
      return skeleton;
    }
    case v1::SkeletonSource::kBvh: {
      absl::StatusOr<BvhOptions> options = BvhOptionsFromProto(
          source.bvh_scale(), source.has_bvh_options(), source.bvh_options(), field, max_frames);
      if (!options.ok()) return options.status();
      absl::StatusOr<BvhClip> clip = ParseBvh(source.bvh(), *options);
      if (!clip.ok()) {
        return absl::Status(clip.status().code(),
                            absl::StrCat(field, ".bvh: ", clip.status().message()));
      }
      return std::move(clip->skeleton);
    }
    case v1::SkeletonSource::KIND_NOT_SET: break;
  }
  return absl::InvalidArgumentError(
      absl::StrCat(field, ": no skeleton given (set 'skeleton', 'urdf' or 'bvh')"));
}

void SkeletonToProto(const Skeleton& skeleton, v1::Skeleton* proto) {
  proto->Clear();
  proto->set_name(skeleton.name);
  for (const FrameSpec& spec : skeleton.frames) {
    v1::Frame* f = proto->add_frames();
    f->set_name(spec.name);
    f->set_parent(spec.parent);
    f->set_joint_name(spec.joint_name);
    f->set_type(JointTypeToProto(spec.type));
    ToProto(spec.position, f->mutable_position());
    v1::Quaternion* q = f->mutable_orientation();
    q->set_w(spec.orientation.w());
    q->set_x(spec.orientation.x());
    q->set_y(spec.orientation.y());
    q->set_z(spec.orientation.z());
    ToProto(spec.axis, f->mutable_axis());
    for (double v : spec.lower) f->add_lower(v);
    for (double v : spec.upper) f->add_upper(v);
    if (spec.mimic.has_value()) {
      v1::Mimic* m = f->mutable_mimic();
      m->set_leader(spec.mimic->leader);
      m->set_multiplier(spec.mimic->multiplier);
      m->set_offset(spec.mimic->offset);
    }
  }
}

void FillSkeletonInfo(const Model& model, const std::string& skeleton_id, v1::SkeletonInfo* info) {
  info->Clear();
  info->set_skeleton_id(skeleton_id);
  info->set_name(model.skeleton.name);
  info->set_nq(model.nq);
  info->set_nv(model.nv);
  for (const std::string& name : model.frame_names) info->add_frame_names(name);
  for (int32_t frame : model.actuated_frames) {
    info->add_joint_names(model.joint_names[frame]);
    info->add_joint_q_index(model.idx_q[frame]);
    info->add_joint_v_index(model.idx_v[frame]);
    info->add_joint_types(JointTypeToProto(model.joint_type[frame]));
    info->add_joint_continuous(IsContinuousJoint(model, frame));
  }
  for (int i = 0; i < model.nv; ++i) {
    info->add_lower(model.lower[i]);
    info->add_upper(model.upper[i]);
  }
}

absl::StatusOr<Eigen::Vector3d> FiniteVectorFromProto(const v1::Vector3& v,
                                                      absl::string_view field) {
  const Eigen::Vector3d p = FromProto(v);
  if (!p.allFinite()) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": non-finite value (", p.x(), ", ", p.y(), ", ", p.z(), ")"));
  }
  return p;
}

absl::StatusOr<CartesianWaypoint> WaypointFromProto(const v1::Pose& pose, absl::string_view field) {
  if (!pose.has_position()) {
    return absl::InvalidArgumentError(absl::StrCat(field, ".position: not set"));
  }
  absl::StatusOr<Eigen::Vector3d> p =
      FiniteVectorFromProto(pose.position(), absl::StrCat(field, ".position"));
  if (!p.ok()) return p.status();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  if (pose.has_orientation()) {
    q = Eigen::Quaterniond(pose.orientation().w(), pose.orientation().x(), pose.orientation().y(),
                           pose.orientation().z());
    const double norm = q.norm();
    if (!IsUnitQuaternion(q)) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ".orientation: (", q.w(), ", ", q.x(), ", ", q.y(), ", ", q.z(),
                       ") is not a unit quaternion (norm ", norm, "; accepted within ",
                       kUnitQuaternionTolerance, " of 1, then normalized)"));
    }
    q.normalize();
  }
  CartesianWaypoint waypoint;
  waypoint.position = *p;
  waypoint.orientation = q;
  return waypoint;
}

absl::StatusOr<ScalarInterpolation> ScalarInterpolationFromProto(v1::ScalarInterpolation scalar) {
  switch (scalar) {
    case v1::SCALAR_INTERPOLATION_UNSPECIFIED:
    case v1::SCALAR_INTERPOLATION_LINEAR: return ScalarInterpolation::kLinear;
    case v1::SCALAR_INTERPOLATION_CUBIC: return ScalarInterpolation::kCubic;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("scalar: unknown ScalarInterpolation value ", static_cast<int>(scalar)));
  }
}

absl::StatusOr<RotationInterpolation> RotationInterpolationFromProto(
    v1::RotationInterpolation rotation) {
  switch (rotation) {
    case v1::ROTATION_INTERPOLATION_UNSPECIFIED:
    case v1::ROTATION_INTERPOLATION_SLERP: return RotationInterpolation::kSlerp;
    case v1::ROTATION_INTERPOLATION_SQUAD: return RotationInterpolation::kSquad;
    default:
      return absl::InvalidArgumentError(absl::StrCat(
          "rotation: unknown RotationInterpolation value ", static_cast<int>(rotation)));
  }
}

v1::CartesianPathStop CartesianStopToProto(CartesianPathStop stop) {
  switch (stop) {
    case CartesianPathStop::kCompleted: return v1::CARTESIAN_PATH_STOP_COMPLETED;
    case CartesianPathStop::kIkFailed: return v1::CARTESIAN_PATH_STOP_IK_FAILED;
    case CartesianPathStop::kJump: return v1::CARTESIAN_PATH_STOP_JUMP;
    case CartesianPathStop::kDeadline: return v1::CARTESIAN_PATH_STOP_DEADLINE;
  }
  return v1::CARTESIAN_PATH_STOP_UNSPECIFIED;
}

}  // namespace kin::server
