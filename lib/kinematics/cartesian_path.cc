#include "kinematics/cartesian_path.h"

#include <algorithm>
#include <cmath>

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

absl::StatusOr<CartesianPathResult> ComputeCartesianPath(const Model& model, IkWorkspace& ws,
                                                         const CartesianPathRequest& request) {
  constexpr int kMaxSteps = 100000;
  if (request.waypoints.empty()) {
    return absl::InvalidArgumentError("waypoints is empty: a Cartesian path needs at least one");
  }
  if (!(request.max_step_m > 0) || !std::isfinite(request.max_step_m)) {
    return absl::InvalidArgumentError(absl::StrCat("max_step_m = ", request.max_step_m, " must be > 0"));
  }
  if (!(request.max_step_rad > 0) || !std::isfinite(request.max_step_rad)) {
    return absl::InvalidArgumentError(absl::StrCat("max_step_rad = ", request.max_step_rad, " must be > 0"));
  }
  if (!(request.jump_threshold > 0) || std::isnan(request.jump_threshold)) {
    return absl::InvalidArgumentError(absl::StrCat("jump_threshold = ", request.jump_threshold, " must be > 0"));
  }
  for (size_t i = 0; i < request.waypoints.size(); ++i) {
    const CartesianWaypoint& w = request.waypoints[i];
    if (!w.position.allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat("waypoints[", i, "].position is not finite"));
    }
    if (!w.orientation.coeffs().allFinite() || std::abs(w.orientation.norm() - 1.0) > 1e-6) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "waypoints[%d].orientation has norm %g: must be a unit quaternion", i, w.orientation.norm()));
    }
  }
  if (!request.point_in_frame.allFinite()) {
    return absl::InvalidArgumentError("point_in_frame is not finite");
  }
  if (absl::Status s = CheckConfiguration(model, request.start); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("start: ", s.message()));
  }
  absl::StatusOr<FrameIndex> frame = model.FindFrame(request.frame);
  if (!frame.ok()) return frame.status();

  // Start pose, then segment lengths and step counts.
  Workspace fk(model);
  internal::ForwardKinematicsUnchecked(model, fk, request.start.data());
  const Pose& start_pose = fk.world_T_frame[frame->value];
  std::vector<CartesianWaypoint> poses;
  poses.push_back({start_pose.Act(request.point_in_frame), Eigen::Quaterniond(start_pose.rotation)});
  poses.insert(poses.end(), request.waypoints.begin(), request.waypoints.end());
  std::vector<int> steps(poses.size() - 1);
  int total = 0;
  for (size_t s = 0; s + 1 < poses.size(); ++s) {
    const double d = (poses[s + 1].position - poses[s].position).norm();
    const double a = request.constrain_orientation
                         ? poses[s].orientation.angularDistance(poses[s + 1].orientation)
                         : 0.0;
    const double n = std::max({1.0, std::ceil(d / request.max_step_m), std::ceil(a / request.max_step_rad)});
    if (n + total > kMaxSteps) {
      return absl::InvalidArgumentError(absl::StrCat(
          "the path needs more than ", kMaxSteps, " steps: raise max_step_m / max_step_rad"));
    }
    steps[s] = static_cast<int>(n);
    total += steps[s];
  }

  IkRequest ik = request.ik;
  ik.restarts = false;
  ik.continuity = Continuity::kFirstSolution;
  ik.targets.assign(1, IkTarget{});
  IkTarget& target = ik.targets[0];
  target.frame = request.frame;
  target.point_in_frame = request.point_in_frame;

  CartesianPathResult result;
  result.total_steps = total;
  result.configurations.push_back(request.start);
  result.path_parameter.push_back(0.0);
  Eigen::VectorXd q = request.start;
  Eigen::VectorXd dq(model.nv);
  int done = 0;
  for (size_t s = 0; s + 1 < poses.size(); ++s) {
    const CartesianWaypoint& a = poses[s];
    const CartesianWaypoint& b = poses[s + 1];
    Eigen::Quaterniond qb = b.orientation;
    if (a.orientation.dot(qb) < 0) qb.coeffs() = -qb.coeffs();
    for (int k = 1; k <= steps[s]; ++k) {
      if (absl::Now() >= ik.deadline) {
        result.stop = CartesianPathStop::kDeadline;
        result.detail = absl::StrCat("deadline reached after ", done, " of ", total, " steps");
        result.fraction = static_cast<double>(done) / total;
        return result;
      }
      const double u = static_cast<double>(k) / steps[s];
      target.position = a.position + u * (b.position - a.position);
      if (request.constrain_orientation) {
        target.orientation = a.orientation.slerp(u, qb).normalized();
      } else {
        target.orientation.reset();
      }
      ik.seed = q;
      absl::StatusOr<IkResult> r = SolveIk(model, ws, ik);
      if (!r.ok()) return r.status();
      if (!r->converged) {
        result.stop = CartesianPathStop::kIkFailed;
        result.detail = absl::StrFormat(
            "IK did not converge at step %d of %d (segment %d, position error %.3g m, "
            "orientation error %.3g rad, %s)", done + 1, total, s, r->position_error,
            r->orientation_error, StopReasonName(r->stop_reason));
        result.fraction = static_cast<double>(done) / total;
        return result;
      }
      Difference(model, q, r->q, dq);
      const double jump = dq.size() ? dq.cwiseAbs().maxCoeff() : 0.0;
      if (jump > request.jump_threshold) {
        result.stop = CartesianPathStop::kJump;
        result.detail = absl::StrFormat(
            "step %d of %d needs a joint motion of %.3g > jump_threshold %.3g", done + 1, total,
            jump, request.jump_threshold);
        result.fraction = static_cast<double>(done) / total;
        return result;
      }
      q = r->q;
      ++done;
      result.configurations.push_back(q);
      result.path_parameter.push_back(static_cast<double>(done) / total);
    }
  }
  result.fraction = 1.0;
  return result;
}

}  // namespace kin
