// SPDX-License-Identifier: Apache-2.0
// File: kinematics/fk_kernel.h
//
// The per-joint forward-kinematics kernel, internal to kin_lib: world_T_frame of one frame from
// its parent's world pose and the configuration. The one implementation of a joint's transform,
// used by ForwardKinematics (forward_kinematics.cc) and by IK's restricted FK (ik/common.cc);
// inline (always) so that both hot loops keep it inlined.

#ifndef KINEMATICS_FK_KERNEL_H_
#define KINEMATICS_FK_KERNEL_H_

#include <Eigen/Core>

#include "absl/base/attributes.h"
#include "kinematics/model.h"
#include "kinematics/pose.h"
#include "kinematics/sincos.h"

namespace kin {
namespace internal {

// Rotation matrix of the quaternion (w, x, y, z) at wxyz, normalized first.
inline Eigen::Matrix3d QuaternionRotation(const double* wxyz) {
  Eigen::Quaterniond quat(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
  quat.normalize();
  return quat.toRotationMatrix();
}

// Rotation of `angle` about the unit `axis` (Rodrigues).
inline Eigen::Matrix3d AxisAngle(const Eigen::Vector3d& axis, double angle) {
  double s, c;
  SinCos(angle, &s, &c);
  const double t = 1.0 - c;
  const double x = axis.x(), y = axis.y(), z = axis.z();
  Eigen::Matrix3d r;
  r << t * x * x + c, t * x * y - s * z, t * x * z + s * y, t * x * y + s * z, t * y * y + c,
      t * y * z - s * x, t * x * z - s * y, t * y * z + s * x, t * z * z + c;
  return r;
}

// a := a * R_axis(angle) for an axis-aligned rotation: only two columns mix.
inline void RotateColumns(Eigen::Matrix3d& a, int i, int j, double angle) {
  double s, c;
  SinCos(angle, &s, &c);
  const Eigen::Vector3d ci = a.col(i), cj = a.col(j);
  a.col(i) = c * ci + s * cj;
  a.col(j) = c * cj - s * ci;
}

// UpdateFrame
//
// world_T_frame of one frame (`pose`) from its parent's, already computed (`parent`), its FK step
// and q (size nq).
ABSL_ATTRIBUTE_ALWAYS_INLINE inline void UpdateFrame(const FkStep& st, const Pose& parent,
                                                     const double* q, Pose& pose) {
  // world_T_joint = world_T_parent * parent_T_joint, then the joint's own motion. Quarter-turn
  // and identity rest rotations are column shuffles; a zero rest translation adds nothing.
  switch (st.placement_kind) {
    case PlacementKind::kIdentity: pose.rotation = parent.rotation; break;
    case PlacementKind::kSignedPermutation:
      for (int c = 0; c < 3; ++c)
        pose.rotation.col(c) = st.sign[c] * parent.rotation.col(st.perm[c]);
      break;
    case PlacementKind::kGeneral:
      pose.rotation.noalias() = parent.rotation * st.parent_T_joint.rotation;
      break;
  }
  if (st.has_translation) {
    pose.translation.noalias() = parent.rotation * st.parent_T_joint.translation;
    pose.translation += parent.translation;
  } else {
    pose.translation = parent.translation;
  }
  if (st.type == JointType::kFixed) return;
  const double value = st.idx_q < 0 ? 0.0 : q[st.idx_q];
  const double scalar = st.mimic ? st.mimic_multiplier * value + st.mimic_offset : value;
  switch (st.type) {
    case JointType::kFixed: break;
    case JointType::kRevolute:
      switch (st.axis_kind) {
        case AxisKind::kX: RotateColumns(pose.rotation, 1, 2, scalar); break;
        case AxisKind::kY: RotateColumns(pose.rotation, 2, 0, scalar); break;
        case AxisKind::kZ: RotateColumns(pose.rotation, 0, 1, scalar); break;
        case AxisKind::kGeneral: {
          const Eigen::Matrix3d r = pose.rotation * AxisAngle(st.axis, scalar);
          pose.rotation = r;
          break;
        }
      }
      break;
    case JointType::kPrismatic:
      pose.translation.noalias() += pose.rotation * (st.axis * scalar);
      break;
    case JointType::kBall: {
      const Eigen::Matrix3d r = pose.rotation * QuaternionRotation(q + st.idx_q);
      pose.rotation = r;
      break;
    }
    case JointType::kFree: {
      const double* p = q + st.idx_q;
      pose.translation.noalias() += pose.rotation * Eigen::Vector3d(p[0], p[1], p[2]);
      const Eigen::Matrix3d r = pose.rotation * QuaternionRotation(p + 3);
      pose.rotation = r;
      break;
    }
  }
}

}  // namespace internal
}  // namespace kin

#endif  // KINEMATICS_FK_KERNEL_H_
