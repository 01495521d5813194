// SPDX-License-Identifier: Apache-2.0
// File: kinematics/ik/ik.cc
//
// SolveIk: request validation, problem set-up (targets, moving joints, frames to compute), the
// restart loop around the methods and the result.

#include "kinematics/ik/ik.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "kinematics/configuration.h"
#include "kinematics/ik/common.h"
#include "kinematics/text.h"

namespace kin {

const char* IkMethodName(IkMethod method) {
  switch (method) {
    case IkMethod::kAnalytic2Link: return "analytic_2link";
    case IkMethod::kPseudoinverse: return "pseudoinverse";
    case IkMethod::kDampedLeastSquares: return "damped_least_squares";
    case IkMethod::kJacobianTranspose: return "jacobian_transpose";
    case IkMethod::kCcd: return "ccd";
    case IkMethod::kFabrik: return "fabrik";
    case IkMethod::kAnalytic: return "analytic";
  }
  return "unknown";
}

absl::StatusOr<IkMethod> IkMethodFromName(std::string_view name) {
  for (IkMethod m :
       {IkMethod::kAnalytic2Link, IkMethod::kPseudoinverse, IkMethod::kDampedLeastSquares,
        IkMethod::kJacobianTranspose, IkMethod::kCcd, IkMethod::kFabrik, IkMethod::kAnalytic}) {
    if (name == IkMethodName(m)) return m;
  }
  return absl::InvalidArgumentError(absl::StrCat(
      "method: unknown IK method '", std::string(name),
      "' (expected analytic_2link, pseudoinverse, damped_least_squares, jacobian_transpose, "
      "ccd, fabrik or analytic)"));
}

const char* StopReasonName(StopReason reason) {
  switch (reason) {
    case StopReason::kConverged: return "converged";
    case StopReason::kIterationLimit: return "iteration_limit";
    case StopReason::kDeadline: return "deadline";
    case StopReason::kStalled: return "stalled";
    case StopReason::kUnreachable: return "unreachable";
  }
  return "unknown";
}

namespace {

using ik_internal::AttemptStop;
using ik_internal::PathEntry;
using ik_internal::Settings;
using ik_internal::Task;

absl::Status ValidateScalars(const IkRequest& r) {
  if (!(r.position_tolerance > 0.0) || !std::isfinite(r.position_tolerance)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "position_tolerance must be a finite value > 0 (metres), got %g", r.position_tolerance));
  }
  if (!(r.orientation_tolerance > 0.0) || !std::isfinite(r.orientation_tolerance)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("orientation_tolerance must be a finite value > 0 (radians), got %g",
                        r.orientation_tolerance));
  }
  if (r.max_iterations < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_iterations must be >= 0, got ", r.max_iterations));
  }
  if (r.max_attempt_iterations < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_attempt_iterations must be >= 0, got ", r.max_attempt_iterations));
  }
  if (r.redundancy_samples < 1 || r.redundancy_samples > 4096) {
    return absl::InvalidArgumentError(
        absl::StrCat("redundancy_samples must be in [1, 4096], got ", r.redundancy_samples));
  }
  if (r.max_restarts < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_restarts must be >= 0, got ", r.max_restarts));
  }
  if (!(r.step_length > 0.0 && r.step_length <= 2.0)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("step_length must be in (0, 2], got %g", r.step_length));
  }
  if (!(r.initial_damping >= 0.0) || !std::isfinite(r.initial_damping)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("initial_damping must be a finite value >= 0, got %g", r.initial_damping));
  }
  switch (r.method) {
    case IkMethod::kAnalytic2Link:
    case IkMethod::kPseudoinverse:
    case IkMethod::kDampedLeastSquares:
    case IkMethod::kJacobianTranspose:
    case IkMethod::kCcd:
    case IkMethod::kFabrik:
    case IkMethod::kAnalytic: break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("method: unknown value ", static_cast<int>(r.method)));
  }
  switch (r.continuity) {
    case Continuity::kFirstSolution:
    case Continuity::kNearestToSeed: break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("continuity: unknown value ", static_cast<int>(r.continuity)));
  }
  if (r.targets.empty()) return absl::InvalidArgumentError("targets: at least one is needed");
  if (!(r.continuity_radius >= 0.0) || !std::isfinite(r.continuity_radius)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "continuity_radius must be a finite value >= 0, got %g", r.continuity_radius));
  }
  if (!(r.max_joint_step >= 0.0) || !std::isfinite(r.max_joint_step)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("max_joint_step must be a finite value >= 0, got %g", r.max_joint_step));
  }
  return absl::OkStatus();
}

