// SPDX-License-Identifier: Apache-2.0
// File: kinematics/ik/fabrik.cc
//
// fabrik: Forward And Backward Reaching IK (Aristidou & Lasenby 2011; Aristidou et al. 2015 for
// trees with several end effectors). The nodes are the origins of the moving joints and one end
// point per position target, linked in a tree by the kinematic structure; segment lengths are the
// current distances between a node and its parent node (rigid for revolute and ball joints).
//   backward: end points are set on their targets; walking toward the base, each node is placed
//     on the line to its (already moved) child at the segment length; a node with several children
//     (a sub-base) takes the mean of the positions they ask for;
//   forward: from the anchored base nodes (fixed in the world) outward, each node is placed on
//     the line from its moved parent at the segment length.
// Rotations are then recovered into the configuration, base to tip: each joint turns, about its
// real axis (this is the hinge-plane constraint) and within its limits (clamping), so that the
// nodes below it best match their FABRIK positions (the same closed form as ccd; orientation
// targets add their frame-axis alignment terms). Positions after recovery always satisfy every
// joint constraint, so the chain cannot "snap"; deadlocks (no progress) end the attempt and
// SolveIk restarts from a random configuration. Free joints are not moved.

#include <algorithm>
#include <cmath>

#include "kinematics/ik/common.h"

