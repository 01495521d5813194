// SPDX-License-Identifier: Apache-2.0
// File: kinematics/ik/common.h
//
// Parts shared by the IK methods (internal to kin_lib): forward kinematics restricted to the
// frames the targets depend on, the stacked task error (position difference and log of the
// rotation error, both in world coordinates) and its weighted Jacobian, integration of a step
// over the moving joints, the lecture's joint-limit handling by column removal, the iteration /
// deadline budget and the per-method attempt functions called by SolveIk's restart loop.

#ifndef KINEMATICS_IK_COMMON_H_
#define KINEMATICS_IK_COMMON_H_

#include <cstdint>
#include <functional>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "absl/status/status.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "kinematics/configuration.h"
#include "kinematics/ik/ik.h"
#include "kinematics/ik/ik_workspace.h"
#include "kinematics/model.h"

namespace kin {
namespace ik_internal {

// Settings of one solve, resolved from the request.
struct Settings {
  double position_tolerance = 1e-5;
  double orientation_tolerance = 1e-5;
  bool respect_limits = true;
  double step_length = 1.0;
  double initial_damping = 0.0;
  int attempt_iterations = 64;
};

// How an attempt (one run of a method from one start) ended.
enum class AttemptStop { kConverged, kStalled, kIterationLimit, kDeadline };

// Budget
//
// Iterations left over the whole solve and the deadline; the clock is read every
// `clock_period` ticks only (it is not free: ~25 ns against ~1 us for a damped least-squares
// iteration; the methods with costlier iterations read it every time).
class Budget {
 public:
  Budget(int max_iterations, absl::Time deadline, int clock_period,
         const std::function<bool()>* cancelled = nullptr)
      : left_(max_iterations),
        deadline_(deadline),
        cancelled_(cancelled != nullptr && *cancelled ? cancelled : nullptr),
        check_clock_(deadline != absl::InfiniteFuture() || cancelled_ != nullptr),
        clock_period_(clock_period) {}
  // Accounts for one iteration. False when no iteration may run; `stop()` then says why.
  bool Tick() {
    if (left_ <= 0) {
      stop_ = AttemptStop::kIterationLimit;
      return false;
    }
    if (check_clock_ && (used_ % clock_period_) == 0 && TimeUp()) {
      stop_ = AttemptStop::kDeadline;
      return false;
    }
    --left_;
    ++used_;
    return true;
  }
  // Reads the clock now (used between attempts).
  bool Expired() {
    if (check_clock_ && TimeUp()) {
      stop_ = AttemptStop::kDeadline;
      return true;
    }
    if (left_ <= 0) {
      stop_ = AttemptStop::kIterationLimit;
      return true;
    }
    return false;
  }
  AttemptStop stop() const { return stop_; }
  int used() const { return used_; }

