// File: kinematics/rotation.h
//
// Exponential and logarithm maps between rotation vectors (axis * angle, radians) and unit
// quaternions, shared by configuration utilities, IK and interpolation.

#ifndef KINEMATICS_ROTATION_H_
#define KINEMATICS_ROTATION_H_

#include <algorithm>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace kin {

// QuatExp
//
// The unit quaternion of the rotation vector w (rotation of |w| radians about w / |w|).
inline Eigen::Quaterniond QuatExp(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-8) {
    return Eigen::Quaterniond(1.0, 0.5 * w.x(), 0.5 * w.y(), 0.5 * w.z()).normalized();
  }
  const double s = std::sin(0.5 * angle) / angle;
  return Eigen::Quaterniond(std::cos(0.5 * angle), s * w.x(), s * w.y(), s * w.z());
}

// QuatLog
//
// The rotation vector of the unit quaternion `quat`, of angle in [0, pi] (the shortest arc:
// quat and -quat give the same result).
inline Eigen::Vector3d QuatLog(Eigen::Quaterniond quat) {
  if (quat.w() < 0) quat.coeffs() = -quat.coeffs();
  const Eigen::Vector3d v = quat.vec();
  const double vn = v.norm();
  if (vn < 1e-12) return 2.0 * v / std::max(quat.w(), 1e-300);
  const double angle = 2.0 * std::atan2(vn, quat.w());
  return (angle / vn) * v;
}

// RotationLog
//
// The rotation vector of a rotation matrix (angle in [0, pi]).
inline Eigen::Vector3d RotationLog(const Eigen::Matrix3d& r) {
  return QuatLog(Eigen::Quaterniond(r));
}

}  // namespace kin

#endif  // KINEMATICS_ROTATION_H_
