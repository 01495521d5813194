// SPDX-License-Identifier: Apache-2.0
// File: kinematics/motion_root.cc
//
// ExtractRootMotion (motion.h): the root's ground trajectory (horizontal position and heading)
// taken out of a clip, leaving it in place.

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/motion.h"
#include "kinematics/rotation.h"
#include "kinematics/text.h"
#include "kinematics/workspace.h"

namespace kin {

namespace {

// Rotation of `angle` about coordinate axis `axis`.
Eigen::Matrix3d AxisRotation(int axis, double angle) {
  return Eigen::AngleAxisd(angle, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
}

// The joints between the root frame and the character's root: one free joint, or a BVH
// channel chain of prismatic joints, then three coordinate-axis revolutes or one ball.
struct RootChain {
  std::vector<int> frames;  // parent first; frames[0]: the root frame's only child
  bool is_free = false;
  std::vector<int> prismatic;
  std::vector<int> revolute;
  int ball = -1;
  int first() const { return frames.front(); }
  int root() const { return frames.back(); }
};

// The frames of the root chain: the root frame's single child, down its channel chain.
absl::StatusOr<std::vector<int>> RootChainFrames(const Model& model) {
  const std::vector<std::vector<int>> children = internal::ChildrenOf(model);
  if (children[0].size() != 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("root frame ", Echo(model.frame_names[0]), " has ", children[0].size(),
                     " children: root motion needs exactly one (the root joint)"));
  }
  const int c = children[0][0];
  std::vector<int> chain;
  if (model.joint_type[c] == JointType::kFree) return std::vector<int>{c};
  const int end = internal::ChannelChainEnd(model, c, children);
  if (end < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "frame ", Echo(model.frame_names[c]), " (", JointTypeName(model.joint_type[c]),
        " joint) below the root is neither a free joint nor the start of a BVH channel chain "
        "('<bone>:<channel>' frames ending at '<bone>')"));
  }
  for (int f = c;; f = children[f][0]) {
    chain.push_back(f);
    if (f == end) break;
  }
  return chain;
}

// Sorts a channel chain's joints into chain->prismatic, revolute and ball, checking its shape.
absl::Status ClassifyRootChain(const Model& model, RootChain* chain) {
  std::vector<int>& prismatic = chain->prismatic;
  std::vector<int>& revolute = chain->revolute;
  int& ball = chain->ball;
  for (size_t n = 0; n < chain->frames.size(); ++n) {
    const int f = chain->frames[n];
    const std::string frame = Echo(model.frame_names[f]);
    if (model.mimic_leader[f] >= 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("root chain frame ", frame, " is a mimic joint"));
    }
    if (n > 0 && (!model.parent_T_joint[f].translation.isZero(0.0) ||
                  !model.parent_T_joint[f].rotation.isIdentity(0.0))) {
      return absl::InvalidArgumentError(
          absl::StrCat("root chain frame ", frame, " has a rest placement (only the first may)"));
    }
    const JointType type = model.joint_type[f];
    if (type == JointType::kPrismatic && revolute.empty() && ball < 0) {
      prismatic.push_back(f);
    } else if (type == JointType::kRevolute && ball < 0 && revolute.size() < 3 &&
               model.axis_kind[f] != AxisKind::kGeneral) {
      revolute.push_back(f);
    } else if (type == JointType::kBall && revolute.empty() && ball < 0) {
      ball = f;
    } else {
      return absl::InvalidArgumentError(absl::StrCat(
          "root chain frame ", frame, " (", JointTypeName(type),
          "): the root chain must be prismatic joints followed by three revolute joints about "
          "distinct coordinate axes (+x, +y, +z) or one ball joint"));
    }
  }
  std::array<bool, 3> seen = {false, false, false};
  for (const int f : revolute) seen[static_cast<int>(model.axis_kind[f])] = true;
  if (ball < 0 && (revolute.size() != 3 || !seen[0] || !seen[1] || !seen[2])) {
    return absl::InvalidArgumentError(absl::StrCat(
        "root chain ending at ", Echo(model.frame_names[chain->root()]), " has ", revolute.size(),
        " revolute joints: expected three about distinct coordinate axes (or a ball joint)"));
  }
  for (size_t a = 0; a < prismatic.size(); ++a) {
    for (size_t b = a + 1; b < prismatic.size(); ++b) {
      if (std::abs(model.axis[prismatic[a]].dot(model.axis[prismatic[b]])) > 1e-12) {
        return absl::InvalidArgumentError(
            absl::StrCat("root chain prismatic axes of ", Echo(model.frame_names[prismatic[a]]),
                         " and ", Echo(model.frame_names[prismatic[b]]), " are not orthogonal"));
      }
    }
  }
  return absl::OkStatus();
}

