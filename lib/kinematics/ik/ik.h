// SPDX-License-Identifier: Apache-2.0
// File: kinematics/ik/ik.h
//
// Inverse kinematics: find a configuration q such that one or more tools (poses fixed in frames)
// reach targets given in any frame of the skeleton, which may itself move with q. One entry
// point, `SolveIk`, and one plain request struct; the method is a field of the request. Methods
// (one file each under kinematics/ik/): the lecture's closed form for a 2-link planar arm, the
// Jacobian pseudo-inverse, damped least squares (Levenberg-Marquardt, the default), the Jacobian
// transpose, cyclic coordinate descent and FABRIK.
//
// Beyond "this frame at that world pose" (docs/ik.md has one example of each): a chain (base and
// tips: every other joint locked, targets in the base), targets relative to a moving frame, tool
// orientations, per-axis bounds (free axes, TRAC-IK's bounds), orientation cones, aiming
// (look-at), joint weights, strict priority levels (each solved in the null space of the levels
// above it) and secondary objectives (posture, joint-limit centering, manipulability) optimized
// once the targets converge. ccd, fabrik and analytic_2link take world targets only.
//
// Units: metres and radians everywhere. Errors: position error is the Euclidean distance (m)
// between the target point and the current point (outside the bounds box when bounds are set);
// orientation error is the angle (rad) of the rotation between the target and the current
// orientation (the norm of its log, outside the bounds box), or the cone's excess angle or the
// look-at angle, so "error <= tolerance" implies every component, in any frame, is within the
// tolerance. Unbounded (continuous) revolute joints are returned at the value nearest the seed.
//
// Not converging is a result (`converged == false` with the best configuration found), never an
// error. Only a malformed request gives a non-OK status.

#ifndef KINEMATICS_IK_IK_H_
#define KINEMATICS_IK_IK_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "kinematics/ik/analytic.h"
#include "kinematics/ik/ik_workspace.h"
#include "kinematics/model.h"

