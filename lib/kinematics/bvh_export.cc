// SPDX-License-Identifier: Apache-2.0
#include "kinematics/bvh_export.h"

#include <cmath>
#include <vector>

#include "absl/container/flat_hash_set.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/rotation.h"
#include "kinematics/text.h"

namespace kin {
namespace {

constexpr double kRadToDeg = 180.0 / kPi;
// ParseBvh's limits (bvh.cc): joints nested below ROOT, and a joint name's length (room for
// the ":Xrotation" suffix within kMaxNameBytes).
constexpr int kMaxBvhDepth = 256;
constexpr size_t kMaxBvhJointNameBytes = kMaxNameBytes - 10;

const char* const kPositionChannels[] = {"Xposition", "Yposition", "Zposition"};
const char* const kRotationChannels[] = {"Zrotation", "Yrotation", "Xrotation"};

// One BVH joint (or End Site): a chain of model frames.
struct Bone {
  std::string name;
  std::vector<int> frames;  // model frames, parent first; the last is the bone frame
  int parent = -1;          // index into the bones, -1 for the ROOT
  std::vector<int> children;
  bool end_site = false;
  int channels = 0;                                  // 0, 3 or 6
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // model units
};

bool MovesRotation(JointType type) {
  return type == JointType::kRevolute || type == JointType::kBall || type == JointType::kFree;
}

// parent_T_bone for configuration q (unit quaternions).
Pose LocalTransform(const Model& model, const Bone& bone, const double* q) {
  Pose local;
  for (const int f : bone.frames)
    local = local * model.parent_T_joint[f] * internal::JointMotion(model, f, q);
  return local;
}

absl::Status CheckToken(const std::string& name) {
  for (const char c : name) {
    if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f' || c == '{' ||
        c == '}') {
      return absl::InvalidArgumentError(absl::StrCat(
          "frame ", Echo(name), " cannot be a BVH joint name: it holds whitespace or a brace"));
    }
  }
  if (name.size() > kMaxBvhJointNameBytes) {
    return absl::InvalidArgumentError(
        absl::StrCat("frame ", Echo(name), " cannot be a BVH joint name: ", name.size(),
                     " bytes is longer than ParseBvh's maximum of ", kMaxBvhJointNameBytes));
  }
  return absl::OkStatus();
}

// Checks WriteBvh's options: scale finite and > 0, precision in [1, 17].
absl::Status CheckExportOptions(const BvhExportOptions& options) {
  if (!std::isfinite(options.scale) || !(options.scale > 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("options.scale = ", FormatDouble(options.scale), " must be finite and > 0"));
  }
  if (options.precision < 1 || options.precision > 17) {
    return absl::InvalidArgumentError(
        absl::StrCat("options.precision = ", options.precision, " must be in [1, 17]"));
  }
  return absl::OkStatus();
}

// The number of channels (0, 3 or 6) of a bone made of `frames`.
int BoneChannels(const Model& model, const std::vector<int>& frames) {
  bool translation_varies = false;
  bool rotation_varies = false;
  Eigen::Matrix3d rest_rotation = Eigen::Matrix3d::Identity();
  for (const int g : frames) {
    const JointType type = model.joint_type[g];
    if (type == JointType::kPrismatic || type == JointType::kFree) translation_varies = true;
    if (rotation_varies && model.placement_has_translation[g]) translation_varies = true;
    if (MovesRotation(type)) rotation_varies = true;
    rest_rotation = rest_rotation * model.parent_T_joint[g].rotation;
  }
  return translation_varies ? 6 : (rotation_varies || !rest_rotation.isIdentity(1e-15)) ? 3 : 0;
}

// The bones, parents first, with their channels and neutral-configuration offsets.
std::vector<Bone> BuildBones(const Model& model) {
  const int nf = model.num_frames();
  const std::vector<std::vector<int>> children = internal::ChildrenOf(model);
  // bone_of_end[f]: the bone whose last frame is f (-1: none; the root frame maps to the
  // synthesized ROOT when there is one).
  std::vector<Bone> bones;
  std::vector<int> bone_of_end(nf, -1);
  std::vector<bool> taken(nf, false);
  const bool synthetic_root = children[0].size() != 1;
  if (synthetic_root) {
    Bone root;
    root.name = model.frame_names[0] == "world" ? "world_root" : model.frame_names[0];
    bones.push_back(root);
    bone_of_end[0] = 0;
  }
  for (int f = 1; f < nf; ++f) {
    if (taken[f]) continue;
    Bone bone;
    const int end = internal::ChannelChainEnd(model, f, children);
    for (int g = f;; g = children[g][0]) {
      bone.frames.push_back(g);
      taken[g] = true;
      if (end < 0 || g == end) break;
    }
    const int last = bone.frames.back();
    bone.name = model.frame_names[last];
    bone.parent = bone_of_end[model.parent[f]];
    const Pose& placement = model.parent_T_joint[f];
    bone.end_site = end < 0 && bone.parent >= 0 && model.parent[f] != 0 && children[f].empty() &&
                    model.joint_type[f] == JointType::kFixed &&
                    placement.rotation.isIdentity(1e-15) &&
                    bone.name == absl::StrCat(bones[bone.parent].name, "_End");
    bone.channels = BoneChannels(model, bone.frames);
    if (bone.parent >= 0) bones[bone.parent].children.push_back(static_cast<int>(bones.size()));
    bone_of_end[last] = static_cast<int>(bones.size());
    bones.push_back(std::move(bone));
  }
  // Offsets at the neutral configuration.
  const Eigen::VectorXd neutral = NeutralConfiguration(model);
  for (Bone& bone : bones) {
    if (!bone.frames.empty()) bone.offset = LocalTransform(model, bone, neutral.data()).translation;
  }
  return bones;
}

// Checks that the bone names are valid tokens, and unique in the re-imported skeleton.
absl::Status CheckBoneNames(const std::vector<Bone>& bones) {
  absl::flat_hash_set<std::string> names = {"world"};
  auto add_name = [&names](const std::string& name) -> absl::Status {
    if (!names.insert(name).second) {
      return absl::InvalidArgumentError(absl::StrCat(
          "frame name ", Echo(name),
          " would appear twice in the skeleton ParseBvh reads back (ParseBvh names its root "
          "'world', End Sites '<joint>_End' and channel frames '<joint>:<channel>')"));
    }
    return absl::OkStatus();
  };
  for (const Bone& bone : bones) {
    if (absl::Status s = CheckToken(bone.name); !s.ok()) return s;
    if (absl::Status s = add_name(bone.name); !s.ok()) return s;
    for (int c = 0; c + 1 < bone.channels; ++c) {
      const char* channel = c < 3 && bone.channels == 6
                                ? kPositionChannels[c]
                                : kRotationChannels[bone.channels == 6 ? c - 3 : c];
      if (absl::Status s = add_name(absl::StrCat(bone.name, ":", channel)); !s.ok()) return s;
    }
  }
  return absl::OkStatus();
}

// Formats a number with `precision` significant digits, never as "-0".
std::string Num(double v, int precision) {
  if (v == 0.0) v = 0.0;  // no "-0"
  return absl::StrFormat("%.*g", precision, v);
}

// Writes the HIERARCHY section, without recursion.
class HierarchyWriter {
 public:
  HierarchyWriter(const std::vector<Bone>& bones, const BvhExportOptions& options, std::string* out)
      : bones_(bones), options_(options), out_(*out) {}

