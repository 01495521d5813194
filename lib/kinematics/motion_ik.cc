// SPDX-License-Identifier: Apache-2.0
#include "kinematics/motion_ik.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <string>
#include <thread>
#include <tuple>
#include <utility>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/time/clock.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/motion_frame_loop.h"
#include "kinematics/rotation.h"
#include "kinematics/workspace.h"

namespace kin {

const char* MotionGoalKindName(MotionGoalKind kind) {
  switch (kind) {
    case MotionGoalKind::kFollowClip: return "follow_clip";
    case MotionGoalKind::kOffset: return "offset";
    case MotionGoalKind::kFixedPosition: return "fixed_position";
    case MotionGoalKind::kLookAt: return "look_at";
  }
  return "unknown";
}

namespace motion_internal {

// ---------------------------------------------------------------------------------------------
// Checks and look-ups shared by the three tools.

// `motion` is a clip of `model`: rows, frame time, every column a configuration. `field` names
// the clip in messages ("motion", "source_motion").
absl::Status CheckMotion(const Model& model, const Motion& motion, const char* field) {
  if (motion.frames.rows() != model.nq) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s.frames has %d rows: the model's configurations have nq = %d", field,
                        motion.frames.rows(), model.nq));
  }
  if (!(motion.frame_time > 0) || !std::isfinite(motion.frame_time)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s.frame_time = %g: must be finite and > 0 (seconds)", field, motion.frame_time));
  }
  for (int k = 0; k < motion.frame_count(); ++k) {
    if (absl::Status s = CheckConfiguration(model, motion.frames.col(k)); !s.ok()) {
      return absl::InvalidArgumentError(
          absl::StrFormat("%s.frames column %d: %s", field, k, s.message()));
    }
  }
  return absl::OkStatus();
}

absl::Status CheckContactOptions(const ContactOptions& o, const char* field) {
  if (o.up_axis < 0 || o.up_axis > 2) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s.up_axis = %d: must be 0 (x), 1 (y) or 2 (z)", field, o.up_axis));
  }
  if (!(o.height_threshold >= 0) || !std::isfinite(o.height_threshold)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s.height_threshold = %g: must be finite and >= 0", field, o.height_threshold));
  }
  if (!(o.speed_threshold > 0) || !std::isfinite(o.speed_threshold)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s.speed_threshold = %g: must be finite and > 0", field, o.speed_threshold));
  }
  if (o.ground_height.has_value() && !std::isfinite(*o.ground_height)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s.ground_height = %g: must be finite", field, *o.ground_height));
  }
  if (o.min_frames < 1) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s.min_frames = %d: must be >= 1", field, o.min_frames));
  }
  return absl::OkStatus();
}

// The frame index of each name; kNotFound naming every unknown one.
absl::StatusOr<std::vector<int>> ResolveFrames(const Model& model,
                                               absl::Span<const std::string> names,
                                               const char* field) {
  std::vector<int> frames;
  std::vector<std::string> unknown;
  for (const std::string& name : names) {
    absl::StatusOr<FrameIndex> f = model.FindFrame(name);
    if (f.ok()) {
      frames.push_back(f->value);
    } else {
      unknown.push_back(absl::StrCat("'", name, "'"));
    }
  }
  if (!unknown.empty()) {
    return absl::NotFoundError(absl::StrCat(
        field, ": unknown frame", unknown.size() > 1 ? "s " : " ", absl::StrJoin(unknown, ", ")));
  }
  return frames;
}

// World positions of the origins of `frames` over the clip: one 3 x N matrix per frame. The
// clip was checked (CheckMotion).
std::vector<Eigen::Matrix3Xd> FramePositions(const Model& model, const Motion& motion,
                                             const std::vector<int>& frames) {
  const int n = motion.frame_count();
  std::vector<Eigen::Matrix3Xd> positions(frames.size(), Eigen::Matrix3Xd(3, n));
  Workspace ws(model);
  // Each frame's chain alone (a toe: its leg, not the whole body); its FK also brings the
  // frames before it up to date, which the frames' order does not rely on.
  for (int k = 0; k < n; ++k) {
    for (size_t j = 0; j < frames.size(); ++j) {
      internal::ForwardKinematicsToFrameUnchecked(model, ws, motion.frames.col(k).data(),
                                                  frames[j]);
      positions[j].col(k) = ws.world_T_frame[frames[j]].translation;
    }
  }
  return positions;
}

