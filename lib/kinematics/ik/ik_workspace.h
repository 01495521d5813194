// SPDX-License-Identifier: Apache-2.0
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

  int32_t index = 0;     // in the request's targets
  int32_t priority = 0;  // IkTarget::priority
  int32_t num_rows = 0;  // rows in its level's stacked error

  // General goal (goals.cc): a reference frame, a tool orientation, bounds, a cone or a
  // look-at. `position` / `rotation` are then given in frame `ref`; the error rows are those of
  // the relative pose (position offset and rotation vector in the target frame's axes).
  bool general = false;
  bool reference_only = false;  // general only because of `ref` (no tool rotation, bounds...)
  int32_t ref = 0;
  Eigen::Matrix3d tool_rotation = Eigen::Matrix3d::Identity();  // tool in frame
  Eigen::Vector3d position_lower = Eigen::Vector3d::Zero();     // bounds, target axes
  Eigen::Vector3d position_upper = Eigen::Vector3d::Zero();
  Eigen::Vector3d orientation_lower = Eigen::Vector3d::Zero();
  Eigen::Vector3d orientation_upper = Eigen::Vector3d::Zero();
  uint8_t position_axes = 7;  // bit i: component i has a row (not free)
  uint8_t orientation_axes = 7;
  bool has_cone = false;
  Eigen::Vector3d cone_axis = Eigen::Vector3d::UnitZ();       // tool axes
  Eigen::Vector3d cone_direction = Eigen::Vector3d::UnitZ();  // ref axes
  double cone_angle = 0.0;
  bool has_look_at = false;
  Eigen::Vector3d look_axis = Eigen::Vector3d::UnitZ();  // tool axes
  Eigen::Vector3d look_point = Eigen::Vector3d::Zero();  // ref
  int32_t ref_path_begin = 0;  // range in IkWorkspace::path: joints moving `ref`
  int32_t ref_path_end = 0;
  // State of the last evaluation, for the Jacobian.
  Eigen::Matrix3d tool_world = Eigen::Matrix3d::Identity();    // tool rotation, world
  Eigen::Matrix3d target_world = Eigen::Matrix3d::Identity();  // target frame rotation, world
  Eigen::Vector3d target_point = Eigen::Vector3d::Zero();      // target position, world
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();            // tool - target, world
  Eigen::Vector3d rotation_vector = Eigen::Vector3d::Zero();   // log(R_target^T R_tool)
  uint8_t position_active = 0;  // bit i: component i outside its bounds (non-zero row)
  uint8_t orientation_active = 0;
  bool cone_active = false;
  Eigen::Vector3d cone_normal = Eigen::Vector3d::Zero();  // unit (u x v) / |u x v|
  Eigen::Vector3d look_u = Eigen::Vector3d::Zero();       // tool axis, world
  Eigen::Vector3d look_v = Eigen::Vector3d::Zero();       // unit direction to the point, world
  Eigen::Vector3d look_target = Eigen::Vector3d::Zero();  // the point, world
  double look_distance = 0.0;
};

// One priority level: tasks [task_begin, task_end) of IkWorkspace::tasks, `rows` error rows.
struct Level {
  int32_t priority = 0;
  int32_t task_begin = 0;
  int32_t task_end = 0;
  int32_t rows = 0;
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
  int rows = 0;                      // size of the stacked error of the first level
  int cols = 0;                      // number of moving degrees of freedom
  // Tasks are ordered by priority (stable); the solve's iterations see the first level's
  // tasks only (tasks[0 .. primary_tasks)), the null-space phase the others.
  std::vector<ik_internal::Level> levels;
  int primary_tasks = 0;
  std::vector<char> allowed_v;  // tangent index -> may move (chain and active_joints)
  // Step metric: column c is scaled by column_scale[c] = 1 / sqrt(weight) (all 1 when
  // `weighted` is false).
  bool weighted = false;
  Eigen::VectorXd column_scale;
  // Spatial Jacobians of a general task: the tool point and the reference frame's origin
  // (rows: linear, angular; world axes), 6 x cols.
  Eigen::MatrixXd tool_jacobian;
  Eigen::MatrixXd ref_jacobian;
  // Largest per-joint step from the seed a recorded best may take (0: no bound).
  double max_joint_step = 0.0;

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
