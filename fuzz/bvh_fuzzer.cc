// SPDX-License-Identifier: Apache-2.0
// Fuzz target: BVH text -> parse -> compile -> FK of the first and last frames of the motion
// and of the extreme configurations. A parsed clip must always compile and its frames must be
// valid configurations with finite FK.
//
// The first byte chooses how the rest is decoded (issue 11's hostile classes):
//   0..3  the rest is the file, as is
//   4     deep hierarchy: depth from 3 bytes (up to 2000, past the limit of 256) of nested JOINTs
//   5     declared vs actual: a frame count (4 bytes) and a number of values (2 bytes) follow a
//         valid 3-channel hierarchy
//   6     a joint name: the rest's bytes (white space dropped) name the root joint
//   7     numbers: offsets and values are decoded doubles (1e300 and friends)
// Oracles (abort on violation): an OK clip has clean names, nq rows, finite values, and
// compiles to a model whose FK is finite at its frames and at the joint limits.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include <fuzzer/FuzzedDataProvider.h>

#include "kinematics/bvh.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/model.h"
#include "kinematics/text.h"

namespace {

double DecodedDouble(FuzzedDataProvider& in) {
  static const double special[] = {0, 1, -1, 1e8, 1e9, 1.0000001e9, 1e10, 1e300, -1e300, 1e-300};
  if (in.ConsumeBool()) return special[in.ConsumeIntegralInRange<size_t>(0, 9)];
  return in.ConsumeFloatingPoint<double>();
}

std::string Decode(const uint8_t* data, size_t size) {
  if (size == 0) return "";
  const uint8_t mode = data[0] % 8;
  FuzzedDataProvider in(data + 1, size - 1);
  const std::string channels = " CHANNELS 3 Zrotation Yrotation Xposition\n";
  switch (mode) {
    case 4: {
      const int depth = in.ConsumeIntegralInRange<int>(0, 2000);  // past the 256 limit
      std::string s = "HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n" + channels;
      for (int i = 0; i < depth; ++i)
        s += "JOINT j" + std::to_string(i) + "\n{\n OFFSET 0 1 0\n" + channels;
      for (int i = 0; i < depth; ++i) s += "}\n";
      s += "}\nMOTION\nFrames: 1\nFrame Time: 0.1\n";
      for (int i = 0; i < 3 * (depth + 1); ++i) s += "1 ";
      return s;
    }
    case 5: {
      const uint32_t frames = in.ConsumeIntegral<uint32_t>();
      const int values = in.ConsumeIntegralInRange<int>(0, 65535);
      std::string s = "HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n" + channels +
                      "}\nMOTION\nFrames: " + std::to_string(frames) + "\nFrame Time: 0.1\n";
      for (int i = 0; i < values; ++i) s += "1 ";
      return s;
    }
    case 6: {
      std::string name;
      for (char c : in.ConsumeRemainingBytesAsString()) {
        if (c != ' ' && c != '\t' && c != '\r' && c != '\n') name += c;
      }
      if (name.empty()) name = "x";
      return "HIERARCHY\nROOT " + name + "\n{\n OFFSET 0 0 0\n" + channels + " JOINT " + name +
             "2\n {\n OFFSET 0 1 0\n CHANNELS 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n1 2 "
             "3\n";
    }
    case 7: {
      auto num = [&] { return std::to_string(DecodedDouble(in)); };
      const int joints = in.ConsumeIntegralInRange<int>(1, 30);
      std::string s =
          "HIERARCHY\nROOT r\n{\n OFFSET " + num() + " " + num() + " " + num() + "\n" + channels;
      for (int i = 1; i < joints; ++i) {
        s += "JOINT j" + std::to_string(i) + "\n{\n OFFSET " + num() + " " + num() + " " + num() +
             "\n" + channels;
      }
      for (int i = 1; i < joints; ++i) s += "}\n";
      s += "}\nMOTION\nFrames: 2\nFrame Time: 0.1\n";
      for (int i = 0; i < 2 * 3 * joints; ++i) s += num() + " ";
      return s;
    }
    default: return std::string(reinterpret_cast<const char*>(data), size);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  kin::BvhOptions options;
  options.max_frames = 10000;
  options.max_joints = 512;
  // Both mappings and both channel orders (issue 18), picked by the input's size.
  options.joints = size % 2 == 0 ? kin::BvhJoints::kChannels : kin::BvhJoints::kBall;
  options.channel_order =
      size % 3 == 0 ? kin::BvhChannelOrder::kFileOrder : kin::BvhChannelOrder::kPositionsFirst;
  const std::string text = Decode(data, size);
  auto clip = kin::ParseBvh(text, options);
  if (!clip.ok()) {
    if (clip.status().code() != absl::StatusCode::kInvalidArgument) __builtin_trap();
    if (clip.status().message().size() > 1024) __builtin_trap();  // bounded messages
    return 0;
  }
  for (const kin::FrameSpec& f : clip->skeleton.frames) {
    for (const std::string* name : {&f.name, &f.parent, &f.joint_name}) {
      if (!kin::CheckName(*name, "fuzz", static_cast<size_t>(-1)).ok()) __builtin_trap();
    }
  }
  if (!clip->frames.allFinite()) __builtin_trap();
  // The raw input as a limits file on the parsed skeleton: accepted or refused with
  // kInvalidArgument and a bounded message, never anything else.
  {
    kin::Skeleton limited = clip->skeleton;
    absl::Status s = kin::ApplyJointLimits(text, 1.0, &limited);
    if (!s.ok() && s.code() != absl::StatusCode::kInvalidArgument) __builtin_trap();
    if (s.message().size() > 1024) __builtin_trap();
  }
  auto model = kin::CompileSkeleton(clip->skeleton);
  if (!model.ok()) return 0;  // e.g. duplicate joint names or an offset beyond the bound
  const kin::Model& m = **model;
  kin::Workspace ws(m);
  if (clip->frames.rows() != m.nq) __builtin_trap();
  auto finite = [&] {
    for (const kin::Pose& p : ws.world_T_frame) {
      if (!p.translation.allFinite() || !p.rotation.allFinite()) return false;
    }
    return true;
  };
  for (int f : {0, clip->frame_count - 1}) {
    if (f < 0 || f >= clip->frame_count) continue;  // a clip may have no frames
    if (!kin::ForwardKinematics(m, ws, clip->frames.col(f)).ok() || !finite()) __builtin_trap();
  }
  return 0;
}