// Largest per-joint difference between q0 and q1: scalar joints by value (unbounded revolute
// joints modulo 2 pi, as Difference wraps them), ball rotations by angle, free joints by the
// larger of their position distance and rotation angle. `dq` is scratch of size nv.
double MaxJointDifference(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q0,
                          const Eigen::Ref<const Eigen::VectorXd>& q1, Eigen::VectorXd& dq) {
  dq.resize(model.nv);
  Difference(model, q0, q1, dq);
  double largest = 0.0;
  for (int32_t f : model.actuated_frames) {
    const int v = model.idx_v[f];
    double d = 0.0;
    switch (model.joint_type[f]) {
      case JointType::kRevolute:
      case JointType::kPrismatic: d = std::abs(dq[v]); break;
      case JointType::kBall: d = dq.segment<3>(v).norm(); break;
      case JointType::kFree:
        d = std::max(dq.segment<3>(v).norm(), dq.segment<3>(v + 3).norm());
        break;
      case JointType::kFixed: break;
    }
    largest = std::max(largest, d);
  }
  return largest;
}

// Frames of one contact run of one frame's heights and speeds.
std::vector<Contact> ContactRuns(const std::string& name, const Eigen::Matrix3Xd& p,
                                 double frame_time, double ground, const ContactOptions& o) {
  const int n = static_cast<int>(p.cols());
  std::vector<Contact> runs;
  auto in_contact = [&](int k) {
    if (p(o.up_axis, k) - ground > o.height_threshold) return false;
    double speed = 0.0;
    if (n > 1) {
      const double back = k > 0 ? (p.col(k) - p.col(k - 1)).norm() : HUGE_VAL;
      const double fwd = k + 1 < n ? (p.col(k + 1) - p.col(k)).norm() : HUGE_VAL;
      speed = std::min(back, fwd) / frame_time;
    }
    return speed <= o.speed_threshold;
  };
  int k = 0;
  while (k < n) {
    if (!in_contact(k)) {
      ++k;
      continue;
    }
    int end = k + 1;
    while (end < n && in_contact(end)) ++end;
    if (end - k >= o.min_frames) {
      Contact c;
      c.frame = name;
      c.first_frame = k;
      c.frame_count = end - k;
      c.position = p.middleCols(k, end - k).rowwise().mean();
      runs.push_back(std::move(c));
    }
    k = end;
  }
  return runs;
}

// DetectContacts once the clip is known to be valid.
absl::StatusOr<std::vector<Contact>> DetectContactsChecked(const Model& model, const Motion& motion,
                                                           absl::Span<const std::string> frames,
                                                           const ContactOptions& options,
                                                           const char* field) {
  if (absl::Status s = CheckContactOptions(options, field); !s.ok()) return s;
  absl::StatusOr<std::vector<int>> ids = ResolveFrames(model, frames, "contact frames");
  if (!ids.ok()) return ids.status();
  std::vector<Contact> contacts;
  if (ids->empty() || motion.frame_count() == 0) return contacts;
  const std::vector<Eigen::Matrix3Xd> p = FramePositions(model, motion, *ids);
  double ground = HUGE_VAL;
  if (options.ground_height.has_value()) {
    ground = *options.ground_height;
  } else {
    for (const Eigen::Matrix3Xd& m : p)
      ground = std::min(ground, m.row(options.up_axis).minCoeff());
  }
  for (size_t j = 0; j < ids->size(); ++j) {
    std::vector<Contact> runs = ContactRuns(frames[j], p[j], motion.frame_time, ground, options);
    contacts.insert(contacts.end(), runs.begin(), runs.end());
  }
  return contacts;
}

// ---------------------------------------------------------------------------------------------
// The per-frame solve shared by SolveMotion and RetargetMotion.

