// SPDX-License-Identifier: Apache-2.0
// File: kinematics/ik/ccd.cc
//
// ccd: cyclic coordinate descent (Luenberger 1989, Wang & Chen 1991). One iteration sweeps the
// moving joints from the tip to the base; each is set to the analytic optimum of the weighted
// cost of the targets it moves, the other joints frozen:
//   revolute: the rotation theta about the world axis a through the joint origin o maximizing
//     sum w_p (T - o) . R(theta) (p - o) + sum w_o sum_k r*_k . R(theta) r_k
//     (r_k, r*_k the current and target frame axes), i.e. theta = atan2(B, A) with
//     A = sum w (u . v - (u . a)(v . a)), B = sum w u . (a x v);
//   prismatic: the displacement along a minimizing sum w_p |p + d a - T|^2;
//   ball: the shortest-arc rotation taking (p - o) to (T - o) for the first position target (or
//     the whole rotation error for an orientation-only target), then clamped to its limits.
// Scalar joints are clamped to their limits. Free joints are not moved by ccd (lock them or use a
// Jacobian method).

#include <algorithm>
#include <cmath>

#include "kinematics/ik/common.h"

namespace kin {
namespace ik_internal {
namespace {

void UpdatePoints(IkWorkspace& ws) {
  for (Task& task : ws.tasks) {
    const Pose& pose = ws.world_T_frame[task.frame];
    task.point_world.noalias() = pose.rotation * task.point;
    task.point_world += pose.translation;
  }
}

}  // namespace

AttemptStop RunCcd(const Model& model, IkWorkspace& ws, const Settings& settings, Budget& budget) {
  AttemptLoop loop(settings, budget, /*window=*/32, /*decrease=*/0.95);
  if (!loop.Start(model, ws)) return loop.stop();
  while (loop.Next()) {
    for (int c = ws.cols - 1; c >= 0; --c) {
      const Column& col = ws.columns[c];
      if (col.sub != 0 || col.type == JointType::kFree) continue;
      ChainFk(model, ws, ws.q);
      UpdatePoints(ws);
      const Pose& pose = ws.world_T_frame[col.frame];
      const Eigen::Vector3d& o = pose.translation;
      if (col.type == JointType::kRevolute) {
        const Eigen::Vector3d a = pose.rotation * model.axis[col.frame];
        double sa = 0.0;
        double sb = 0.0;
        for (const Task& task : ws.tasks) {
          if (!TaskMovedBy(ws, task, col.frame)) continue;
          if (task.has_position) {
            AccumulateAlignment(a, task.position - o, task.point_world - o,
                                task.sqrt_wp * task.sqrt_wp, &sa, &sb);
          }
          if (task.has_orientation) {
            AccumulateOrientation(a, task, ws.world_T_frame[task.frame].rotation, &sa, &sb);
          }
        }
        TurnToOptimum(ws, c, sa, sb, settings.respect_limits, ws.q);
      } else if (col.type == JointType::kPrismatic) {
        const Eigen::Vector3d a = pose.rotation * model.axis[col.frame];
        double num = 0.0;
        double den = 0.0;
        for (const Task& task : ws.tasks) {
          if (!task.has_position || !TaskMovedBy(ws, task, col.frame)) continue;
          const double w = task.sqrt_wp * task.sqrt_wp;
          num += w * a.dot(task.position - task.point_world);
          den += w;
        }
        if (den > 0.0) AddToScalar(ws, c, num / den, settings.respect_limits, ws.q);
      } else if (col.type == JointType::kBall) {
        for (const Task& task : ws.tasks) {
          if (!TaskMovedBy(ws, task, col.frame)) continue;
          Eigen::Matrix3d rotation;
          if (task.has_position) {
            const Eigen::Vector3d v = task.point_world - o;
            const Eigen::Vector3d u = task.position - o;
            if (v.norm() < 1e-12 || u.norm() < 1e-12) continue;
            rotation = Eigen::Quaterniond::FromTwoVectors(v, u).toRotationMatrix();
          } else {
            rotation = task.rotation * ws.world_T_frame[task.frame].rotation.transpose();
          }
          RotateBall(model, ws, c, rotation, pose.rotation, settings.respect_limits, ws.q);
          break;
        }
      }
    }
    if (!loop.EvaluateAndEnd(model, ws)) return loop.stop();
  }
  return loop.stop();
}

}  // namespace ik_internal
}  // namespace kin