// The root chain of `model`, checked and classified.
absl::StatusOr<RootChain> FindRootChain(const Model& model) {
  absl::StatusOr<std::vector<int>> frames = RootChainFrames(model);
  if (!frames.ok()) return frames.status();
  RootChain chain;
  chain.frames = *std::move(frames);
  chain.is_free = model.joint_type[chain.first()] == JointType::kFree;
  if (!chain.is_free) {
    if (absl::Status s = ClassifyRootChain(model, &chain); !s.ok()) return s;
  }
  return chain;
}

// Writes into q_out the chain's joint values that realize `joint` (the motion after the
// chain's rest placement) at frame k, staying close to the original configuration q.
absl::Status SolveRootChain(const Model& model, const RootChain& chain, const Pose& joint,
                            const Eigen::VectorXd& q, int k, const std::string& root_frame,
                            Eigen::Ref<Eigen::VectorXd> q_out) {
  if (chain.is_free) {
    const int i = model.idx_q[chain.first()];
    q_out.segment<3>(i) = joint.translation;
    Eigen::Quaterniond quat(joint.rotation);
    if (quat.coeffs().dot(LoadQuaternion(&q[i + 3]).coeffs()) < 0) quat.coeffs() *= -1.0;
    StoreQuaternion(quat, &q_out[i + 3]);
    return absl::OkStatus();
  }
  Eigen::Vector3d residual = joint.translation;
  for (const int f : chain.prismatic) {
    const double d = model.axis[f].dot(joint.translation);
    q_out[model.idx_q[f]] = d;
    residual -= d * model.axis[f];
  }
  if (residual.norm() > 1e-9 * std::max(1.0, joint.translation.norm())) {
    return absl::InvalidArgumentError(absl::StrCat(
        "frame ", k, ": the root chain's prismatic joints cannot place ", Echo(root_frame),
        " at the in-place position (", FormatDouble(residual.norm()), " off)"));
  }
  if (chain.ball >= 0) {
    const int i = model.idx_q[chain.ball];
    Eigen::Quaterniond quat(joint.rotation);
    if (quat.coeffs().dot(LoadQuaternion(&q[i]).coeffs()) < 0) quat.coeffs() *= -1.0;
    StoreQuaternion(quat, &q_out[i]);
  } else {
    std::array<int, 3> axes;
    Eigen::Vector3d reference;
    for (int r = 0; r < 3; ++r) {
      axes[r] = static_cast<int>(model.axis_kind[chain.revolute[r]]);
      reference[r] = q[model.idx_q[chain.revolute[r]]];
    }
    const Eigen::Vector3d angles = internal::EulerAngles(joint.rotation, axes, reference);
    for (int r = 0; r < 3; ++r) q_out[model.idx_q[chain.revolute[r]]] = angles[r];
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<RootMotionResult> ExtractRootMotion(const Model& model, const Motion& motion,
                                                   int up_axis) {
  if (absl::Status s = CheckMotion(model, motion); !s.ok()) return s;
  if (up_axis < 0 || up_axis > 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("up_axis = ", up_axis, " must be 0 (x), 1 (y) or 2 (z)"));
  }
  absl::StatusOr<RootChain> chain = FindRootChain(model);
  if (!chain.ok()) return chain.status();
  const int root = chain->root();

  const int n = motion.frame_count();
  RootMotionResult result;
  result.root_frame = model.frame_names[root];
  result.in_place = motion;
  result.trajectory.up_axis = up_axis;
  result.trajectory.position.resize(3, n);
  result.trajectory.heading.resize(n);
  Workspace ws(model);
  const Eigen::Vector3d up = Eigen::Vector3d::Unit(up_axis);
  // parent_T_joint of the chain's first frame (its parent is the root, at the identity).
  const Pose& rest = model.parent_T_joint[chain->first()];
  const Pose rest_inverse = rest.Inverse();
  for (int k = 0; k < n; ++k) {
    Eigen::VectorXd q = motion.frames.col(k);
    NormalizeQuaternions(model, q);
    if (absl::Status s = ForwardKinematics(model, ws, q); !s.ok()) return s;
    const Pose& world_T_root = ws.world_T_frame[root];
    const Eigen::Quaterniond rotation(world_T_root.rotation);
    double heading = 2.0 * std::atan2(rotation.vec().dot(up), rotation.w());
    heading = k == 0 ? WrapAngle(heading)
                     : result.trajectory.heading[k - 1] +
                           WrapAngle(heading - result.trajectory.heading[k - 1]);
    Eigen::Vector3d ground = world_T_root.translation;
    ground[up_axis] = 0.0;
    result.trajectory.heading[k] = heading;
    result.trajectory.position.col(k) = ground;
    Pose world_T_ground;
    world_T_ground.rotation = AxisRotation(up_axis, heading);
    world_T_ground.translation = ground;
    // The chain's motion after its rest placement, that puts the root at ground^-1 * original.
    const Pose joint = rest_inverse * world_T_ground.Inverse() * world_T_root;
    if (absl::Status s = SolveRootChain(model, *chain, joint, q, k, result.root_frame,
                                        result.in_place.frames.col(k));
        !s.ok()) {
      return s;
    }
  }
  return result;
}

}  // namespace kin