// The solve of frames [begin, end) into columns of `out` and entries of `frames`.
absl::Status SolveChunk(const FrameLoop& loop, int begin, int end, Eigen::MatrixXd* out,
                        std::vector<MotionFrameResult>* frames) {
  const Model& model = *loop.model;
  const Eigen::MatrixXd& ref = *loop.reference;
  IkWorkspace ws(model);
  IkRequest ik = loop.ik;
  Eigen::VectorXd seed(model.nq), prev(model.nq), dq(model.nv);
  // World goals: an empty reference frame is the root unless the template sets a chain base (a
  // named reference makes SolveIk take its general, slower path for relative targets).
  const std::string world = ik.base.empty() ? std::string() : model.frame_names[0];
  for (int k = begin; k < end; ++k) {
    if (k == begin) {
      seed = ref.col(k);
    } else {
      Difference(model, ref.col(k - 1), ref.col(k), dq);
      Integrate(model, prev, dq, seed);
    }
    size_t count = 0;
    for (const PlannedGoal& g : loop.goals) {
      if (k < g.begin || k >= g.end) continue;
      if (ik.targets.size() <= count) ik.targets.emplace_back();
      IkTarget& t = ik.targets[count++];
      t.frame = g.frame;
      t.point_in_frame = g.point;
      t.reference_frame = world;
      t.position.reset();
      t.orientation.reset();
      t.look_at.reset();
      if (g.position.cols() > 0) t.position = g.position.col(k - g.begin);
      if (!g.orientation.empty()) t.orientation = g.orientation[k - g.begin];
      t.look_at = g.look_at;
      t.position_weight = g.position_weight;
      t.orientation_weight = g.orientation_weight;
      t.priority = g.priority;
    }
    ik.targets.resize(count);
    MotionFrameResult& fr = (*frames)[k];
    if (count == 0) {
      out->col(k) = seed;
      fr = MotionFrameResult{};
      fr.converged = true;
    } else {
      ik.seed = seed;
      if (loop.posture_to_reference) ik.objectives.posture = ref.col(k);
      absl::StatusOr<IkResult> r = SolveIk(model, ws, ik);
      if (!r.ok()) {
        return absl::Status(r.status().code(),
                            absl::StrCat("ik: frame ", k, ": ", r.status().message()));
      }
      out->col(k) = r->q;
      fr.converged = r->converged;
      fr.position_error = r->position_error;
      fr.orientation_error = r->orientation_error;
      fr.iterations = r->iterations + r->objective_iterations;
      fr.stop = r->stop_reason;
    }
    prev = out->col(k);
  }
  return absl::OkStatus();
}

// Runs `loop` over all frames of its reference in `threads` contiguous chunks, then measures
// joint steps (across seams too) and clip deviations.
absl::StatusOr<LoopOutcome> RunFrames(const FrameLoop& loop, int threads) {
  const Model& model = *loop.model;
  const int n = static_cast<int>(loop.reference->cols());
  LoopOutcome outcome;
  outcome.q.resize(model.nq, n);
  outcome.frames.resize(n);
  const int chunks = std::max(1, std::min(threads, n));
  for (int c = 0; c < chunks; ++c) outcome.chunk_starts.push_back(c * n / chunks);
  if (n == 0) return outcome;
  std::vector<absl::Status> status(chunks);
  auto run = [&](int c) {
    const int begin = outcome.chunk_starts[c];
    const int end = c + 1 < chunks ? outcome.chunk_starts[c + 1] : n;
    status[c] = SolveChunk(loop, begin, end, &outcome.q, &outcome.frames);
  };
  if (chunks == 1) {
    run(0);
  } else {
    std::vector<std::thread> pool;
    pool.reserve(chunks - 1);
    for (int c = 1; c < chunks; ++c) pool.emplace_back(run, c);
    run(0);
    for (std::thread& t : pool) t.join();
  }
  for (const absl::Status& s : status) {
    if (!s.ok()) return s;
  }
  Eigen::VectorXd dq(model.nv);
  for (int k = 0; k < n; ++k) {
    MotionFrameResult& fr = outcome.frames[k];
    fr.joint_step =
        k == 0 ? 0.0 : MaxJointDifference(model, outcome.q.col(k - 1), outcome.q.col(k), dq);
    fr.clip_deviation = MaxJointDifference(model, loop.reference->col(k), outcome.q.col(k), dq);
  }
  return outcome;
}

