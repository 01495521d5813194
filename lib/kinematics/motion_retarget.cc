// SPDX-License-Identifier: Apache-2.0
// File: kinematics/motion_retarget.cc
//
// RetargetMotion (motion_ik.h): a clip carried onto another skeleton through its end effectors,
// solved with the per-frame loop shared with SolveMotion (motion_frame_loop.h).

#include <algorithm>
#include <cctype>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/motion_frame_loop.h"
#include "kinematics/motion_ik.h"
#include "kinematics/rotation.h"
#include "kinematics/workspace.h"

namespace kin {

using motion_internal::CheckMotion;
using motion_internal::DetectContactsChecked;
using motion_internal::FrameLoop;
using motion_internal::FramePositions;
using motion_internal::FrameTemplate;
using motion_internal::LoopOutcome;
using motion_internal::PlannedGoal;
using motion_internal::ResolveFrames;
using motion_internal::RunFrames;

// ---------------------------------------------------------------------------------------------
// RetargetMotion.

namespace {

// Lower case letters and digits only: "Left_Foot" -> "leftfoot".
std::string LooseName(const std::string& name) {
  std::string s;
  for (char c : name) {
    if (std::isalnum(static_cast<unsigned char>(c))) {
      s.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
    }
  }
  return s;
}

// Source frame -> target frame (indices), in source order.
absl::StatusOr<std::vector<std::pair<int, int>>> ResolveFrameMap(const Model& source,
                                                                 const Model& target,
                                                                 const RetargetOptions& o) {
  std::vector<std::pair<int, int>> map;
  if (!o.frame_map.empty()) {
    std::vector<std::string> src, dst;
    for (const auto& [s, t] : o.frame_map) {
      src.push_back(s);
      dst.push_back(t);
    }
    absl::StatusOr<std::vector<int>> s = ResolveFrames(source, src, "frame_map (source)");
    if (!s.ok()) return s.status();
    absl::StatusOr<std::vector<int>> t = ResolveFrames(target, dst, "frame_map (target)");
    if (!t.ok()) return t.status();
    for (size_t i = 0; i < s->size(); ++i) {
      if ((*s)[i] == 0 || (*t)[i] == 0) continue;  // root frames are never mapped
      map.emplace_back((*s)[i], (*t)[i]);
    }
    return map;
  }
  absl::flat_hash_map<std::string, int> loose;
  for (int i = target.num_frames() - 1; i >= 1; --i) loose[LooseName(target.frame_names[i])] = i;
  for (int i = 1; i < source.num_frames(); ++i) {
    const std::string& name = source.frame_names[i];
    auto exact = target.frame_by_name.find(name);
    if (exact != target.frame_by_name.end() && exact->second != 0) {
      map.emplace_back(i, exact->second);
      continue;
    }
    auto it = loose.find(LooseName(name));
    if (it != loose.end()) map.emplace_back(i, it->second);
  }
  return map;
}

bool IsProperAncestor(const Model& model, int ancestor, int frame) {
  for (int f = model.parent[frame]; f >= 0; f = model.parent[f]) {
    if (f == ancestor) return true;
  }
  return false;
}

// The deepest frame that is a proper ancestor of every frame of `frames` (not empty).
int CommonAncestor(const Model& model, const std::vector<int>& frames) {
  int a = model.parent[frames[0]];
  while (a > 0) {
    bool all = true;
    for (int f : frames) all = all && IsProperAncestor(model, a, f);
    if (all) break;
    a = model.parent[a];
  }
  return std::max(a, 0);
}

// Sum of the distances between consecutive frame origins from `root` down to `frame`, in the
// neutral configuration.
double ChainLength(const Model& model, const Workspace& rest, int root, int frame) {
  double length = 0.0;
  for (int f = frame; f != root && f > 0; f = model.parent[f]) {
    length += (rest.world_T_frame[f].translation - rest.world_T_frame[model.parent[f]].translation)
                  .norm();
  }
  return length;
}

// The joints that move `frame` relative to the world (its ancestors' and its own), as frame
// names (mimics excluded: they follow their leaders).
std::vector<std::string> RootJoints(const Model& model, int frame) {
  std::vector<std::string> joints;
  for (int f = frame; f > 0; f = model.parent[f]) {
    if (model.joint_type[f] != JointType::kFixed && model.mimic_leader[f] < 0) {
      joints.push_back(model.frame_names[f]);
    }
  }
  return joints;
}

Pose PoseOf(const Eigen::Vector3d& p, const Eigen::Matrix3d& r) {
  Pose pose;
  pose.rotation = r;
  pose.translation = p;
  return pose;
}

// Checks RetargetMotion's scale, source_to_target and seed options.
absl::Status CheckRetargetOptions(const Model& target, const RetargetOptions& o) {
  if (!(o.scale >= 0) || !std::isfinite(o.scale)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("scale = %g: must be finite and >= 0 (0: automatic)", o.scale));
  }
  if (!IsUnitQuaternion(o.source_to_target)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "source_to_target has norm %g: must be a unit quaternion", o.source_to_target.norm()));
  }
  if (o.seed.size() != 0) {
    if (o.seed.size() != target.nq) {
      return absl::InvalidArgumentError(
          absl::StrFormat("seed has %d values: the target's configurations have nq = %d",
                          o.seed.size(), target.nq));
    }
    if (absl::Status s = CheckConfiguration(target, o.seed); !s.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("seed: ", s.message()));
    }
  }
  return absl::OkStatus();
}

