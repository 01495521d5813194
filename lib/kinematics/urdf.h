// File: kinematics/urdf.h
//
// URDF import through urdfdom (Debian's liburdfdom-dev). Every link becomes a frame (the root
// link is the root frame); each joint attaches its child link: revolute -> kRevolute with its
// limits, continuous -> unbounded kRevolute, prismatic -> kPrismatic, fixed -> kFixed,
// floating -> kFree, <mimic> -> Mimic. The joint's origin xyz / rpy is the rest placement and
// its axis the joint axis. Planar joints have no exact representation and are rejected.

#ifndef KINEMATICS_URDF_H_
#define KINEMATICS_URDF_H_

#include <string>
#include "absl/strings/string_view.h"

#include "absl/status/statusor.h"
#include "kinematics/skeleton.h"

namespace kin {

// SkeletonFromUrdf
//
// kInvalidArgument for XML urdfdom cannot parse (with its reason when known) and for planar or
// unknown joints (naming the joint).
[[nodiscard]] absl::StatusOr<Skeleton> SkeletonFromUrdf(absl::string_view urdf_xml);

// LoadUrdfFile
//
// Reads `path` and imports it. kNotFound when the file cannot be read.
[[nodiscard]] absl::StatusOr<Skeleton> LoadUrdfFile(const std::string& path);

}  // namespace kin

#endif  // KINEMATICS_URDF_H_