 private:
  // The deadline passed, or the caller cancelled (reported as the deadline: the solve stops
  // with its best configuration either way).
  bool TimeUp() const {
    return absl::Now() >= deadline_ || (cancelled_ != nullptr && (*cancelled_)());
  }
  int left_;
  int used_ = 0;
  absl::Time deadline_;
  const std::function<bool()>* cancelled_;
  bool check_clock_;
  int clock_period_;
  AttemptStop stop_ = AttemptStop::kIterationLimit;
};

// Result of an evaluation of the targets.
struct Evaluation {
  double cost = 0.0;  // 0.5 * |weighted error|^2
  bool converged = false;
};

// SetUp (setup.cc)
//
// Resolves the request's chain, active / locked joints, weights and targets (tasks ordered by
// priority, ws.levels), the frames to compute, the moving columns and paths, and sizes the
// buffers. Errors name the request field.
[[nodiscard]] absl::Status SetUp(const Model& model, IkWorkspace& ws, const IkRequest& request);

// FoldFixedReferences (setup.cc)
//
// A target whose only general feature is a reference frame that no moving joint moves (a
// chain's base, joints above it locked) is the same target in the world: its pose is mapped
// through the reference's pose at ws.q_seed once and it takes the plain path (exact, not an
// approximation: the reference cannot move during the solve). Call after the seed is set.
void FoldFixedReferences(const Model& model, IkWorkspace& ws);

// ChainFk
//
// world_T_frame for every frame in ws.frames (into ws.world_T_frame), from q (size nq, unit
// quaternions): the core library's per-joint kernel (internal::UpdateFrame) over those frames.
void ChainFk(const Model& model, IkWorkspace& ws, const Eigen::VectorXd& q);

// Evaluate
//
// ChainFk(q), then the stacked weighted error into `error` (size ws.rows), per-task errors and
// world points in ws.tasks, the cost and whether every target is within tolerance.
Evaluation Evaluate(const Model& model, IkWorkspace& ws, const Settings& settings,
                    const Eigen::VectorXd& q, Eigen::VectorXd& error);

// EvaluateTasks
//
// Errors of ws.tasks[begin, end) at the poses of the last ChainFk into `error` (rows from each
// task's row: a level's stacked error), per-task errors in ws.tasks. True when all are within
// tolerance.
bool EvaluateTasks(IkWorkspace& ws, const Settings& settings, int begin, int end,
                   Eigen::VectorXd& error);

// TaskRows
//
// The weighted Jacobian of ws.tasks[begin, end) (a level) into `jac` (its rows x ws.cols), at
// the state of the last EvaluateTasks over them.
void TaskRows(const Model& model, IkWorkspace& ws, int begin, int end, Eigen::MatrixXd& jac);

// General goals (goals.cc): a task with `general` set. EvaluateGeneralTask writes its error
// rows into error[task.row ...] and its state; true when within tolerance. GeneralTaskRows
// writes its Jacobian rows into `jac` (uses ws.tool_jacobian, ws.ref_jacobian).
bool EvaluateGeneralTask(const IkWorkspace& ws, const Settings& settings, Task& task,
                         double* error);
void GeneralTaskRows(const Model& model, IkWorkspace& ws, const Task& task, Eigen::MatrixXd& jac);

// TaskJacobian
//
// Weighted task Jacobian (ws.rows x ws.cols) into ws.jacobian from the poses of the last
// ChainFk / Evaluate: rows of a task follow its error (position then orientation, world axes),
// columns the moving degrees of freedom. The columns are the core library's
// (internal::JointJacobianColumns), scaled by the square roots of the task's weights.
void TaskJacobian(const Model& model, IkWorkspace& ws);

// IntegrateColumns
//
// out = q (+) step over the moving degrees of freedom (scalars add, ball / free rotations are
// multiplied on the right by exp(step), free translations add), then, when limits are
// respected, clamped into them. `out` may alias `q`.
void IntegrateColumns(const IkWorkspace& ws, const Eigen::VectorXd& q, const Eigen::VectorXd& step,
                      bool respect_limits, Eigen::VectorXd& out);

// ClampColumns
//
// Brings the moving degrees of freedom of q within their limits: scalars clamped, ball / free
// rotations by internal::ClampBallRotation (the clamp of ClampToLimits).
void ClampColumns(const IkWorkspace& ws, Eigen::VectorXd& q);

// RandomColumns
//
// Draws the moving degrees of freedom of q uniformly within their limits (unbounded revolute in
// [-pi, pi], unbounded translations in [-1, 1] m, ball rotations RandomQuaternion then
// clamped); the other entries of q are left alone.
void RandomColumns(const IkWorkspace& ws, Rng& rng, Eigen::VectorXd& q);

// SeedDistance
//
// Squared distance between q and the seed over the moving degrees of freedom (unbounded revolute
// modulo 2 pi, ball by angle).
double SeedDistance(const IkWorkspace& ws, const Eigen::VectorXd& q, const Eigen::VectorXd& seed);

// MaxJointStep
//
// Largest per-degree-of-freedom difference between q and the seed over the moving joints
// (scalars by absolute difference, unbounded revolute modulo 2 pi, ball / free rotations by
// angle).
double MaxJointStep(const IkWorkspace& ws, const Eigen::VectorXd& q, const Eigen::VectorXd& seed);

// WrapContinuous
//
// Moves every moving unbounded revolute joint of q to the representative (modulo 2 pi)
// nearest its seed value: the same pose.
void WrapContinuous(const IkWorkspace& ws, const Eigen::VectorXd& seed, Eigen::VectorXd& q);

// SolveStep
//
// ws.step = argmin |ws.error - J dq|^2 + lambda |dq|^2 (J = ws.jacobian), through the smaller
// of the two normal systems (J J^T + lambda I or J^T J + lambda I, Cholesky). With limits
// respected, the lecture's algorithm: a joint whose step would pass a limit is moved exactly to
// that limit and its column removed; the step of the others is recomputed from the remaining
// error, and the check repeated until no limit is passed. lambda = 0 gives the pseudo-inverse
// (a relative 1e-12 regularization keeps the factorization defined). Returns the number of
// columns held.
int SolveStep(IkWorkspace& ws, const Eigen::VectorXd& q, double lambda, bool respect_limits);

// CholeskySolveInPlace
//
// Solves A x = b for symmetric positive definite A (n x n, column-major with leading dimension
// lda, only the lower triangle read; overwritten by its Cholesky factor); b is overwritten by x.
// False when A is not positive definite.
bool CholeskySolveInPlace(double* a, int n, int lda, double* b);

// RecordBest
//
// Keeps q in ws.q_best when its cost is the lowest of the solve (among configurations within
// ws.max_joint_step of the seed when that bound is set).
void RecordBest(IkWorkspace& ws, const Eigen::VectorXd& q, double cost);

// Joint-at-a-time helpers shared by ccd and fabrik.
//
// AccumulateAlignment adds to (a, b) the terms of sum w * u . R(theta) v for rotation about
// unit axis `axis`, so that the best theta is atan2(b, a).
inline void AccumulateAlignment(const Eigen::Vector3d& axis, const Eigen::Vector3d& u,
                                const Eigen::Vector3d& v, double w, double* a, double* b) {
  *a += w * (u.dot(v) - u.dot(axis) * v.dot(axis));
  *b += w * u.dot(axis.cross(v));
}
// AccumulateOrientation adds the terms of `task`'s orientation target: its three target axes
// against the frame's current ones (`frame_rotation`), weighted by the orientation weight.
inline void AccumulateOrientation(const Eigen::Vector3d& axis, const Task& task,
                                  const Eigen::Matrix3d& frame_rotation, double* a, double* b) {
  const double w = task.sqrt_wo * task.sqrt_wo;
  for (int k = 0; k < 3; ++k) {
    AccumulateAlignment(axis, task.rotation.col(k), frame_rotation.col(k), w, a, b);
  }
}
// True when `frame`'s joint is on the path of `task` (it moves the task's frame).
bool TaskMovedBy(const IkWorkspace& ws, const Task& task, int frame);
// Turns the scalar joint of column c by atan2(b, a), the optimum of the alignment terms
// accumulated in (a, b); nothing when both are zero.
void TurnToOptimum(const IkWorkspace& ws, int c, double a, double b, bool respect_limits,
                   Eigen::VectorXd& q);
// Adds `delta` to scalar joint of column c (clamped when limits are respected).
void AddToScalar(const IkWorkspace& ws, int c, double delta, bool respect_limits,
                 Eigen::VectorXd& q);
// Applies the world rotation `world_rotation` to the ball joint of column c whose frame has world
// rotation `frame_rotation` (clamped when limits are respected).
void RotateBall(const Model& model, const IkWorkspace& ws, int c,
                const Eigen::Matrix3d& world_rotation, const Eigen::Matrix3d& frame_rotation,
                bool respect_limits, Eigen::VectorXd& q);

// AttemptLoop
//
// The frame of an attempt shared by the iterative methods: the evaluation of the start, the
// iteration cap and the budget before each iteration, and at the end of each iteration the
// best-so-far record, the convergence test and the stall window (the attempt has stalled when
// the cost did not fall below `decrease` times its value at the window's start over `window`
// iterations). Use:
//   AttemptLoop loop(settings, budget, kWindow, kDecrease);
//   if (!loop.Start(model, ws)) return loop.stop();
//   while (loop.Next()) {
//     ...one iteration: a new ws.q (or ws.step, then StepAndEnd)...
//     if (!loop.EvaluateAndEnd(model, ws)) return loop.stop();
//   }
//   return loop.stop();
class AttemptLoop {
 public:
  AttemptLoop(const Settings& settings, Budget& budget, int window, double decrease)
      : settings_(settings), budget_(budget), window_(window), decrease_(decrease) {}
  // Evaluates ws.q into ws.error (also into `ev` when given) and records it. False when the
  // attempt ends here: converged, or nothing can move (stalled).
  bool Start(const Model& model, IkWorkspace& ws, Evaluation* ev = nullptr);
  // True when one more iteration may run (the attempt's cap, then the budget's Tick).
  bool Next();
  // After an iteration whose configuration ws.q has evaluation `ev`. False when the attempt
  // ends: converged, or stalled by the window rule.
  bool End(IkWorkspace& ws, const Evaluation& ev);
  // End after evaluating ws.q (into ws.error).
  bool EvaluateAndEnd(const Model& model, IkWorkspace& ws);
  // ws.q (+)= ws.step (IntegrateColumns, clamped when limits are respected), then
  // EvaluateAndEnd.
  bool StepAndEnd(const Model& model, IkWorkspace& ws);
  // Why the attempt ended (valid once Start, Next or End returned false).
  AttemptStop stop() const { return stop_; }

