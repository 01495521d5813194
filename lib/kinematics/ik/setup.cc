// SPDX-License-Identifier: Apache-2.0
// File: kinematics/ik/setup.cc
//
// SolveIk's problem set-up: which joints may move (chain, active and locked joints), the tasks
// (one per target, ordered by priority level, with their reference frames and goals), the
// frames whose poses they depend on, the moving columns, each task's joint paths and the
// buffers, all validated with errors naming the request field.

#include <algorithm>
#include <cmath>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "kinematics/ik/common.h"
#include "kinematics/rotation.h"
#include "kinematics/text.h"

namespace kin {
namespace ik_internal {
namespace {

std::string Vec(const Eigen::Vector3d& v) {
  return absl::StrFormat("(%g, %g, %g)", v.x(), v.y(), v.z());
}

// A frame of the model; "world" names the root whatever it is called. `field` names the
// request field in the error.
absl::StatusOr<int> FindFrameField(const Model& model, const std::string& name,
                                   const std::string& field) {
  absl::StatusOr<FrameIndex> f = model.FindFrame(name);
  if (!f.ok()) return absl::NotFoundError(absl::StrCat(field, ": unknown frame ", Echo(name)));
  return f->value;
}

// The joint `name` (as locked_joints names them) for field `field`: its frame, a moving,
// non-mimic joint.
absl::StatusOr<int> FindMovingJoint(const Model& model, const std::string& name,
                                    const std::string& field) {
  absl::StatusOr<FrameIndex> f = model.FindJoint(name);
  if (!f.ok()) return absl::NotFoundError(absl::StrCat(field, ": unknown joint ", Echo(name)));
  const int fi = f->value;
  if (model.joint_type[fi] == JointType::kFixed || model.idx_v[fi] < 0) {
    return absl::InvalidArgumentError(absl::StrCat(field, ": joint '", name, "' is fixed"));
  }
  if (model.mimic_leader[fi] >= 0) {
    return absl::InvalidArgumentError(absl::StrCat(field, ": joint '", name,
                                                   "' is a mimic; name its leader '",
                                                   model.joint_names[model.mimic_leader[fi]], "'"));
  }
  return fi;
}

void MarkJoint(const Model& model, int frame, char value, std::vector<char>& mask) {
  for (int k = 0; k < JointNv(model.joint_type[frame]); ++k) mask[model.idx_v[frame] + k] = value;
}

bool IsAncestor(const Model& model, int ancestor, int frame) {
  for (int g = frame; g >= 0; g = model.parent[g]) {
    if (g == ancestor) return true;
  }
  return false;
}

// ws.allowed_v from the chain (base, tips) and active_joints; `base` out: the chain's base
// frame (-1 when no chain is set).
absl::Status ResolveChain(const Model& model, IkWorkspace& ws, const IkRequest& request,
                          int* base) {
  ws.allowed_v.assign(model.nv, 1);
  *base = -1;
  if (request.base.empty() && request.tips.empty()) return absl::OkStatus();
  int b = 0;
  if (!request.base.empty()) {
    absl::StatusOr<int> f = FindFrameField(model, request.base, "base");
    if (!f.ok()) return f.status();
    b = *f;
  }
  std::vector<int> tips;
  std::vector<std::string> tip_fields;
  for (size_t i = 0; i < request.tips.size(); ++i) {
    const std::string field = absl::StrCat("tips[", i, "]");
    absl::StatusOr<int> f = FindFrameField(model, request.tips[i], field);
    if (!f.ok()) return f.status();
    tips.push_back(*f);
    tip_fields.push_back(field);
  }
  if (tips.empty()) {  // the targets' frames
    for (size_t i = 0; i < request.targets.size(); ++i) {
      const std::string field = absl::StrCat("targets[", i, "].frame");
      absl::StatusOr<int> f = FindFrameField(model, request.targets[i].frame, field);
      if (!f.ok()) return f.status();
      tips.push_back(*f);
      tip_fields.push_back(absl::StrCat(field, " (a tip of the chain: tips is empty)"));
    }
  }
  ws.allowed_v.assign(model.nv, 0);
  for (size_t i = 0; i < tips.size(); ++i) {
    if (!IsAncestor(model, b, tips[i])) {
      return absl::InvalidArgumentError(absl::StrCat(
          tip_fields[i], ": frame '", model.frame_names[tips[i]], "' is not below base '",
          model.frame_names[b], "' (the base must be an ancestor of every tip)"));
    }
    for (int g = tips[i]; g != b; g = model.parent[g]) {
      if (model.idx_v[g] < 0 || model.joint_type[g] == JointType::kFixed) continue;
      const int leader = model.mimic_leader[g] >= 0 ? model.mimic_leader[g] : g;
      MarkJoint(model, leader, 1, ws.allowed_v);
    }
  }
  *base = b;
  return absl::OkStatus();
}

// ws.locked_v: every tangent entry that may not move (not allowed, not active, or locked).
absl::Status ResolveJoints(const Model& model, IkWorkspace& ws, const IkRequest& request) {
  if (!request.active_joints.empty()) {
    std::vector<char> active(model.nv, 0);
    for (size_t i = 0; i < request.active_joints.size(); ++i) {
      absl::StatusOr<int> f =
          FindMovingJoint(model, request.active_joints[i], absl::StrCat("active_joints[", i, "]"));
      if (!f.ok()) return f.status();
      MarkJoint(model, *f, 1, active);
    }
    for (int v = 0; v < model.nv; ++v) ws.allowed_v[v] = ws.allowed_v[v] && active[v];
  }
  ws.locked_v.assign(model.nv, 0);
  for (int v = 0; v < model.nv; ++v) ws.locked_v[v] = !ws.allowed_v[v];
  for (size_t i = 0; i < request.locked_joints.size(); ++i) {
    absl::StatusOr<int> f =
        FindMovingJoint(model, request.locked_joints[i], absl::StrCat("locked_joints[", i, "]"));
    if (!f.ok()) return f.status();
    MarkJoint(model, *f, 1, ws.locked_v);
  }
  return absl::OkStatus();
}

// The position part of target `field` into `task` (rows 3 more when set).
absl::Status ResolvePosition(const IkTarget& target, const std::string& field, Task& task) {
  if (!target.position.has_value()) return absl::OkStatus();
  if (!target.position->allFinite()) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ".position = ", Vec(*target.position), " is not finite"));
  }
  if (!(target.position_weight > 0.0) || !std::isfinite(target.position_weight)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s.position_weight must be finite and > 0 when a position is set, got %g",
                        field, target.position_weight));
  }
  task.has_position = true;
  task.position = *target.position;
  task.sqrt_wp = std::sqrt(target.position_weight);
  return absl::OkStatus();
}