  // Appends the hierarchy to out; returns the bones with channels, in file order.
  absl::StatusOr<std::vector<int>> Write() {
    out_ += "HIERARCHY\n";
    if (absl::Status s = Open(0); !s.ok()) return s;
    while (!stack_.empty()) {
      auto& [b, next] = stack_.back();
      if (next < bones_[b].children.size()) {
        const int child = bones_[b].children[next++];
        if (absl::Status s = Open(child); !s.ok()) return s;
        continue;
      }
      stack_.pop_back();
      absl::StrAppend(&out_, std::string(stack_.size(), '\t'), "}\n");
    }
    return std::move(order_);
  }

 private:
  // Writes bone b's header (or its whole End Site) and pushes it on the stack.
  absl::Status Open(int b) {
    const Bone& bone = bones_[b];
    const std::string indent(stack_.size(), '\t');
    const Eigen::Vector3d offset = bone.offset / options_.scale;
    const int precision = options_.precision;
    const std::string offset_line =
        absl::StrCat("OFFSET ", Num(offset.x(), precision), " ", Num(offset.y(), precision), " ",
                     Num(offset.z(), precision), "\n");
    if (bone.end_site) {
      absl::StrAppend(&out_, indent, "End Site\n", indent, "{\n", indent, "\t", offset_line, indent,
                      "}\n");
      return absl::OkStatus();
    }
    if (static_cast<int>(stack_.size()) > kMaxBvhDepth) {
      return absl::InvalidArgumentError(
          absl::StrCat("frame ", Echo(bone.name), " is nested ", stack_.size(),
                       " joints below the ROOT: BVH (ParseBvh) allows ", kMaxBvhDepth));
    }
    absl::StrAppend(&out_, indent, stack_.empty() ? "ROOT " : "JOINT ", bone.name, "\n", indent,
                    "{\n", indent, "\t", offset_line, indent, "\tCHANNELS ", bone.channels);
    if (bone.channels == 6) {
      for (const char* c : kPositionChannels) absl::StrAppend(&out_, " ", c);
    }
    if (bone.channels >= 3) {
      for (const char* c : kRotationChannels) absl::StrAppend(&out_, " ", c);
    }
    out_ += "\n";
    if (bone.channels > 0) order_.push_back(b);
    stack_.push_back({b, 0});
    return absl::OkStatus();
  }

