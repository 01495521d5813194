// SPDX-License-Identifier: Apache-2.0
// File: kinematics/jacobian.h
//
// The geometric Jacobian J (6 x nv) of a point fixed in a frame: rows 0-2 map joint velocities
// to the linear velocity of the point, rows 3-5 to the angular velocity of the frame (linear
// first, then angular), both relative to the world. Columns follow the tangent layout of the
// configuration (see configuration.h): revolute [w x r; w], prismatic [a; 0], ball three columns
// [e_k x r; e_k] for the axes e_k of the moving joint frame in world, free six columns (three
// translations along the parent-side joint frame axes, then three rotations as a ball). A mimic
// joint adds multiplier * its column to its leader's column.

#ifndef KINEMATICS_JACOBIAN_H_
#define KINEMATICS_JACOBIAN_H_

#include <Eigen/Core>

#include "absl/status/status.h"
#include "kinematics/model.h"
#include "kinematics/workspace.h"

namespace kin {

// ComputeJacobian
//
// J of the point `point_in_frame` (metres, coordinates in `frame`) for configuration q. The
// velocities are those relative to the world; with `expressed_in` other than the root their
// coordinates are given in the axes of that frame (J_e = diag(R^T, R^T) J_world, R the world
// rotation of `expressed_in`). `jacobian` must be 6 x nv. Runs FK itself on the ancestors of
// `frame` and `expressed_in` only (ws.world_T_frame is up to date for those frames alone); does
// not allocate.
// kInvalidArgument for a bad q or wrong jacobian size, kOutOfRange for a frame index outside the
// model.
[[nodiscard]] absl::Status ComputeJacobian(const Model& model, Workspace& ws,
                                           const Eigen::Ref<const Eigen::VectorXd>& q,
                                           FrameIndex frame, const Eigen::Vector3d& point_in_frame,
                                           FrameIndex expressed_in,
                                           Eigen::Ref<Eigen::MatrixXd> jacobian);

namespace internal {
// World-frame Jacobian of world point `point_world` rigidly attached to `frame`, from the poses
// already in ws.world_T_frame (after ForwardKinematicsUnchecked). Columns of joints that do not
// move `frame` are zero. Hot path of IK.
void JacobianFromPoses(const Model& model, const Workspace& ws, int frame,
                       const Eigen::Vector3d& point_world, Eigen::Ref<Eigen::MatrixXd> jacobian);
}  // namespace internal

}  // namespace kin

#endif  // KINEMATICS_JACOBIAN_H_
