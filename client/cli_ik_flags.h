// SPDX-License-Identifier: Apache-2.0
// File: client/cli_ik_flags.h
//
// The flags of `ik` and `session` beyond a target's JSON: the chain (--base, --tips,
// --active_joints), joint weights, secondary objectives, the continuity radius, the largest
// joint step and the closed form (--numeric_only, --redundancy_samples, --redundancy_joint;
// IkOptions fields), and the shape of each target (--reference, --tool_orientation,
// --position_bounds, --orientation_bounds, --free_axis, --cone, --look_at, --priority). A flag
// not given changes nothing; a given flag wins over --request / --options / --target. Parsing is
// strict: a value that cannot be read is kInvalidArgument naming the flag and the value (the
// command then exits 2, as for an enum flag's unknown value).

#ifndef KINEMATICS_CLIENT_CLI_IK_FLAGS_H_
#define KINEMATICS_CLIENT_CLI_IK_FLAGS_H_

#include "absl/status/status.h"
#include "kinematics/v1/kinematics.pb.h"

namespace kin::cli {

namespace v1 = ::kinematics::v1;

// IkOptionFlags
//
// The IkOptions flags that are given, into `options`: --base, --tips, --active_joints,
// --joint_weights (NAME:W,NAME:W), --posture_weight, --posture, --limit_centering_weight,
// --manipulability_weight, --continuity_radius, --max_joint_step, --numeric_only,
// --redundancy_samples (an integer), --redundancy_joint.
[[nodiscard]] absl::Status IkOptionFlags(v1::IkOptions* options);

// IkTargetFlags
//
// The per-target flags that are given, into `targets`. Each takes one value for
// every target, or values separated by ';', one per target (an empty one leaves its target
// as it is). kInvalidArgument when such a flag is given and there is no target, when a
// ';' list has neither one value nor one per target, when bounds or a free axis are given for
// a target without the position / orientation they bound, or for --free_axis together with
// --orientation_bounds.
[[nodiscard]] absl::Status IkTargetFlags(google::protobuf::RepeatedPtrField<v1::IkTarget>* targets);

// IkTargetFlagsGiven: true when any per-target flag is given.
bool IkTargetFlagsGiven();

}  // namespace kin::cli

#endif  // KINEMATICS_CLIENT_CLI_IK_FLAGS_H_
