// SPDX-License-Identifier: Apache-2.0
// File: kinematics/skeleton.h
//
// The plain, user-facing description of an articulated body: a tree of named frames (bones,
// links), each non-root frame hanging from its parent by a joint. A `Skeleton` is what users
// write, importers (URDF, BVH) produce and the service receives; it is validated and compiled
// into an immutable `Model` (model.h) before any computation.
//
// Units: metres and radians. Rest placements are expressed in the parent frame.
//
// Numeric closure: a skeleton that validates gives only finite forward kinematics and Jacobians
// for every configuration within the joint limits whose values are at most 1e9 in magnitude
// (CheckConfiguration's kMaxConfigurationValue, forward_kinematics.h, bounds the unbounded
// joints). ValidateSkeleton enforces the bounds below so that no product or sum along a chain
// can overflow.

#ifndef KINEMATICS_SKELETON_H_
#define KINEMATICS_SKELETON_H_

#include <algorithm>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/status.h"
#include "kinematics/rotation.h"

namespace kin {

// JointType
//
// The closed set of joints. Number of configuration values (nq) and of velocity / tangent
// values (nv) of each:
//   kFixed      nq 0, nv 0   rigid attachment (tool points, end sites)
//   kRevolute   nq 1, nv 1   rotation about `axis` (a hinge), radians
//   kPrismatic  nq 1, nv 1   translation along `axis`, metres
//   kBall       nq 4, nv 3   any rotation, a unit quaternion (w, x, y, z)
//   kFree       nq 7, nv 6   position (x, y, z) in the joint frame, then a unit quaternion
//                            (w, x, y, z): a floating root
enum class JointType { kFixed, kRevolute, kPrismatic, kBall, kFree };

// Number of configuration values of a joint of type `type`.
int JointNq(JointType type);
// Number of degrees of freedom (tangent-space size) of a joint of type `type`.
int JointNv(JointType type);
// "fixed", "revolute", ... as used in messages.
const char* JointTypeName(JointType type);
// Revolute or prismatic: one value, about / along `axis` (the joints that have an axis, may
// mimic and may lead a mimic).
bool IsScalarJoint(JointType type);

// Mimic
//
// URDF-style coupling: this joint's value is `multiplier * leader + offset` and it adds no
// degree of freedom. Only revolute and prismatic joints may mimic, and only a revolute or
// prismatic leader that is not itself a mimic. A mimic's own limits (its FrameSpec's lower /
// upper) narrow its leader's, so that both joints stay within their limits: see
// MimicLeaderRange.
struct Mimic {
  std::string leader;  // joint name of the leader
  double multiplier = 1.0;
  double offset = 0.0;  // radians or metres, as the joint
};

// ScalarInterval
//
// The closed interval [lower, upper] of one revolute or prismatic value (radians or metres);
// lower may be -inf and upper +inf. Empty when lower > upper.
struct ScalarInterval {
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  bool empty() const { return !(lower <= upper); }
};

// Intersection of `a` and `b` (empty when they do not meet).
inline ScalarInterval Meet(ScalarInterval a, ScalarInterval b) {
  return {std::max(a.lower, b.lower), std::min(a.upper, b.upper)};
}

// kMaxCoordinate
//
// Bound on lengths and coordinates, in the skeleton's units (metres for URDF, file units times
// the scale for BVH): 1e9. ValidateSkeleton refuses
//   - a rest position component or a finite joint limit of magnitude above it,
//   - a |mimic multiplier| or |mimic offset| above it, and, when the leader's limits are both
//     finite, |multiplier| * max(|leader lower|, |leader upper|) + |offset| above it,
//   - a root -> leaf path whose reach (the sum over its frames of |rest position| plus, for a
//     prismatic joint or a free joint's position, the largest |finite limit|, and for a
//     prismatic mimic its bounded range above) is above it.
// With every coordinate within it, every pose translation is below 2e9 and every angle is
// finite, so FK and Jacobians stay finite.
inline constexpr double kMaxCoordinate = 1e9;

// MimicLeaderRange
//
// The leader values that keep a mimic within its own limits `own` (finite ends within
// kMaxCoordinate, either end may be infinite): the x with multiplier * x + offset in `own`,
// that is `own` shifted by -offset and divided by the multiplier, its ends swapped when the
// multiplier is negative. Each finite end is moved inward by what rounding needs, so that the
// mimic's value computed as multiplier * x + offset from any x inside lies within `own`. An end
// beyond kMaxCoordinate on the outer side becomes infinite (no configuration value reaches it,
// see kMaxConfigurationValue). A multiplier of 0 holds the mimic at `offset`: the whole line
// when `own` contains it, else empty. Empty, too, when no value within kMaxCoordinate qualifies.
// The leader's effective limits are its own met with this range of each of its mimics
// (Model::lower / upper); ValidateSkeleton refuses a skeleton where that leaves nothing.
ScalarInterval MimicLeaderRange(const Mimic& mimic, ScalarInterval own);

// kMaxLimitedRotation
//
// Ball-joint limits are a box on the rotation vector (log map, norm = angle <= pi). A limited
// rotation is kept at most this angle (pi - 1e-6 rad): at pi itself the rotation vector's
// sign is ambiguous. Validation refuses boxes that hold no rotation vector this short.
inline constexpr double kMaxLimitedRotation = kPi - 1e-6;

// FrameSpec
//
// One frame of the skeleton. The root frame has an empty `parent` and no joint (its type must
// be kFixed, its placement the identity, no limits, no mimic); it is the world frame of all
// poses. For the others:
//   parent_T_child(q) = Translation(position) * Rotation(orientation) * JointMotion(q)
// where JointMotion is a rotation about / translation along `axis` (expressed in the joint
// frame, i.e. after the rest placement) or the ball / free motion.
struct FrameSpec {
  std::string name;
  std::string parent;  // empty for the root
  // Name of the joint that attaches this frame to its parent (URDF's joint name). Empty means
  // "the frame's name". Joint names are unique among joints.
  std::string joint_name;
  JointType type = JointType::kFixed;
  // Rest placement of the joint frame in the parent frame.
  Eigen::Vector3d position = Eigen::Vector3d::Zero();               // metres
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // unit quaternion
  // Revolute / prismatic only: any finite non-zero length (it is normalized; 1e-200 is fine).
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  // Limits per degree of freedom, each of size JointNv(type), or both empty (unbounded, e.g.
  // URDF's continuous joint). Revolute: radians; prismatic: metres; ball: bounds on each
  // component of the rotation vector log(rotation) in radians; free: position (3, metres) then
  // rotation vector (3, radians). A lower bound may be -inf and an upper bound +inf (one-sided
  // limits); NaN, lower = +inf and upper = -inf are invalid. A mimic's limits bound its own
  // value and so narrow its leader's range (MimicLeaderRange).
  std::vector<double> lower;
  std::vector<double> upper;
  std::optional<Mimic> mimic;
};

// Skeleton
//
// A whole body. Frame order is free (parents may come after their children); compilation
// sorts parents before children.
struct Skeleton {
  std::string name;
  std::vector<FrameSpec> frames;
};

// ValidationOptions
struct ValidationOptions {
  int max_joints = 4096;  // maximum number of non-root frames
  // Allowed deviation of a quaternion's norm from 1.
  double unit_quaternion_tolerance = kUnitQuaternionTolerance;
};

// ValidateSkeleton
//
// Checks every rule a skeleton must follow. Returns kInvalidArgument, with a message naming the
// frame, the field and the bad value (user strings echoed through Echo, so a message is short
// whatever the input), for:
//   - a name (skeleton.name, frames[i].name / parent / joint_name / mimic.leader) that is not
//     valid UTF-8, holds a control character or is longer than kMaxNameBytes (CheckName, with
//     the field "skeleton.frames[i].name" and so on),
//   - empty or duplicate names, unknown parent, a cycle, zero or several roots,
//   - a non-finite number anywhere, an axis that is exactly zero (any other finite length is
//     accepted), a quaternion whose norm is off 1 by more than the tolerance,
//   - limits of the wrong size, NaN, or lower > upper,
//   - a mimic on a joint that cannot mimic, a missing leader or a leader that is itself a
//     mimic or not scalar,
//   - a mimic whose own limits, mapped onto its leader (MimicLeaderRange), do not meet the
//     leader's limits as its earlier mimics (in frame order) left them: no configuration would
//     keep every one of these joints within its limits (the message names both joints and the
//     ranges),
//   - a number beyond kMaxCoordinate (see there: positions, limits, mimic ranges, path reach),
//   - more joints than `options.max_joints`.
// Runs in time linear in the number of frames and without recursion (a chain of any length is
// fine).
[[nodiscard]] absl::Status ValidateSkeleton(const Skeleton& skeleton,
                                            const ValidationOptions& options = {});

}  // namespace kin

#endif  // KINEMATICS_SKELETON_H_