// The end effectors as (source, target) frames: o.end_effectors, or else the mapped frames
// with no mapped frame below them.
absl::StatusOr<std::vector<std::pair<int, int>>> ResolveEndEffectors(
    const Model& source, const RetargetOptions& o, const std::vector<std::pair<int, int>>& map,
    const absl::flat_hash_map<int, int>& mapped) {
  std::vector<std::pair<int, int>> ee;
  if (!o.end_effectors.empty()) {
    absl::StatusOr<std::vector<int>> ids = ResolveFrames(source, o.end_effectors, "end_effectors");
    if (!ids.ok()) return ids.status();
    for (size_t i = 0; i < ids->size(); ++i) {
      auto it = mapped.find((*ids)[i]);
      if (it == mapped.end()) {
        return absl::InvalidArgumentError(absl::StrCat(
            "end_effectors[", i, "] = '", o.end_effectors[i], "' is not mapped to a target frame"));
      }
      ee.emplace_back(it->first, it->second);
    }
  } else {
    std::vector<char> mapped_below(source.num_frames(), 0);
    for (int f = source.num_frames() - 1; f >= 1; --f) {
      if (mapped.contains(f) || mapped_below[f]) mapped_below[source.parent[f]] = 1;
    }
    for (const auto& [s, t] : map) {
      if (!mapped_below[s]) ee.emplace_back(s, t);
    }
  }
  if (ee.empty()) {
    return absl::InvalidArgumentError(
        "no end effector: frame_map maps no frame (or end_effectors is empty)");
  }
  return ee;
}

