// SPDX-License-Identifier: Apache-2.0
// File: kinematics/ik/analytic_2link.cc
//
// analytic_2link: the lecture's closed form for a planar arm of two parallel revolute joints
// ("Bras 2D - cinématique inverse"). In the plane orthogonal to the common axis a, through the
// first joint, with l1 the distance between the two axes and l2 the distance from the second
// axis to the target point:
//   pi - theta2 = acos((l1^2 + l2^2 - (px^2 + py^2)) / (2 l1 l2))      (Al-Kashi)
//   theta1 = atan2(py, px) - atan2(l2 sin theta2, l1 + l2 cos theta2)   (theta1 = alpha - beta)
// Both elbow branches (theta2 and -theta2) are returned; the one within the joint limits and
// nearest to the seed comes first and is the result. Joint angles are measured from the links'
// current directions, so joint offsets, axes pointing either way and the target point's height
// along the axis are all handled. Beyond reach (r > l1 + l2, or r < |l1 - l2|) the arm is
// stretched (folded) toward the target and the result is not converged (kUnreachable).

#include <cmath>
#include <limits>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "kinematics/ik/common.h"
#include "kinematics/rotation.h"

namespace kin {
namespace ik_internal {
namespace {

absl::Status ShapeError(const std::string& why) {
  return absl::InvalidArgumentError(absl::StrCat(
      "method analytic_2link needs one position target moved by exactly two parallel revolute "
      "joints: ",
      why));
}

// One position target moved by exactly two independent revolute joints (their parallelism is
// checked with their current axes, in ProjectArm).
absl::Status CheckShape(const Model& model, const IkWorkspace& ws) {
  if (ws.tasks.size() != 1) {
    return ShapeError(absl::StrCat("targets has ", ws.tasks.size(), " entries"));
  }
  const Task& task = ws.tasks[0];
  if (!task.has_position) return ShapeError("targets[0].position is not set");
  const int path_size = task.path_end - task.path_begin;
  if (ws.cols != 2 || path_size != 2) {
    return ShapeError(absl::StrCat(ws.cols, " moving degrees of freedom move frame '",
                                   model.frame_names[task.frame], "'"));
  }
  const PathEntry& e2 = ws.path[task.path_begin];      // elbow (nearer the tip)
  const PathEntry& e1 = ws.path[task.path_begin + 1];  // shoulder
  for (const PathEntry* e : {&e1, &e2}) {
    if (model.joint_type[e->frame] != JointType::kRevolute || model.mimic_leader[e->frame] >= 0) {
      return ShapeError(absl::StrCat("joint '", model.joint_names[e->frame],
                                     "' is not an independent revolute joint"));
    }
  }
  return absl::OkStatus();
}

// The arm in the plane orthogonal to the common axis a, through the shoulder: u along the
// first link, w = a x u.
struct PlanarArm {
  double s2 = 1.0;  // +1 when the elbow's axis points along a, -1 against
  double l1 = 0.0;  // distance between the two axes
  double l2 = 0.0;  // distance from the elbow's axis to the target point
  double px = 0.0;  // target, in (u, w)
  double py = 0.0;
  double phi = 0.0;            // current elbow angle
  double height_change = 0.0;  // |change of the target point's height along a| needed
};

// The arm at ws.q (shoulder e1, elbow e2) projected into its plane.
absl::StatusOr<PlanarArm> ProjectArm(const Model& model, IkWorkspace& ws, const PathEntry& e1,
                                     const PathEntry& e2, const Task& task) {
  ChainFk(model, ws, ws.q);
  const Pose& pose1 = ws.world_T_frame[e1.frame];
  const Pose& pose2 = ws.world_T_frame[e2.frame];
  const Pose& tip = ws.world_T_frame[task.frame];
  const Eigen::Vector3d a = pose1.rotation * model.axis[e1.frame];
  const Eigen::Vector3d a2 = pose2.rotation * model.axis[e2.frame];
  if (a.cross(a2).norm() > 1e-9) return ShapeError("the two joint axes are not parallel");
  PlanarArm arm;
  arm.s2 = a.dot(a2) > 0.0 ? 1.0 : -1.0;
  const Eigen::Vector3d o1 = pose1.translation;
  const Eigen::Vector3d p = tip.rotation * task.point + tip.translation;
  const auto perp = [&](const Eigen::Vector3d& x) -> Eigen::Vector3d { return x - a * a.dot(x); };
  const Eigen::Vector3d v1 = perp(pose2.translation - o1);
  const Eigen::Vector3d v2 = perp(p - pose2.translation);
  arm.l1 = v1.norm();
  arm.l2 = v2.norm();
  if (arm.l1 < 1e-12 || arm.l2 < 1e-12) {
    return ShapeError("a link has zero length in the plane of the joints");
  }
  const Eigen::Vector3d u = v1 / arm.l1;
  const Eigen::Vector3d w = a.cross(u);
  const Eigen::Vector3d target = task.position - o1;
  arm.px = u.dot(target);
  arm.py = w.dot(target);
  arm.phi = std::atan2(a.dot(v1.cross(v2)), v1.dot(v2));
  arm.height_change = std::abs(a.dot(target) - a.dot(p - o1));
  return arm;
}

// |theta2| by Al-Kashi; beyond reach the arm stretched (0) or folded (pi) toward the target
// and `*reachable` false.
double ElbowAngle(const PlanarArm& arm, bool* reachable) {
  const double l1 = arm.l1;
  const double l2 = arm.l2;
  const double r2 = arm.px * arm.px + arm.py * arm.py;
  const double r = std::sqrt(r2);
  if (r > l1 + l2) {
    *reachable = false;
    return 0.0;  // stretched toward the target
  }
  if (r < std::abs(l1 - l2)) {
    *reachable = false;
    return kPi;  // folded toward the target
  }
  double c = (l1 * l1 + l2 * l2 - r2) / (2.0 * l1 * l2);
  c = std::min(1.0, std::max(-1.0, c));
  return kPi - std::acos(c);
}

// One elbow branch: the configuration, whether it is within the limits, its squared distance
// from the current one.
struct Branch {
  Eigen::VectorXd q;
  bool feasible = false;
  double distance = 0.0;
};

// The branch of elbow angle `theta2` from ws.q (columns c1 shoulder, c2 elbow).
Branch ElbowBranch(const PlanarArm& arm, double theta2, const Eigen::VectorXd& q, const Column& c1,
                   const Column& c2, bool respect_limits) {
  const double q1 = q[c1.q];
  const double q2 = q[c2.q];
  const double theta1 = std::atan2(arm.py, arm.px) -
                        std::atan2(arm.l2 * std::sin(theta2), arm.l1 + arm.l2 * std::cos(theta2));
  double v1_new;
  double v2_new;
  const bool f1 = FitAngle(q1 + theta1, q1, respect_limits ? c1.lower : -INFINITY,
                           respect_limits ? c1.upper : INFINITY, &v1_new);
  const bool f2 =
      FitAngle(q2 + arm.s2 * (theta2 - arm.phi), q2, respect_limits ? c2.lower : -INFINITY,
               respect_limits ? c2.upper : INFINITY, &v2_new);
  Branch branch{q, f1 && f2, 0.0};
  branch.q[c1.q] = v1_new;
  branch.q[c2.q] = v2_new;
  branch.distance = (v1_new - q1) * (v1_new - q1) + (v2_new - q2) * (v2_new - q2);
  return branch;
}

}  // namespace

absl::Status Analytic2Link(const Model& model, IkWorkspace& ws, const Settings& settings,
                           IkResult* result) {
  if (absl::Status s = CheckShape(model, ws); !s.ok()) return s;
  const Task& task = ws.tasks[0];
  const PathEntry& e2 = ws.path[task.path_begin];      // elbow (nearer the tip)
  const PathEntry& e1 = ws.path[task.path_begin + 1];  // shoulder
  absl::StatusOr<PlanarArm> arm = ProjectArm(model, ws, e1, e2, task);
  if (!arm.ok()) return arm.status();
  bool reachable = true;
  const double theta2_abs = ElbowAngle(*arm, &reachable);
  // Height along the axis cannot change.
  if (arm->height_change > settings.position_tolerance) reachable = false;

  const Column& c1 = ws.columns[e1.column];
  const Column& c2 = ws.columns[e2.column];
  const Branch branches[2] = {
      ElbowBranch(*arm, theta2_abs, ws.q, c1, c2, settings.respect_limits),
      ElbowBranch(*arm, -theta2_abs, ws.q, c1, c2, settings.respect_limits)};
  int pick = 0;
  if (branches[1].feasible != branches[0].feasible) {
    pick = branches[1].feasible ? 1 : 0;
  } else if (branches[1].distance < branches[0].distance) {
    pick = 1;
  }
  result->q = branches[pick].q;
  result->branches.clear();
  result->branches.push_back(branches[pick].q);
  result->branches.push_back(branches[1 - pick].q);
  result->iterations = 0;
  result->restarts = 0;
  result->stop_reason =
      reachable && branches[pick].feasible ? StopReason::kConverged : StopReason::kUnreachable;
  // The solutions: the reachable branches within the limits (at most 2), the returned one first.
  result->geometry = ChainGeometry::kTwoLinkPlanar;
  result->solutions.clear();
  if (reachable) {
    for (int b : {pick, 1 - pick}) {
      if (branches[b].feasible) result->solutions.push_back(branches[b].q);
    }
    if (result->solutions.size() == 2 &&
        (result->solutions[0] - result->solutions[1]).cwiseAbs().maxCoeff() < 1e-12) {
      result->solutions.pop_back();  // stretched or folded: one solution
    }
  }
  return absl::OkStatus();
}

}  // namespace ik_internal
}  // namespace kin
