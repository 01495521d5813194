// SPDX-License-Identifier: Apache-2.0
// File: kinematics/interpolation.h
//
// Keyframe interpolation of configurations (the lecture's "interpolation positions / vitesses /
// rotations"): scalar joints (revolute, prismatic, free-joint positions) linearly or by a
// natural cubic spline through the keys (C2: continuous velocity and acceleration); ball and
// free-joint rotations by slerp or squad. Rotation keys are first sign-chained (each key
// negated when needed so that consecutive keys have a non-negative dot product: slerp then
// takes the shortest arc key to key); squad is Shoemake's, on the chained keys and their
// control points, its inner and outer slerps following their operands' signs (continuous on
// any data). Output quaternions carry the sign of the key their span starts from as the
// caller gave it: a sample at a key time is that key exactly. Velocities are tangent vectors
// (configuration.h layout: angular velocities of ball / free joints in the moving joint frame).

#ifndef KINEMATICS_INTERPOLATION_H_
#define KINEMATICS_INTERPOLATION_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "kinematics/model.h"

namespace kin {

enum class ScalarInterpolation { kLinear, kCubic };
enum class RotationInterpolation { kSlerp, kSquad };

// Keyframe: a configuration (size nq, unit quaternions) at a time in seconds.
struct Keyframe {
  double time = 0.0;
  Eigen::VectorXd q;
};

struct InterpolationOptions {
  ScalarInterpolation scalar = ScalarInterpolation::kLinear;
  RotationInterpolation rotation = RotationInterpolation::kSlerp;
  // When true, samples outside the joint limits (a cubic can overshoot) are clamped into them;
  // either way every violation is counted in the result.
  bool clamp_to_limits = false;
};

// Trajectory: the samples, one column each.
struct Trajectory {
  std::vector<double> times;      // seconds
  Eigen::MatrixXd positions;      // nq x N
  Eigen::MatrixXd velocities;     // nv x N (rad/s, m/s)
  Eigen::MatrixXd accelerations;  // nv x N (rad/s^2, m/s^2); zero inside linear / slerp spans
  int limit_violations = 0;       // (sample, DOF) pairs outside the limits before clamping
  std::string first_violation;    // description of the first one, empty when none
};

// SampleTimes
//
// Times from `start` to `end` inclusive at `rate_hz` samples per second (the last sample is
// `end` itself). kInvalidArgument for a non-finite or non-positive rate, end < start, or more
// than `max_samples` samples.
[[nodiscard]] absl::StatusOr<std::vector<double>> SampleTimes(double start, double end,
                                                              double rate_hz,
                                                              int max_samples = 1000000);

// kMinKeySpacing
//
// Smallest time between two consecutive keys, seconds (a nanosecond). Closer keys make the
// velocities and accelerations of a cubic overflow (key times a denormal apart gave NaN); with
// this spacing and configuration values within kMaxConfigurationValue every sample is finite.
inline constexpr double kMinKeySpacing = 1e-9;

// InterpolateKeyframes
//
// Samples the curve through `keys` at `times`. Keys need finite times increasing by at least
// kMinKeySpacing and valid configurations; every sample time must lie within [first key, last
// key]. One key gives a constant trajectory. kInvalidArgument naming the key / time index
// otherwise, and when a sample would not be finite (it cannot, within the bounds above: that
// check is the net under them). An OK trajectory holds finite numbers only.
[[nodiscard]] absl::StatusOr<Trajectory> InterpolateKeyframes(const Model& model,
                                                              absl::Span<const Keyframe> keys,
                                                              absl::Span<const double> times,
                                                              const InterpolationOptions& options);

}  // namespace kin

#endif  // KINEMATICS_INTERPOLATION_H_