absl::Status CheckUnitQuaternion(const Eigen::Quaterniond& quat, const std::string& field) {
  const double norm = quat.coeffs().norm();
  if (!quat.coeffs().allFinite() || !IsUnitQuaternion(quat)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s = (w %g, x %g, y %g, z %g) is not a unit quaternion (norm %.9g; "
        "accepted within %g of 1, then normalized)",
        field, quat.w(), quat.x(), quat.y(), quat.z(), norm, kUnitQuaternionTolerance));
  }
  return absl::OkStatus();
}

// The orientation part of target `field` into `task`.
absl::Status ResolveOrientation(const IkTarget& target, const std::string& field, Task& task) {
  if (!target.orientation.has_value()) return absl::OkStatus();
  if (absl::Status s = CheckUnitQuaternion(*target.orientation, field + ".orientation"); !s.ok()) {
    return s;
  }
  if (!(target.orientation_weight > 0.0) || !std::isfinite(target.orientation_weight)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s.orientation_weight must be finite and > 0 when an orientation is set, got %g", field,
        target.orientation_weight));
  }
  task.has_orientation = true;
  task.rotation = target.orientation->normalized().toRotationMatrix();
  task.sqrt_wo = std::sqrt(target.orientation_weight);
  return absl::OkStatus();
}

// Bounds `field` into (lower, upper, axes): no NaN, lower <= upper, free axes (both infinite)
// cleared from `axes`.
absl::Status ResolveBounds(const AxisBounds& bounds, const std::string& field,
                           Eigen::Vector3d& lower, Eigen::Vector3d& upper, uint8_t& axes) {
  static const char* const kAxis[] = {"x", "y", "z"};
  axes = 0;
  for (int i = 0; i < 3; ++i) {
    const double lo = bounds.lower[i];
    const double hi = bounds.upper[i];
    if (std::isnan(lo) || std::isnan(hi) || !(lo <= hi) || lo == HUGE_VAL || hi == -HUGE_VAL) {
      return absl::InvalidArgumentError(
          absl::StrFormat("%s: axis %s has lower %g and upper %g (need lower <= upper, no NaN, "
                          "lower < +inf, upper > -inf)",
                          field, kAxis[i], lo, hi));
    }
    if (std::isfinite(lo) || std::isfinite(hi)) axes |= static_cast<uint8_t>(1u << i);
  }
  lower = bounds.lower;
  upper = bounds.upper;
  return absl::OkStatus();
}

