// SPDX-License-Identifier: Apache-2.0
// File: kinematics/motion_ik.h
//
// Motion-level IK: tools that run warm-started IK over every frame of a clip (Motion,
// motion.h) so that the joint motion stays continuous from frame to frame.
//   - DetectContacts: when a frame (a toe, a heel: usually an end site) is planted on the ground.
//   - SolveMotion: edit a clip with goals over ranges of frames (follow the clip, offset it,
//     hold a world position, aim) and planted contacts, keeping the rest of the clip's style
//     (a posture pull toward each frame of the clip).
//   - RetargetMotion: carry a clip from one skeleton onto another (a scaled copy, a humanoid
//     robot) through the positions of mapped end effectors relative to a root frame.
//
// Units: the model's (metres for URDF; file units times BvhOptions::scale for BVH), radians,
// seconds. World means the model's root frame. Every function is thread-compatible: the Models
// may be shared, nothing is kept between calls. Not converging at a frame is a result
// (MotionFrameResult::converged false with the best configuration), never an error.

#ifndef KINEMATICS_MOTION_IK_H_
#define KINEMATICS_MOTION_IK_H_

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "kinematics/ik/ik.h"
#include "kinematics/model.h"
#include "kinematics/motion.h"

namespace kin {

// ContactOptions
//
// A frame is in contact at clip frame k while its world origin is within `height_threshold`
// of the ground (along `up_axis`) and moves slower than `speed_threshold`; a run of at least
// `min_frames` consecutive such frames is one contact.
struct ContactOptions {
  int up_axis = 1;                 // world axis pointing up: 0 x, 1 y (BVH), 2 z (URDF robots)
  double height_threshold = 0.05;  // model units above the ground, finite and >= 0
  // Model units per second, finite and > 0. The speed at frame k is the smaller of the backward
  // and forward finite differences |p_k - p_(k-1)| / frame_time and |p_(k+1) - p_k| /
  // frame_time (the one that exists at the clip's ends; 0 for a one-frame clip), so the first
  // and last frames of a plant, whose other side moves, count as stationary.
  double speed_threshold = 0.5;
  // Up coordinate of the ground (model units, finite). Unset: the lowest up coordinate any of
  // the frames asked for reaches over the clip.
  std::optional<double> ground_height;
  int min_frames = 3;  // >= 1: shorter runs are not contacts
};

// Contact: one planted run of a frame.
struct Contact {
  std::string frame;    // the frame's name, as asked for
  int first_frame = 0;  // first clip frame of the run
  int frame_count = 0;  // length of the run (>= ContactOptions::min_frames)
  // Planted world position of the frame's origin: the mean of its world position over the run,
  // every coordinate (the up one too: the clip's own contact height is kept, not snapped to the
  // ground).
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

// DetectContacts
//
// The contacts of each frame of `frames` over `motion` (FK of every clip frame), ordered by
// frame as asked for, then by first_frame; the runs of one frame never overlap. An empty clip
// or an empty `frames` gives no contacts.
// Status codes: kInvalidArgument naming the field and value for motion.frames with a row count
// other than model.nq, a non-finite or non-positive motion.frame_time, a clip column that is
// not a valid configuration (CheckConfiguration; the column named), up_axis outside 0..2, a
// threshold or ground_height that is negative / non-finite, min_frames < 1; kNotFound naming
// every unknown frame.
[[nodiscard]] absl::StatusOr<std::vector<Contact>> DetectContacts(
    const Model& model, const Motion& motion, absl::Span<const std::string> frames,
    const ContactOptions& options = {});

// MotionGoalKind: what a MotionGoal asks of its frame at each clip frame k of its range.
enum class MotionGoalKind {
  // The point's world position in clip frame k (and the frame's world orientation when
  // MotionGoal::orientation): it stays where the clip had it while other goals change the body.
  kFollowClip,
  // The point's world position in clip frame k plus MotionGoal::offset (world), and the clip's
  // orientation when MotionGoal::orientation.
  kOffset,
  // MotionGoal::position (world) at every frame of the range.
  kFixedPosition,
  // The frame's axis MotionGoal::look_at.axis (frame axes) aims at look_at.point (world); see
  // IkLookAt. No position goal.
  kLookAt,
};
// "follow_clip", "offset", "fixed_position", "look_at".
const char* MotionGoalKindName(MotionGoalKind kind);

// MotionGoal: one goal applied over a range of clip frames.
struct MotionGoal {
  MotionGoalKind kind = MotionGoalKind::kFollowClip;
  std::string frame;  // frame name (Model::frame_names); kNotFound when unknown
  Eigen::Vector3d point_in_frame = Eigen::Vector3d::Zero();  // model units, in `frame`'s axes
  int first_frame = 0;  // first clip frame of the range, in [0, frame_count)
  // Number of frames of the range (>= 0); 0: to the end of the clip. The range must end within
  // the clip.
  int frame_count = 0;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();    // kOffset: added to the clip position, world
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // kFixedPosition: world
  IkLookAt look_at;                                    // kLookAt: axis in frame axes, point world
  // kFollowClip / kOffset: also hold the frame's world orientation of clip frame k.
  bool orientation = false;
  // IkTarget weights (finite, > 0) and priority level (>= 0, 0 the highest); see ik.h.
  double position_weight = 1.0;
  double orientation_weight = 1.0;
  int priority = 0;
};

// SolveMotionOptions
struct SolveMotionOptions {
  // Per-frame IK template: method, tolerances, max_iterations, max_attempt_iterations, limits,
  // locked / active joints, chain, joint weights, objectives, max_joint_step, continuity_radius,
  // cancelled, and the deadline (for the whole clip: frames after it keep their seed and report
  // StopReason::kDeadline) are used as given. Its seed and targets must be empty
  // (kInvalidArgument otherwise): they are set per frame. Restarts are turned off (a restart
  // would jump to another branch) and continuity is kFirstSolution (with one attempt there is
  // nothing to choose between).
  IkRequest ik;
  std::vector<MotionGoal> goals;
  // When not empty: DetectContacts(model, motion, contact_frames, contacts) and each contact
  // planted (a kFixedPosition goal at Contact::position on the frame's origin over its run,
  // weight 1, priority 0).
  std::vector<std::string> contact_frames;
  ContactOptions contacts;
  // > 0 (finite): ik.objectives.posture_weight, with ik.objectives.posture = clip frame k (the
  // pull toward the clip's own pose, which keeps its style; IkObjectives run once the goals
  // have converged). 0: the template's objectives are used unchanged.
  double posture_weight = 1e-3;
  // >= 1. Above 1, the clip is split into that many contiguous chunks (at most one per frame)
  // solved in parallel (std::thread, one IkWorkspace each), each chunk's first frame seeded with
  // the clip's own configuration as frame 0 is. Continuity across a seam is reported (the
  // joint_step of the chunk's first frame), not guaranteed. ik.cancelled is then called from
  // every chunk's thread: it must be thread-safe.
  int threads = 1;
};

// MotionFrameResult: the solve of one clip frame.
struct MotionFrameResult {
  // Every goal active at this frame met (IkResult::converged). A frame without any active goal
  // keeps its seed and counts as converged.
  bool converged = false;
  double position_error = 0.0;     // worst over the frame's goals, model units
  double orientation_error = 0.0;  // worst over the frame's goals, radians
  // Largest per-joint change from the previous frame's solution (radians or model units; ball /
  // free rotations by angle, free positions by distance; unbounded revolute joints modulo
  // 2 pi). 0 at frame 0.
  double joint_step = 0.0;
  // Largest per-joint difference from the clip's own frame (same measure).
  double clip_deviation = 0.0;
  int iterations = 0;  // IK iterations spent on the frame
  StopReason stop = StopReason::kConverged;
};

// SolveMotionResult
struct SolveMotionResult {
  Motion motion;  // the solved clip: same frame_time and frame count as the input
  std::vector<MotionFrameResult> frames;  // one per clip frame
  std::vector<Contact> contacts;          // the contacts planted (DetectContacts' order)
  std::vector<int> chunk_starts;          // first frame of each parallel chunk ({0} serial)
  int frames_converged = 0;
  double max_joint_step = 0.0;  // largest MotionFrameResult::joint_step
  int max_joint_step_frame = 0;
  // The input clip's own largest per-joint change between consecutive frames (same measure),
  // to compare max_joint_step with.
  double clip_max_joint_step = 0.0;
  double max_position_error = 0.0;     // over frames, model units
  double max_orientation_error = 0.0;  // over frames, radians
};

// SolveMotion
//
// Solves every frame of `motion` in order against the goals active at it (and the planted
// contacts). Frame k is warm-started from the previous frame's solution advanced by the clip's
// own change between the two frames: seed_k = solution_(k-1) (+) (clip_k (-) clip_(k-1)) on the
// configuration manifold (Integrate / Difference, configuration.h); frame 0, and the first
// frame of each parallel chunk, is seeded with the clip's configuration. A frame without any
// active goal is its seed.
// Status codes: kInvalidArgument naming the field and value for a malformed clip (as
// DetectContacts), ik.seed or ik.targets not empty, a goal range outside the clip, a non-finite
// goal value, a weight <= 0, a negative priority, threads < 1, a negative or non-finite
// posture_weight, and whatever SolveIk refuses in the template (its message prefixed with
// "ik: "); kNotFound naming the unknown goal or contact frames.
[[nodiscard]] absl::StatusOr<SolveMotionResult> SolveMotion(const Model& model,
                                                            const Motion& motion,
                                                            const SolveMotionOptions& options);

// RetargetOptions
struct RetargetOptions {
  // Source frame -> target frame. Empty: source frames matched by name with the target's
  // frames, exactly first, then ignoring case and every character that is not a letter or a
  // digit ("Left_Foot" ~ "leftfoot"); unmatched frames are ignored. The root frames (index 0)
  // are never mapped. kNotFound naming an unknown frame of an explicit map.
  std::vector<std::pair<std::string, std::string>> frame_map;
  // Source frames whose positions become position goals on their mapped target frames (hands,
  // feet). Empty: every mapped source frame none of whose descendants is mapped. Each must be
  // mapped (kInvalidArgument otherwise).
  std::vector<std::string> end_effectors;
  // Target length / source length (finite, >= 0). 0: automatic, the ratio of the summed rest
  // lengths of the root -> end effector chains (target over source; the length of a chain is
  // the sum of the distances between consecutive frame origins in the neutral configuration,
  // NeutralConfiguration).
  double scale = 0.0;
  // The pelvis frames. Empty source_root: the deepest frame that is an ancestor of (or is) every
  // source end effector. Empty target_root: source_root's mapped frame when it is mapped, else
  // the same rule on the target end effectors.
  std::string source_root;
  std::string target_root;
  // Rotation from source world axes to target world axes (a unit quaternion), facing included:
  // a Y-up BVH onto a Z-up robot is Rx(+90 deg); a CMU clip (facing +z at rest) onto a robot
  // facing +x is Rz(+90 deg) * Rx(+90 deg).
  Eigen::Quaterniond source_to_target = Eigen::Quaterniond::Identity();
  // Source frames (mapped) whose contacts are detected on the source clip (ContactOptions in
  // source units and axes) and planted on their mapped target frames: over each run, the goal
  // is held at the mean of its retargeted position.
  std::vector<std::string> contact_frames;
  ContactOptions contacts;
  IkRequest ik;  // per-frame template, as SolveMotionOptions::ik
  // > 0: ik.objectives.posture_weight with the posture at the seed (minimal displacement from
  // the previous frame's solution); 0: the template's objectives unchanged.
  double posture_weight = 1e-3;
  // Target configuration at which frame 0 starts (size target.nq). Empty: the target's
  // MidRangeConfiguration (and the root joints set from the source root, see RetargetMotion).
  Eigen::VectorXd seed;
};

// RetargetResult
struct RetargetResult {
  Motion motion;  // target configurations, one per source frame, the source's frame_time
  // Per frame, as SolveMotion; clip_deviation is measured from the reference configuration
  // (RetargetOptions::seed or the mid-range one, with the root joints at their frame values).
  std::vector<MotionFrameResult> frames;
  // Per frame, the largest end-effector goal position error, target units.
  std::vector<double> tracking_error;
  double scale = 0.0;  // the scale used (given or automatic)
  std::vector<std::pair<std::string, std::string>> frame_map_used;      // source -> target
  std::vector<std::pair<std::string, std::string>> end_effectors_used;  // source -> target
  std::string source_root_used;
  std::string target_root_used;
  // True when the target root frame has moving joints above it (a free joint, BVH root
  // channels): they are set per frame to the mapped root trajectory and locked.
  bool root_moving = false;
  // The mapped root trajectory, target world: position_k = scale * source_to_target *
  // source_root_position_k, orientation_k = source_to_target * R_source_k * R_source_rest^T *
  // source_to_target^-1 * R_target_rest (R_rest: the root frames' world orientations in the
  // neutral configuration). For a fixed-base target (root_moving false, e.g. TALOS' URDF), the
  // motion is solved relative to its fixed root and this is where to place the robot.
  Eigen::Matrix3Xd root_positions;
  std::vector<Eigen::Quaterniond> root_orientations;
  std::vector<Contact> contacts;  // planted: source frame names, positions in the mapped world
  int frames_converged = 0;
  double max_joint_step = 0.0;  // largest MotionFrameResult::joint_step
  int max_joint_step_frame = 0;
};

// RetargetMotion
//
// Per frame k, the goals are the source end effectors' positions relative to the source root
// frame, rotated by source_to_target, scaled, and expressed relative to the target root:
// goal_k = root_T_k * (scale * M * R_source_k^T * (p_ee_k - p_root_k)), M the rest alignment
// R_target_rest^T * source_to_target * R_source_rest. When the target root frame has moving
// joints above it, they are first solved (IK on the root frame's full pose, only those joints
// moving) to the mapped root trajectory (RetargetResult::root_positions / root_orientations),
// then locked, and root_T_k is the root frame's pose so reached: the goals are
// scale * source_to_target * p_ee_k in the world. Otherwise root_T_k is the fixed root pose.
// Frames are solved in order with SolveMotion's warm start (seed_k = solution_(k-1), the root
// joints at their frame-k values), restarts off, joint limits as the template says (respected
// by default).
// Status codes: kInvalidArgument naming the field and value for a malformed source clip (as
// DetectContacts), ik.seed or ik.targets not empty, a seed of the wrong size, a negative or
// non-finite scale, a non-unit source_to_target, an end effector or contact frame that is not
// mapped, no end effector, a root that is not an ancestor of every end effector, an automatic
// scale with a zero source length; kNotFound naming unknown frames.
[[nodiscard]] absl::StatusOr<RetargetResult> RetargetMotion(const Model& source,
                                                            const Motion& source_motion,
                                                            const Model& target,
                                                            const RetargetOptions& options);

}  // namespace kin

#endif  // KINEMATICS_MOTION_IK_H_
