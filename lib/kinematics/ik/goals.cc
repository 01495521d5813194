// SPDX-License-Identifier: Apache-2.0
// File: kinematics/ik/goals.cc
//
// General goals: a tool pose fixed in a frame, reaching a target given in another frame that
// may move with q, with per-axis bounds, an orientation cone or an aiming (look-at) constraint.
// The error functions f (residual rows are -f, the Jacobian rows df/dq) and their exact
// derivatives:
//
//   position   d = R_t^T (p_tool - p_t)        (offset from the target, target axes)
//              dd = R_t^T (v_tool - v_t + (p_tool - p_t) x w_ref)
//   rotation   r = log(R_t^T R_tool)            (rotation from the target, target axes)
//              dr = Jl^-1(r) R_t^T (w_tool - w_ref)
//   bounds     per component: the distance outside [lower, upper] (0 inside, no row when both
//              bounds are infinite); its derivative is the component's, or 0 inside the box
//   cone       theta - max_angle when positive, theta = angle(u, v), u = R_tool a, v = R_ref d:
//              dtheta = n . (w_ref - w_tool), n = (u x v) / |u x v|
//   look-at    u - v, u = R_tool a, v = (P - p_tool) / |P - p_tool|, P fixed in the reference:
//              d(u - v) = w_tool x u - (I - v v^T) (v_P - v_tool) / |P - p_tool|
//
// where R_t, p_t is the target frame (reference frame times the target's position and
// orientation), v_x the velocity of a point and w_x the angular velocity of a frame, all in world
// axes. tests/ik/ik_goals_test.cc checks each against finite differences.

#include <cmath>

#include "kinematics/ik/common.h"
#include "kinematics/jacobian_kernel.h"
#include "kinematics/rotation.h"

