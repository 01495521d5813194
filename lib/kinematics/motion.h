// SPDX-License-Identifier: Apache-2.0
// File: kinematics/motion.h
//
// Motion clips: one configuration of a Model per frame, frames evenly spaced in time (what a
// BVH file's MOTION section holds, bvh.h), and the editing utilities animation tools need:
// checking, resampling, cutting, looping, crossfading, blending, mirroring left / right and
// splitting the root's ground trajectory from an in-place clip.
//
// Every function is a pure function of its arguments (no state; safe from any thread).
// Configurations follow configuration.h's layout; blends work on the manifold (scalars
// linearly, ball / free rotations by slerp on the shortest arc, free positions linearly).

#ifndef KINEMATICS_MOTION_H_
#define KINEMATICS_MOTION_H_

#include <array>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "kinematics/interpolation.h"
#include "kinematics/model.h"

namespace kin {

// Motion
//
// A clip: one configuration of a Model per frame, frames evenly spaced in time.
struct Motion {
  double frame_time = 0.0;  // seconds between frames, finite and > 0
  Eigen::MatrixXd frames;   // nq x frame_count, each column a valid configuration
  int frame_count() const { return static_cast<int>(frames.cols()); }
};

// kMaxMotionFrames
//
// Largest number of frames a utility produces (ResampleMotion at a high rate): 1e6.
inline constexpr int kMaxMotionFrames = 1000000;

// CheckMotion
//
// OK when `motion` is a valid clip of `model`. Otherwise kInvalidArgument naming the field and
// the value: frame_time not finite and > 0, frames.rows() != model.nq, zero frames, or a column
// that is not a valid configuration ("frames[k]." followed by CheckConfiguration's message).
[[nodiscard]] absl::Status CheckMotion(const Model& model, const Motion& motion);

// ResampleMotion
//
// The clip at `rate_hz` frames per second over the same duration D = (N - 1) * frame_time:
// new frame j at time j / rate_hz for every j with j / rate_hz <= D (within 1e-9 of a new
// frame step, so the end is not lost to rounding; the last new frame is at or before the end),
// interpolated through the original frames with InterpolateKeyframes and `options` (scalar
// linear or cubic, rotation slerp or squad; default linear + slerp). The new frame_time is
// 1 / rate_hz. A one-frame clip stays one frame.
// kInvalidArgument for an invalid motion (CheckMotion) or a rate that is not finite and > 0;
// kResourceExhausted when the result would have more than kMaxMotionFrames frames.
[[nodiscard]] absl::StatusOr<Motion> ResampleMotion(const Model& model, const Motion& motion,
                                                    double rate_hz,
                                                    const InterpolationOptions& options = {});

// CutMotion
//
// Frames [first_frame, first_frame + frame_count) of `motion` (frame_count 0: up to the end),
// same frame_time. kInvalidArgument naming the value when frame_time is not finite and > 0,
// first_frame is outside [0, N), frame_count is negative or first_frame + frame_count > N.
// (The configurations are copied as they are; CheckMotion checks them against a model.)
[[nodiscard]] absl::StatusOr<Motion> CutMotion(const Motion& motion, int first_frame,
                                               int frame_count);

// BlendConfigurations
//
// (1 - w) a + w b per joint on the manifold: revolute / prismatic values and free-joint
// positions linearly (no angle wrapping), ball and free-joint rotations by slerp along the
// shortest arc (a * exp(w log(a^-1 b)); w = 0 gives a's quaternion, w = 1 b's up to sign).
// Preconditions (not checked, assert only): a and b have model.nq values with unit
// quaternions (CheckConfiguration). w is usually in [0, 1]; other values extrapolate.
Eigen::VectorXd BlendConfigurations(const Model& model, const Eigen::VectorXd& a,
                                    const Eigen::VectorXd& b, double w);

// SmoothStep
//
// 3 x^2 - 2 x^3 for x clamped to [0, 1]: the blend weight of LoopMotion and CrossfadeMotions.
double SmoothStep(double x);

// LoopMotion
//
// A clip that plays cyclically without a seam. With N frames and b = blend_frames, the result
// has N - b frames: frame i < b is BlendConfigurations(q[N - b + i], q[i], SmoothStep((i + 1) /
// (b + 1))), frames b .. N - b - 1 are unchanged. So the last frame N - b - 1 is followed, when
// looping, by frame 0, which is mostly the original frame N - b: the clip's end flows into its
// start across the b blended frames. b = 0 returns the clip unchanged.
// Every joint is blended, the root included: a clip that travels (a walk) then slides back
// across the blend. Loop such a clip after ExtractRootMotion (loop `in_place`, and re-apply the
// trajectory's per-cycle displacement yourself).
// kInvalidArgument for an invalid motion (CheckMotion) or blend_frames outside [0, N / 2]
// (the blended start and the tail it absorbs must not overlap).
[[nodiscard]] absl::StatusOr<Motion> LoopMotion(const Model& model, const Motion& motion,
                                                int blend_frames);

// CrossfadeMotions
//
// `a` then `b`, the last k = blend_frames frames of a overlapping the first k of b: the result
// has Na + Nb - k frames: a's frames 0 .. Na - k - 1, then for i < k
// BlendConfigurations(a[Na - k + i], b[i], SmoothStep((i + 1) / (k + 1))), then b's frames
// k .. Nb - 1. The frame_time is a's.
// kInvalidArgument for an invalid motion (CheckMotion, the message says "a: " or "b: "),
// frame times that differ by more than 1e-9 relative (naming both), blend_frames outside
// [0, min(Na, Nb)].
[[nodiscard]] absl::StatusOr<Motion> CrossfadeMotions(const Model& model, const Motion& a,
                                                      const Motion& b, int blend_frames);

// MirrorOptions
struct MirrorOptions {
  // Normal of the mirror plane through the world origin: 0 x, 1 y, 2 z.
  int axis = 0;
  // Left / right frame pairs by frame name (order within a pair does not matter). For each pair
  // (a, b), the frames "a:<channel>" and "b:<channel>" (a BVH import's channel frames, bvh.h)
  // are paired as well when both exist. Frames in no pair are their own mirror image.
  // When empty, pairs are found by name (MirrorPartnerName).
  std::vector<std::pair<std::string, std::string>> pairs;
};

// MirrorPartnerName
//
// The name-matching rule of MirrorMotion: the first of these rules that applies to `name`
// gives the partner's name (a frame with that name must then exist to form a pair):
//   1. "Left" <-> "Right": every occurrence of either is swapped ("LeftArm:Zrotation" <->
//      "RightArm:Zrotation");
//   2. "left" <-> "right", the same;
//   3. a leading "L" or "R" followed by an upper-case ASCII letter ("LHipJoint" <->
//      "RHipJoint"; "LowerBack" has none);
//   4. a leading "l_" <-> "r_" or "L_" <-> "R_" ("l_arm" <-> "r_arm");
//   5. "_l" <-> "_r" or "_L" <-> "_R" at the end of the name or followed by a character that
//      is not an ASCII letter or digit ("hand_l" <-> "hand_r", "arm_l:Zrotation"; every such
//      occurrence is swapped).
// Returns `name` itself when no rule applies.
std::string MirrorPartnerName(const std::string& name);

// MirrorMotion
//
// Reflects the motion across the plane through the world origin with normal `options.axis`
// (M = that reflection), swapping left and right: for every frame f with partner g (f itself
// when unpaired), the world pose of g in the mirrored motion is M * world_T_f * M (rotation
// M R M, position M p), at every frame. Per joint: a revolute value keeps its sign when the
// partner's axis is -M times the frame's axis and flips when it is +M times it; a prismatic
// value the opposite; a ball quaternion (w, v) becomes (w, -M v); a free joint's position
// p becomes M p and its quaternion as a ball's.
// Requires the skeleton to be mirror-symmetric at rest for those pairs: each pair has partner
// parents, equal joint types, rest positions p_g = M p_f and rest rotations R_g = M R_f M
// (within 1e-9), scalar axes a_g = +-M a_f, and mimics of partner leaders with equal
// multipliers and offsets consistent with the sign mapping.
// kInvalidArgument for an invalid motion (CheckMotion), an axis outside [0, 2], a pair naming
// the same frame twice or a frame in two pairs, and the first pair / field that is not
// symmetric (naming both frames, the field and the values); kNotFound for a pair naming an
// unknown frame.
[[nodiscard]] absl::StatusOr<Motion> MirrorMotion(const Model& model, const Motion& motion,
                                                  const MirrorOptions& options);

// RootTrajectory
//
// The ground trajectory of a clip's root: per frame k, the world transform
//   world_T_ground(k) = Translation(position.col(k)) * Rotation(heading[k] about up_axis),
// position.col(k) having its up component 0 (the root's horizontal position), heading the
// twist of the root's world rotation about the up axis (swing-twist decomposition, radians,
// unwrapped across frames: consecutive values differ by at most pi).
struct RootTrajectory {
  int up_axis = 1;              // 0 x, 1 y (BVH's convention), 2 z
  Eigen::Matrix3Xd position;    // 3 x N, world frame, up component 0
  std::vector<double> heading;  // N angles, radians
};

// RootMotionResult
struct RootMotionResult {
  // The clip with the root's horizontal position and heading removed: the root frame's world
  // pose at frame k is world_T_ground(k)^-1 * the original one (horizontal position 0, heading
  // 0, height and the remaining swing kept). Every other joint is unchanged.
  Motion in_place;
  RootTrajectory trajectory;
  std::string root_frame;  // the frame whose pose the trajectory follows
};

// ExtractRootMotion
//
// Splits the root joint's motion into a ground trajectory and an in-place clip, so that for
// every frame F below the root bone (and the root bone itself), world_T_F(original, k) =
// world_T_ground(k) * world_T_F(in_place, k).
// The root bone: the model's root frame must have exactly one child c. Either c has a free
// joint (root_frame = c), or c starts a BVH import's channel chain (bvh.h: frames
// "<bone>:<channel>" each with one child, ending at the frame "<bone>" = root_frame) made of
// prismatic joints with mutually orthogonal axes followed by either three revolute joints about
// distinct coordinate axes (+x, +y, +z) or a ball joint, all but the first frame at zero rest
// position and identity rest rotation. The chain's values are re-solved per frame (the Euler
// angles nearest the original ones); its intermediate frames' poses are not kept by the
// recomposition above, only root_frame's and its descendants'.
// kInvalidArgument for an invalid motion (CheckMotion), an up_axis outside [0, 2], a root that
// is not of that form (naming the frame and why), or a frame whose in-place pose the chain
// cannot represent (prismatic axes that do not span the needed translation).
[[nodiscard]] absl::StatusOr<RootMotionResult> ExtractRootMotion(const Model& model,
                                                                 const Motion& motion,
                                                                 int up_axis = 1);

namespace internal {

// ChannelChainEnd
//
// When `frame` is a BVH import's intermediate channel frame (bvh.h): named "<bone>:<channel>"
// (channel one of [XYZ]position / [XYZ]rotation), with exactly one child, and its chain of
// single children named "<bone>:<channel>" reaches the frame named "<bone>": that frame's index.
// Otherwise -1. `children` lists each frame's children (ChildrenOf).
int ChannelChainEnd(const Model& model, int frame, const std::vector<std::vector<int>>& children);

// ChildrenOf: each frame's children, in model order.
std::vector<std::vector<int>> ChildrenOf(const Model& model);

// EulerAngles
//
// Angles (a, b, c), radians, with r = Rot(axes[0], a) * Rot(axes[1], b) * Rot(axes[2], c)
// about the coordinate axes axes[0..2] (distinct, 0 x 1 y 2 z), of the two equivalent triples
// (a, b, c) and (a + pi, pi - b, c + pi), each angle shifted by whole turns, the one nearest
// `reference` (sum of squared differences). Exact reconstruction within rounding, gimbal lock
// included (where the split between a and c is arbitrary).
Eigen::Vector3d EulerAngles(const Eigen::Matrix3d& r, const std::array<int, 3>& axes,
                            const Eigen::Vector3d& reference);

}  // namespace internal
}  // namespace kin

#endif  // KINEMATICS_MOTION_H_