  const std::vector<Bone>& bones_;
  const BvhExportOptions& options_;
  std::string& out_;
  std::vector<int> order_;  // bones with channels, in file order
  // Explicit stack (no recursion): (bone, next child to write).
  std::vector<std::pair<int, size_t>> stack_;
};

// Appends the MOTION section: one line of channel values per frame of `motion`.
void WriteMotionSection(const Model& model, const Motion& motion, const std::vector<Bone>& bones,
                        const std::vector<int>& order, const BvhExportOptions& options,
                        std::string* out) {
  const int precision = options.precision;
  const int n = motion.frame_count();
  absl::StrAppend(out, "MOTION\nFrames: ", n, "\nFrame Time: ", Num(motion.frame_time, precision),
                  "\n");
  std::vector<Eigen::Vector3d> previous(bones.size(), Eigen::Vector3d::Zero());
  Eigen::VectorXd q;
  for (int k = 0; k < n; ++k) {
    q = motion.frames.col(k);
    NormalizeQuaternions(model, q);
    bool first = true;
    for (const int b : order) {
      const Bone& bone = bones[b];
      const Pose local = LocalTransform(model, bone, q.data());
      if (bone.channels == 6) {
        const Eigen::Vector3d position = (local.translation - bone.offset) / options.scale;
        for (int c = 0; c < 3; ++c) {
          absl::StrAppend(out, first ? "" : " ", Num(position[c], precision));
          first = false;
        }
      }
      const Eigen::Vector3d angles = internal::EulerAngles(local.rotation, {2, 1, 0}, previous[b]);
      previous[b] = angles;
      for (int c = 0; c < 3; ++c) {
        absl::StrAppend(out, first ? "" : " ", Num(angles[c] * kRadToDeg, precision));
        first = false;
      }
    }
    *out += "\n";
  }
}

}  // namespace

absl::StatusOr<std::string> WriteBvh(const Model& model, const Motion& motion,
                                     const BvhExportOptions& options) {
  if (absl::Status s = CheckMotion(model, motion); !s.ok()) return s;
  if (absl::Status s = CheckExportOptions(options); !s.ok()) return s;
  const std::vector<Bone> bones = BuildBones(model);
  if (absl::Status s = CheckBoneNames(bones); !s.ok()) return s;
  std::string out;
  absl::StatusOr<std::vector<int>> order = HierarchyWriter(bones, options, &out).Write();
  if (!order.ok()) return order.status();
  WriteMotionSection(model, motion, bones, *order, options, &out);
  return out;
}

}  // namespace kin
