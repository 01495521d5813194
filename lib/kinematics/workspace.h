// File: kinematics/workspace.h
//
// All scratch memory a computation writes (Pinocchio's Data). Sized once from a Model; the hot
// paths (FK, Jacobian, one IK iteration) never allocate. One Workspace per thread / request; a
// Workspace may be reused for any number of calls on the Model it was built for.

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
  // Jacobian scratch, 6 x nv.
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian;
  // Frame-index scratch (one per frame): a root-to-frame path.
  std::vector<int> path;
  // Configuration-sized and tangent-sized scratch vectors.
  Eigen::VectorXd q_scratch;
  Eigen::VectorXd v_scratch;
};

}  // namespace kin

#endif  // KINEMATICS_WORKSPACE_H_