// The (source, target) root frames: given, mapped, or the end effectors' common ancestor;
// checked to be proper ancestors of every end effector.
absl::StatusOr<std::pair<int, int>> ResolveRoots(const Model& source, const Model& target,
                                                 const RetargetOptions& o,
                                                 const absl::flat_hash_map<int, int>& mapped,
                                                 const std::vector<std::pair<int, int>>& ee) {
  std::vector<int> src_ee, dst_ee;
  for (const auto& [s, t] : ee) {
    src_ee.push_back(s);
    dst_ee.push_back(t);
  }
  int src_root = 0, dst_root = 0;
  if (!o.source_root.empty()) {
    absl::StatusOr<FrameIndex> f = source.FindFrame(o.source_root);
    if (!f.ok()) return absl::NotFoundError(absl::StrCat("source_root: ", f.status().message()));
    src_root = f->value;
  } else {
    src_root = CommonAncestor(source, src_ee);
  }
  if (!o.target_root.empty()) {
    absl::StatusOr<FrameIndex> f = target.FindFrame(o.target_root);
    if (!f.ok()) return absl::NotFoundError(absl::StrCat("target_root: ", f.status().message()));
    dst_root = f->value;
  } else if (auto it = mapped.find(src_root); it != mapped.end()) {
    dst_root = it->second;
  } else {
    dst_root = CommonAncestor(target, dst_ee);
  }
  for (const auto& [s, t] : ee) {
    if (!IsProperAncestor(source, src_root, s)) {
      return absl::InvalidArgumentError(absl::StrCat("source_root '", source.frame_names[src_root],
                                                     "' is not an ancestor of the end effector '",
                                                     source.frame_names[s], "'"));
    }
    if (!IsProperAncestor(target, dst_root, t)) {
      return absl::InvalidArgumentError(absl::StrCat("target_root '", target.frame_names[dst_root],
                                                     "' is not an ancestor of the end effector '",
                                                     target.frame_names[t], "'"));
    }
  }
  return std::make_pair(src_root, dst_root);
}

// Checks that every known contact frame is mapped (DetectContacts names the unknown ones).
absl::Status CheckContactFrames(const Model& source, const RetargetOptions& o,
                                const absl::flat_hash_map<int, int>& mapped) {
  for (size_t i = 0; i < o.contact_frames.size(); ++i) {
    absl::StatusOr<FrameIndex> f = source.FindFrame(o.contact_frames[i]);
    if (!f.ok()) continue;  // DetectContacts names every unknown one
    if (!mapped.contains(f->value)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "contact_frames[", i, "] = '", o.contact_frames[i], "' is not mapped to a target frame"));
    }
  }
  return absl::OkStatus();
}

// What the retargeting phases share: the roots, the scale, the rotations between the
// skeletons and the source's root and end-effector trajectories.
struct RetargetGeometry {
  const Model* source = nullptr;
  const Motion* source_motion = nullptr;
  const Model* target = nullptr;
  std::vector<std::pair<int, int>> ee;  // (source, target) end effectors
  int src_root = 0;
  int dst_root = 0;
  double scale = 1.0;
  Eigen::Matrix3d c;       // source_to_target
  Eigen::Matrix3d src_r0;  // rest orientations of the roots
  Eigen::Matrix3d dst_r0;
  std::vector<Eigen::Matrix3Xd> p;          // per end effector, then the root: world positions
  std::vector<Eigen::Matrix3d> src_root_r;  // the source root's orientation per frame
  std::vector<Pose> virtual_root;           // the mapped root pose per frame

  const Eigen::Matrix3Xd& p_root() const { return p.back(); }
  // A source point (world, frame k), retargeted into the target root's rest frame.
  Eigen::Vector3d Local(const Eigen::Vector3d& point, int k) const {
    return scale * dst_r0.transpose() * c * src_r0 * src_root_r[k].transpose() *
           (point - p_root().col(k));
  }
};

// The scale: o.scale, or (0) the ratio of the target's to the source's root -> end effector
// chain lengths at rest.
absl::StatusOr<double> RetargetScale(const RetargetGeometry& g, const Workspace& src_rest,
                                     const Workspace& dst_rest, double scale) {
  if (scale != 0.0) return scale;
  double src_len = 0.0, dst_len = 0.0;
  for (const auto& [s, t] : g.ee) {
    src_len += ChainLength(*g.source, src_rest, g.src_root, s);
    dst_len += ChainLength(*g.target, dst_rest, g.dst_root, t);
  }
  if (!(src_len > 0)) {
    return absl::InvalidArgumentError(
        "scale = 0 (automatic) but the source's root -> end effector chains have length 0");
  }
  return dst_len / src_len;
}

