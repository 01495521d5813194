// SPDX-License-Identifier: Apache-2.0
// File: kinematics/workspace.h
//
// All scratch memory FK and the Jacobian write (Pinocchio's Data). Sized once from a Model; the
// hot paths never allocate. One Workspace per thread / request; a Workspace may be reused for
// any number of calls on the Model it was built for.
//
// Which scratch type where: `Workspace` for ForwardKinematics, ComputeFramePose,
// ForwardKinematicsBatch and ComputeJacobian (the caller owns the 6 x nv Jacobian matrix);
// `IkWorkspace` (ik/ik_workspace.h) for SolveIk and ComputeCartesianPath, independent of this
// one. The server's `Scratch` / `IkScratch` (server/skeleton_cache.h, server/ik_convert.h) only
// bundle the two for a leased request.

#ifndef KINEMATICS_WORKSPACE_H_
#define KINEMATICS_WORKSPACE_H_

#include <vector>

#include <Eigen/Core>

#include "kinematics/model.h"
#include "kinematics/pose.h"

namespace kin {

struct Workspace {
  explicit Workspace(const Model& model);

  int nq = 0;
  int nv = 0;
  // world_T_frame[i]: pose of frame i in the root (world) frame after the last FK.
  std::vector<Pose> world_T_frame;
  // Frame-index scratch (one per frame): a root-to-frame path.
  std::vector<int> path;
};

}  // namespace kin

#endif  // KINEMATICS_WORKSPACE_H_
