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
  }
  return "unknown";
}

absl::StatusOr<IkMethod> IkMethodFromName(std::string_view name) {
  for (IkMethod m :
       {IkMethod::kAnalytic2Link, IkMethod::kPseudoinverse, IkMethod::kDampedLeastSquares,
        IkMethod::kJacobianTranspose, IkMethod::kCcd, IkMethod::kFabrik}) {
    if (name == IkMethodName(m)) return m;
  }
  return absl::InvalidArgumentError(absl::StrCat(
      "method: unknown IK method '", std::string(name),
      "' (expected analytic_2link, pseudoinverse, damped_least_squares, jacobian_transpose, "
      "ccd or fabrik)"));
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
using ik_internal::Column;
using ik_internal::PathEntry;
using ik_internal::Settings;
using ik_internal::Task;

bool Finite3(const Eigen::Vector3d& v) { return v.allFinite(); }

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
    case IkMethod::kFabrik: break;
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
    if (std::abs(norm - 1.0) > 1e-6) {
      return absl::InvalidArgumentError(
          absl::StrFormat("seed[%d..%d]: quaternion of joint '%s' has norm %.9g, expected 1", at,
                          at + 3, model.joint_names[f], norm));
    }
  }
  return absl::OkStatus();
}

// Marks the tangent entries of the request's locked joints in ws.locked_v.
absl::Status ResolveLockedJoints(const Model& model, IkWorkspace& ws, const IkRequest& request) {
  ws.locked_v.assign(model.nv, 0);
  for (size_t i = 0; i < request.locked_joints.size(); ++i) {
    const std::string& name = request.locked_joints[i];
    absl::StatusOr<FrameIndex> f = model.FindJoint(name);
    if (!f.ok()) {
      return absl::NotFoundError(
          absl::StrCat("locked_joints[", i, "]: unknown joint ", Echo(name)));
    }
    const int fi = f->value;
    if (model.joint_type[fi] == JointType::kFixed || model.idx_v[fi] < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("locked_joints[", i, "]: joint '", name, "' is fixed"));
    }
    if (model.mimic_leader[fi] >= 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("locked_joints[", i, "]: joint '", name, "' is a mimic; lock its leader '",
                       model.joint_names[model.mimic_leader[fi]], "'"));
    }
    for (int k = 0; k < JointNv(model.joint_type[fi]); ++k) ws.locked_v[model.idx_v[fi] + k] = 1;
  }
  return absl::OkStatus();
}

// The position part of target `field` into `task` (rows 3 more when set).
absl::Status ResolvePosition(const IkTarget& target, const std::string& field, Task& task,
                             int& rows) {
  if (!target.position.has_value()) return absl::OkStatus();
  if (!Finite3(*target.position)) {
    return absl::InvalidArgumentError(absl::StrFormat("%s.position = (%g, %g, %g) is not finite",
                                                      field, target.position->x(),
                                                      target.position->y(), target.position->z()));
  }
  if (!(target.position_weight > 0.0) || !std::isfinite(target.position_weight)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s.position_weight must be finite and > 0 when a position is set, got %g",
                        field, target.position_weight));
  }
  task.has_position = true;
  task.position = *target.position;
  task.sqrt_wp = std::sqrt(target.position_weight);
  rows += 3;
  return absl::OkStatus();
}

// The orientation part of target `field` into `task` (rows 3 more when set).
absl::Status ResolveOrientation(const IkTarget& target, const std::string& field, Task& task,
                                int& rows) {
  if (!target.orientation.has_value()) return absl::OkStatus();
  const Eigen::Quaterniond& quat = *target.orientation;
  const double norm = quat.coeffs().norm();
  if (!quat.coeffs().allFinite() || std::abs(norm - 1.0) > 1e-6) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s.orientation = (w %g, x %g, y %g, z %g) is not a unit quaternion (norm %.9g)", field,
        quat.w(), quat.x(), quat.y(), quat.z(), norm));
  }
  if (!(target.orientation_weight > 0.0) || !std::isfinite(target.orientation_weight)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s.orientation_weight must be finite and > 0 when an orientation is set, got %g", field,
        target.orientation_weight));
  }
  task.has_orientation = true;
  task.rotation = quat.normalized().toRotationMatrix();
  task.sqrt_wo = std::sqrt(target.orientation_weight);
  rows += 3;
  return absl::OkStatus();
}

