// SPDX-License-Identifier: Apache-2.0
// File: server/convert.h
//
// proto <-> library conversions: skeletons and skeleton descriptions, vectors, poses, the
// interpolation and Cartesian-path enums. The library knows nothing of protobuf; this file is
// where the two meet (IK conversions live in ik_convert.h, pose answers in pose_output.h).
// Every error is kInvalidArgument naming the proto field (e.g. "skeleton.frames[3].type") and
// the bad value.

#ifndef KINEMATICS_SERVER_CONVERT_H_
#define KINEMATICS_SERVER_CONVERT_H_

#include <string>
#include "absl/strings/string_view.h"

#include "absl/status/statusor.h"
#include "kinematics/bvh.h"
#include "kinematics/cartesian_path.h"
#include "kinematics/interpolation.h"
#include "kinematics/model.h"
#include "kinematics/skeleton.h"
#include "kinematics/v1/kinematics.pb.h"

namespace kin::server {

namespace v1 = ::kinematics::v1;

// SkeletonFromProto
//
// The library skeleton described by `proto`; `field` prefixes error messages. Only the enum
// and presence rules are checked here; ValidateSkeleton (run by CompileSkeleton) checks the
// rest.
[[nodiscard]] absl::StatusOr<Skeleton> SkeletonFromProto(const v1::Skeleton& proto,
                                                         absl::string_view field);

// SkeletonFromSource
//
// A skeleton from a message, URDF text or BVH text (at most `max_frames` BVH joints).
// kInvalidArgument for an empty source, bad URDF / BVH or a bad bvh_scale.
[[nodiscard]] absl::StatusOr<Skeleton> SkeletonFromSource(const v1::SkeletonSource& source,
                                                          absl::string_view field,
                                                          int max_frames = 4096);

// BvhOptionsFromProto
//
// The BVH import options of a source or a PlayMotion request: `bvh_scale` (0: 1) and, when
// `has_options`, `options`; at most `max_joints` joints. kInvalidArgument naming
// "<field>.bvh_scale" / "<field>.bvh_options.<name>" for a negative or non-finite scale or an
// unknown enum value.
[[nodiscard]] absl::StatusOr<BvhOptions> BvhOptionsFromProto(double bvh_scale, bool has_options,
                                                             const v1::BvhImportOptions& options,
                                                             absl::string_view field,
                                                             int max_joints);

// SkeletonToProto
//
// The message form of `skeleton` (orientation and axis always set).
void SkeletonToProto(const Skeleton& skeleton, v1::Skeleton* proto);

// FillSkeletonInfo
//
// Names, sizes, configuration layout and limits of `model`, registered under `skeleton_id`.
void FillSkeletonInfo(const Model& model, const std::string& skeleton_id, v1::SkeletonInfo* info);

// JointTypeToProto
v1::JointType JointTypeToProto(JointType type);

// FiniteVectorFromProto
//
// `v` as a vector; kInvalidArgument "<field>: non-finite value (x, y, z)" when a coordinate is
// NaN or infinite.
[[nodiscard]] absl::StatusOr<Eigen::Vector3d> FiniteVectorFromProto(const v1::Vector3& v,
                                                                    absl::string_view field);

// WaypointFromProto
//
// A world pose of a Cartesian path: position required and finite, orientation (unset:
// identity) a unit quaternion within kUnitQuaternionTolerance (1e-3), normalized. kInvalidArgument
// naming
// "<field>.position" or "<field>.orientation" otherwise.
[[nodiscard]] absl::StatusOr<CartesianWaypoint> WaypointFromProto(const v1::Pose& pose,
                                                                  absl::string_view field);

// ScalarInterpolationFromProto / RotationInterpolationFromProto
//
// UNSPECIFIED means linear / slerp. kInvalidArgument naming the field `scalar` / `rotation`
// for a value the enum does not have.
[[nodiscard]] absl::StatusOr<ScalarInterpolation> ScalarInterpolationFromProto(
    v1::ScalarInterpolation scalar);
[[nodiscard]] absl::StatusOr<RotationInterpolation> RotationInterpolationFromProto(
    v1::RotationInterpolation rotation);

// CartesianStopToProto
v1::CartesianPathStop CartesianStopToProto(CartesianPathStop stop);

}  // namespace kin::server

#endif  // KINEMATICS_SERVER_CONVERT_H_
