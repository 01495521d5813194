// SPDX-License-Identifier: Apache-2.0
// File: kinematics/cartesian_path.h
//
// Cartesian paths (after MoveIt's computeCartesianPath): move one frame (or a point fixed in it)
// through a list of world poses along straight lines (position interpolated linearly,
// orientation by slerp), in steps no longer than a maximum in metres and in radians, solving
// warm-started IK at each step so that the joint motion stays continuous. The path stops,
// instead of passing through, where IK fails or where one step would make the joints jump.

#ifndef KINEMATICS_CARTESIAN_PATH_H_
#define KINEMATICS_CARTESIAN_PATH_H_

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "kinematics/ik/ik.h"
#include "kinematics/model.h"

namespace kin {

// CartesianWaypoint: a world pose of the moving point / frame.
struct CartesianWaypoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();               // metres, world
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // world, unit
};

struct CartesianPathRequest {
  Eigen::VectorXd start;  // start configuration, size nq (the path starts at its FK pose)
  std::string frame;      // the frame that moves
  Eigen::Vector3d point_in_frame = Eigen::Vector3d::Zero();  // metres, in `frame`
  std::vector<CartesianWaypoint> waypoints;                  // at least one
  bool constrain_orientation = true;  // false: only the position follows the path
  double max_step_m = 0.01;           // > 0: longest translation of one step
  double max_step_rad = 0.05;         // > 0: largest rotation of one step
  // Largest joint motion of one step, max over DOFs of |difference| (rad or m), > 0; a step
  // that needs more stops the path (a jump through a singularity or to another branch).
  double jump_threshold = 0.5;
  // Per-step IK settings. Its seed and targets are replaced at each step; restarts are turned
  // off (a restart would jump); method, tolerances, iterations, limits, locked joints and the
  // deadline (for the whole path) are used as given.
  IkRequest ik;
};

enum class CartesianPathStop { kCompleted, kIkFailed, kJump, kDeadline };
// "completed", "ik_failed", "jump", "deadline".
const char* CartesianPathStopName(CartesianPathStop stop);

struct CartesianPathResult {
  // configurations[0] is the start; then one per completed step.
  std::vector<Eigen::VectorXd> configurations;
  std::vector<double> path_parameter;  // per configuration, in [0, 1] (step count fraction)
  double fraction = 0.0;               // fraction of the steps achieved, in [0, 1]
  int total_steps = 0;
  CartesianPathStop stop = CartesianPathStop::kCompleted;
  std::string detail;  // why it stopped, when not completed
};

// ComputeCartesianPath
//
// kInvalidArgument / kNotFound for a malformed request (as SolveIk, plus: no waypoints,
// non-finite or non-unit waypoint values, non-positive step sizes or jump threshold, more than
// 100000 steps). Not completing the path is a result, not an error.
[[nodiscard]] absl::StatusOr<CartesianPathResult> ComputeCartesianPath(
    const Model& model, IkWorkspace& ws, const CartesianPathRequest& request);

}  // namespace kin

#endif  // KINEMATICS_CARTESIAN_PATH_H_
