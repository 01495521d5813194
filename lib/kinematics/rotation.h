// SPDX-License-Identifier: Apache-2.0
// File: kinematics/rotation.h
//
// The one home of the library's rotation math: pi, angle wrapping, quaternion storage in
// configuration vectors, and the exponential and logarithm maps between rotation vectors
// (axis * angle, radians) and unit quaternions. Used by the configuration utilities, FK, IK and
// interpolation; tests/math/rotation_test.cc pins the maps near 0 and near pi.

#ifndef KINEMATICS_ROTATION_H_
#define KINEMATICS_ROTATION_H_

#include <algorithm>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace kin {

// kPi
//
// pi as the nearest double. Defined here once (a C++17 inline variable) rather than taken from
// M_PI (POSIX, not ISO C++) or EIGEN_PI (an Eigen-internal long double macro); std::numbers::pi
// would do once the project moves to C++20.
inline constexpr double kPi = 3.14159265358979323846;

// kUnitQuaternionTolerance
//
// How far from 1 the norm of a quaternion given as a rotation (an IK target, a Cartesian
// waypoint, a ball or free joint's coordinates, a rest orientation) may be; it is normalized
// afterwards. 1e-3 accepts a quaternion printed with 4 digits and copied back (its norm is then
// off by up to ~1e-4); a quaternion farther from unit is refused, naming its norm.
inline constexpr double kUnitQuaternionTolerance = 1e-3;

// IsUnitQuaternion: finite coefficients and |norm - 1| <= `tolerance`.
inline bool IsUnitQuaternion(const Eigen::Quaterniond& quat,
                             double tolerance = kUnitQuaternionTolerance) {
  return quat.coeffs().allFinite() && std::abs(quat.norm() - 1.0) <= tolerance;
}

// WrapAngle
//
// `angle` (radians) minus the nearest multiple of 2 pi, in [-pi, pi] (std::remainder, exact).
// An angle already in [-pi, pi] is returned as is without calling std::remainder (slow in glibc:
// a third of SolveMotion's time on a BVH clip, whose joints are all unbounded): the same value,
// since its quotient by 2 pi is within [-1/2, 1/2] and rounds (ties to even) to 0.
inline double WrapAngle(double angle) {
  return std::abs(angle) <= kPi ? angle : std::remainder(angle, 2.0 * kPi);
}

// LoadQuaternion / StoreQuaternion
//
// A quaternion as stored in a configuration vector, (w, x, y, z) at p[0..3]; no normalization.
inline Eigen::Quaterniond LoadQuaternion(const double* p) {
  return Eigen::Quaterniond(p[0], p[1], p[2], p[3]);
}
inline void StoreQuaternion(const Eigen::Quaterniond& quat, double* p) {
  p[0] = quat.w();
  p[1] = quat.x();
  p[2] = quat.y();
  p[3] = quat.z();
}

// CanonicalQuaternion
//
// `quat` or -quat (the same rotation), whichever has w >= 0.
inline Eigen::Quaterniond CanonicalQuaternion(const Eigen::Quaterniond& quat) {
  Eigen::Quaterniond out = quat;
  if (out.w() < 0.0) out.coeffs() = -out.coeffs();
  return out;
}

// QuatExp
//
// The unit quaternion of the rotation vector w (rotation of |w| radians about w / |w|).
// Below |w| = 1e-8 the closed form (cos |w|/2, sin(|w|/2) w / |w|) is replaced by the
// normalized first-order (1, w / 2), whose relative error (|w|^2 / 12 < 1e-17) is below
// rounding; it also covers w = 0 and |w|^2 underflowing.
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
// quat and -quat give the same result). The angle is 2 atan2(|v|, w), accurate over the whole
// range (also near pi, where w -> 0); below |v| = 1e-12 the factor angle / |v| is replaced by
// 2 / w (relative error |v|^2 / 3 < 1e-24), which also covers v = 0.
inline Eigen::Vector3d QuatLog(const Eigen::Quaterniond& quat_in) {
  const Eigen::Quaterniond quat = CanonicalQuaternion(quat_in);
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
