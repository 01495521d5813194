// SPDX-License-Identifier: Apache-2.0
// File: bench/ik/bench_priorities.cc
//
// Mode "priorities": TALOS (talos_full_v2.urdf) standing on both feet and reaching with its
// left hand, as strict priority levels:
//   level 0  left_sole_link and right_sole_link at their poses at the seed (full poses)
//   level 1  gripper_left_base_link at a target pose (full pose)
//   level 2  posture (objectives.posture_weight = --posture_weight, posture = the seed), in
//            the "+posture" rows only
// through the chain API (tips = the two soles and the hand, base = the root: the legs, the torso
// and the left arm move). The seed: every joint at mid-range except the legs, in the
// half-sitting posture of talos_data's SRDF (hip -0.411, knee 0.859, ankle -0.448 rad).
//
// Two models:
//   fixed_base     the URDF as is (root base_link, the pelvis): the soles are fixed relative to
//                  the pelvis, so level 0 only holds the legs and the hand depends on the torso
//                  and the arm alone: the levels do not interact.
//   floating_base  a free joint "root_joint" added between a new root "ground" and base_link
//                  (position within +-0.3 m, rotation vector within +-0.6 rad): the soles are
//                  fixed in the world, the pelvis moves, the legs must follow the hand's reach.
// Hand targets: FK of configurations that keep the feet (torso and left arm uniform in their
// limits; floating: the pelvis moved by up to 8 cm / 12 cm down and 0.15 rad per axis, then
// the legs solved back onto the soles by our IK, level 0 only; draws whose legs do not converge
// are redrawn), so a solution always exists. "unreachable": the same targets moved along the line
// from the left shoulder (at the seed) to 2 m from it, a level 1 that cannot be met: level 0 must
// still hold.
// Peer in the same run: "flat", every target at level 0 (one least-squares problem).
//
// Every answer is checked by FK: level-0 residual = the largest position component (m) and
// rotation-vector component (rad) of either sole's deviation from its seed pose; level 1
// succeeds when every component of the hand's deviation is within 1e-5.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "bench/ik/bench_common.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/urdf.h"
#include "kinematics/workspace.h"

