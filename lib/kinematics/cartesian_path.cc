// SPDX-License-Identifier: Apache-2.0
#include "kinematics/cartesian_path.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/rotation.h"

namespace kin {

const char* CartesianPathStopName(CartesianPathStop stop) {
  switch (stop) {
    case CartesianPathStop::kCompleted: return "completed";
    case CartesianPathStop::kIkFailed: return "ik_failed";
    case CartesianPathStop::kJump: return "jump";
    case CartesianPathStop::kDeadline: return "deadline";
  }
  return "unknown";
}

namespace {

// ComputeCartesianPath's phases.

constexpr int kMaxSteps = 100000;

// The request's step sizes, waypoints, point and start are usable (its frame is looked up
// after).
absl::Status CheckRequest(const Model& model, const CartesianPathRequest& request) {
  if (request.waypoints.empty()) {
    return absl::InvalidArgumentError("waypoints is empty: a Cartesian path needs at least one");
  }
  if (!(request.max_step_m > 0) || !std::isfinite(request.max_step_m)) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_step_m = ", request.max_step_m, " must be > 0"));
  }
  if (!(request.max_step_rad > 0) || !std::isfinite(request.max_step_rad)) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_step_rad = ", request.max_step_rad, " must be > 0"));
  }
  if (!(request.jump_threshold > 0) || std::isnan(request.jump_threshold)) {
    return absl::InvalidArgumentError(
        absl::StrCat("jump_threshold = ", request.jump_threshold, " must be > 0"));
  }
  for (size_t i = 0; i < request.waypoints.size(); ++i) {
    const CartesianWaypoint& w = request.waypoints[i];
    if (!w.position.allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat("waypoints[", i, "].position is not finite"));
    }
    if (!IsUnitQuaternion(w.orientation)) {
      return absl::InvalidArgumentError(
          absl::StrFormat("waypoints[%d].orientation has norm %g: must be a unit quaternion "
                          "(within %g of 1; it is then normalized)",
                          i, w.orientation.norm(), kUnitQuaternionTolerance));
    }
  }
  if (!request.point_in_frame.allFinite()) {
    return absl::InvalidArgumentError("point_in_frame is not finite");
  }
  if (absl::Status s = CheckConfiguration(model, request.start); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("start: ", s.message()));
  }
  return absl::OkStatus();
}

// The poses the path goes through and its steps: segment s runs from poses[s] to poses[s + 1]
// in steps[s] steps.
struct PathPlan {
  std::vector<CartesianWaypoint> poses;  // the start pose, then the waypoints
  std::vector<int> steps;
  int total = 0;  // sum of steps
};

// The start pose (FK of the start at `frame`), then segment lengths and step counts; at most
// kMaxSteps steps in all.
absl::StatusOr<PathPlan> PlanPath(const Model& model, const CartesianPathRequest& request,
                                  FrameIndex frame) {
  Workspace fk(model);
  internal::ForwardKinematicsUnchecked(model, fk, request.start.data());
  const Pose& start_pose = fk.world_T_frame[frame.value];
  PathPlan plan;
  std::vector<CartesianWaypoint>& poses = plan.poses;
  poses.push_back(
      {start_pose.Act(request.point_in_frame), Eigen::Quaterniond(start_pose.rotation)});
  poses.insert(poses.end(), request.waypoints.begin(), request.waypoints.end());
  plan.steps.resize(poses.size() - 1);
  for (size_t s = 0; s + 1 < poses.size(); ++s) {
    const double d = (poses[s + 1].position - poses[s].position).norm();
    const double a = request.constrain_orientation
                         ? poses[s].orientation.angularDistance(poses[s + 1].orientation)
                         : 0.0;
    const double n =
        std::max({1.0, std::ceil(d / request.max_step_m), std::ceil(a / request.max_step_rad)});
    if (n + plan.total > kMaxSteps) {
      return absl::InvalidArgumentError(absl::StrCat("the path needs more than ", kMaxSteps,
                                                     " steps: raise max_step_m / max_step_rad"));
    }
    plan.steps[s] = static_cast<int>(n);
    plan.total += plan.steps[s];
  }
  return plan;
}

// The request's IK settings for every step: no restarts (a restart would jump), the first
// solution, one target at the request's frame and point (its pose set at each step).
IkRequest StepIkRequest(const CartesianPathRequest& request) {
  IkRequest ik = request.ik;
  ik.restarts = false;
  ik.continuity = Continuity::kFirstSolution;
  ik.targets.assign(1, IkTarget{});
  IkTarget& target = ik.targets[0];
  target.frame = request.frame;
  target.point_in_frame = request.point_in_frame;
  return ik;
}

// Where the walk is: the configuration reached after `done` steps, and scratch.
struct Walk {
  Eigen::VectorXd q;
  Eigen::VectorXd dq;  // nv
  int done = 0;
};

