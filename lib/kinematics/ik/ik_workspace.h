// File: kinematics/ik/ik_workspace.h
//
// Scratch memory of the IK solvers, sized from a Model (the IK counterpart of Workspace). One per
// thread / request; reusable for any number of solves on the Model it was built for. After the
// first solve of a given shape (number of targets and moving joints), solves reuse its buffers:
// no iteration and no restart allocates.
//
// The members are the solvers' internal state, public only so that the method files can share
// them; callers only construct an IkWorkspace and pass it to SolveIk.
//
// Which scratch type where: `Workspace` (workspace.h) is the core library's, for
// ForwardKinematics, ComputeFramePose and ComputeJacobian; `IkWorkspace` is for SolveIk and
// ComputeCartesianPath only (it keeps its own poses of the frames the targets depend on and holds
// no Workspace); the server's `IkScratch` (an IkWorkspace and a reusable IkRequest) and `Scratch`
// (a Workspace, a 6 x nv Jacobian and an IkScratch, leased per request) only bundle these two.

#ifndef KINEMATICS_IK_IK_WORKSPACE_H_
#define KINEMATICS_IK_IK_WORKSPACE_H_

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "kinematics/model.h"
#include "kinematics/pose.h"
#include "kinematics/skeleton.h"
#include "kinematics/workspace.h"

namespace kin {
namespace ik_internal {

// One moving degree of freedom (a column of the task Jacobian).
struct Column {
  int32_t frame = 0;  // frame whose joint owns it
  int32_t v = 0;      // tangent index in the model
  int32_t q = 0;      // configuration index of the joint's first value
  int32_t sub = 0;    // component within the joint (0 for scalar joints; 0..2 ball, 0..5 free)
  JointType type = JointType::kRevolute;
  bool bounded = false;  // scalar joint (or free translation) with finite limits
  double lower = 0.0;
  double upper = 0.0;
};

// One joint on the path from the root to a target frame: it moves the target through column
// `column` (the first of its columns for ball / free joints) scaled by `multiplier` (mimics).
struct PathEntry {
  int32_t frame = 0;
  int32_t column = 0;
  double multiplier = 1.0;
};

// A resolved target.
struct Task {
  int32_t frame = 0;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // in frame
  bool has_position = false;
  bool has_orientation = false;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      // world
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // world
  double sqrt_wp = 1.0;                                    // square roots of the weights
  double sqrt_wo = 1.0;
  int32_t row = 0;         // first row in the stacked error
  int32_t path_begin = 0;  // range in IkWorkspace::path
  int32_t path_end = 0;
  // Current state (after Evaluate).
  Eigen::Vector3d point_world = Eigen::Vector3d::Zero();
  double position_error = 0.0;
  double orientation_error = 0.0;
};

}  // namespace ik_internal

// IkWorkspace
struct IkWorkspace {
  explicit IkWorkspace(const Model& model);

  const Model* model = nullptr;  // the model it was built for (checked by SolveIk)

  // Problem description, rebuilt at the start of each solve.
  std::vector<ik_internal::Task> tasks;
  std::vector<ik_internal::Column> columns;
  std::vector<ik_internal::PathEntry> path;
  std::vector<int32_t> frames;       // frames whose pose the targets depend on, model order
  std::vector<int32_t> column_of_v;  // tangent index -> column, -1 when not moving
  std::vector<char> locked_v;        // tangent index -> locked by the request
  std::vector<char> needed_frame;    // frame -> in `frames`
  int rows = 0;                      // size of the stacked error
  int cols = 0;                      // number of moving degrees of freedom

  // Poses of the frames in `frames` (model indexed, only those entries are kept current).
  std::vector<Pose> world_T_frame;

  // Iteration state.
  Eigen::VectorXd q;            // current configuration
  Eigen::VectorXd q_trial;      // candidate configuration
  Eigen::VectorXd q_best;       // best configuration of the solve
  Eigen::VectorXd q_seed;       // the (clamped) seed
  Eigen::VectorXd q_found;      // nearest-to-seed solution so far
  Eigen::VectorXd error;        // stacked weighted error, rows
  Eigen::VectorXd error_trial;  // stacked weighted error at q_trial
  Eigen::MatrixXd jacobian;     // weighted task Jacobian, rows x cols
  Eigen::MatrixXd normal;       // normal matrix, min(rows, cols) squared
  Eigen::VectorXd rhs;          // right-hand side / solution scratch
  Eigen::VectorXd step;         // dq over columns
  Eigen::VectorXd held_step;    // dq of held (removed) columns
  Eigen::VectorXd residual;     // error minus the held columns' contribution
  Eigen::VectorXd jdq;          // J * dq, rows
  std::vector<char> held;       // column removed (held at a limit) in this iteration
  double best_cost = 0.0;       // cost of q_best
  int limit_holds = 0;          // columns held at a limit over the solve

  // FABRIK node tree: moving joints (model order), then one end point per position target.
  std::vector<int32_t> node_column;  // first column of a joint node, -1 for end points
  std::vector<int32_t> node_task;    // task of an end point, -1 for joint nodes
  std::vector<int32_t> node_parent;  // parent node, -1 when anchored (fixed in the world)
  std::vector<int32_t> desc_begin;   // descendants of node i: desc[desc_begin[i]..desc_end[i])
  std::vector<int32_t> desc_end;
  std::vector<int32_t> desc;
  std::vector<double> node_length;             // distance to the parent node
  std::vector<Eigen::Vector3d> node_now;       // current positions
  std::vector<Eigen::Vector3d> node_backward;  // after the backward pass
  std::vector<Eigen::Vector3d> node_forward;   // after the forward pass
  std::vector<Eigen::Vector3d> node_sum;       // backward-pass proposals
  std::vector<double> node_weight;
  std::vector<int32_t> node_of_frame;  // frame -> joint node, -1 when none
};

}  // namespace kin

#endif  // KINEMATICS_IK_IK_WORKSPACE_H_