// Fills g->p and g->src_root_r: the source's end-effector and root trajectories.
void TrackSource(RetargetGeometry* g) {
  const Model& source = *g->source;
  const Motion& source_motion = *g->source_motion;
  const int n = source_motion.frame_count();
  std::vector<int> src_frames;
  for (const auto& [s, t] : g->ee) src_frames.push_back(s);
  src_frames.push_back(g->src_root);
  g->p = FramePositions(source, source_motion, src_frames);
  g->src_root_r.resize(n);
  Workspace ws(source);
  for (int k = 0; k < n; ++k) {
    internal::ForwardKinematicsToFrameUnchecked(source, ws, source_motion.frames.col(k).data(),
                                                g->src_root);
    g->src_root_r[k] = ws.world_T_frame[g->src_root].rotation;
  }
}

// Fills the result's names and the mapped ("virtual") root trajectory, into g->virtual_root too.
void MapRoot(RetargetGeometry* g, const std::vector<std::pair<int, int>>& map,
             RetargetResult* result) {
  const Model& source = *g->source;
  const Model& target = *g->target;
  const int n = g->source_motion->frame_count();
  result->scale = g->scale;
  result->source_root_used = source.frame_names[g->src_root];
  result->target_root_used = target.frame_names[g->dst_root];
  for (const auto& [s, t] : map) {
    result->frame_map_used.emplace_back(source.frame_names[s], target.frame_names[t]);
  }
  for (const auto& [s, t] : g->ee) {
    result->end_effectors_used.emplace_back(source.frame_names[s], target.frame_names[t]);
  }
  result->root_positions.resize(3, n);
  result->root_orientations.resize(n);
  g->virtual_root.resize(n);
  for (int k = 0; k < n; ++k) {
    const Eigen::Matrix3d r =
        g->c * g->src_root_r[k] * g->src_r0.transpose() * g->c.transpose() * g->dst_r0;
    result->root_positions.col(k) = g->scale * g->c * g->p_root().col(k);
    result->root_orientations[k] = Eigen::Quaterniond(r).normalized();
    g->virtual_root[k] = PoseOf(result->root_positions.col(k), r);
  }
}

// The reference sequence (the frame-0 seed with the root joints solved per frame onto the
// virtual root) and the target root's actual pose per frame.
struct RootReference {
  Eigen::MatrixXd reference;
  std::vector<Pose> actual_root;
};

// Solves the target's root joints per frame so that its root follows the virtual root.
absl::StatusOr<RootReference> SolveRootReference(const RetargetGeometry& g, const IkRequest& ik,
                                                 const Eigen::VectorXd& seed0,
                                                 const std::vector<std::string>& root_joints,
                                                 const RetargetResult& result) {
  const Model& target = *g.target;
  const int n = g.source_motion->frame_count();
  const int dst_root = g.dst_root;
  RootReference out;
  out.reference = seed0.replicate(1, n);
  {
    Workspace fk(target);
    internal::ForwardKinematicsUnchecked(target, fk, seed0.data());
    out.actual_root.assign(n, fk.world_T_frame[dst_root]);
  }
  if (!result.root_moving) return out;
  IkWorkspace ws(target);
  IkRequest root_ik = ik;
  root_ik.objectives = IkObjectives{};
  root_ik.active_joints = root_joints;
  root_ik.locked_joints.clear();
  root_ik.base.clear();
  root_ik.tips.clear();
  root_ik.max_joint_step = 0.0;
  root_ik.targets.assign(1, IkTarget{});
  IkTarget& t = root_ik.targets[0];
  t.frame = target.frame_names[dst_root];
  t.reference_frame = target.frame_names[0];
  Workspace fk(target);
  for (int k = 0; k < n; ++k) {
    root_ik.seed = k == 0 ? seed0 : Eigen::VectorXd(out.reference.col(k - 1));
    t.position = g.virtual_root[k].translation;
    t.orientation = result.root_orientations[k];
    absl::StatusOr<IkResult> r = SolveIk(target, ws, root_ik);
    if (!r.ok()) {
      return absl::Status(r.status().code(),
                          absl::StrCat("ik: root at frame ", k, ": ", r.status().message()));
    }
    out.reference.col(k) = r->q;
    internal::ForwardKinematicsToFrameUnchecked(target, fk, r->q.data(), dst_root);
    out.actual_root[k] = fk.world_T_frame[dst_root];
  }
  return out;
}