bool HasObjectives(const IkObjectives& o) {
  return o.posture_weight > 0.0 || o.limit_centering_weight > 0.0 || o.manipulability_weight > 0.0;
}

absl::Status ValidateObjectives(const Model& model, const IkObjectives& o) {
  const double weights[] = {o.posture_weight, o.limit_centering_weight, o.manipulability_weight};
  const char* const names[] = {"posture_weight", "limit_centering_weight", "manipulability_weight"};
  for (int i = 0; i < 3; ++i) {
    if (!(weights[i] >= 0.0) || !std::isfinite(weights[i])) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "objectives.%s must be a finite value >= 0, got %g", names[i], weights[i]));
    }
  }
  if (o.max_iterations <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("objectives.max_iterations must be > 0, got ", o.max_iterations));
  }
  if (o.posture.size() != 0) {
    if (o.posture.size() != model.nq) {
      return absl::InvalidArgumentError(absl::StrCat(
          "objectives.posture has size ", o.posture.size(), ", the model needs nq = ", model.nq));
    }
    if (!o.posture.allFinite()) {
      return absl::InvalidArgumentError("objectives.posture has a value that is not finite");
    }
  }
  return absl::OkStatus();
}

// What the closed form, ccd and fabrik cannot do (they work on world targets of one level).
absl::Status CheckMethodSupports(const IkWorkspace& ws, const IkRequest& r) {
  const bool joint_at_a_time = r.method == IkMethod::kCcd || r.method == IkMethod::kFabrik;
  const bool analytic = r.method == IkMethod::kAnalytic2Link || r.method == IkMethod::kAnalytic;
  if (!joint_at_a_time && !analytic) {
    return absl::OkStatus();
  }
  const char* method = IkMethodName(r.method);
  // The closed form takes a tool orientation and a fixed reference frame (analytic.cc says
  // what else it refuses).
  for (const Task& task : ws.tasks) {
    if (task.general && r.method != IkMethod::kAnalytic) {
      return absl::InvalidArgumentError(absl::StrCat(
          "targets[", task.index, "]: method ", method,
          " supports position / orientation targets in the world only (no moving reference_frame, "
          "tool_orientation, bounds, cone or look_at); use damped_least_squares"));
    }
  }
  if (!r.joint_weights.empty() && r.method != IkMethod::kJacobianTranspose) {
    return absl::InvalidArgumentError(absl::StrCat(
        "joint_weights: method ", method,
        " has no step metric; use damped_least_squares, pseudoinverse or jacobian_transpose"));
  }
  if (analytic && (ws.levels.size() > 1 || HasObjectives(r.objectives))) {
    return absl::InvalidArgumentError(
        absl::StrCat("method ", method, ": priorities and objectives need an iterative method"));
  }
  return absl::OkStatus();
}

absl::Status ValidateSeed(const Model& model, const Eigen::VectorXd& seed) {
  if (seed.size() != model.nq) {
    return absl::InvalidArgumentError(
        absl::StrCat("seed has size ", seed.size(), ", the model needs nq = ", model.nq));
  }
  for (int i = 0; i < model.nq; ++i) {
    if (!std::isfinite(seed[i])) {
      return absl::InvalidArgumentError(absl::StrFormat("seed[%d] = %g is not finite", i, seed[i]));
    }
  }
  for (int f = 1; f < model.num_frames(); ++f) {
    const JointType t = model.joint_type[f];
    if ((t != JointType::kBall && t != JointType::kFree) || model.mimic_leader[f] >= 0) continue;
    const int at = model.idx_q[f] + (t == JointType::kFree ? 3 : 0);
    const double norm = seed.segment<4>(at).norm();
    if (std::abs(norm - 1.0) > kUnitQuaternionTolerance) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "seed[%d..%d]: quaternion of joint '%s' has norm %.9g, expected 1 (within %g; it is "
          "then normalized)",
          at, at + 3, model.joint_names[f], norm, kUnitQuaternionTolerance));
    }
  }
  return absl::OkStatus();
}

