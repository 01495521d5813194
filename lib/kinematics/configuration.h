// SPDX-License-Identifier: Apache-2.0
// File: kinematics/configuration.h
//
// Utilities on configurations q (size nq) and tangent vectors dq (size nv).
//
// Layout per joint, in model order: revolute / prismatic one value (q) and one tangent value;
// ball: q = quaternion (w, x, y, z), dq = rotation vector in the moving joint frame (local);
// free: q = (x, y, z, w, qx, qy, qz), dq = (translation in the parent-side joint frame,
// rotation vector in the moving frame). Fixed and mimic joints have none.

#ifndef KINEMATICS_CONFIGURATION_H_
#define KINEMATICS_CONFIGURATION_H_

#include <cstdint>
#include <random>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "absl/functional/function_ref.h"

#include "kinematics/model.h"

namespace kin {

// Rng
//
// A seeded generator whose output is the same on every platform (mt19937_64 and an explicit
// mapping to doubles, unlike std::uniform_real_distribution).
class Rng {
 public:
  explicit Rng(uint64_t seed) : engine_(seed) {}
  // Uniform in [0, 1).
  double Uniform01() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform01(); }
  // Standard normal (Box-Muller).
  double Normal();
  uint64_t Next() { return engine_(); }

 private:
  std::mt19937_64 engine_;
};

// NeutralConfiguration
//
// Every joint at rest: scalar values 0, identity quaternions, free positions 0.
Eigen::VectorXd NeutralConfiguration(const Model& model);

// MidRangeConfiguration
//
// Scalar joints at the middle of their limits (0 when unbounded); ball and free as neutral.
Eigen::VectorXd MidRangeConfiguration(const Model& model);

// RandomConfiguration
//
// Uniform within limits: bounded scalars in [lower, upper], unbounded revolute joints in
// [-pi, pi], unbounded prismatic in [-1, 1] m; ball joints uniform on SO(3) then clamped to
// their limits; free positions uniform in their limits or [-1, 1] m.
Eigen::VectorXd RandomConfiguration(const Model& model, Rng& rng);
void RandomConfiguration(const Model& model, Rng& rng, Eigen::Ref<Eigen::VectorXd> q);

// RandomQuaternion
//
// A unit quaternion uniform on SO(3) (Shoemake's method, three Uniform01 draws), w >= 0.
Eigen::Quaterniond RandomQuaternion(Rng& rng);

// Integrate
//
// q_out = q (+) dq: scalars add, quaternions are multiplied on the right by exp(dq) (the
// exponential map), free positions add. q_out may alias q. Does not allocate.
void Integrate(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
               const Eigen::Ref<const Eigen::VectorXd>& dq, Eigen::Ref<Eigen::VectorXd> q_out);

// Difference
//
// dq such that Integrate(q0, dq) = q1 (the shortest rotation for quaternions; for unbounded
// revolute joints the angle wrapped to [-pi, pi], i.e. equal modulo 2 pi).
void Difference(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q0,
                const Eigen::Ref<const Eigen::VectorXd>& q1, Eigen::Ref<Eigen::VectorXd> dq);

// ClampToLimits
//
// Brings every bounded value of q into its limits (ball / free rotation vectors as
// internal::ClampBallRotation). Returns true when something changed.
bool ClampToLimits(const Model& model, Eigen::Ref<Eigen::VectorXd> q);

// WithinLimits
//
// True when every bounded value of q lies within its limits widened by `tolerance`.
bool WithinLimits(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                  double tolerance = 0.0);

// LimitViolation: one bounded value of a configuration outside its limits.
struct LimitViolation {
  int frame = 0;          // the joint's frame
  int tangent_index = 0;  // index into model.lower / model.upper
  // 0 for a revolute / prismatic value; 0..2 = x, y, z of a free joint's position; 0..2 of a
  // ball's (or 3..5 of a free joint's) rotation vector, the box the limits bound.
  int component = 0;
  double value = 0.0;
};
// Describe: "joint 'elbow' = 2.5", "joint 'hip' rotation vector[1] = 0.7",
// "joint 'root' position[2] = -3".
std::string Describe(const Model& model, const LimitViolation& violation);

// VisitLimitViolations
//
// Calls `visit` for each bounded value of q outside its limits widened by `tolerance`, in
// joint order, until `visit` returns false. Returns the number of violations visited.
int VisitLimitViolations(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                         double tolerance, absl::FunctionRef<bool(const LimitViolation&)> visit);

// NormalizeQuaternions
//
// Rescales every ball / free quaternion of q to unit norm (and w >= 0).
void NormalizeQuaternions(const Model& model, Eigen::Ref<Eigen::VectorXd> q);

namespace internal {

// ClampBallRotation
//
// The one clamp of a ball joint's (or a free joint's) rotation, used by ClampToLimits,
// RandomConfiguration and IK: the unit quaternion (w, x, y, z) at `quat_storage` is brought into
// the box [model.lower, model.upper][v .. v + 2] on its rotation vector, each clamped component
// 1e-12 rad inside the box, and the result pulled back within kMaxLimitedRotation of zero (a box
// corner can lie beyond pi). Stored with w >= 0. No-op (false) when the three components are
// unbounded or already inside; true when q changed.
bool ClampBallRotation(const Model& model, int v, double* quat_storage);

}  // namespace internal
}  // namespace kin

#endif  // KINEMATICS_CONFIGURATION_H_