// Adds the goal of each contact (the mean retargeted position over its run, replacing a
// planted end effector's goal there) to loop, and the planted contacts to result.
void AddContactGoals(const RetargetGeometry& g, const std::vector<Contact>& contacts,
                     const absl::flat_hash_map<int, int>& mapped,
                     const std::vector<Pose>& actual_root, FrameLoop* loop,
                     RetargetResult* result) {
  const Model& source = *g.source;
  for (const Contact& contact : contacts) {
    const int s = source.FindFrame(contact.frame)->value;
    const int t = mapped.at(s);
    // The retargeted (virtual world) position of the frame over the run.
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    Workspace ws(source);
    for (int k = contact.first_frame; k < contact.first_frame + contact.frame_count; ++k) {
      internal::ForwardKinematicsToFrameUnchecked(source, ws, g.source_motion->frames.col(k).data(),
                                                  s);
      mean += g.virtual_root[k].Act(g.Local(ws.world_T_frame[s].translation, k));
    }
    mean /= contact.frame_count;
    Contact planted = contact;
    planted.position = mean;
    result->contacts.push_back(planted);
    PlannedGoal goal;
    goal.frame = g.target->frame_names[t];
    goal.begin = contact.first_frame;
    goal.end = contact.first_frame + contact.frame_count;
    goal.position.resize(3, contact.frame_count);
    for (int k = goal.begin; k < goal.end; ++k) {
      goal.position.col(k - goal.begin) = actual_root[k].Act(g.virtual_root[k].Inverse().Act(mean));
    }
    // A planted end effector: the plant replaces its goal over the run.
    for (size_t j = 0; j < g.ee.size(); ++j) {
      if (g.ee[j].second != t) continue;
      PlannedGoal& e = loop->goals[j];
      e.position.middleCols(goal.begin, contact.frame_count) = goal.position;
      goal.frame.clear();
    }
    if (!goal.frame.empty()) loop->goals.push_back(std::move(goal));
  }
}

// The frame loop: the retargeted end-effector positions, through the virtual root onto the
// actual one, with the root joints locked when they moved.
FrameLoop PlanRetargetLoop(const RetargetGeometry& g, IkRequest ik,
                           const std::vector<std::string>& root_joints, bool root_moving,
                           const RootReference& root) {
  const int n = g.source_motion->frame_count();
  FrameLoop loop;
  loop.model = g.target;
  loop.reference = &root.reference;
  loop.ik = std::move(ik);
  loop.posture_to_reference = false;
  if (root_moving) {
    loop.ik.locked_joints.insert(loop.ik.locked_joints.end(), root_joints.begin(),
                                 root_joints.end());
  }
  for (size_t j = 0; j < g.ee.size(); ++j) {
    PlannedGoal goal;
    goal.frame = g.target->frame_names[g.ee[j].second];
    goal.begin = 0;
    goal.end = n;
    goal.position.resize(3, n);
    for (int k = 0; k < n; ++k) {
      goal.position.col(k) = root.actual_root[k].Act(g.Local(g.p[j].col(k), k));
    }
    loop.goals.push_back(std::move(goal));
  }
  return loop;
}