// True when some position target is farther from the first moving joint of its path than the
// whole chain can reach (checked at the poses of the last evaluation).
bool ProvablyUnreachable(const Model& model, const IkWorkspace& ws, double tolerance) {
  for (int t = 0; t < ws.primary_tasks; ++t) {
    const Task& task = ws.tasks[t];
    // A general goal's target moves with its reference frame (or is a box): no simple bound.
    if (!task.has_position || task.general) continue;
    double reach = 0.0;
    Eigen::Vector3d previous = task.point_world;
    bool ok = true;
    int anchor = -1;
    for (int32_t k = task.path_begin; k < task.path_end; ++k) {
      const PathEntry& entry = ws.path[k];
      const int g = entry.frame;
      const JointType type = model.joint_type[g];
      if (model.mimic_leader[g] >= 0 || type == JointType::kFree) {
        ok = false;
        break;
      }
      const Eigen::Vector3d& origin = ws.world_T_frame[g].translation;
      reach += (previous - origin).norm();
      previous = origin;
      if (type == JointType::kPrismatic) {
        const double width = model.upper[model.idx_v[g]] - model.lower[model.idx_v[g]];
        if (!std::isfinite(width)) {
          ok = false;
          break;
        }
        reach += width;
      }
      anchor = g;
    }
    if (!ok || anchor < 0) continue;
    const double distance = (task.position - previous).norm();
    if (distance > reach + tolerance) return true;
  }
  return false;
}

AttemptStop RunMethod(IkMethod method, const Model& model, IkWorkspace& ws,
                      const Settings& settings, ik_internal::Budget& budget) {
  switch (method) {
    case IkMethod::kPseudoinverse:
      return ik_internal::RunPseudoinverse(model, ws, settings, budget);
    case IkMethod::kJacobianTranspose:
      return ik_internal::RunJacobianTranspose(model, ws, settings, budget);
    case IkMethod::kCcd: return ik_internal::RunCcd(model, ws, settings, budget);
    case IkMethod::kFabrik: return ik_internal::RunFabrik(model, ws, settings, budget);
    case IkMethod::kDampedLeastSquares:
    case IkMethod::kAnalytic2Link:
    default: return ik_internal::RunDampedLeastSquares(model, ws, settings, budget);
  }
}

int DefaultAttemptIterations(IkMethod method) {
  switch (method) {
    case IkMethod::kJacobianTranspose: return 4000;
    case IkMethod::kCcd:
    case IkMethod::kFabrik: return 400;
    default: return 64;
  }
}

Settings MakeSettings(const IkRequest& request) {
  Settings settings;
  settings.position_tolerance = request.position_tolerance;
  settings.orientation_tolerance = request.orientation_tolerance;
  settings.respect_limits = request.respect_joint_limits;
  settings.step_length = request.step_length;
  settings.initial_damping = request.initial_damping;
  settings.attempt_iterations = request.max_attempt_iterations > 0
                                    ? request.max_attempt_iterations
                                    : DefaultAttemptIterations(request.method);
  return settings;
}

// Seed quaternions are unit within kUnitQuaternionTolerance (ValidateSeed): each is scaled to
// unit norm, left bit for bit as given when already unit to rounding.
void ScaleSeedQuaternions(const Model& model, Eigen::VectorXd& q) {
  for (int f : model.actuated_frames) {
    const JointType t = model.joint_type[f];
    if (t != JointType::kBall && t != JointType::kFree) continue;
    auto quat = q.segment<4>(model.idx_q[f] + (t == JointType::kFree ? 3 : 0));
    const double norm = quat.norm();
    if (std::abs(norm - 1.0) > 4 * std::numeric_limits<double>::epsilon()) quat /= norm;
  }
}

// The seed (the request's, or mid-range), clamped when limits are respected, as the start of
// every configuration of the solve.
void StartFromSeed(const Model& model, IkWorkspace& ws, const IkRequest& request,
                   const Settings& settings) {
  if (request.seed.size() == 0) {
    ws.q_seed = MidRangeConfiguration(model);
  } else {
    ws.q_seed = request.seed;
    if (model.has_quaternions) ScaleSeedQuaternions(model, ws.q_seed);
  }
  if (settings.respect_limits) ik_internal::ClampColumns(ws, ws.q_seed);
  ws.q = ws.q_seed;
  ws.q_trial = ws.q_seed;
  ws.q_best = ws.q_seed;
  ws.q_found = ws.q_seed;
}

