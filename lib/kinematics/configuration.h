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

#include <Eigen/Core>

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
// Brings every bounded value of q into its limits (ball / free rotation vectors clamped per
// component). Returns true when something changed.
bool ClampToLimits(const Model& model, Eigen::Ref<Eigen::VectorXd> q);

// WithinLimits
//
// True when every bounded value of q lies within its limits widened by `tolerance`.
bool WithinLimits(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                  double tolerance = 0.0);

// NormalizeQuaternions
//
// Rescales every ball / free quaternion of q to unit norm (and w >= 0).
void NormalizeQuaternions(const Model& model, Eigen::Ref<Eigen::VectorXd> q);

}  // namespace kin

#endif  // KINEMATICS_CONFIGURATION_H_