// The template checks shared by SolveMotion and RetargetMotion; returns the per-frame template.
absl::StatusOr<IkRequest> FrameTemplate(const IkRequest& ik, double posture_weight) {
  if (ik.seed.size() != 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "ik.seed has %d values: it must be empty (each frame is seeded by the motion tools)",
        ik.seed.size()));
  }
  if (!ik.targets.empty()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "ik.targets has %d targets: it must be empty (goals are MotionGoals)", ik.targets.size()));
  }
  if (!(posture_weight >= 0) || !std::isfinite(posture_weight)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("posture_weight = %g: must be finite and >= 0", posture_weight));
  }
  IkRequest t = ik;
  t.restarts = false;
  t.continuity = Continuity::kFirstSolution;
  if (posture_weight > 0) {
    t.objectives.posture_weight = posture_weight;
    t.objectives.posture.resize(0);
  }
  return t;
}

// Largest joint change between consecutive columns of `frames`.
double ClipMaxJointStep(const Model& model, const Eigen::MatrixXd& frames) {
  Eigen::VectorXd dq(model.nv);
  double largest = 0.0;
  for (int k = 1; k < frames.cols(); ++k) {
    largest = std::max(largest, MaxJointDifference(model, frames.col(k - 1), frames.col(k), dq));
  }
  return largest;
}

absl::Status CheckGoal(const MotionGoal& g, size_t i, int n) {
  const std::string f = absl::StrCat("goals[", i, "]");
  if (n > 0) {
    if (g.first_frame < 0 || g.first_frame >= n) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s.first_frame = %d: must be in [0, %d) (the clip's frames)", f, g.first_frame, n));
    }
    if (g.frame_count < 0 || g.frame_count > n - g.first_frame) {
      return absl::InvalidArgumentError(
          absl::StrFormat("%s.frame_count = %d: must be in [0, %d] (0: to the end of the clip)", f,
                          g.frame_count, n - g.first_frame));
    }
  }
  if (!g.point_in_frame.allFinite() || !g.offset.allFinite() || !g.position.allFinite() ||
      !g.look_at.axis.allFinite() || !g.look_at.point.allFinite()) {
    return absl::InvalidArgumentError(
        absl::StrCat(f, ": point_in_frame, offset, position and look_at must be finite (frame '",
                     g.frame, "')"));
  }
  if (!(g.position_weight > 0) || !std::isfinite(g.position_weight)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s.position_weight = %g: must be finite and > 0", f, g.position_weight));
  }
  if (!(g.orientation_weight > 0) || !std::isfinite(g.orientation_weight)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s.orientation_weight = %g: must be finite and > 0", f, g.orientation_weight));
  }
  if (g.priority < 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s.priority = %d: must be >= 0", f, g.priority));
  }
  return absl::OkStatus();
}

// A MotionGoal resolved against the clip (its frame index checked).
PlannedGoal PlanGoal(const Model& model, const Motion& motion, const MotionGoal& g, int frame) {
  const int n = motion.frame_count();
  PlannedGoal p;
  p.frame = g.frame;
  p.point = g.point_in_frame;
  p.begin = g.first_frame;
  p.end = g.frame_count == 0 ? n : g.first_frame + g.frame_count;
  p.position_weight = g.position_weight;
  p.orientation_weight = g.orientation_weight;
  p.priority = g.priority;
  const int len = p.end - p.begin;
  switch (g.kind) {
    case MotionGoalKind::kFollowClip:
    case MotionGoalKind::kOffset: {
      Workspace ws(model);
      p.position.resize(3, len);
      if (g.orientation) p.orientation.resize(len);
      const Eigen::Vector3d offset =
          g.kind == MotionGoalKind::kOffset ? g.offset : Eigen::Vector3d::Zero();
      for (int k = p.begin; k < p.end; ++k) {
        internal::ForwardKinematicsToFrameUnchecked(model, ws, motion.frames.col(k).data(), frame);
        const Pose& world_T_f = ws.world_T_frame[frame];
        p.position.col(k - p.begin) = world_T_f.Act(g.point_in_frame) + offset;
        if (g.orientation) p.orientation[k - p.begin] = Eigen::Quaterniond(world_T_f.rotation);
      }
      break;
    }
    case MotionGoalKind::kFixedPosition: p.position = g.position.replicate(1, len); break;
    case MotionGoalKind::kLookAt: p.look_at = g.look_at; break;
  }
  return p;
}

