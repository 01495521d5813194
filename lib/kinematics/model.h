// SPDX-License-Identifier: Apache-2.0
// File: kinematics/model.h
//
// The compiled, immutable form of a Skeleton (Pinocchio's Model): flat arrays indexed by frame,
// parents before children so forward kinematics is one forward loop, name -> index maps, the
// layout of the configuration vector q (size nq) and of the tangent / velocity vector (size nv).
// A Model holds no mutable state: many threads share one `std::shared_ptr<const Model>`, each
// with its own Workspace (workspace.h).

#ifndef KINEMATICS_MODEL_H_
#define KINEMATICS_MODEL_H_

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>
#include "absl/strings/string_view.h"

#include <Eigen/Core>

#include "absl/container/flat_hash_map.h"
#include "absl/status/statusor.h"
#include "kinematics/pose.h"
#include "kinematics/skeleton.h"

namespace kin {

// FrameIndex
//
// Index of a frame in a Model (0 is the root / world frame). A strong type so that a frame
// index is never confused with a joint or DOF index.
struct FrameIndex {
  int32_t value = 0;
  constexpr FrameIndex() = default;
  constexpr explicit FrameIndex(int32_t v) : value(v) {}
  friend constexpr bool operator==(FrameIndex a, FrameIndex b) { return a.value == b.value; }
  friend constexpr bool operator!=(FrameIndex a, FrameIndex b) { return a.value != b.value; }
};

inline constexpr FrameIndex kRootFrame{0};

// AxisKind: how a revolute / prismatic axis is stored, so that the common axis-aligned case
// costs a few multiplications.
enum class AxisKind : uint8_t { kX, kY, kZ, kGeneral };

// PlacementKind: the structure of a rest rotation, so that FK composes the common cases
// (identity; quarter turns, as DH and URDF models are full of) without multiplications.
enum class PlacementKind : uint8_t { kIdentity, kSignedPermutation, kGeneral };

// FkStep: everything forward kinematics reads about one frame, packed in one record so the
// hot loop walks a single array (derived from the per-frame arrays below by CompileSkeleton).
struct FkStep {
  Pose parent_T_joint;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  std::array<double, 3> sign = {1, 1, 1};
  double mimic_multiplier = 1.0;
  double mimic_offset = 0.0;
  int32_t parent = -1;
  int32_t idx_q = -1;
  JointType type = JointType::kFixed;
  AxisKind axis_kind = AxisKind::kGeneral;
  PlacementKind placement_kind = PlacementKind::kGeneral;
  bool has_translation = true;
  bool mimic = false;
  // True when the ancestors of this frame are exactly frames 0 .. i-1 (a chain so far): FK up
  // to it is then the plain loop over those frames.
  bool chain_prefix = false;
  std::array<int8_t, 3> perm = {0, 1, 2};
};

// Model
//
// Built only by CompileSkeleton; read-only afterwards. Every per-frame array has num_frames()
// entries, in topological order (parent index < child index; frame 0 is the root).
struct Model {
  int nq = 0;  // size of a configuration vector
  int nv = 0;  // number of degrees of freedom (size of a tangent / velocity vector)
  bool has_quaternions = false;  // some ball or free joint (q holds quaternions)

  int num_frames() const { return static_cast<int>(frame_names.size()); }

  // Per frame.
  std::vector<std::string> frame_names;
  std::vector<std::string> joint_names;  // name of the joint into this frame ("" for the root)
  std::vector<int32_t> parent;           // -1 for the root
  std::vector<JointType> joint_type;
  std::vector<Pose> parent_T_joint;   // rest placement
  std::vector<Eigen::Vector3d> axis;  // unit axis in the joint frame (revolute/prismatic)
  std::vector<AxisKind> axis_kind;    // kX/kY/kZ when axis is exactly +x/+y/+z
  // Rest rotation structure. For kSignedPermutation, column j of parent_T_joint.rotation is
  // placement_sign[i][j] times unit vector placement_perm[i][j]; the rotation is stored with
  // its entries exactly 0 / +-1 (they were within 1e-12 of it).
  std::vector<PlacementKind> placement_kind;
  std::vector<std::array<int8_t, 3>> placement_perm;
  std::vector<std::array<double, 3>> placement_sign;
  std::vector<uint8_t> placement_has_translation;  // 0 when the rest translation is exactly 0
  std::vector<FkStep> fk_steps;                    // the same data, packed for FK
  std::vector<int32_t> idx_q;                      // first configuration index, -1 when none
  std::vector<int32_t> idx_v;                      // first tangent index, -1 when none
  // Mimic joints: leader frame index (-1 when not a mimic), value = multiplier*q[leader]+offset.
  // A mimic's idx_q/idx_v are its leader's.
  std::vector<int32_t> mimic_leader;
  std::vector<double> mimic_multiplier;
  std::vector<double> mimic_offset;

  // Per degree of freedom (size nv): the frame whose joint owns it, and its limits
  // (-inf / +inf when unbounded). For scalar joints the limit applies to q directly; for ball
  // and free joints see FrameSpec::lower. A mimic leader's limits are its own met with the
  // MimicLeaderRange of each of its mimics' own limits (skeleton.h), so a configuration within
  // them keeps every mimic within its own limits too.
  std::vector<int32_t> dof_frame;
  Eigen::VectorXd lower;
  Eigen::VectorXd upper;

  // Names of the joints that own degrees of freedom, in configuration order (mimics excluded).
  std::vector<std::string> dof_joint_names;
  // Frames whose joint owns configuration values (mimics excluded), in configuration order.
  std::vector<int32_t> actuated_frames;

  // The normalized skeleton this model was compiled from: frames in model order, axes made
  // unit, joint names filled in. Same skeleton in => same normalized skeleton out.
  Skeleton skeleton;

  absl::flat_hash_map<std::string, int32_t> frame_by_name;
  absl::flat_hash_map<std::string, int32_t> joint_frame_by_name;  // joint name -> frame

  // FindFrame
  //
  // Index of the frame called `name`; "world" names the root (frame 0) unless a frame is
  // called "world". kNotFound naming it otherwise.
  [[nodiscard]] absl::StatusOr<FrameIndex> FindFrame(absl::string_view name) const;
  // FindJoint
  //
  // Index of the frame moved by the joint called `name` (a frame name is accepted too);
  // kNotFound otherwise.
  [[nodiscard]] absl::StatusOr<FrameIndex> FindJoint(absl::string_view name) const;

  const std::string& frame_name(FrameIndex f) const { return frame_names[f.value]; }
  // Approximate heap footprint in bytes (used by caches to bound memory).
  size_t MemoryBytes() const;
};

// IsContinuousJoint
//
// True when the joint of `frame` is revolute, owns its value (not a mimic) and has no finite
// limit on either side, like URDF's continuous joint: angles a whole turn apart are then the
// same joint position. A continuous leader whose mimics' own limits bound it is not.
bool IsContinuousJoint(const Model& model, int32_t frame);

// CompileSkeleton
//
// Validates `skeleton` (ValidateSkeleton's rules and codes) and compiles it into a Model.
[[nodiscard]] absl::StatusOr<std::shared_ptr<const Model>> CompileSkeleton(
    const Skeleton& skeleton, const ValidationOptions& options = {});

}  // namespace kin

#endif  // KINEMATICS_MODEL_H_
