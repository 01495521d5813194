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

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "kinematics/ik/common.h"
#include "kinematics/rotation.h"

namespace kin {
namespace ik_internal {
namespace {

// Value equal to `value` modulo 2 pi that is within [lower, upper] and nearest to `seed`
// (nearest to seed when unbounded). False when no such value exists.
bool FitAngle(double value, double seed, double lower, double upper, double* out) {
  // Nearest to the seed first.
  double best = value + 2.0 * kPi * std::round((seed - value) / (2.0 * kPi));
  if (best >= lower && best <= upper) {
    *out = best;
    return true;
  }
  double chosen = std::numeric_limits<double>::quiet_NaN();
  double distance = std::numeric_limits<double>::infinity();
  for (int k = -3; k <= 3; ++k) {
    const double v = best + 2.0 * kPi * k;
    if (v >= lower && v <= upper && std::abs(v - seed) < distance) {
      distance = std::abs(v - seed);
      chosen = v;
    }
  }
  if (std::isnan(chosen)) {
    *out = std::min(std::max(best, lower), upper);
    return false;
  }
  *out = chosen;
  return true;
}

}  // namespace

absl::Status Analytic2Link(const Model& model, IkWorkspace& ws, const Settings& settings,
                           IkResult* result) {
  const auto shape_error = [&](const std::string& why) {
    return absl::InvalidArgumentError(absl::StrCat(
        "method analytic_2link needs one position target moved by exactly two parallel revolute "
        "joints: ", why));
  };
  if (ws.tasks.size() != 1) {
    return shape_error(absl::StrCat("targets has ", ws.tasks.size(), " entries"));
  }
  const Task& task = ws.tasks[0];
  if (!task.has_position) return shape_error("targets[0].position is not set");
  const int path_size = task.path_end - task.path_begin;
  if (ws.cols != 2 || path_size != 2) {
    return shape_error(absl::StrCat(ws.cols, " moving degrees of freedom move frame '",
                                    model.frame_names[task.frame], "'"));
  }
  const PathEntry& e2 = ws.path[task.path_begin];      // elbow (nearer the tip)
  const PathEntry& e1 = ws.path[task.path_begin + 1];  // shoulder
  for (const PathEntry* e : {&e1, &e2}) {
    if (model.joint_type[e->frame] != JointType::kRevolute || model.mimic_leader[e->frame] >= 0) {
      return shape_error(absl::StrCat("joint '", model.joint_names[e->frame],
                                      "' is not an independent revolute joint"));
    }
  }
  ChainFk(model, ws, ws.q);
  const Pose& pose1 = ws.world_T_frame[e1.frame];
  const Pose& pose2 = ws.world_T_frame[e2.frame];
  const Pose& tip = ws.world_T_frame[task.frame];
  const Eigen::Vector3d a = pose1.rotation * model.axis[e1.frame];
  const Eigen::Vector3d a2 = pose2.rotation * model.axis[e2.frame];
  if (a.cross(a2).norm() > 1e-9) return shape_error("the two joint axes are not parallel");
  const double s2 = a.dot(a2) > 0.0 ? 1.0 : -1.0;
  const Eigen::Vector3d o1 = pose1.translation;
  const Eigen::Vector3d p = tip.rotation * task.point + tip.translation;
  const auto perp = [&](const Eigen::Vector3d& x) -> Eigen::Vector3d {
    return x - a * a.dot(x);
  };
  const Eigen::Vector3d v1 = perp(pose2.translation - o1);
  const Eigen::Vector3d v2 = perp(p - pose2.translation);
  const double l1 = v1.norm();
  const double l2 = v2.norm();
  if (l1 < 1e-12 || l2 < 1e-12) {
    return shape_error("a link has zero length in the plane of the joints");
  }
  const Eigen::Vector3d u = v1 / l1;
  const Eigen::Vector3d w = a.cross(u);
  const Eigen::Vector3d target = task.position - o1;
  const double px = u.dot(target);
  const double py = w.dot(target);
  const double phi = std::atan2(a.dot(v1.cross(v2)), v1.dot(v2));  // current elbow angle

  const double r2 = px * px + py * py;
  const double r = std::sqrt(r2);
  bool reachable = true;
  double theta2_abs;  // |theta2|
  const double theta1_base = std::atan2(py, px);
  if (r > l1 + l2) {
    reachable = false;
    theta2_abs = 0.0;  // stretched toward the target
  } else if (r < std::abs(l1 - l2)) {
    reachable = false;
    theta2_abs = kPi;  // folded toward the target
  } else {
    double c = (l1 * l1 + l2 * l2 - r2) / (2.0 * l1 * l2);
    c = std::min(1.0, std::max(-1.0, c));
    theta2_abs = kPi - std::acos(c);
  }
  // Height along the axis cannot change.
  if (std::abs(a.dot(target) - a.dot(p - o1)) > settings.position_tolerance) reachable = false;

  const Column& c1 = ws.columns[e1.column];
  const Column& c2 = ws.columns[e2.column];
  const double q1 = ws.q[c1.q];
  const double q2 = ws.q[c2.q];
  Eigen::VectorXd candidates[2] = {ws.q, ws.q};
  bool feasible[2];
  double distance[2];
  for (int b = 0; b < 2; ++b) {
    const double theta2 = b == 0 ? theta2_abs : -theta2_abs;
    const double theta1 =
        theta1_base - std::atan2(l2 * std::sin(theta2), l1 + l2 * std::cos(theta2));
    double v1_new;
    double v2_new;
    const bool f1 = FitAngle(q1 + theta1, q1, settings.respect_limits ? c1.lower : -INFINITY,
                             settings.respect_limits ? c1.upper : INFINITY, &v1_new);
    const bool f2 = FitAngle(q2 + s2 * (theta2 - phi), q2,
                             settings.respect_limits ? c2.lower : -INFINITY,
                             settings.respect_limits ? c2.upper : INFINITY, &v2_new);
    candidates[b][c1.q] = v1_new;
    candidates[b][c2.q] = v2_new;
    feasible[b] = f1 && f2;
    distance[b] = (v1_new - q1) * (v1_new - q1) + (v2_new - q2) * (v2_new - q2);
  }
  int pick = 0;
  if (feasible[1] != feasible[0]) {
    pick = feasible[1] ? 1 : 0;
  } else if (distance[1] < distance[0]) {
    pick = 1;
  }
  result->q = candidates[pick];
  result->branches.clear();
  result->branches.push_back(candidates[pick]);
  result->branches.push_back(candidates[1 - pick]);
  result->iterations = 0;
  result->restarts = 0;
  result->stop_reason =
      reachable && feasible[pick] ? StopReason::kConverged : StopReason::kUnreachable;
  return absl::OkStatus();
}

}  // namespace ik_internal
}  // namespace kin