namespace kin_bench {
namespace {

constexpr const char* kLeftSole = "left_sole_link";
constexpr const char* kRightSole = "right_sole_link";
constexpr const char* kHand = "gripper_left_base_link";
constexpr const char* kShoulder = "arm_left_1_link";
// "unreachable" hand targets: this far from the shoulder (m), beyond the arm, torso and pelvis.
constexpr double kUnreachableDistance = 2.0;
// talos_data's half-sitting legs (hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll).
constexpr double kHalfSittingLeg[6] = {0.0, 0.0, -0.411354, 0.859395, -0.448041, -0.001708};

struct Humanoid {
  std::string name;  // fixed_base, floating_base
  std::shared_ptr<const kin::Model> model;
  bool floating = false;
  int left = 0, right = 0, hand = 0, shoulder = 0;
  Eigen::VectorXd seed;
  kin::Pose left_pose, right_pose;                    // at the seed, in the root
  std::vector<std::string> leg_joints, upper_joints;  // leg joints; torso + left arm joints
};

absl::StatusOr<int> Frame(const kin::Model& model, const char* name) {
  absl::StatusOr<kin::FrameIndex> f = model.FindFrame(name);
  if (!f.ok()) return f.status();
  return f->value;
}

// Moving joints from `frame` up to the root (leaders of mimics, no free joint).
std::vector<int> PathJoints(const kin::Model& model, int frame) {
  std::vector<int> joints;
  for (int g = frame; g > 0; g = model.parent[g]) {
    if (model.idx_v[g] < 0 || model.mimic_leader[g] >= 0) continue;
    if (model.joint_type[g] == kin::JointType::kRevolute ||
        model.joint_type[g] == kin::JointType::kPrismatic) {
      joints.push_back(g);
    }
  }
  return joints;
}

absl::Status BuildHumanoid(const std::string& urdf, bool floating, Humanoid* h) {
  absl::StatusOr<kin::Skeleton> skeleton = kin::LoadUrdfFile(urdf);
  if (!skeleton.ok()) return skeleton.status();
  h->floating = floating;
  h->name = floating ? "floating_base" : "fixed_base";
  if (floating) {
    for (kin::FrameSpec& f : skeleton->frames) {
      if (!f.parent.empty()) continue;
      f.parent = "ground";
      f.joint_name = "root_joint";
      f.type = kin::JointType::kFree;
      f.lower = {-0.3, -0.3, -0.3, -0.6, -0.6, -0.6};
      f.upper = {0.3, 0.3, 0.3, 0.6, 0.6, 0.6};
      break;
    }
    kin::FrameSpec ground;
    ground.name = "ground";
    skeleton->frames.push_back(ground);
  }
  absl::StatusOr<std::shared_ptr<const kin::Model>> model = kin::CompileSkeleton(*skeleton);
  if (!model.ok()) return model.status();
  h->model = *model;
  const kin::Model& m = *h->model;
  for (auto [name, out] : {std::pair{kLeftSole, &h->left}, std::pair{kRightSole, &h->right},
                           std::pair{kHand, &h->hand}, std::pair{kShoulder, &h->shoulder}}) {
    absl::StatusOr<int> f = Frame(m, name);
    if (!f.ok()) return f.status();
    *out = *f;
  }
  h->seed = kin::MidRangeConfiguration(m);
  for (int sole : {h->left, h->right}) {
    std::vector<int> leg = PathJoints(m, sole);  // ankle roll first
    if (leg.size() != 6) return absl::InvalidArgumentError("a TALOS leg should have 6 joints");
    for (int k = 0; k < 6; ++k) {
      h->seed[m.idx_q[leg[5 - k]]] = kHalfSittingLeg[k];
      h->leg_joints.push_back(m.joint_names[leg[5 - k]]);
    }
  }
  for (int g : PathJoints(m, h->hand)) h->upper_joints.push_back(m.joint_names[g]);
  if (floating) {
    const int root = m.FindJoint("root_joint")->value;
    h->seed.segment<7>(m.idx_q[root]) << 0, 0, 0, 1, 0, 0, 0;
  }
  kin::Workspace ws(m);
  h->left_pose = *kin::ComputeFramePose(m, ws, h->seed, kin::FrameIndex(h->left));
  h->right_pose = *kin::ComputeFramePose(m, ws, h->seed, kin::FrameIndex(h->right));
  return absl::OkStatus();
}

// Euclidean distance over the revolute / prismatic joints (rad, m).
double ScalarDistance(const kin::Model& m, const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  double sum = 0.0;
  for (int f : m.actuated_frames) {
    if (!kin::IsScalarJoint(m.joint_type[f])) continue;
    const double d = a[m.idx_q[f]] - b[m.idx_q[f]];
    sum += d * d;
  }
  return std::sqrt(sum);
}

kin::IkTarget PoseTarget(const std::string& frame, const kin::Pose& pose, int priority) {
  kin::IkTarget t;
  t.frame = frame;
  t.reference_frame = "world";
  t.position = pose.translation;
  t.orientation = Eigen::Quaterniond(pose.rotation).normalized();
  t.priority = priority;
  return t;
}

// Level-0 residuals of q (largest components over both soles).
void SoleResidual(const Humanoid& h, kin::Workspace& ws, const Eigen::VectorXd& q, double* position,
                  double* rotation) {
  *position = 0.0;
  *rotation = 0.0;
  for (auto [frame, want] : {std::pair{h.left, &h.left_pose}, std::pair{h.right, &h.right_pose}}) {
    const kin::Pose got = *kin::ComputeFramePose(*h.model, ws, q, kin::FrameIndex(frame));
    *position = std::max(*position, PositionDeviation(got, *want));
    *rotation = std::max(*rotation, RotationDeviation(got, *want));
  }
}

// Hand targets that a configuration keeping both feet reaches.
std::vector<kin::Pose> HandTargets(const Humanoid& h, const Options& opt, int* draws) {
  const kin::Model& m = *h.model;
  kin::Rng rng(opt.seed);
  kin::IkWorkspace ik(m);
  kin::Workspace ws(m);
  kin::IkRequest legs;
  legs.active_joints = h.leg_joints;
  legs.position_tolerance = legs.orientation_tolerance = 1e-9;
  legs.max_iterations = 5000;
  legs.targets = {PoseTarget(kLeftSole, h.left_pose, 0), PoseTarget(kRightSole, h.right_pose, 0)};
  std::vector<kin::Pose> targets;
  *draws = 0;
  while (static_cast<int>(targets.size()) < opt.samples && *draws < 100 * opt.samples) {
    ++*draws;
    Eigen::VectorXd q = h.seed;
    for (const std::string& joint : h.upper_joints) {
      const int f = m.FindJoint(joint)->value;
      q[m.idx_q[f]] = SampleJoint(m, f, rng.Uniform01());
    }
    if (h.floating) {
      const int root = m.FindJoint("root_joint")->value;
      const int i = m.idx_q[root];
      q[i] = rng.Uniform(-0.08, 0.08);
      q[i + 1] = rng.Uniform(-0.08, 0.08);
      q[i + 2] = rng.Uniform(-0.12, 0.03);
      const Eigen::Vector3d w(rng.Uniform(-0.15, 0.15), rng.Uniform(-0.15, 0.15),
                              rng.Uniform(-0.15, 0.15));
      const Eigen::Quaterniond quat(Eigen::AngleAxisd(w.norm(), w.normalized()));
      q.segment<4>(i + 3) << quat.w(), quat.x(), quat.y(), quat.z();
      legs.seed = q;
      legs.random_seed = rng.Next();
      absl::StatusOr<kin::IkResult> r = kin::SolveIk(m, ik, legs);
      if (!r.ok() || !r->converged) continue;
      q = r->q;
      double pos = 0.0, rot = 0.0;
      SoleResidual(h, ws, q, &pos, &rot);
      if (pos > 1e-7 || rot > 1e-7) continue;
    }
    targets.push_back(*kin::ComputeFramePose(m, ws, q, kin::FrameIndex(h.hand)));
  }
  return targets;
}

struct Variant {
  std::string name;
  bool prioritized = true;
  bool posture = false;
  bool unreachable = false;
};

void RunVariant(const Humanoid& h, const std::vector<kin::Pose>& hands, const Variant& v,
                const Options& opt) {
  const kin::Model& m = *h.model;
  kin::IkWorkspace ws(m);
  kin::Workspace check(m);
  kin::IkRequest request;
  request.seed = h.seed;
  request.tips = {kLeftSole, kRightSole, kHand};
  request.position_tolerance = kTolerance;
  request.orientation_tolerance = kTolerance;
  if (v.posture) {
    request.objectives.posture_weight = opt.posture_weight;
    request.objectives.posture = h.seed;
  }
  request.targets = {PoseTarget(kLeftSole, h.left_pose, 0), PoseTarget(kRightSole, h.right_pose, 0),
                     PoseTarget(kHand, kin::Pose(), v.prioritized ? 1 : 0)};
  const Eigen::Vector3d shoulder =
      kin::ComputeFramePose(m, check, h.seed, kin::FrameIndex(h.shoulder))->translation;
  std::vector<double> cpu, wall, l0_pos, l0_rot, l1_error, distance;
  int l0_ok = 0, l1_ok = 0, lib_l0_ok = 0;
  double iterations = 0.0, restarts = 0.0, objective_iterations = 0.0;
  for (size_t i = 0; i < hands.size(); ++i) {
    kin::Pose hand = hands[i];
    if (v.unreachable) {
      const Eigen::Vector3d away = (hand.translation - shoulder).normalized();
      hand.translation = shoulder + kUnreachableDistance * away;
    }
    request.targets[2].position = hand.translation;
    request.targets[2].orientation = Eigen::Quaterniond(hand.rotation).normalized();
    request.random_seed = opt.seed + i;
    const double c0 = ThreadCpuUs();
    const auto t0 = std::chrono::steady_clock::now();
    ApplyBudget(opt, request);
    absl::StatusOr<kin::IkResult> r = kin::SolveIk(m, ws, request);
    const auto t1 = std::chrono::steady_clock::now();
    cpu.push_back(ThreadCpuUs() - c0);
    wall.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    if (!r.ok()) {
      std::fprintf(stderr, "%s %s: %s\n", h.name.c_str(), v.name.c_str(),
                   std::string(r.status().message()).c_str());
      return;
    }
    double pos = 0.0, rot = 0.0;
    SoleResidual(h, check, r->q, &pos, &rot);
    l0_pos.push_back(pos);
    l0_rot.push_back(rot);
    l0_ok += pos <= kTolerance && rot <= kTolerance;
    lib_l0_ok += !r->levels.empty() && r->levels[0].converged;
    const kin::Pose got = *kin::ComputeFramePose(m, check, r->q, kin::FrameIndex(h.hand));
    l1_error.push_back((got.translation - hand.translation).norm());
    const bool reached = PositionDeviation(got, hand) <= kTolerance &&
                         RotationDeviation(got, hand) <= kTolerance &&
                         kin::WithinLimits(m, r->q, 1e-12);
    l1_ok += reached;
    if (reached) distance.push_back(ScalarDistance(m, r->q, h.seed));
    iterations += r->iterations;
    restarts += r->restarts;
    objective_iterations += r->objective_iterations;
  }
  const double n = static_cast<double>(hands.size());
  Row()
      .Add("bench", "priorities")
      .Add("model", h.name)
      .Add("variant", v.name)
      .Add("samples", static_cast<int>(hands.size()))
      .Add("l0_ok_rate", 100.0 * l0_ok / n, 3)
      .Add("l0_pos_max_m", Max(l0_pos), 9)
      .Add("l0_rot_max_rad", Max(l0_rot), 9)
      .Add("l0_pos_mean_m", Mean(l0_pos), 9)
      .Add("l1_success_rate", 100.0 * l1_ok / n, 3)
      .Add("l1_pos_err_mean_m", Mean(l1_error), 4)
      .Add("lib_l0_converged_rate", 100.0 * lib_l0_ok / n, 3)
      .Add("dist_seed_mean", Mean(distance), 3)
      .Add("cpu_mean_all_us", Mean(cpu), 1)
      .Add("cpu_median_us", Median(cpu), 1)
      .Add("cpu_max_us", Max(cpu), 0)
      .Add("mean_all_us", Mean(wall), 1)
      .Add("wall_max_us", Max(wall), 0)
      .Add("mean_iterations", iterations / n, 1)
      .Add("mean_restarts", restarts / n, 2)
      .Add("mean_objective_iterations", objective_iterations / n, 1)
      .Print(opt.json);
}

}  // namespace

int RunPriorities(const Options& opt) {
  const std::string urdf = opt.models + "/urdf/talos_full_v2.urdf";
  const Variant variants[] = {
      {"prioritized", true, false, false},
      {"prioritized+posture", true, true, false},
      {"flat", false, false, false},
      {"flat+posture", false, true, false},
      {"prioritized_unreachable", true, false, true},
      {"flat_unreachable", false, false, true},
  };
  for (bool floating : {false, true}) {
    Humanoid h;
    if (absl::Status s = BuildHumanoid(urdf, floating, &h); !s.ok()) {
      std::fprintf(stderr, "skipping priorities: %s\n", std::string(s.message()).c_str());
      return 0;
    }
    int draws = 0;
    const std::vector<kin::Pose> hands = HandTargets(h, opt, &draws);
    if (static_cast<int>(hands.size()) < opt.samples) {
      std::fprintf(stderr, "%s: only %zu hand targets in %d draws\n", h.name.c_str(), hands.size(),
                   draws);
    }
    for (const Variant& v : variants) RunVariant(h, hands, v, opt);
  }
  return 0;
}

}  // namespace kin_bench
