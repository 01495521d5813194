// File: kinematics/ik/ik.h
//
// Inverse kinematics: find a configuration q such that one or more frames (or points fixed in
// them) reach target positions and / or orientations given in the world (root) frame. One entry
// point, `SolveIk`, and one plain request struct; the method is a field of the request. Methods
// (one file each under kinematics/ik/): the lecture's closed form for a 2-link planar arm, the
// Jacobian pseudo-inverse, damped least squares (Levenberg-Marquardt, the default), the Jacobian
// transpose, cyclic coordinate descent and FABRIK.
//
// Units: metres and radians everywhere. Errors: position error is the Euclidean distance (m)
// between the target point and the current point; orientation error is the angle (rad) of the
// rotation R_target * R_current^T (the norm of its log), so both are frame independent and
// "error <= tolerance" implies every component, in any frame, is within the tolerance.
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
};

// "analytic_2link", "pseudoinverse", "damped_least_squares", "jacobian_transpose", "ccd",
// "fabrik".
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

// IkTarget
//
// One goal: the point `point_in_frame` fixed in frame `frame` should reach `position` and / or
// the frame should reach `orientation`. At least one of the two must be set.
struct IkTarget {
  std::string frame;  // frame name (Model::frame_names); kNotFound when unknown
  Eigen::Vector3d point_in_frame = Eigen::Vector3d::Zero();  // metres, in `frame`'s axes
  std::optional<Eigen::Vector3d> position;                   // metres, world (root) frame
  // World orientation of `frame`; a unit quaternion (norm within 1e-6 of 1).
  std::optional<Eigen::Quaterniond> orientation;
  // Weights (finite and > 0 for the parts present; ignored for absent parts) of the squared
  // position error (1/m^2) and squared orientation error (1/rad^2) in the least-squares cost;
  // they balance targets and components against each other. Convergence uses the tolerances.
  double position_weight = 1.0;
  double orientation_weight = 1.0;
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
  Continuity continuity = Continuity::kFirstSolution;
  // The lecture's step length gamma for pseudoinverse and jacobian_transpose, in (0, 2].
  double step_length = 1.0;
  // Initial Levenberg-Marquardt damping (>= 0; 0 = automatic, 1e-2 * max diag of J^T W J).
  double initial_damping = 0.0;
};

// IkTargetError
struct IkTargetError {
  double position_error = 0.0;     // metres; 0 when the target has no position
  double orientation_error = 0.0;  // radians; 0 when the target has no orientation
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
