// SPDX-License-Identifier: Apache-2.0
// File: kinematics/pose.h
//
// A rigid transform a_T_b (rotation matrix + translation) that maps coordinates in frame b to
// coordinates in frame a: p_a = rotation * p_b + translation. Plain 3x3 + 3 storage, no
// alignment requirements, cheap to compose.

#ifndef KINEMATICS_POSE_H_
#define KINEMATICS_POSE_H_

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace kin {

struct Pose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  static Pose Identity() { return Pose(); }

  // a_T_b * b_T_c = a_T_c
  Pose operator*(const Pose& b_T_c) const {
    Pose a_T_c;
    a_T_c.rotation.noalias() = rotation * b_T_c.rotation;
    a_T_c.translation.noalias() = rotation * b_T_c.translation;
    a_T_c.translation += translation;
    return a_T_c;
  }
  // Maps a point given in b to a.
  Eigen::Vector3d Act(const Eigen::Vector3d& p_b) const { return rotation * p_b + translation; }
  // b_T_a from a_T_b.
  Pose Inverse() const {
    Pose b_T_a;
    b_T_a.rotation = rotation.transpose();
    b_T_a.translation.noalias() = -(b_T_a.rotation * translation);
    return b_T_a;
  }
  Eigen::Quaterniond Quaternion() const { return Eigen::Quaterniond(rotation); }
};

}  // namespace kin

#endif  // KINEMATICS_POSE_H_
