// SPDX-License-Identifier: Apache-2.0
// File: client/cli_output.h
//
// How kinematics-cli prints: answers as JSON (protobuf's JSON mapping, snake_case field names; the
// default, for scripts) or as tables for people (--output=table), and errors as
//   error: CODE: message
//   hint: what to do next
// on stderr.

#ifndef KINEMATICS_CLIENT_CLI_OUTPUT_H_
#define KINEMATICS_CLIENT_CLI_OUTPUT_H_

#include <google/protobuf/message.h>

#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "kinematics/v1/kinematics.pb.h"

namespace kin::cli {

namespace v1 = ::kinematics::v1;

// Exit status of a command line that could not be understood (unknown command, a flag value outside
// its set). Other failures exit with the gRPC / absl code of the error (1..16).
inline constexpr int kUsageExit = 2;

// SetErrorContext: the command being run, for the hints of Fail.
void SetErrorContext(absl::string_view command);

// Fail: prints `status` and a hint on stderr; returns its code as the exit status (1 for OK).
int Fail(const absl::Status& status);

// FailUsage: prints `status` and a hint on stderr; returns kUsageExit.
int FailUsage(const absl::Status& status);

// ToJson / PrintJson: `message` as JSON (one line with `compact` / --compact). PrintJson returns 0.
std::string ToJson(const google::protobuf::Message& message, bool compact);
int PrintJson(const google::protobuf::Message& message);

// Names of a skeleton's configuration values (size nq: "elbow", "hip.qw" ...) and of its degrees of
// freedom (size nv: "elbow", "hip.rx" ...); "q[i]" / "dof[i]" when `info` is unset or does not fit
// `size`.
std::vector<std::string> ConfigurationNames(const std::optional<v1::SkeletonInfo>& info, int size);
std::vector<std::string> DofNames(const std::optional<v1::SkeletonInfo>& info, int size);

// Tables (--output=table) on stdout; each returns 0.
//
// PrintPoseTable: one row per (set, frame): x y z (m), the rotation as a quaternion w x y z and as
// roll pitch yaw (degrees, R = Rz(yaw) Ry(pitch) Rx(roll)). `set_label` names the first column
// ("config", "clip_frame"), which is left out when there is one set.
int PrintPoseTable(absl::string_view set_label, const std::vector<int>& set_ids,
                   const google::protobuf::RepeatedPtrField<std::string>& frames, int pose_size,
                   const google::protobuf::RepeatedField<double>& poses);
// PrintJacobianTable: rows vx vy vz wx wy wz, one column per degree of freedom.
int PrintJacobianTable(const v1::ComputeJacobianResponse& r, const std::vector<std::string>& dofs);
// SolutionCheck: one solution's pose error checked by ForwardKinematics (cli_solutions.h), the
// worst over the targets that have a position / orientation goal; unset when none has one.
struct SolutionCheck {
  std::optional<double> position_error;     // metres
  std::optional<double> orientation_error;  // radians
};

// PrintIkTable: per problem a summary, one row per target (position and orientation errors, within
// the tolerances or not), the largest joint step from the seed (and the objective when one is
// set), one row per priority level when there are several, the closed form's line (geometry,
// solutions, dropped ones) when one ran, and the configuration reached. With `checks` (one list
// per result, one entry per solution: ik --all_solutions), also one row per solution: its index,
// its joint values and its checked errors.
int PrintIkTable(const v1::SolveIkRequest& request, const v1::SolveIkResponse& response,
                 const std::vector<std::string>& names,
                 const std::vector<std::vector<SolutionCheck>>* checks = nullptr);
// PrintChainTable: a DescribeChain answer: geometry, reversed, joints, redundancy joint, solutions
// per pose, or the reason there is no closed form.
int PrintChainTable(const v1::DescribeChainResponse& chain);
// PrintSkeletonTable: id, name, sizes, frames, and one row per joint with its limits.
int PrintSkeletonTable(const v1::SkeletonInfo& info);

}  // namespace kin::cli

#endif  // KINEMATICS_CLIENT_CLI_OUTPUT_H_