absl::Status CheckAxis(const Eigen::Vector3d& v, const std::string& field) {
  const double norm = v.norm();
  if (!v.allFinite() || std::abs(norm - 1.0) > 1e-6) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s = %s is not a unit vector (norm %.9g)", field, Vec(v), norm));
  }
  return absl::OkStatus();
}

// Weight of cone / look-at rows: the orientation weight.
absl::Status CheckOrientationWeight(const IkTarget& target, const std::string& field) {
  if (!(target.orientation_weight > 0.0) || !std::isfinite(target.orientation_weight)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s.orientation_weight must be finite and > 0, got %g", field, target.orientation_weight));
  }
  return absl::OkStatus();
}

// Bounds, cone and look-at of target `field` into `task`.
absl::Status ResolveGoals(const IkTarget& target, const std::string& field, Task& task) {
  if (target.position_bounds.has_value()) {
    if (!target.position.has_value()) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ".position_bounds: needs a position (the box is around it)"));
    }
    if (absl::Status s =
            ResolveBounds(*target.position_bounds, field + ".position_bounds", task.position_lower,
                          task.position_upper, task.position_axes);
        !s.ok()) {
      return s;
    }
  }
  if (target.orientation_bounds.has_value()) {
    if (!target.orientation.has_value()) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ".orientation_bounds: needs an orientation (the box is around it)"));
    }
    if (absl::Status s =
            ResolveBounds(*target.orientation_bounds, field + ".orientation_bounds",
                          task.orientation_lower, task.orientation_upper, task.orientation_axes);
        !s.ok()) {
      return s;
    }
  }
  if (target.cone.has_value()) {
    const IkCone& cone = *target.cone;
    if (absl::Status s = CheckAxis(cone.axis, field + ".cone.axis"); !s.ok()) return s;
    if (absl::Status s = CheckAxis(cone.direction, field + ".cone.direction"); !s.ok()) return s;
    if (!(cone.max_angle > 0.0 && cone.max_angle <= kPi)) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s.cone.max_angle must be in (0, pi] radians, got %g", field, cone.max_angle));
    }
    if (absl::Status s = CheckOrientationWeight(target, field); !s.ok()) return s;
    task.has_cone = true;
    task.cone_axis = cone.axis.normalized();
    task.cone_direction = cone.direction.normalized();
    task.cone_angle = cone.max_angle;
    task.sqrt_wo = std::sqrt(target.orientation_weight);
  }
  if (target.look_at.has_value()) {
    const IkLookAt& look = *target.look_at;
    if (absl::Status s = CheckAxis(look.axis, field + ".look_at.axis"); !s.ok()) return s;
    if (!look.point.allFinite()) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ".look_at.point = ", Vec(look.point), " is not finite"));
    }
    if (absl::Status s = CheckOrientationWeight(target, field); !s.ok()) return s;
    task.has_look_at = true;
    task.look_axis = look.axis.normalized();
    task.look_point = look.point;
    task.sqrt_wo = std::sqrt(target.orientation_weight);
  }
  return absl::OkStatus();
}

int PopCount3(uint8_t bits) { return (bits & 1) + ((bits >> 1) & 1) + ((bits >> 2) & 1); }