namespace kin {

// IkMethod
//
// The solver used. See docs/ik.md for the algorithms and which targets each supports.
enum class IkMethod {
  // Closed form (Al-Kashi) for a chain of exactly two parallel revolute joints and one position
  // target; both elbow branches; the branch nearest the seed (within limits) is returned.
  kAnalytic2Link,
  // q += gamma * J^+ e, J^+ = J^T (J J^T)^-1 or (J^T J)^-1 J^T whichever is smaller.
  kPseudoinverse,
  // Levenberg-Marquardt with adaptive damping (gain ratio). The default.
  kDampedLeastSquares,
  // q += gamma * alpha * J^T e with alpha = <e, J J^T e> / |J J^T e|^2.
  kJacobianTranspose,
  // Cyclic coordinate descent: one joint at a time at its analytic optimum, tip to base.
  kCcd,
  // Forward and backward reaching on joint positions, then joint values recovered.
  kFabrik,
  // Closed form by geometric subproblems (analytic.h) for a chain of 6 revolute joints whose
  // geometry DescribeChain recognizes, one full-pose target: every solution
  // (IkResult::solutions), nearest to the seed first. 7 revolute joints: one joint's value is
  // sampled (IkRequest::redundancy_samples) and the other six solved in closed form. Two
  // parallel revolute joints and one position target: analytic_2link's closed form.
  kAnalytic,
};

// "analytic_2link", "pseudoinverse", "damped_least_squares", "jacobian_transpose", "ccd",
// "fabrik", "analytic".
const char* IkMethodName(IkMethod method);
// Inverse of IkMethodName; kInvalidArgument naming the value for an unknown name.
[[nodiscard]] absl::StatusOr<IkMethod> IkMethodFromName(std::string_view name);

// StopReason
//
// Why the solver stopped.
enum class StopReason {
  kConverged,       // every target within tolerance
  kIterationLimit,  // IkRequest::max_iterations reached (over all attempts)
  kDeadline,        // IkRequest::deadline reached
  kStalled,         // no more progress and no restart left (restarts off or max_restarts used)
  kUnreachable,     // a target is provably out of reach (beyond the chain's total length,
                    // or the closed form says so); the best configuration is returned
};
// "converged", "iteration_limit", "deadline", "stalled", "unreachable".
const char* StopReasonName(StopReason reason);

// Continuity
//
// Which solution to return when several exist.
enum class Continuity {
  // The first converged configuration found (fastest).
  kFirstSolution,
  // Keep restarting until the deadline, max_restarts or max_iterations, and return the converged
  // configuration nearest to the seed (Euclidean norm of the tangent difference over the moving
  // joints; unbounded revolute joints compared modulo 2 pi). Use a finite deadline or a small
  // max_restarts with it.
  kNearestToSeed,
};

// AxisBounds
//
// Per-component tolerance box (TRAC-IK's "bounds"): component i is satisfied when it lies in
// [lower[i], upper[i]]. A component with both bounds infinite is free: it adds no error and no
// Jacobian row. lower <= upper, no NaN.
struct AxisBounds {
  Eigen::Vector3d lower = Eigen::Vector3d::Zero();
  Eigen::Vector3d upper = Eigen::Vector3d::Zero();
};

// IkCone
//
// Orientation cone: the unit axis `axis` of the tool (in tool axes) must lie within `max_angle`
// (radians, in (0, pi]) of the unit `direction` (in the target's reference frame axes).
struct IkCone {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();
  double max_angle = 0.0;
};

// IkLookAt
//
// Aiming: the unit axis `axis` of the tool (in tool axes) must point at `point` (metres, in the
// target's reference frame). Its error is the angle between the axis and the direction from the
// tool's origin to the point.
struct IkLookAt {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

// IkTarget
//
// One goal on a tool: the pose (point_in_frame, tool_orientation) fixed in frame `frame`. The
// tool should reach `position` and / or `orientation`, given in `reference_frame`, which may
// itself move with q (a hand relative to the other hand); the error and its Jacobian are those
// of the relative pose. The target frame is reference_frame * (position, orientation) (each part
// identity when unset); per-axis bounds are expressed in its axes. At least one of position,
// orientation, cone and look_at must be set.
struct IkTarget {
  std::string frame;  // frame name (Model::frame_names, or "world"); kNotFound when unknown
  Eigen::Vector3d point_in_frame = Eigen::Vector3d::Zero();  // metres, in `frame`'s axes
  // Orientation of the tool in `frame`; a unit quaternion. The orientation goal, cone and
  // look-at axes apply to the tool's axes.
  Eigen::Quaterniond tool_orientation = Eigen::Quaterniond::Identity();
  // Frame the position, orientation, cone direction and look-at point are given in. Empty: the
  // request's chain base when one is set, else the root; "world" is always the root.
  std::string reference_frame;
  std::optional<Eigen::Vector3d> position;  // metres, in reference_frame
  // Orientation of the tool in reference_frame; a unit quaternion (norm within
  // kUnitQuaternionTolerance = 1e-3 of 1; normalized).
  std::optional<Eigen::Quaterniond> orientation;
  // Allowed offset of the tool's position from `position`, in the target frame's axes (metres).
  // Unset: exactly [0, 0] on every axis (a point target). Needs `position`.
  std::optional<AxisBounds> position_bounds;
  // Allowed rotation of the tool from `orientation`: bounds on the rotation vector
  // log(R_target^T R_tool) in the target frame's axes (radians); e.g. z in (-inf, inf) leaves
  // the rotation about the target's z free (5-DOF targets). Needs `orientation`.
  std::optional<AxisBounds> orientation_bounds;
  std::optional<IkCone> cone;
  std::optional<IkLookAt> look_at;
  // Weights (finite and > 0 for the parts present; ignored for absent parts) of the squared
  // position error (1/m^2) and squared orientation error (1/rad^2, also cone and look-at) in
  // the least-squares cost; they balance targets and components against each other.
  // Convergence uses the tolerances.
  double position_weight = 1.0;
  double orientation_weight = 1.0;
  // Priority level (>= 0, 0 the highest). Level 0 is solved first (restarts, convergence);
  // each lower level is then solved in the null space of the levels above it and can never
  // degrade them. When a lower level is not reached, up to 32 more starts (within max_restarts)
  // are tried and the best kept; `converged` then needs every level. Levels need not be contiguous;
  // at most kMaxPriorityLevels distinct ones.
  int priority = 0;
};

// Distinct IkTarget::priority values a request may use.
inline constexpr int kMaxPriorityLevels = 16;

// IkJointWeight
//
// Weight of a joint in the step metric: a weight w > 1 makes the joint w times costlier to move
// (the step minimizes sum w_j dq_j^2), so lighter joints do the work.
struct IkJointWeight {
  std::string joint;    // Model::dof_joint_names or the frame the joint moves
  double weight = 1.0;  // finite, > 0
};

// IkObjectives
//
// Secondary objectives, optimized in the null space of the targets once the targets have
// converged; only configurations that keep every level-0 target within tolerance are accepted,
// so they never change whether a solve converges. Weights >= 0; 0 turns an objective off.
struct IkObjectives {
  // Attraction to `posture` (size nq; empty: the seed, i.e. minimal displacement from the
  // seed): 0.5 * weight * |q (-) posture|^2 over the moving joints.
  double posture_weight = 0.0;
  Eigen::VectorXd posture;
  // Joint-limit avoidance: 0.5 * weight * sum ((q - mid) / (upper - lower))^2 over bounded
  // moving scalar joints.
  double limit_centering_weight = 0.0;
  // Manipulability: - weight * log det(J J^T) of the level-0 targets (away from singularities).
  double manipulability_weight = 0.0;
  // Iterations of the null-space phase (> 0).
  int max_iterations = 200;
};
// IkRequest
//
// Everything a solve needs. Plain data with defaults: a service layer maps each field.
struct IkRequest {
  // Start configuration, size model.nq. Empty means the mid-range configuration
  // (MidRangeConfiguration). Locked joints and joints that move no target keep its values.
  // When joint limits are respected, a seed outside them is first clamped into them.
  Eigen::VectorXd seed;
  std::vector<IkTarget> targets;  // at least one
  IkMethod method = IkMethod::kDampedLeastSquares;
  double position_tolerance = 1e-5;     // metres, > 0: max position error of every target
  double orientation_tolerance = 1e-5;  // radians, > 0: max orientation error of every target
  // Total iterations over all attempts (>= 0). 0 evaluates the seed only.
  int max_iterations = 100000;
  // Iterations of one attempt before it counts as stalled and a restart is drawn (>= 0; 0 picks
  // the method's default: 64 for pseudoinverse / damped_least_squares, 4000 for the transpose,
  // 400 for ccd / fabrik).
  int max_attempt_iterations = 0;
  // Absolute time budget. Checked every 8 iterations (every iteration for ccd / fabrik) and
  // between attempts; the solve returns its best so far when it passes (StopReason::kDeadline),
  // late by at most that many iterations. Infinite by default.
  absl::Time deadline = absl::InfiniteFuture();
  // Optional: polled with the clock (every few iterations); when it returns true the solve
  // stops as at the deadline and returns its best so far (a service's call cancellation).
  std::function<bool()> cancelled;
  // Restart from a random configuration within the limits (drawn from random_seed) when an
  // attempt stalls. A target provably out of reach gets at most 2 restarts.
  bool restarts = true;
  int max_restarts = 1000;   // >= 0; attempts = 1 + restarts used
  uint64_t random_seed = 0;  // seeds the restarts: the same request gives the same answer
  // When true (default) no returned or intermediate configuration leaves the joint limits
  // (Jacobian methods: the lecture's column removal; ccd / fabrik: clamping).
  bool respect_joint_limits = true;
  // Joint names (Model::dof_joint_names, or the name of the frame a joint moves) kept at their
  // seed value; kNotFound when unknown, kInvalidArgument for a fixed or mimic joint.
  std::vector<std::string> locked_joints;
  // Chain: when `base` or `tips` is set, only the joints on the paths from `base` (the root
  // when empty) down to each tip move (every other joint is locked), and targets without a
  // reference_frame are given in `base`. Tips default to the targets' frames. The base must be
  // an ancestor of every tip (kInvalidArgument); kNotFound for unknown names.
  std::string base;
  std::vector<std::string> tips;
  // When not empty, only these joints (names as locked_joints) may move (intersected with the
  // chain, minus locked_joints).
  std::vector<std::string> active_joints;
  // Per-joint weights of the step metric (joints not listed weigh 1).
  std::vector<IkJointWeight> joint_weights;
  IkObjectives objectives;
  // Continuity radius (radians / metres, >= 0; 0: off). With kNearestToSeed, the restart loop
  // stops at the first converged configuration within this distance of the seed (largest
  // per-joint difference, as max_joint_step measures it).
  double continuity_radius = 0.0;
  // Largest accepted per-joint change from the seed (>= 0; 0: off). Scalar joints are kept
  // within this distance of their seed value like extra joint limits (when
  // respect_joint_limits), and no configuration farther from the seed is returned: the result
  // is the best configuration the solve found within the bound (converged false and
  // IkResult::joint_step_exceeded true) unless one converges within it.
  double max_joint_step = 0.0;
  Continuity continuity = Continuity::kFirstSolution;
  // The lecture's step length gamma for pseudoinverse and jacobian_transpose, in (0, 2].
  double step_length = 1.0;
  // Initial Levenberg-Marquardt damping (>= 0; 0 = automatic, 1e-2 * max diag of J^T W J).
  double initial_damping = 0.0;
  // damped_least_squares (the default) only: when the problem is one full-pose target (position
  // and orientation, no bounds, cone or look-at; a reference frame that does not move) on a
  // chain of 6 revolute joints with a closed form (DescribeChain), and no priorities or
  // objectives, the closed form answers: the solution within the limits (and max_joint_step)
  // nearest to the seed, IkResult::method = kAnalytic and every solution in
  // IkResult::solutions. Otherwise, or when no solution qualifies, the iterative method runs as
  // usual. false: always iterate.
  bool closed_form = true;
  // analytic on 7 moving revolute joints: how many values of the redundancy joint are solved
  // (evenly spaced over its range, the seed's value first), in [1, 4096]. When none reaches
  // the pose, a second pass solves 8 times as many (at most 4096).
  int redundancy_samples = 32;
  // analytic on 7 moving revolute joints: the joint whose value parameterizes the self-motion
  // (names as locked_joints). Empty: the first joint, base to tip, whose locking leaves a
  // closed-form chain of 6.
  std::string redundancy_joint;
};

// IkTargetError
struct IkTargetError {
  double position_error = 0.0;     // metres; 0 when the target has no position
  double orientation_error = 0.0;  // radians; 0 when the target has no orientation
};

// IkLevelResidual: the worst errors of the targets of one priority level at IkResult::q.
struct IkLevelResidual {
  int priority = 0;
  double position_error = 0.0;
  double orientation_error = 0.0;
  bool converged = false;
};

// IkResult
struct IkResult {
  Eigen::VectorXd q;  // the configuration reached (the best one when not converged), size nq
  bool converged = false;
  std::vector<IkTargetError> target_errors;  // one per request target, at q
  double position_error = 0.0;               // worst over targets, metres
  double orientation_error = 0.0;            // worst over targets, radians
  int iterations = 0;                        // over all attempts
  int restarts = 0;                          // restarts used (attempts - 1)
  // Diagnostic: how many times a joint was held at a limit (its Jacobian column removed, the
  // lecture's rule) over the solve; 0 for ccd, fabrik and analytic_2link (they clamp).
  int limit_holds = 0;
  absl::Duration elapsed;  // wall time of the solve
  IkMethod method = IkMethod::kDampedLeastSquares;
  StopReason stop_reason = StopReason::kIterationLimit;
  // analytic_2link only: both elbow branches (the returned one first), each a full configuration.
  std::vector<Eigen::VectorXd> branches;
  // analytic and analytic_2link (and the default method when the closed form answered): every
  // solution, each verified by forward kinematics within the tolerances, within the joint
  // limits when they are respected, unbounded revolute joints at the value nearest the seed,
  // nearest to the seed first (q is solutions[0] when there is one). Solutions that differ by
  // less than 1e-9 on every joint are one.
  std::vector<Eigen::VectorXd> solutions;
  // Solutions of the closed form dropped because a joint could not be brought within its limits
  // (respect_joint_limits) or max_joint_step.
  int solutions_outside_limits = 0;
  // A returned solution lies on a continuum of solutions (a singular configuration: wrist axes
  // aligned, shoulder over the base): one representative was returned, with the joints of the
  // continuum at their seed values where possible.
  bool solution_continuum = false;
  // The closed form's view of the chain (kNone when no closed form ran).
  ChainGeometry geometry = ChainGeometry::kNone;
  bool geometry_reversed = false;  // solved from the tip to the base (ChainDescription)
  std::string redundancy_joint;    // 7 joints: the joint that was sampled
  // One per priority level present, highest (0) first.
  std::vector<IkLevelResidual> levels;
  // Largest per-joint change from the seed (radians or metres; ball / free rotations by angle;
  // unbounded revolute joints modulo 2 pi, as returned: wrapped to the value nearest the seed).
  double max_joint_step = 0.0;
  // Not converged while the request's max_joint_step confined the search (the target may need
  // a larger step, or be out of reach).
  bool joint_step_exceeded = false;
  // Value of the secondary objectives (IkObjectives) at q; 0 when none is set.
  double objective = 0.0;
  int objective_iterations = 0;  // iterations of the null-space phase
};

// SolveIk
//
// Solves `request` on `model` using the scratch `ws` (built for this model: IkWorkspace(model)).
// Thread safety: the Model may be shared; each thread needs its own IkWorkspace. After a first
// solve of a given shape, iterations and restarts never allocate; a solve allocates only its
// result.
//
// Status codes: kInvalidArgument naming the field and value for a malformed request (seed of the
// wrong size or non-finite, no targets, a target without position and orientation, a non-finite
// or non-unit value, non-positive tolerance, negative max_iterations / max_attempt_iterations /
// max_restarts, step_length outside (0, 2], a negative weight, a workspace built for another
// model, a chain analytic_2link cannot solve, a fixed or mimic joint in locked_joints);
// kNotFound for an unknown target frame or locked joint name.
[[nodiscard]] absl::StatusOr<IkResult> SolveIk(const Model& model, IkWorkspace& ws,
                                               const IkRequest& request);

}  // namespace kin

#endif  // KINEMATICS_IK_IK_H_
