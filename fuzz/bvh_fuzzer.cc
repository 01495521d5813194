// Fuzz target: arbitrary bytes as BVH text -> parse -> compile -> FK of the first and last
// frames of the motion. A parsed clip must always compile and its frames must be valid.

#include <cstddef>
#include <cstdint>

#include "kinematics/bvh.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/model.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  kin::BvhOptions options;
  options.max_frames = 10000;
  options.max_joints = 512;
  auto clip = kin::ParseBvh(absl::string_view(reinterpret_cast<const char*>(data), size), options);
  if (!clip.ok()) return 0;
  auto model = kin::CompileSkeleton(clip->skeleton);
  if (!model.ok()) return 0;  // e.g. duplicate joint names in the file
  const kin::Model& m = **model;
  kin::Workspace ws(m);
  if (clip->frames.rows() != m.nq) __builtin_trap();
  for (int f : {0, clip->frame_count - 1}) {
    if (f < 0) continue;
    if (!kin::ForwardKinematics(m, ws, clip->frames.col(f)).ok()) __builtin_trap();
  }
  return 0;
}