// One Task for target i.
absl::Status ResolveTarget(const Model& model, const IkRequest& request, size_t i, int base,
                           Task& task) {
  const IkTarget& target = request.targets[i];
  const std::string field = absl::StrCat("targets[", i, "]");
  absl::StatusOr<int> f = FindFrameField(model, target.frame, field + ".frame");
  if (!f.ok()) return f.status();
  if (!target.position.has_value() && !target.orientation.has_value() && !target.cone.has_value() &&
      !target.look_at.has_value()) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": neither position nor orientation (nor a cone or look_at) is set"));
  }
  if (!target.point_in_frame.allFinite()) {
    return absl::InvalidArgumentError(absl::StrCat(field, ".point_in_frame is not finite"));
  }
  if (absl::Status s = CheckUnitQuaternion(target.tool_orientation, field + ".tool_orientation");
      !s.ok()) {
    return s;
  }
  if (target.priority < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ".priority must be >= 0, got ", target.priority));
  }
  task.frame = *f;
  task.index = static_cast<int32_t>(i);
  task.priority = target.priority;
  task.point = target.point_in_frame;
  task.ref = 0;
  if (!target.reference_frame.empty()) {
    absl::StatusOr<int> r =
        FindFrameField(model, target.reference_frame, field + ".reference_frame");
    if (!r.ok()) return r.status();
    task.ref = *r;
  } else if (base >= 0) {
    task.ref = base;
  }
  if (absl::Status s = ResolvePosition(target, field, task); !s.ok()) return s;
  if (absl::Status s = ResolveOrientation(target, field, task); !s.ok()) return s;
  if (absl::Status s = ResolveGoals(target, field, task); !s.ok()) return s;
  task.tool_rotation = target.tool_orientation.normalized().toRotationMatrix();
  const bool tool_rotated =
      !target.tool_orientation.normalized().isApprox(Eigen::Quaterniond::Identity(), 0.0);
  const bool goal_features = tool_rotated || target.position_bounds.has_value() ||
                             target.orientation_bounds.has_value() || task.has_cone ||
                             task.has_look_at;
  task.general = task.ref != 0 || goal_features;
  task.reference_only = task.general && !goal_features;
  task.num_rows = 0;
  if (task.has_position) task.num_rows += task.general ? PopCount3(task.position_axes) : 3;
  if (task.has_orientation) task.num_rows += task.general ? PopCount3(task.orientation_axes) : 3;
  if (task.has_cone) task.num_rows += 1;
  if (task.has_look_at) task.num_rows += 3;
  return absl::OkStatus();
}

// Tasks ordered by priority (stable), their rows within their level, ws.levels and ws.rows.
absl::Status ResolveTargets(const Model& model, IkWorkspace& ws, const IkRequest& request,
                            int base) {
  ws.tasks.clear();
  for (size_t i = 0; i < request.targets.size(); ++i) {
    Task task;
    if (absl::Status s = ResolveTarget(model, request, i, base, task); !s.ok()) return s;
    ws.tasks.push_back(task);
  }
  const auto by_priority = [](const Task& a, const Task& b) { return a.priority < b.priority; };
  // stable_sort takes a temporary buffer: only when the levels are not already in order (one
  // level, the common case, never is out of order), so plain solves do not allocate here.
  if (!std::is_sorted(ws.tasks.begin(), ws.tasks.end(), by_priority)) {
    std::stable_sort(ws.tasks.begin(), ws.tasks.end(), by_priority);
  }
  ws.levels.clear();
  for (int t = 0; t < static_cast<int>(ws.tasks.size()); ++t) {
    Task& task = ws.tasks[t];
    if (ws.levels.empty() || ws.levels.back().priority != task.priority) {
      // Each level costs dense decompositions per null-space iteration: a bounded number.
      if (ws.levels.size() == static_cast<size_t>(kMaxPriorityLevels)) {
        return absl::InvalidArgumentError(absl::StrCat(
            "targets[", task.index, "].priority: ", task.priority, " would be priority level ",
            kMaxPriorityLevels + 1, "; at most ", kMaxPriorityLevels, " distinct levels"));
      }
      Level level;
      level.priority = task.priority;
      level.task_begin = t;
      level.task_end = t;
      ws.levels.push_back(level);
    }
    Level& level = ws.levels.back();
    task.row = level.rows;
    level.rows += task.num_rows;
    level.task_end = t + 1;
  }
  ws.primary_tasks = ws.levels.front().task_end;
  ws.rows = ws.levels.front().rows;
  return absl::OkStatus();
}