// max_joint_step as limits: every scalar column is kept within `bound` of its seed value
// (intersected with its own limits), so iterations, column removal and restarts all stay inside
// and the best configuration within the bound is found, not only filtered. Ball rotations are
// not boxed; MaxJointStep's test still applies to them.
void BoundStepsFromSeed(IkWorkspace& ws, double bound) {
  for (ik_internal::Column& col : ws.columns) {
    const bool scalar = col.type == JointType::kRevolute || col.type == JointType::kPrismatic ||
                        (col.type == JointType::kFree && col.sub < 3);
    if (!scalar) continue;
    const double seed = ws.q_seed[col.q + col.sub];
    col.lower = std::max(col.lower, seed - bound);
    col.upper = std::min(col.upper, seed + bound);
    col.bounded = true;
  }
}

// How the restart loop ended.
struct Restarts {
  bool found = false;  // ws.q_found holds a converged configuration
  AttemptStop stop = AttemptStop::kStalled;
  int restarts = 0;
};

// Runs the method from ws.q, then from random configurations, until a solution is found
// (first-solution continuity), the restarts are used up or the budget ends. With
// nearest-to-seed continuity the converged configuration nearest to the seed is kept.
Restarts RestartLoop(const Model& model, IkWorkspace& ws, const IkRequest& request,
                     const Settings& settings, ik_internal::Budget& budget, int max_restarts) {
  Restarts out;
  Rng rng(request.random_seed);
  double found_distance = std::numeric_limits<double>::infinity();
  while (true) {
    out.stop = RunMethod(request.method, model, ws, settings, budget);
    if (out.stop == AttemptStop::kConverged && request.max_joint_step > 0.0 &&
        ik_internal::MaxJointStep(ws, ws.q, ws.q_seed) > request.max_joint_step) {
      // A solution, but too far from the seed (a ball rotation: scalars are boxed): go on.
      out.stop = AttemptStop::kStalled;
    }
    if (out.stop == AttemptStop::kConverged) {
      if (request.continuity == Continuity::kFirstSolution) {
        out.found = true;
        ws.q_found = ws.q;
        break;
      }
      const double d = ik_internal::SeedDistance(ws, ws.q, ws.q_seed);
      if (!out.found || d < found_distance) {
        out.found = true;
        found_distance = d;
        ws.q_found = ws.q;
      }
      // Near enough to the seed: no restart will be worth its time.
      if (request.continuity_radius > 0.0 &&
          ik_internal::MaxJointStep(ws, ws.q, ws.q_seed) <= request.continuity_radius) {
        break;
      }
    } else if (out.stop == AttemptStop::kDeadline || out.stop == AttemptStop::kIterationLimit) {
      break;
    }
    if (out.restarts >= max_restarts || ws.cols == 0) break;
    if (budget.Expired()) {
      out.stop = budget.stop();
      break;
    }
    ++out.restarts;
    ik_internal::RandomColumns(ws, rng, ws.q);
  }
  return out;
}

StopReason ReasonOf(const Restarts& run, bool unreachable) {
  if (run.found) return StopReason::kConverged;
  if (run.stop == AttemptStop::kDeadline) return StopReason::kDeadline;
  if (run.stop == AttemptStop::kIterationLimit) return StopReason::kIterationLimit;
  if (unreachable) return StopReason::kUnreachable;
  return StopReason::kStalled;
}

