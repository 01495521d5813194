// SPDX-License-Identifier: Apache-2.0
// File: kinematics/jacobian_kernel.h
//
// The per-joint Jacobian-column kernel, internal to kin_lib: the geometric-Jacobian columns one
// joint contributes for a world point, from the world poses after FK. The one implementation of
// the column formulas, used by ComputeJacobian (jacobian.cc, internal::JacobianFromPoses) and by
// IK's weighted task Jacobian (ik/common.cc, TaskJacobian); always inline, so that both hot
// loops keep it inlined and the callback costs nothing.

#ifndef KINEMATICS_JACOBIAN_KERNEL_H_
#define KINEMATICS_JACOBIAN_KERNEL_H_

#include <Eigen/Core>

#include "absl/base/attributes.h"
#include "kinematics/model.h"
#include "kinematics/pose.h"

namespace kin {
namespace internal {

// JointJacobianColumns
//
// Calls column(k, linear, angular) for each tangent column k = 0 .. JointNv(st.type) - 1 of the
// joint of the frame whose world pose is `pose` (its parent frame's world pose `parent`), for
// the world point `point_world` (metres); linear and angular in world axes, r = point_world -
// pose.translation:
//   revolute  [w x r; w] with w the world axis;  prismatic [w; 0];
//   ball      three columns [e_k x r; e_k], e_k the axes of the moving joint frame in world;
//   free      three [e'_k; 0] (e'_k the parent-side joint frame's axes), then three as ball.
// Nothing for a fixed joint. A mimic joint's multiplier is left to the caller.
template <typename Column>
ABSL_ATTRIBUTE_ALWAYS_INLINE inline void JointJacobianColumns(const FkStep& st, const Pose& pose,
                                                              const Pose& parent,
                                                              const Eigen::Vector3d& point_world,
                                                              Column&& column) {
  const Eigen::Vector3d r = point_world - pose.translation;
  switch (st.type) {
    case JointType::kFixed: break;
    case JointType::kRevolute:
    case JointType::kPrismatic: {
      // World axis: the axis is invariant under the joint's own motion.
      Eigen::Vector3d w = Eigen::Vector3d::Zero();
      switch (st.axis_kind) {
        case AxisKind::kX: w = pose.rotation.col(0); break;
        case AxisKind::kY: w = pose.rotation.col(1); break;
        case AxisKind::kZ: w = pose.rotation.col(2); break;
        case AxisKind::kGeneral: w.noalias() = pose.rotation * st.axis; break;
      }
      if (st.type == JointType::kRevolute) {
        column(0, w.cross(r), w);
      } else {
        column(0, w, Eigen::Vector3d::Zero());
      }
      break;
    }
    case JointType::kFree: {
      // Translations along the parent-side joint frame's axes (before the joint's rotation).
      const Eigen::Matrix3d world_R_joint = parent.rotation * st.parent_T_joint.rotation;
      for (int k = 0; k < 3; ++k) column(k, world_R_joint.col(k), Eigen::Vector3d::Zero());
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d e = pose.rotation.col(k);
        column(3 + k, e.cross(r), e);
      }
      break;
    }
    case JointType::kBall:
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d e = pose.rotation.col(k);
        column(k, e.cross(r), e);
      }
      break;
  }
}

}  // namespace internal
}  // namespace kin

#endif  // KINEMATICS_JACOBIAN_KERNEL_H_
