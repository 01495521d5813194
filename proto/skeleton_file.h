// SPDX-License-Identifier: Apache-2.0
// File: proto/skeleton_file.h
//
// A skeleton file as the SkeletonSource that registers it, chosen by the file's extension:
// .urdf / .xml (URDF text), .bvh (BVH text), .json (a kinematics.v1.Skeleton in protobuf's
// JSON mapping). Shared by the server (--skeleton=FILE preloading) and kinematics-cli
// (register FILE, --skeleton=FILE).

#ifndef KINEMATICS_PROTO_SKELETON_FILE_H_
#define KINEMATICS_PROTO_SKELETON_FILE_H_

#include <string>

#include "absl/status/statusor.h"
#include "kinematics/v1/kinematics.pb.h"

namespace kin {

// The file at `path` as a SkeletonSource. Errors name the path: those of kin::ReadFile
// (kNotFound, kPermissionDenied, ...); kInvalidArgument for text that is not UTF-8 (protobuf
// strings must be), JSON that is not a Skeleton, or an unknown extension.
absl::StatusOr<::kinematics::v1::SkeletonSource> SkeletonSourceFromFile(const std::string& path);

}  // namespace kin

#endif  // KINEMATICS_PROTO_SKELETON_FILE_H_