// The null-space phase from ws.q_found; while a lower level is not reached and restarts are
// left (at most 32 more starts), further converged starts are refined too and the one with the
// lowest lower-level cost kept (a lower level may need another branch of the first level's
// solutions). Returns the phase's iterations.
int RefineLowerLevels(const Model& model, IkWorkspace& ws, const IkRequest& request,
                      const Settings& settings, ik_internal::Budget& budget, int max_restarts,
                      Restarts* run) {
  int iterations = ik_internal::RefineInNullSpace(model, ws, settings, request, budget);
  if (ws.levels.size() < 2) return iterations;
  bool converged = false;
  double best = ik_internal::LowerLevelsCost(model, ws, settings, ws.q_found, &converged);
  Eigen::VectorXd best_q = ws.q_found;
  Rng rng(request.random_seed ^ 0x9e3779b97f4a7c15ULL);
  // Conflicting levels are common and each start costs a whole null-space phase: a few more
  // starts, not the whole restart budget.
  constexpr int kLowerLevelStarts = 32;
  const int limit = std::min(max_restarts, run->restarts + kLowerLevelStarts);
  while (!converged && run->restarts < limit && ws.cols > 0 && !budget.Expired()) {
    ++run->restarts;
    ik_internal::RandomColumns(ws, rng, ws.q);
    const AttemptStop stop = RunMethod(request.method, model, ws, settings, budget);
    if (stop != AttemptStop::kConverged) continue;
    if (request.max_joint_step > 0.0 &&
        ik_internal::MaxJointStep(ws, ws.q, ws.q_seed) > request.max_joint_step) {
      continue;
    }
    ws.q_found = ws.q;
    iterations += ik_internal::RefineInNullSpace(model, ws, settings, request, budget);
    const double cost = ik_internal::LowerLevelsCost(model, ws, settings, ws.q_found, &converged);
    if (cost < best) {
      best = cost;
      best_q = ws.q_found;
    }
  }
  ws.q_found = best_q;
  return iterations;
}

// An iterative method (all but the analytic one): result q, iterations, restarts, stop reason.
void SolveIterative(const Model& model, IkWorkspace& ws, const IkRequest& request,
                    const Settings& settings, absl::Time start, IkResult* result) {
  if (request.method == IkMethod::kFabrik) ik_internal::PrepareFabrik(model, ws);
  const bool costly_iterations =
      request.method == IkMethod::kCcd || request.method == IkMethod::kFabrik;
  ik_internal::Budget budget(request.max_iterations, request.deadline, costly_iterations ? 1 : 8,
                             &request.cancelled);
  const ik_internal::Evaluation first = ik_internal::Evaluate(model, ws, settings, ws.q, ws.error);
  ws.best_cost = std::numeric_limits<double>::infinity();
  ik_internal::RecordBest(ws, ws.q, first.cost);
  const bool unreachable = ProvablyUnreachable(model, ws, request.position_tolerance);
  int max_restarts = request.restarts ? request.max_restarts : 0;
  if (unreachable) max_restarts = std::min(max_restarts, 2);
  Restarts run;
  if (request.deadline <= start) {
    run.stop = AttemptStop::kDeadline;
    if (first.converged) {
      run.found = true;
      ws.q_found = ws.q;
    }
  } else {
    run = RestartLoop(model, ws, request, settings, budget, max_restarts);
  }
  if (run.found && (ws.levels.size() > 1 || HasObjectives(request.objectives))) {
    result->objective_iterations =
        RefineLowerLevels(model, ws, request, settings, budget, max_restarts, &run);
  }
  result->iterations = budget.used();
  result->restarts = run.restarts;
  result->q = run.found ? ws.q_found : ws.q_best;
  result->stop_reason = ReasonOf(run, unreachable);
  // The bound confined a search that did not converge (the target may need a larger step or
  // be out of reach: telling them apart would need a second, unbounded solve).
  result->joint_step_exceeded = request.max_joint_step > 0.0 && !run.found;
}

// The default method's closed-form path (IkRequest::closed_form): true when the closed form
// answered; false (result untouched) when it does not apply or no solution qualifies.
bool TryClosedForm(const Model& model, IkWorkspace& ws, const IkRequest& request,
                   const Settings& settings, absl::Time start, IkResult* result) {
  if (request.method != IkMethod::kDampedLeastSquares || !request.closed_form || ws.cols != 6 ||
      ws.tasks.size() != 1 || HasObjectives(request.objectives) || !request.joint_weights.empty() ||
      request.max_iterations <= 0 || request.deadline <= start) {
    return false;
  }
  IkResult closed;
  if (!ik_internal::SolveAnalytic(model, ws, settings, request, false, &closed).ok() ||
      closed.solutions.empty()) {
    return false;
  }
  *result = std::move(closed);
  return true;
}