 private:
  const Settings& settings_;
  Budget& budget_;
  int window_;
  double decrease_;
  int iteration_ = 0;         // iterations started
  double window_cost_ = 0.0;  // cost at the start of the current window
  AttemptStop stop_ = AttemptStop::kStalled;
};

// Attempt functions: run one method from ws.q until convergence, a stall, the attempt's
// iteration cap or the budget's end; ws.q holds the attempt's last configuration and
// RecordBest was called with the best ones.
AttemptStop RunPseudoinverse(const Model& model, IkWorkspace& ws, const Settings& settings,
                             Budget& budget);
AttemptStop RunDampedLeastSquares(const Model& model, IkWorkspace& ws, const Settings& settings,
                                  Budget& budget);
AttemptStop RunJacobianTranspose(const Model& model, IkWorkspace& ws, const Settings& settings,
                                 Budget& budget);
AttemptStop RunCcd(const Model& model, IkWorkspace& ws, const Settings& settings, Budget& budget);
AttemptStop RunFabrik(const Model& model, IkWorkspace& ws, const Settings& settings,
                      Budget& budget);

// RefineInNullSpace (null_space.cc)
//
// From ws.q_found (its first level converged), lowers the lower levels' errors (each in the
// null space of the levels above it) and then the secondary objectives, accepting only
// configurations that keep the first level within tolerance and do not worsen a higher level.
// Returns the iterations used; ws.q_found holds the refined configuration.
int RefineInNullSpace(const Model& model, IkWorkspace& ws, const Settings& settings,
                      const IkRequest& request, Budget& budget);

// LowerLevelsCost: 0.5 |e|^2 summed over the levels below the first at q; `converged` says
// whether all of them are within tolerance.
double LowerLevelsCost(const Model& model, IkWorkspace& ws, const Settings& settings,
                       const Eigen::VectorXd& q, bool* converged);

// ObjectiveValue: the secondary objectives (IkObjectives) at q (ChainFk done for q).
double ObjectiveValue(const Model& model, IkWorkspace& ws, const IkRequest& request,
                      const Eigen::VectorXd& q);

// PrepareFabrik
//
// Builds the FABRIK node tree (moving joints and end points) in ws; called once per solve.
void PrepareFabrik(const Model& model, IkWorkspace& ws);

// Analytic2Link
//
// The closed form; fills result->q, branches, converged and stop_reason (errors are filled by
// the caller). kInvalidArgument when the problem is not a 2-link planar one.
[[nodiscard]] absl::Status Analytic2Link(const Model& model, IkWorkspace& ws,
                                         const Settings& settings, IkResult* result);

// FitAngle
//
// The value equal to `value` modulo 2 pi within [lower, upper] nearest to `seed` (nearest to
// the seed when unbounded) into *out; false when none exists (*out is then `value`'s nearest
// representative clamped into the range).
bool FitAngle(double value, double seed, double lower, double upper, double* out);

// SolveAnalytic (analytic.cc)
//
// Method analytic: every closed-form solution of the request's one full-pose target into
// result (solutions, q, geometry, stop reason; errors are filled by the caller). `required`
// (the method was asked for): kInvalidArgument saying why when the closed form does not apply
// (kNotFound for an unknown redundancy_joint). Not required (the default method's attempt):
// kCancelled when it does not apply (6 joints only), OK otherwise.
[[nodiscard]] absl::Status SolveAnalytic(const Model& model, IkWorkspace& ws,
                                         const Settings& settings, const IkRequest& request,
                                         bool required, IkResult* result);

}  // namespace ik_internal
}  // namespace kin

#endif  // KINEMATICS_IK_COMMON_H_