// One Task per target into ws.tasks, their rows in the stacked error, ws.rows.
absl::Status ResolveTargets(const Model& model, IkWorkspace& ws, const IkRequest& request) {
  ws.tasks.clear();
  int rows = 0;
  for (size_t i = 0; i < request.targets.size(); ++i) {
    const IkTarget& target = request.targets[i];
    const std::string field = absl::StrCat("targets[", i, "]");
    absl::StatusOr<FrameIndex> f = model.FindFrame(target.frame);
    if (!f.ok()) {
      return absl::NotFoundError(absl::StrCat(field, ".frame: unknown frame ", Echo(target.frame)));
    }
    if (!target.position.has_value() && !target.orientation.has_value()) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ": neither position nor orientation is set"));
    }
    if (!Finite3(target.point_in_frame)) {
      return absl::InvalidArgumentError(absl::StrCat(field, ".point_in_frame is not finite"));
    }
    Task task;
    task.frame = f->value;
    task.point = target.point_in_frame;
    task.row = rows;
    if (absl::Status s = ResolvePosition(target, field, task, rows); !s.ok()) return s;
    if (absl::Status s = ResolveOrientation(target, field, task, rows); !s.ok()) return s;
    ws.tasks.push_back(task);
  }
  ws.rows = rows;
  return absl::OkStatus();
}

// Frames the targets depend on (ancestors of target frames) into ws.frames, model order.
void SelectFrames(const Model& model, IkWorkspace& ws) {
  const int nf = model.num_frames();
  ws.needed_frame.assign(nf, 0);
  std::vector<char>& needed = ws.needed_frame;
  needed[0] = 1;
  for (const Task& task : ws.tasks) {
    for (int g = task.frame; g > 0 && !needed[g]; g = model.parent[g]) needed[g] = 1;
  }
  ws.frames.clear();
  for (int g = 0; g < nf; ++g) {
    if (needed[g]) ws.frames.push_back(g);
  }
}

// Columns: moving degrees of freedom of joints that move some target (and leaders of mimics
// among them, whose columns move them), in model order.
void BuildColumns(const Model& model, IkWorkspace& ws) {
  const int nf = model.num_frames();
  ws.column_of_v.assign(model.nv, -1);
  ws.columns.clear();
  std::vector<char>& owner = ws.held;  // reused as scratch: frame owns columns
  owner.assign(nf, 0);
  for (int32_t g : ws.frames) {
    if (g == 0 || model.idx_v[g] < 0) continue;
    const int leader = model.mimic_leader[g] >= 0 ? model.mimic_leader[g] : g;
    owner[leader] = 1;
  }
  for (int g = 1; g < nf; ++g) {
    if (!owner[g]) continue;
    const JointType type = model.joint_type[g];
    const int nvj = JointNv(type);
    for (int k = 0; k < nvj; ++k) {
      const int v = model.idx_v[g] + k;
      if (ws.locked_v[v]) continue;
      Column col;
      col.frame = g;
      col.v = v;
      col.q = model.idx_q[g];
      col.sub = k;
      col.type = type;
      col.lower = model.lower[v];
      col.upper = model.upper[v];
      const bool scalar_like = type == JointType::kRevolute || type == JointType::kPrismatic ||
                               (type == JointType::kFree && k < 3);
      col.bounded = scalar_like && (std::isfinite(col.lower) || std::isfinite(col.upper));
      ws.column_of_v[v] = static_cast<int32_t>(ws.columns.size());
      ws.columns.push_back(col);
    }
  }
  ws.cols = static_cast<int>(ws.columns.size());
}

// Paths (tip to root) of each task over moving joints.
void BuildPaths(const Model& model, IkWorkspace& ws) {
  ws.path.clear();
  for (Task& task : ws.tasks) {
    task.path_begin = static_cast<int32_t>(ws.path.size());
    for (int g = task.frame; g > 0; g = model.parent[g]) {
      if (model.idx_v[g] < 0 || model.joint_type[g] == JointType::kFixed) continue;
      const int c = ws.column_of_v[model.idx_v[g]];
      if (c < 0) continue;
      PathEntry entry;
      entry.frame = g;
      entry.column = c;
      entry.multiplier = model.mimic_leader[g] >= 0 ? model.mimic_multiplier[g] : 1.0;
      ws.path.push_back(entry);
    }
    task.path_end = static_cast<int32_t>(ws.path.size());
  }
}

