// File: kinematics/bvh.h
//
// BVH (Biovision Hierarchy) import: the HIERARCHY becomes a Skeleton that reproduces each
// joint's channels exactly, in the order the file declares them, and the MOTION becomes one
// configuration per frame.
//
// Mapping: a BVH joint with channels c1..ck becomes k frames chained in that order, each a
// prismatic (Xposition / Yposition / Zposition, along the parent's x / y / z) or revolute
// (Xrotation / Yrotation / Zrotation, about x / y / z) joint; the first carries the joint's
// OFFSET as its rest placement, the last one is named after the BVH joint (the bone frame), the
// others "<joint>:<channel>". So for "CHANNELS 3 Zrotation Yrotation Xrotation" the bone's
// local transform is T(offset) Rz Ry Rx, the BVH convention. Joint names are "<joint>:<channel>".
// A joint without channels is a fixed frame; an End Site is a fixed frame "<parent>_End".
// The configuration layout is then exactly the channel order of a MOTION line, with angles
// converted from degrees to radians (positions are kept in the file's units, times `scale`).

#ifndef KINEMATICS_BVH_H_
#define KINEMATICS_BVH_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "kinematics/skeleton.h"

namespace kin {

struct BvhOptions {
  double scale = 1.0;  // multiplies every OFFSET and position channel (e.g. 0.01 for cm -> m)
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
  // Per configuration index: "<joint>:<channel>" as the file names them.
  std::vector<std::string> channels;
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

// LoadBvhFile
//
// Reads `path` (ReadFile, file.h: its errors name the path and the reason) and parses it.
[[nodiscard]] absl::StatusOr<BvhClip> LoadBvhFile(const std::string& path,
                                                  const BvhOptions& options = {});

}  // namespace kin

#endif  // KINEMATICS_BVH_H_