namespace kin {
namespace ik_internal {
namespace {

// Current positions of every node from ws.world_T_frame.
void CurrentNodes(IkWorkspace& ws) {
  const int count = static_cast<int>(ws.node_parent.size());
  for (int k = 0; k < count; ++k) {
    if (ws.node_column[k] >= 0) {
      ws.node_now[k] = ws.world_T_frame[ws.columns[ws.node_column[k]].frame].translation;
    } else {
      const Task& task = ws.tasks[ws.node_task[k]];
      const Pose& pose = ws.world_T_frame[task.frame];
      ws.node_now[k] = pose.rotation * task.point + pose.translation;
    }
  }
}

}  // namespace

void PrepareFabrik(const Model& model, IkWorkspace& ws) {
  ws.node_column.clear();
  ws.node_task.clear();
  ws.node_parent.clear();
  ws.node_of_frame.assign(model.num_frames(), -1);
  for (int c = 0; c < ws.cols; ++c) {
    const Column& col = ws.columns[c];
    if (col.sub != 0 || col.type == JointType::kFree) continue;
    ws.node_of_frame[col.frame] = static_cast<int32_t>(ws.node_column.size());
    ws.node_column.push_back(c);
    ws.node_task.push_back(-1);
  }
  auto nearest = [&](int frame) {
    for (int g = frame; g > 0; g = model.parent[g]) {
      if (ws.node_of_frame[g] >= 0) return ws.node_of_frame[g];
    }
    return -1;
  };
  for (size_t i = 0; i < ws.node_column.size(); ++i) {
    ws.node_parent.push_back(nearest(model.parent[ws.columns[ws.node_column[i]].frame]));
  }
  for (size_t t = 0; t < ws.tasks.size(); ++t) {
    if (!ws.tasks[t].has_position) continue;
    ws.node_column.push_back(-1);
    ws.node_task.push_back(static_cast<int32_t>(t));
    ws.node_parent.push_back(nearest(ws.tasks[t].frame));
  }
  const int count = static_cast<int>(ws.node_parent.size());
  ws.desc.clear();
  ws.desc_begin.assign(count, 0);
  ws.desc_end.assign(count, 0);
  for (int j = 0; j < count; ++j) {
    ws.desc_begin[j] = static_cast<int32_t>(ws.desc.size());
    for (int k = j + 1; k < count; ++k) {
      for (int p = ws.node_parent[k]; p >= 0; p = ws.node_parent[p]) {
        if (p == j) {
          ws.desc.push_back(k);
          break;
        }
      }
    }
    ws.desc_end[j] = static_cast<int32_t>(ws.desc.size());
  }
  ws.node_length.assign(count, 0.0);
  ws.node_weight.assign(count, 0.0);
  ws.node_now.assign(count, Eigen::Vector3d::Zero());
  ws.node_backward.assign(count, Eigen::Vector3d::Zero());
  ws.node_forward.assign(count, Eigen::Vector3d::Zero());
  ws.node_sum.assign(count, Eigen::Vector3d::Zero());
}

namespace {

// Node positions and segment lengths at the current configuration (poses are current).
void MeasureNodes(IkWorkspace& ws) {
  const int count = static_cast<int>(ws.node_parent.size());
  CurrentNodes(ws);
  for (int k = 0; k < count; ++k) {
    const int p = ws.node_parent[k];
    ws.node_length[k] = p >= 0 ? (ws.node_now[k] - ws.node_now[p]).norm() : 0.0;
    ws.node_sum[k].setZero();
    ws.node_weight[k] = 0.0;
  }
}

// Backward reaching: end points on their targets, toward the base.
void ReachBackward(IkWorkspace& ws) {
  const int count = static_cast<int>(ws.node_parent.size());
  for (int k = count - 1; k >= 0; --k) {
    if (ws.node_task[k] >= 0) {
      ws.node_backward[k] = ws.tasks[ws.node_task[k]].position;
    } else if (ws.node_weight[k] > 0.0) {
      ws.node_backward[k] = ws.node_sum[k] / ws.node_weight[k];
    } else {
      ws.node_backward[k] = ws.node_now[k];
    }
    const int p = ws.node_parent[k];
    if (p < 0) continue;
    const Eigen::Vector3d dir = ws.node_now[p] - ws.node_backward[k];
    const double norm = dir.norm();
    const Eigen::Vector3d proposal =
        norm > 1e-12 ? Eigen::Vector3d(ws.node_backward[k] + (ws.node_length[k] / norm) * dir)
                     : Eigen::Vector3d(ws.node_backward[k] + (ws.node_now[p] - ws.node_now[k]));
    ws.node_sum[p] += proposal;
    ws.node_weight[p] += 1.0;
  }
}

// Forward reaching: from the anchored nodes outward.
void ReachForward(IkWorkspace& ws) {
  const int count = static_cast<int>(ws.node_parent.size());
  for (int k = 0; k < count; ++k) {
    const int p = ws.node_parent[k];
    if (p < 0) {
      ws.node_forward[k] = ws.node_now[k];
      continue;
    }
    const Eigen::Vector3d dir = ws.node_backward[k] - ws.node_forward[p];
    const double norm = dir.norm();
    ws.node_forward[k] =
        norm > 1e-12 ? Eigen::Vector3d(ws.node_forward[p] + (ws.node_length[k] / norm) * dir)
                     : Eigen::Vector3d(ws.node_forward[p] + (ws.node_now[k] - ws.node_now[p]));
  }
}

// Recovery of the joint values, base to tip: each joint turns (or slides) about its own axis so
// that the nodes below it best match their FABRIK positions.
void RecoverJoints(const Model& model, IkWorkspace& ws, const Settings& settings) {
  const int count = static_cast<int>(ws.node_parent.size());
  for (int j = 0; j < count; ++j) {
    const int c = ws.node_column[j];
    if (c < 0) continue;
    const Column& col = ws.columns[c];
    ChainFk(model, ws, ws.q);
    CurrentNodes(ws);
    const Pose& pose = ws.world_T_frame[col.frame];
    const Eigen::Vector3d& o = pose.translation;
    if (col.type == JointType::kRevolute) {
      const Eigen::Vector3d a = pose.rotation * model.axis[col.frame];
      double sa = 0.0;
      double sb = 0.0;
      for (int32_t d = ws.desc_begin[j]; d < ws.desc_end[j]; ++d) {
        const int k = ws.desc[d];
        AccumulateAlignment(a, ws.node_forward[k] - o, ws.node_now[k] - o, 1.0, &sa, &sb);
      }
      for (const Task& task : ws.tasks) {
        if (!task.has_orientation || !TaskMovedBy(ws, task, col.frame)) continue;
        AccumulateOrientation(a, task, ws.world_T_frame[task.frame].rotation, &sa, &sb);
      }
      TurnToOptimum(ws, c, sa, sb, settings.respect_limits, ws.q);
    } else if (col.type == JointType::kPrismatic) {
      const Eigen::Vector3d a = pose.rotation * model.axis[col.frame];
      double num = 0.0;
      int n = 0;
      for (int32_t d = ws.desc_begin[j]; d < ws.desc_end[j]; ++d) {
        const int k = ws.desc[d];
        num += a.dot(ws.node_forward[k] - ws.node_now[k]);
        ++n;
      }
      if (n > 0) AddToScalar(ws, c, num / n, settings.respect_limits, ws.q);
    } else if (col.type == JointType::kBall) {
      // Shortest arc for the farthest descendant.
      double best = 0.0;
      int pick = -1;
      for (int32_t d = ws.desc_begin[j]; d < ws.desc_end[j]; ++d) {
        const double len = (ws.node_now[ws.desc[d]] - o).norm();
        if (len > best) {
          best = len;
          pick = ws.desc[d];
        }
      }
      if (pick < 0 || best < 1e-12) continue;
      const Eigen::Vector3d u = ws.node_forward[pick] - o;
      if (u.norm() < 1e-12) continue;
      const Eigen::Matrix3d rotation =
          Eigen::Quaterniond::FromTwoVectors(ws.node_now[pick] - o, u).toRotationMatrix();
      RotateBall(model, ws, c, rotation, pose.rotation, settings.respect_limits, ws.q);
    }
  }
}

}  // namespace

AttemptStop RunFabrik(const Model& model, IkWorkspace& ws, const Settings& settings,
                      Budget& budget) {
  AttemptLoop loop(settings, budget, /*window=*/32, /*decrease=*/0.95);
  if (!loop.Start(model, ws)) return loop.stop();
  while (loop.Next()) {
    MeasureNodes(ws);
    ReachBackward(ws);
    ReachForward(ws);
    RecoverJoints(model, ws, settings);
    if (!loop.EvaluateAndEnd(model, ws)) return loop.stop();
  }
  return loop.stop();
}

}  // namespace ik_internal
}  // namespace kin