namespace kin {
namespace ik_internal {
namespace {

// Distance of x outside [lo, hi] (signed: positive above, negative below, 0 inside).
double Violation(double x, double lo, double hi) {
  if (x > hi) return x - hi;
  if (x < lo) return x - lo;
  return 0.0;
}

// Rows of bounded components: residual -sqrt_w * violation; bit i of `active` set when
// component i has a non-zero derivative (outside the box, or a box of zero width).
double BoundedRows(const Eigen::Vector3d& x, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                   uint8_t axes, double sqrt_w, double* error, int* row, uint8_t* active) {
  double sq = 0.0;
  *active = 0;
  for (int i = 0; i < 3; ++i) {
    if (!(axes & (1u << i))) continue;
    const double v = Violation(x[i], lo[i], hi[i]);
    if (v != 0.0 || lo[i] == hi[i]) *active |= static_cast<uint8_t>(1u << i);
    error[(*row)++] = -sqrt_w * v;
    sq += v * v;
  }
  return std::sqrt(sq);
}

// Inverse of the left Jacobian of SO(3) at rotation vector r: d log(exp([phi]) R) / d phi.
Eigen::Matrix3d InverseLeftJacobian(const Eigen::Vector3d& r) {
  const double theta = r.norm();
  Eigen::Matrix3d k;
  k << 0.0, -r.z(), r.y(), r.z(), 0.0, -r.x(), -r.y(), r.x(), 0.0;
  double c;
  if (theta < 1e-4) {
    c = 1.0 / 12.0 + theta * theta / 720.0;
  } else if (theta > kPi - 1e-3) {
    c = 0.0;  // near pi the logarithm itself is ambiguous; keep the first-order part
  } else {
    c = 1.0 / (theta * theta) - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  }
  return Eigen::Matrix3d::Identity() - 0.5 * k + c * k * k;
}

// A unit vector perpendicular to u (unit).
Eigen::Vector3d AnyPerpendicular(const Eigen::Vector3d& u) {
  const Eigen::Vector3d other =
      std::abs(u.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return u.cross(other).normalized();
}

double Angle(const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
  return std::atan2(u.cross(v).norm(), u.dot(v));
}

// Adds to `jac` (6 x cols) the spatial Jacobian (linear at `point`, angular) of the frames on
// ws.path[begin, end).
void SpatialJacobian(const Model& model, const IkWorkspace& ws, int32_t begin, int32_t end,
                     const Eigen::Vector3d& point, Eigen::MatrixXd& jac) {
  const FkStep* steps = model.fk_steps.data();
  for (int32_t k = begin; k < end; ++k) {
    const PathEntry& entry = ws.path[k];
    const FkStep& st = steps[entry.frame];
    const double m = entry.multiplier;
    internal::JointJacobianColumns(
        st, ws.world_T_frame[entry.frame], ws.world_T_frame[st.parent], point,
        [&](int i, const Eigen::Vector3d& lin, const Eigen::Vector3d& ang) {
          jac.block<3, 1>(0, entry.column + i) += m * lin;
          jac.block<3, 1>(3, entry.column + i) += m * ang;
        });
  }
}

}  // namespace

bool EvaluateGeneralTask(const IkWorkspace& ws, const Settings& settings, Task& task,
                         double* error) {
  const Pose& frame = ws.world_T_frame[task.frame];
  const Pose& ref = ws.world_T_frame[task.ref];
  task.point_world.noalias() = frame.rotation * task.point;
  task.point_world += frame.translation;
  task.tool_world.noalias() = frame.rotation * task.tool_rotation;
  task.target_world.noalias() = ref.rotation * task.rotation;
  task.target_point.noalias() = ref.rotation * task.position;
  task.target_point += ref.translation;
  int row = task.row;
  task.position_error = 0.0;
  task.orientation_error = 0.0;
  if (task.has_position) {
    task.offset = task.point_world - task.target_point;
    const Eigen::Vector3d d = task.target_world.transpose() * task.offset;
    task.position_error =
        BoundedRows(d, task.position_lower, task.position_upper, task.position_axes, task.sqrt_wp,
                    error, &row, &task.position_active);
  }
  if (task.has_orientation) {
    const Eigen::Matrix3d e = task.target_world.transpose() * task.tool_world;
    task.rotation_vector = RotationLog(e);
    task.orientation_error =
        BoundedRows(task.rotation_vector, task.orientation_lower, task.orientation_upper,
                    task.orientation_axes, task.sqrt_wo, error, &row, &task.orientation_active);
  }
  if (task.has_cone) {
    const Eigen::Vector3d u = task.tool_world * task.cone_axis;
    const Eigen::Vector3d v = ref.rotation * task.cone_direction;
    const Eigen::Vector3d c = u.cross(v);
    const double s = c.norm();
    const double excess = std::max(0.0, std::atan2(s, u.dot(v)) - task.cone_angle);
    task.cone_active = excess > 0.0;
    task.cone_normal = s > 1e-12 ? Eigen::Vector3d(c / s) : AnyPerpendicular(u);
    error[row++] = -task.sqrt_wo * excess;
    task.orientation_error = std::max(task.orientation_error, excess);
  }
  if (task.has_look_at) {
    task.look_u = task.tool_world * task.look_axis;
    task.look_target.noalias() = ref.rotation * task.look_point;
    task.look_target += ref.translation;
    const Eigen::Vector3d r = task.look_target - task.point_world;
    task.look_distance = r.norm();
    // A point at the tool's origin gives no direction: nothing to aim at.
    task.look_v =
        task.look_distance > 1e-12 ? Eigen::Vector3d(r / task.look_distance) : task.look_u;
    for (int i = 0; i < 3; ++i) error[row++] = task.sqrt_wo * (task.look_v[i] - task.look_u[i]);
    task.orientation_error = std::max(task.orientation_error, Angle(task.look_u, task.look_v));
  }
  return task.position_error <= settings.position_tolerance &&
         task.orientation_error <= settings.orientation_tolerance;
}

void GeneralTaskRows(const Model& model, IkWorkspace& ws, const Task& task, Eigen::MatrixXd& jac) {
  Eigen::MatrixXd& jt = ws.tool_jacobian;
  Eigen::MatrixXd& jr = ws.ref_jacobian;
  jt.setZero();
  jr.setZero();
  SpatialJacobian(model, ws, task.path_begin, task.path_end, task.point_world, jt);
  const Eigen::Vector3d& origin = ws.world_T_frame[task.ref].translation;
  SpatialJacobian(model, ws, task.ref_path_begin, task.ref_path_end, origin, jr);
  int row = task.row;
  if (task.has_position) {
    const Eigen::Vector3d lever = task.target_point - origin;
    const Eigen::Matrix3d rt = task.target_world.transpose();
    for (int c = 0; c < ws.cols; ++c) {
      const Eigen::Vector3d w_ref = jr.block<3, 1>(3, c);
      const Eigen::Vector3d v_target = jr.block<3, 1>(0, c) + w_ref.cross(lever);
      const Eigen::Vector3d dd = rt * (jt.block<3, 1>(0, c) - v_target + task.offset.cross(w_ref));
      int r = row;
      for (int i = 0; i < 3; ++i) {
        if (!(task.position_axes & (1u << i))) continue;
        jac(r++, c) = (task.position_active & (1u << i)) ? task.sqrt_wp * dd[i] : 0.0;
      }
    }
    row += __builtin_popcount(task.position_axes);
  }
  if (task.has_orientation) {
    const Eigen::Matrix3d map =
        InverseLeftJacobian(task.rotation_vector) * task.target_world.transpose();
    for (int c = 0; c < ws.cols; ++c) {
      const Eigen::Vector3d dr = map * (jt.block<3, 1>(3, c) - jr.block<3, 1>(3, c));
      int r = row;
      for (int i = 0; i < 3; ++i) {
        if (!(task.orientation_axes & (1u << i))) continue;
        jac(r++, c) = (task.orientation_active & (1u << i)) ? task.sqrt_wo * dr[i] : 0.0;
      }
    }
    row += __builtin_popcount(task.orientation_axes);
  }
  if (task.has_cone) {
    for (int c = 0; c < ws.cols; ++c) {
      const double dtheta = task.cone_normal.dot(jr.block<3, 1>(3, c) - jt.block<3, 1>(3, c));
      jac(row, c) = task.cone_active ? task.sqrt_wo * dtheta : 0.0;
    }
    ++row;
  }
  if (task.has_look_at) {
    const Eigen::Vector3d lever = task.look_target - origin;
    const bool aimed = task.look_distance > 1e-12;
    const Eigen::Matrix3d project =
        aimed ? Eigen::Matrix3d(
                    (Eigen::Matrix3d::Identity() - task.look_v * task.look_v.transpose()) /
                    task.look_distance)
              : Eigen::Matrix3d::Zero();
    for (int c = 0; c < ws.cols; ++c) {
      const Eigen::Vector3d v_point =
          jr.block<3, 1>(0, c) + Eigen::Vector3d(jr.block<3, 1>(3, c)).cross(lever);
      const Eigen::Vector3d d = Eigen::Vector3d(jt.block<3, 1>(3, c)).cross(task.look_u) -
                                project * (v_point - jt.block<3, 1>(0, c));
      jac.block<3, 1>(row, c) = task.sqrt_wo * d;
    }
  }
}

}  // namespace ik_internal
}  // namespace kin
