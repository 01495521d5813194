// SPDX-License-Identifier: Apache-2.0
// File: kinematics/bvh_export.h
//
// BVH export: any Model (a URDF robot, a skeleton message, a BVH import) and a Motion of it as a
// BVH file that ParseBvh (bvh.h) reads back to the same forward kinematics.
//
// Mapping (model frame -> BVH):
//   - A BVH import's channel chain (frames "<bone>:<channel>" ending at "<bone>", bvh.h) is one
//     BVH joint named "<bone>"; every other frame is its own BVH joint. A joint's local
//     transform is the product of its frames' parent_T_child.
//   - ROOT: the root frame's only child; when the root frame has no or several children, a
//     ROOT named after the root frame ("world_root" when that is "world", ParseBvh's own root
//     frame name) with OFFSET 0 and CHANNELS 0. The root frame's own name is otherwise not
//     written (ParseBvh calls its root "world"; its pose is the identity either way).
//   - OFFSET: the joint's local translation at the neutral configuration, / scale.
//   - CHANNELS 6 (Xposition Yposition Zposition Zrotation Yrotation Xrotation) when the local
//     translation varies (a prismatic or free joint, or a rest offset after a moving rotation
//     within a channel chain); 3 (Zrotation Yrotation Xrotation) when only the rotation varies
//     or it is constant but not the identity; 0 when the local transform is constant with an
//     identity rotation (fixed frames). Positions are (translation - OFFSET) / scale; the
//     rotation values are the ZYX Euler angles in degrees of the joint's whole local rotation
//     (rest orientation * joint motion), T(offset + position) Rz Ry Rx, unwrapped across frames:
//     frame 0 takes the triple nearest (0, 0, 0), each later frame the equivalent triple nearest
//     the previous frame's (internal::EulerAngles).
//   - End Site: a fixed leaf frame with an identity rest rotation whose name is "<parent
//     joint>_End" (what ParseBvh names an End Site). Other leaf frames are JOINTs without
//     children (ParseBvh reads them; their names survive the round trip).
// Numbers are written with `precision` significant digits (17: the round trip is exact up to
// the degree <-> radian conversion).

#ifndef KINEMATICS_BVH_EXPORT_H_
#define KINEMATICS_BVH_EXPORT_H_

#include <string>

#include "absl/status/statusor.h"
#include "kinematics/model.h"
#include "kinematics/motion.h"

namespace kin {

// BvhExportOptions
struct BvhExportOptions {
  // Output units = model units / scale (the inverse of BvhOptions::scale: import with the same
  // scale to get the model's units back). Finite and > 0.
  double scale = 1.0;
  // Significant digits of every number, in [1, 17]; 17 reads back exactly.
  int precision = 17;
};

// WriteBvh
//
// The model's hierarchy and `motion` as BVH text (mapping above); the frame time is the
// motion's. ParseBvh(text, {.scale = options.scale}) gives a skeleton whose frames named like
// the model's (every frame but the root and the channel chains' intermediate frames) have the
// same world poses at every frame, within rounding.
// kInvalidArgument for an invalid motion (CheckMotion), a scale not finite and > 0, a precision
// outside [1, 17], a frame whose name is not a valid BVH token (whitespace or a brace, naming
// it) or longer than ParseBvh accepts (kMaxNameBytes - 10 bytes), a joint nested deeper than
// 256 below the ROOT (ParseBvh's limit), and a name the re-import would create twice (e.g. a
// frame named "world" below the root, or "a:Zrotation" that is not one of a's channel frames),
// naming it.
[[nodiscard]] absl::StatusOr<std::string> WriteBvh(const Model& model, const Motion& motion,
                                                   const BvhExportOptions& options = {});

}  // namespace kin

#endif  // KINEMATICS_BVH_EXPORT_H_