// Buffers sized for ws.rows x ws.cols (no reallocation when the shape repeats).
void SizeBuffers(IkWorkspace& ws) {
  const int m = std::max(ws.rows, 1);
  const int n = std::max(ws.cols, 1);
  if (ws.error.size() != m) {
    ws.error.resize(m);
    ws.error_trial.resize(m);
    ws.residual.resize(m);
    ws.jdq.resize(m);
  }
  ws.error.setZero();
  ws.error_trial.setZero();
  if (ws.jacobian.rows() != m || ws.jacobian.cols() != n) ws.jacobian.resize(m, n);
  const int k = std::max(m, n);
  if (ws.normal.rows() != k) ws.normal.resize(k, k);
  if (ws.rhs.size() != k) ws.rhs.resize(k);
  if (ws.step.size() != n) {
    ws.step.resize(n);
    ws.held_step.resize(n);
  }
  ws.step.setZero();
  ws.held.assign(n, 0);
}

// Resolves targets, locked joints, moving columns, paths and the frames to compute.
absl::Status SetUp(const Model& model, IkWorkspace& ws, const IkRequest& request) {
  if (absl::Status s = ResolveLockedJoints(model, ws, request); !s.ok()) return s;
  if (absl::Status s = ResolveTargets(model, ws, request); !s.ok()) return s;
  SelectFrames(model, ws);
  BuildColumns(model, ws);
  BuildPaths(model, ws);
  SizeBuffers(ws);
  return absl::OkStatus();
}

// True when some position target is farther from the first moving joint of its path than the
// whole chain can reach (checked at the poses of the last evaluation).
bool ProvablyUnreachable(const Model& model, const IkWorkspace& ws, double tolerance) {
  for (const Task& task : ws.tasks) {
    if (!task.has_position) continue;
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

// The seed (the request's, or mid-range), clamped when limits are respected, as the start of
// every configuration of the solve.
void StartFromSeed(const Model& model, IkWorkspace& ws, const IkRequest& request,
                   const Settings& settings) {
  if (request.seed.size() == 0) {
    ws.q_seed = MidRangeConfiguration(model);
  } else {
    ws.q_seed = request.seed;
  }
  if (settings.respect_limits) ik_internal::ClampColumns(ws, ws.q_seed);
  ws.q = ws.q_seed;
  ws.q_trial = ws.q_seed;
  ws.q_best = ws.q_seed;
  ws.q_found = ws.q_seed;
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
  result->iterations = budget.used();
  result->restarts = run.restarts;
  result->q = run.found ? ws.q_found : ws.q_best;
  result->stop_reason = ReasonOf(run, unreachable);
}

// Errors at result->q (per target and the largest), convergence.
void ReportErrors(const Model& model, IkWorkspace& ws, const Settings& settings, IkResult* result) {
  const ik_internal::Evaluation final_eval =
      ik_internal::Evaluate(model, ws, settings, result->q, ws.error);
  result->converged = final_eval.converged;
  if (result->converged) result->stop_reason = StopReason::kConverged;
  result->target_errors.resize(ws.tasks.size());
  for (size_t i = 0; i < ws.tasks.size(); ++i) {
    const Task& task = ws.tasks[i];
    IkTargetError& e = result->target_errors[i];
    e.position_error = task.has_position ? task.position_error : 0.0;
    e.orientation_error = task.has_orientation ? task.orientation_error : 0.0;
    result->position_error = std::max(result->position_error, e.position_error);
    result->orientation_error = std::max(result->orientation_error, e.orientation_error);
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
  if (absl::Status s = SetUp(model, ws, request); !s.ok()) return s;
  const Settings settings = MakeSettings(request);
  StartFromSeed(model, ws, request, settings);

  IkResult result;
  result.method = request.method;
  ws.limit_holds = 0;
  if (request.method == IkMethod::kAnalytic2Link) {
    if (absl::Status s = ik_internal::Analytic2Link(model, ws, settings, &result); !s.ok()) {
      return s;
    }
  } else {
    SolveIterative(model, ws, request, settings, start, &result);
  }
  ReportErrors(model, ws, settings, &result);
  result.limit_holds = ws.limit_holds;
  result.elapsed = absl::Now() - start;
  return result;
}

}  // namespace kin