// Joint weights into ws.column_scale (after BuildColumns).
absl::Status ResolveWeights(const Model& model, IkWorkspace& ws, const IkRequest& request) {
  ws.weighted = !request.joint_weights.empty();
  if (!ws.weighted) return absl::OkStatus();
  std::vector<double> weight_v(model.nv, 1.0);
  for (size_t i = 0; i < request.joint_weights.size(); ++i) {
    const IkJointWeight& jw = request.joint_weights[i];
    const std::string field = absl::StrCat("joint_weights[", i, "]");
    absl::StatusOr<int> f = FindMovingJoint(model, jw.joint, field + ".joint");
    if (!f.ok()) return f.status();
    if (!(jw.weight > 0.0) || !std::isfinite(jw.weight)) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s.weight must be finite and > 0 (joint '%s'), got %g", field, jw.joint, jw.weight));
    }
    for (int k = 0; k < JointNv(model.joint_type[*f]); ++k) {
      weight_v[model.idx_v[*f] + k] = jw.weight;
    }
  }
  ws.column_scale.resize(std::max(ws.cols, 1));
  ws.column_scale.setOnes();
  for (int c = 0; c < ws.cols; ++c) ws.column_scale[c] = 1.0 / std::sqrt(weight_v[ws.columns[c].v]);
  return absl::OkStatus();
}

// Frames the tasks depend on (ancestors of their frames and reference frames) into ws.frames,
// model order.
void SelectFrames(const Model& model, IkWorkspace& ws) {
  const int nf = model.num_frames();
  ws.needed_frame.assign(nf, 0);
  std::vector<char>& needed = ws.needed_frame;
  needed[0] = 1;
  for (const Task& task : ws.tasks) {
    for (int g = task.frame; g > 0 && !needed[g]; g = model.parent[g]) needed[g] = 1;
    for (int g = task.ref; g > 0 && !needed[g]; g = model.parent[g]) needed[g] = 1;
  }
  ws.frames.clear();
  for (int g = 0; g < nf; ++g) {
    if (needed[g]) ws.frames.push_back(g);
  }
}

// Columns: moving degrees of freedom of joints that move some task (and leaders of mimics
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

// Appends the moving joints from `frame` up to the root to ws.path.
void AppendPath(const Model& model, IkWorkspace& ws, int frame) {
  for (int g = frame; g > 0; g = model.parent[g]) {
    if (model.idx_v[g] < 0 || model.joint_type[g] == JointType::kFixed) continue;
    const int c = ws.column_of_v[model.idx_v[g]];
    if (c < 0) continue;
    PathEntry entry;
    entry.frame = g;
    entry.column = c;
    entry.multiplier = model.mimic_leader[g] >= 0 ? model.mimic_multiplier[g] : 1.0;
    ws.path.push_back(entry);
  }
}

// Paths (tip to root) of each task's frame and reference frame over moving joints.
void BuildPaths(const Model& model, IkWorkspace& ws) {
  ws.path.clear();
  for (Task& task : ws.tasks) {
    task.path_begin = static_cast<int32_t>(ws.path.size());
    AppendPath(model, ws, task.frame);
    task.path_end = static_cast<int32_t>(ws.path.size());
    task.ref_path_begin = task.path_end;
    if (task.general) AppendPath(model, ws, task.ref);
    task.ref_path_end = static_cast<int32_t>(ws.path.size());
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
  bool general = false;
  for (const Task& task : ws.tasks) general = general || task.general;
  if (general && ws.tool_jacobian.cols() != n) {
    ws.tool_jacobian.resize(6, n);
    ws.ref_jacobian.resize(6, n);
  }
}

}  // namespace

absl::Status SetUp(const Model& model, IkWorkspace& ws, const IkRequest& request) {
  int base = -1;
  if (absl::Status s = ResolveChain(model, ws, request, &base); !s.ok()) return s;
  if (absl::Status s = ResolveJoints(model, ws, request); !s.ok()) return s;
  if (absl::Status s = ResolveTargets(model, ws, request, base); !s.ok()) return s;
  SelectFrames(model, ws);
  BuildColumns(model, ws);
  BuildPaths(model, ws);
  SizeBuffers(ws);
  if (absl::Status s = ResolveWeights(model, ws, request); !s.ok()) return s;
  return absl::OkStatus();
}

void FoldFixedReferences(const Model& model, IkWorkspace& ws) {
  bool any = false;
  for (const Task& task : ws.tasks) {
    any = any || (task.reference_only && task.ref_path_begin == task.ref_path_end);
  }
  if (!any) return;
  ChainFk(model, ws, ws.q_seed);
  for (Task& task : ws.tasks) {
    if (!task.reference_only || task.ref_path_begin != task.ref_path_end) continue;
    const Pose& ref = ws.world_T_frame[task.ref];
    task.position = ref.rotation * task.position + ref.translation;
    task.rotation = ref.rotation * task.rotation;
    task.ref = 0;
    task.general = false;
    task.reference_only = false;
  }
}

}  // namespace ik_internal
}  // namespace kin