// A planted contact as a goal on the frame's origin.
PlannedGoal PlantGoal(const Contact& c, const Eigen::Matrix3Xd& positions) {
  PlannedGoal p;
  p.frame = c.frame;
  p.begin = c.first_frame;
  p.end = c.first_frame + c.frame_count;
  p.position = positions;
  return p;
}

}  // namespace motion_internal

using motion_internal::CheckGoal;
using motion_internal::CheckMotion;
using motion_internal::ClipMaxJointStep;
using motion_internal::DetectContactsChecked;
using motion_internal::FrameLoop;
using motion_internal::FramePositions;
using motion_internal::FrameTemplate;
using motion_internal::LoopOutcome;
using motion_internal::PlanGoal;
using motion_internal::PlannedGoal;
using motion_internal::PlantGoal;
using motion_internal::ResolveFrames;
using motion_internal::RunFrames;

absl::StatusOr<std::vector<Contact>> DetectContacts(const Model& model, const Motion& motion,
                                                    absl::Span<const std::string> frames,
                                                    const ContactOptions& options) {
  if (absl::Status s = CheckMotion(model, motion, "motion"); !s.ok()) return s;
  return DetectContactsChecked(model, motion, frames, options, "options");
}

absl::StatusOr<SolveMotionResult> SolveMotion(const Model& model, const Motion& motion,
                                              const SolveMotionOptions& options) {
  if (absl::Status s = CheckMotion(model, motion, "motion"); !s.ok()) return s;
  absl::StatusOr<IkRequest> ik = FrameTemplate(options.ik, options.posture_weight);
  if (!ik.ok()) return ik.status();
  if (options.threads < 1) {
    return absl::InvalidArgumentError(
        absl::StrFormat("threads = %d: must be >= 1", options.threads));
  }
  const int n = motion.frame_count();
  std::vector<std::string> goal_frames;
  for (size_t i = 0; i < options.goals.size(); ++i) {
    if (absl::Status s = CheckGoal(options.goals[i], i, n); !s.ok()) return s;
    goal_frames.push_back(options.goals[i].frame);
  }
  absl::StatusOr<std::vector<int>> ids = ResolveFrames(model, goal_frames, "goals");
  if (!ids.ok()) return ids.status();
  absl::StatusOr<std::vector<Contact>> contacts =
      DetectContactsChecked(model, motion, options.contact_frames, options.contacts, "contacts");
  if (!contacts.ok()) return contacts.status();

  FrameLoop loop;
  loop.model = &model;
  loop.reference = &motion.frames;
  loop.ik = *std::move(ik);
  loop.posture_to_reference = options.posture_weight > 0;
  for (size_t i = 0; i < options.goals.size(); ++i) {
    loop.goals.push_back(PlanGoal(model, motion, options.goals[i], (*ids)[i]));
  }
  for (const Contact& c : *contacts) {
    loop.goals.push_back(PlantGoal(c, c.position.replicate(1, c.frame_count)));
  }
  absl::StatusOr<LoopOutcome> outcome = RunFrames(loop, options.threads);
  if (!outcome.ok()) return outcome.status();

  SolveMotionResult result;
  result.motion.frame_time = motion.frame_time;
  result.motion.frames = std::move(outcome->q);
  result.frames = std::move(outcome->frames);
  result.contacts = *std::move(contacts);
  result.chunk_starts = std::move(outcome->chunk_starts);
  result.clip_max_joint_step = ClipMaxJointStep(model, motion.frames);
  for (int k = 0; k < n; ++k) {
    const MotionFrameResult& fr = result.frames[k];
    result.frames_converged += fr.converged ? 1 : 0;
    if (fr.joint_step > result.max_joint_step) {
      result.max_joint_step = fr.joint_step;
      result.max_joint_step_frame = k;
    }
    result.max_position_error = std::max(result.max_position_error, fr.position_error);
    result.max_orientation_error = std::max(result.max_orientation_error, fr.orientation_error);
  }
  return result;
}

}  // namespace kin
