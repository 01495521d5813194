// SPDX-License-Identifier: Apache-2.0
// File: client/cli_solutions.h
//
// `ik --all_solutions --output=table`: every solution of an answer (IkResult.solutions) checked
// independently of the solver, by one ForwardKinematics call through the client: the pose each
// solution gives each target's tool, and its distance to the target.

#ifndef KINEMATICS_CLIENT_CLI_SOLUTIONS_H_
#define KINEMATICS_CLIENT_CLI_SOLUTIONS_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/cli_output.h"
#include "kinematics/client.h"

namespace kin::cli {

// CheckSolutions
//
// One SolutionCheck per solution of `result`, the answer to `problem` under `options` on
// skeleton `skeleton_id`: each target's tool (its point and tool_orientation in its frame) is
// placed by ForwardKinematics and compared with the target's position (metres) and orientation
// (radians, the angle between them) in its reference frame (empty: options.base, else the root).
// Targets with bounds, a cone or a look-at are not checked. Errors of the call as they come.
[[nodiscard]] absl::StatusOr<std::vector<SolutionCheck>> CheckSolutions(
    client::KinematicsClient& client, const std::string& skeleton_id, const v1::IkOptions& options,
    const v1::IkProblem& problem, const v1::IkResult& result);

}  // namespace kin::cli

#endif  // KINEMATICS_CLIENT_CLI_SOLUTIONS_H_
