// SPDX-License-Identifier: Apache-2.0
// File: kinematics/bvh.h
//
// BVH (Biovision Hierarchy) import: the HIERARCHY becomes a Skeleton, the MOTION one
// configuration per frame. Two mappings (BvhOptions::joints):
//
// kChannels (the default): a BVH joint with channels c1..ck becomes k frames chained, each a
// prismatic (Xposition / Yposition / Zposition, along the parent's x / y / z) or revolute
// (Xrotation / Yrotation / Zrotation, about x / y / z) joint; the first carries the joint's
// OFFSET as its rest placement, the last one is named after the BVH joint (the bone frame), the
// others "<joint>:<channel>". Joint names are "<joint>:<channel>". Position channels come first
// (BvhChannelOrder::kPositionsFirst, what common BVH readers do: a joint's position channels
// are its translation wherever the CHANNELS line lists them), then the rotation channels in
// the file's order: for "CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation"
// the bone's local transform is T(offset) T(position) Rz Ry Rx, the BVH convention.
// kFileOrder chains every channel in the file's order instead (a rotation listed before a
// position then rotates the translation). Configuration rows are the joint's channels in
// frame order, joints in file order; BvhClip::channels names each row. Angles are converted
// from degrees to radians and, with unwrap_euler, unwrapped across frames (see there).
//
// kBall: each BVH joint becomes one frame named after it: a ball joint (its rotation channels,
// composed in the file's order, as a unit quaternion per frame) or, when it has position
// channels (the root), a free joint (the position channels as its translation, then the
// rotation). Configuration rows: "<joint>:x/y/z" for a free joint's position, then
// "<joint>:qw/qx/qy/qz". Quaternions are sign-continuous across frames (the first with
// w >= 0). Slerp / squad, ball limits and rotation-aware IK then apply to the joint as a
// whole. A joint with fewer than three rotation channels is still a ball joint: limits
// (ApplyJointLimits) can hold its other axes.
//
// In both, a joint without channels is a fixed frame and an End Site a fixed frame
// "<parent>_End". Positions (OFFSETs, position channels) are in the file's units times `scale`.
//
// Units: BVH files carry no unit. Common values of `scale` to get metres: 0.01 for files in
// centimetres (most exporters: Blender, MotionBuilder, Mixamo), 1 for files in metres, and
// 0.0254 / 0.45 = 0.05644 for the CMU motion-capture database (its files are in units of
// 0.45 in, so that 0.01 gives a figure ~0.25 m tall; with 0.05644 a subject is ~1.7 m). No
// scale is guessed: the caller decides.
#ifndef KINEMATICS_BVH_H_
#define KINEMATICS_BVH_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "kinematics/skeleton.h"

namespace kin {

enum class BvhJoints { kChannels, kBall };
enum class BvhChannelOrder { kPositionsFirst, kFileOrder };

struct BvhOptions {
  double scale = 1.0;  // multiplies every OFFSET and position channel (see Units above)
  BvhJoints joints = BvhJoints::kChannels;
  BvhChannelOrder channel_order = BvhChannelOrder::kPositionsFirst;  // kChannels only
  // kChannels only: each frame's rotation angles of a joint are moved by multiples of 2 pi
  // and, for three distinct axes, possibly replaced by the other angle triple of the same
  // rotation (a + 180, 180 - b, c + 180 degrees), so as to be nearest to the previous frame's:
  // clips hold single-frame flips of ~339 degrees between equivalent triples, which
  // interpolation would otherwise spin through. Every frame's rotation (its FK) is unchanged;
  // BvhClip::unwrapped_values counts the values changed. false: the file's angles as given.
  bool unwrap_euler = true;
  // Joint limits to apply (ApplyJointLimits' format); empty: none (BVH has no limits).
  std::string limits;
  int max_frames = 1000000;
  int max_joints = 4096;
};

// BvhClip
struct BvhClip {
  Skeleton skeleton;
  int frame_count = 0;
  double frame_time = 0.0;  // seconds between frames
  // One configuration per column: nq x frame_count (radians, scaled file units).
  Eigen::MatrixXd frames;
  // Per configuration row: "<joint>:<channel>" as the file names them (kChannels), or
  // "<joint>:x" ... "<joint>:qz" (kBall).
  std::vector<std::string> channels;
  // Angle values changed by unwrap_euler (each by a multiple of 2 pi or to the equivalent
  // triple); 0 when off or nothing needed it.
  int unwrapped_values = 0;
};

// ParseBvh
//
// kInvalidArgument with the line number ("bvh line N: ...") for a malformed file: unknown
// keywords, a missing brace, a bad channel name or count, a non-numeric value, a frame count
// that disagrees with the number of values, and so on; also for:
//   - a joint name that is not valid UTF-8, holds a control character or is longer than
//     kMaxNameBytes - 10 bytes (room for the ":Xrotation" suffix; text.h CheckName),
//   - joints nested deeper than 256 below ROOT, more than options.max_joints joints, more than
//     options.max_frames frames,
//   - a header that declares more frames x channels than the rest of the text can hold (each
//     value needs at least 2 bytes): refused before anything is sized from it, so memory grows
//     only with the input (the frame matrix is at most 4 bytes per input byte),
//   - a value whose magnitude after scaling is beyond kMaxCoordinate (skeleton.h).
// The hierarchy is read with an explicit stack (no recursion). Messages echo the file's words
// bounded (Echo).
[[nodiscard]] absl::StatusOr<BvhClip> ParseBvh(absl::string_view text,
                                               const BvhOptions& options = {});

// ApplyJointLimits
//
// Sets joint limits from a text (a limits file), on any skeleton (a BVH import in either
// mapping, a URDF, a message). One joint per line: its joint name (FrameSpec::joint_name, or
// the frame name when that is empty), then a lower and an upper bound per degree of freedom
// (JointNv: 1 for revolute / prismatic, 3 for ball: a box on the rotation vector's x, y, z, 6
// for free: position x, y, z then rotation vector); angles in degrees, lengths in the file's
// units, multiplied by `length_scale` (the BVH scale). "-inf" / "inf" leave a side open. '#'
// starts a comment; blank lines are skipped. Example (kBall):
//   LeftForeArm  -5 5  -150 0  -5 5     # the elbow: bends about y only
// kInvalidArgument "limits line N: ..." for an unknown joint, a fixed joint, a wrong number of
// bounds, a value that is not a number, lower > upper, or a joint given twice. The skeleton is
// validated afterwards by the caller (ValidateSkeleton bounds the ball boxes).
[[nodiscard]] absl::Status ApplyJointLimits(absl::string_view text, double length_scale,
                                            Skeleton* skeleton);

// LoadBvhFile
//
// Reads `path` (ReadFile, file.h: its errors name the path and the reason) and parses it.
[[nodiscard]] absl::StatusOr<BvhClip> LoadBvhFile(const std::string& path,
                                                  const BvhOptions& options = {});

}  // namespace kin

#endif  // KINEMATICS_BVH_H_