// Ends the path at `walk.done` steps of `total` for `stop`.
void StopAt(CartesianPathStop stop, std::string detail, const Walk& walk, int total,
            CartesianPathResult* result) {
  result->stop = stop;
  result->detail = std::move(detail);
  result->fraction = static_cast<double>(walk.done) / total;
}

// Solves the step toward `ik`'s target (set) from `walk->q` of segment `s`; on success
// appends it to `result`. False when the path stops here (IK failed, or a jump).
absl::StatusOr<bool> SolveStep(const Model& model, IkWorkspace& ws,
                               const CartesianPathRequest& request, int total, size_t s,
                               IkRequest& ik, Walk* walk, CartesianPathResult* result) {
  ik.seed = walk->q;
  absl::StatusOr<IkResult> r = SolveIk(model, ws, ik);
  if (!r.ok()) return r.status();
  if (!r->converged) {
    StopAt(
        CartesianPathStop::kIkFailed,
        absl::StrFormat("IK did not converge at step %d of %d (segment %d, position error %.3g m, "
                        "orientation error %.3g rad, %s)",
                        walk->done + 1, total, s, r->position_error, r->orientation_error,
                        StopReasonName(r->stop_reason)),
        *walk, total, result);
    return false;
  }
  Difference(model, walk->q, r->q, walk->dq);
  const double jump = walk->dq.size() ? walk->dq.cwiseAbs().maxCoeff() : 0.0;
  if (jump > request.jump_threshold) {
    StopAt(CartesianPathStop::kJump,
           absl::StrFormat("step %d of %d needs a joint motion of %.3g > jump_threshold %.3g",
                           walk->done + 1, total, jump, request.jump_threshold),
           *walk, total, result);
    return false;
  }
  walk->q = r->q;
  ++walk->done;
  result->configurations.push_back(walk->q);
  result->path_parameter.push_back(static_cast<double>(walk->done) / total);
  return true;
}

// The steps of segment `s` of `plan`, the deadline checked before each. False when the path
// stops in it.
absl::StatusOr<bool> WalkSegment(const Model& model, IkWorkspace& ws,
                                 const CartesianPathRequest& request, const PathPlan& plan,
                                 size_t s, IkRequest& ik, Walk* walk, CartesianPathResult* result) {
  const CartesianWaypoint& a = plan.poses[s];
  const CartesianWaypoint& b = plan.poses[s + 1];
  // Waypoint quaternions are unit within kUnitQuaternionTolerance only.
  const Eigen::Quaterniond qa = a.orientation.normalized();
  Eigen::Quaterniond qb = b.orientation.normalized();
  if (qa.dot(qb) < 0) qb.coeffs() = -qb.coeffs();
  IkTarget& target = ik.targets[0];
  for (int k = 1; k <= plan.steps[s]; ++k) {
    if (absl::Now() >= ik.deadline) {
      StopAt(CartesianPathStop::kDeadline,
             absl::StrCat("deadline reached after ", walk->done, " of ", plan.total, " steps"),
             *walk, plan.total, result);
      return false;
    }
    const double u = static_cast<double>(k) / plan.steps[s];
    target.position = a.position + u * (b.position - a.position);
    if (request.constrain_orientation) {
      target.orientation = qa.slerp(u, qb).normalized();
    } else {
      target.orientation.reset();
    }
    absl::StatusOr<bool> go_on = SolveStep(model, ws, request, plan.total, s, ik, walk, result);
    if (!go_on.ok() || !*go_on) return go_on;
  }
  return true;
}

}  // namespace

absl::StatusOr<CartesianPathResult> ComputeCartesianPath(const Model& model, IkWorkspace& ws,
                                                         const CartesianPathRequest& request) {
  if (absl::Status s = CheckRequest(model, request); !s.ok()) return s;
  absl::StatusOr<FrameIndex> frame = model.FindFrame(request.frame);
  if (!frame.ok()) return frame.status();
  absl::StatusOr<PathPlan> plan = PlanPath(model, request, *frame);
  if (!plan.ok()) return plan.status();
  IkRequest ik = StepIkRequest(request);

  CartesianPathResult result;
  result.total_steps = plan->total;
  result.configurations.push_back(request.start);
  result.path_parameter.push_back(0.0);
  Walk walk{request.start, Eigen::VectorXd(model.nv), 0};
  for (size_t s = 0; s + 1 < plan->poses.size(); ++s) {
    absl::StatusOr<bool> go_on = WalkSegment(model, ws, request, *plan, s, ik, &walk, &result);
    if (!go_on.ok()) return go_on.status();
    if (!*go_on) return result;
  }
  result.fraction = 1.0;
  return result;
}

}  // namespace kin