// Moves the solved clip into result and summarizes it (tracking error, convergence, steps).
void FillRetargetResult(double frame_time, int n, LoopOutcome outcome, RetargetResult* result) {
  result->motion.frame_time = frame_time;
  result->motion.frames = std::move(outcome.q);
  result->frames = std::move(outcome.frames);
  result->tracking_error.resize(n);
  for (int k = 0; k < n; ++k) {
    const MotionFrameResult& fr = result->frames[k];
    result->tracking_error[k] = fr.position_error;
    result->frames_converged += fr.converged ? 1 : 0;
    if (fr.joint_step > result->max_joint_step) {
      result->max_joint_step = fr.joint_step;
      result->max_joint_step_frame = k;
    }
  }
}

}  // namespace

absl::StatusOr<RetargetResult> RetargetMotion(const Model& source, const Motion& source_motion,
                                              const Model& target, const RetargetOptions& o) {
  if (absl::Status s = CheckMotion(source, source_motion, "source_motion"); !s.ok()) return s;
  absl::StatusOr<IkRequest> ik = FrameTemplate(o.ik, o.posture_weight);
  if (!ik.ok()) return ik.status();
  if (absl::Status s = CheckRetargetOptions(target, o); !s.ok()) return s;
  absl::StatusOr<std::vector<std::pair<int, int>>> map = ResolveFrameMap(source, target, o);
  if (!map.ok()) return map.status();
  absl::flat_hash_map<int, int> mapped(map->begin(), map->end());

  RetargetGeometry g;
  g.source = &source;
  g.source_motion = &source_motion;
  g.target = &target;
  absl::StatusOr<std::vector<std::pair<int, int>>> ee =
      ResolveEndEffectors(source, o, *map, mapped);
  if (!ee.ok()) return ee.status();
  g.ee = *std::move(ee);
  absl::StatusOr<std::pair<int, int>> roots = ResolveRoots(source, target, o, mapped, g.ee);
  if (!roots.ok()) return roots.status();
  std::tie(g.src_root, g.dst_root) = *roots;
  if (absl::Status s = CheckContactFrames(source, o, mapped); !s.ok()) return s;
  absl::StatusOr<std::vector<Contact>> contacts =
      DetectContactsChecked(source, source_motion, o.contact_frames, o.contacts, "contacts");
  if (!contacts.ok()) return contacts.status();

  // Rest poses and the scale.
  Workspace src_rest(source), dst_rest(target);
  internal::ForwardKinematicsUnchecked(source, src_rest, NeutralConfiguration(source).data());
  internal::ForwardKinematicsUnchecked(target, dst_rest, NeutralConfiguration(target).data());
  absl::StatusOr<double> scale = RetargetScale(g, src_rest, dst_rest, o.scale);
  if (!scale.ok()) return scale.status();
  g.scale = *scale;
  g.c = o.source_to_target.normalized().toRotationMatrix();
  g.src_r0 = src_rest.world_T_frame[g.src_root].rotation;
  g.dst_r0 = dst_rest.world_T_frame[g.dst_root].rotation;
  TrackSource(&g);

  RetargetResult result;
  MapRoot(&g, *map, &result);
  const std::vector<std::string> root_joints = RootJoints(target, g.dst_root);
  result.root_moving = !root_joints.empty();
  const Eigen::VectorXd seed0 = o.seed.size() != 0 ? o.seed : MidRangeConfiguration(target);
  absl::StatusOr<RootReference> root = SolveRootReference(g, *ik, seed0, root_joints, result);
  if (!root.ok()) return root.status();

  FrameLoop loop = PlanRetargetLoop(g, *std::move(ik), root_joints, result.root_moving, *root);
  AddContactGoals(g, *contacts, mapped, root->actual_root, &loop, &result);
  absl::StatusOr<LoopOutcome> outcome = RunFrames(loop, 1);
  if (!outcome.ok()) return outcome.status();
  FillRetargetResult(source_motion.frame_time, source_motion.frame_count(), *std::move(outcome),
                     &result);
  return result;
}

}  // namespace kin