// Errors at result->q (per target, per level and the largest), convergence, the joint step
// and the objective. Continuous joints are first wrapped to the value nearest the seed.
void ReportErrors(const Model& model, IkWorkspace& ws, const IkRequest& request,
                  const Settings& settings, IkResult* result) {
  ik_internal::WrapContinuous(ws, ws.q_seed, result->q);
  ik_internal::Evaluation level0 = ik_internal::Evaluate(model, ws, settings, result->q, ws.error);
  result->converged = level0.converged;
  result->levels.resize(ws.levels.size());
  Eigen::VectorXd lower_error;  // only for lower levels
  for (size_t l = 0; l < ws.levels.size(); ++l) {
    const ik_internal::Level& level = ws.levels[l];
    bool converged = level0.converged;
    if (l > 0) {
      lower_error.setZero(std::max(level.rows, 1));
      converged =
          ik_internal::EvaluateTasks(ws, settings, level.task_begin, level.task_end, lower_error);
      result->converged = result->converged && converged;
    }
    IkLevelResidual& out = result->levels[l];
    out.priority = level.priority;
    out.converged = converged;
    for (int t = level.task_begin; t < level.task_end; ++t) {
      out.position_error = std::max(out.position_error, ws.tasks[t].position_error);
      out.orientation_error = std::max(out.orientation_error, ws.tasks[t].orientation_error);
    }
  }
  if (result->converged) {
    result->stop_reason = StopReason::kConverged;
  } else if (result->stop_reason == StopReason::kConverged) {
    result->stop_reason = StopReason::kStalled;  // the first level only: lower ones not reached
  }
  result->target_errors.resize(ws.tasks.size());
  for (const Task& task : ws.tasks) {
    IkTargetError& e = result->target_errors[task.index];
    const bool orientation_goal = task.has_orientation || task.has_cone || task.has_look_at;
    e.position_error = task.has_position ? task.position_error : 0.0;
    e.orientation_error = orientation_goal ? task.orientation_error : 0.0;
    result->position_error = std::max(result->position_error, e.position_error);
    result->orientation_error = std::max(result->orientation_error, e.orientation_error);
  }
  result->max_joint_step = ik_internal::MaxJointStep(ws, result->q, ws.q_seed);
  if (HasObjectives(request.objectives)) {
    result->objective = ik_internal::ObjectiveValue(model, ws, request, result->q);
  }
}

}  // namespace

absl::StatusOr<IkResult> SolveIk(const Model& model, IkWorkspace& ws, const IkRequest& request) {
  const absl::Time start = absl::Now();
  if (ws.model != &model) {
    return absl::InvalidArgumentError(
        "workspace: IkWorkspace was built for another model (construct IkWorkspace(model))");
  }
  if (absl::Status s = ValidateScalars(request); !s.ok()) return s;
  if (request.seed.size() != 0) {
    if (absl::Status s = ValidateSeed(model, request.seed); !s.ok()) return s;
  }
  if (absl::Status s = ValidateObjectives(model, request.objectives); !s.ok()) return s;
  if (absl::Status s = ik_internal::SetUp(model, ws, request); !s.ok()) return s;
  const Settings settings = MakeSettings(request);
  StartFromSeed(model, ws, request, settings);
  if (request.max_joint_step > 0.0) BoundStepsFromSeed(ws, request.max_joint_step);
  ik_internal::FoldFixedReferences(model, ws);
  if (absl::Status s = CheckMethodSupports(ws, request); !s.ok()) return s;
  ws.max_joint_step = request.max_joint_step;

  IkResult result;
  result.method = request.method;
  ws.limit_holds = 0;
  if (request.method == IkMethod::kAnalytic) {
    if (absl::Status s = ik_internal::SolveAnalytic(model, ws, settings, request, true, &result);
        !s.ok()) {
      return s;
    }
  } else if (request.method == IkMethod::kAnalytic2Link) {
    if (absl::Status s = ik_internal::Analytic2Link(model, ws, settings, &result); !s.ok()) {
      return s;
    }
  } else if (!TryClosedForm(model, ws, request, settings, start, &result)) {
    SolveIterative(model, ws, request, settings, start, &result);
  }
  ReportErrors(model, ws, request, settings, &result);
  result.limit_holds = ws.limit_holds;
  result.elapsed = absl::Now() - start;
  return result;
}

}  // namespace kin
