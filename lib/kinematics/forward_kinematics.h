// SPDX-License-Identifier: Apache-2.0
// File: kinematics/forward_kinematics.h
//
// Forward kinematics: the pose of frames for a configuration q, as the product of the
// homogeneous transforms from the root (the lecture's 0T1 1T2 ... n-1Tn). Poses are expressed in
// the world (root) frame, or in any chosen reference frame ("changer l'origine de la chaîne").

#ifndef KINEMATICS_FORWARD_KINEMATICS_H_
#define KINEMATICS_FORWARD_KINEMATICS_H_

#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "kinematics/model.h"
#include "kinematics/pose.h"
#include "kinematics/rotation.h"
#include "kinematics/workspace.h"

namespace kin {

// kMaxConfigurationValue
//
// Largest magnitude of a configuration value (radians or skeleton units). With the placement
// and mimic bounds ValidateSkeleton enforces, it guarantees that FK, Jacobians and everything
// built on them are finite for every accepted configuration: no product can overflow.
inline constexpr double kMaxConfigurationValue = 1e9;

// CheckConfiguration
//
// OK when q has model.nq finite values of magnitude at most kMaxConfigurationValue and every
// ball / free quaternion has a norm within `tolerance` of 1. Otherwise kInvalidArgument naming
// the index, the joint and the value.
[[nodiscard]] absl::Status CheckConfiguration(const Model& model,
                                              const Eigen::Ref<const Eigen::VectorXd>& q,
                                              double tolerance = kUnitQuaternionTolerance);

// ForwardKinematics
//
// Computes the world pose of every frame into ws.world_T_frame. Quaternions in q are used
// after normalization (they are checked to be unit within 1e-6 first). kInvalidArgument for a
// bad q (see CheckConfiguration). Does not allocate.
[[nodiscard]] absl::Status ForwardKinematics(const Model& model, Workspace& ws,
                                             const Eigen::Ref<const Eigen::VectorXd>& q);

// ComputeFramePose
//
// reference_T_frame for configuration q. Only the ancestors of `frame` and `reference` are
// computed, so afterwards ws.world_T_frame is up to date for those frames alone.
// kInvalidArgument for a bad q, kOutOfRange for a frame index outside the model.
[[nodiscard]] absl::StatusOr<Pose> ComputeFramePose(const Model& model, Workspace& ws,
                                                    const Eigen::Ref<const Eigen::VectorXd>& q,
                                                    FrameIndex frame,
                                                    FrameIndex reference = kRootFrame);

// ForwardKinematicsBatch
//
// For each column k of `configurations` (nq x N) and each frame f of `frames` (all frames, in
// model order, when empty), writes reference_T_f into (*poses)[k * F + j], F the number of
// frames asked for. `poses` is resized (the only allocation). Errors as ForwardKinematics,
// with the column named.
[[nodiscard]] absl::Status ForwardKinematicsBatch(
    const Model& model, Workspace& ws, const Eigen::Ref<const Eigen::MatrixXd>& configurations,
    absl::Span<const FrameIndex> frames, FrameIndex reference, std::vector<Pose>* poses);

namespace internal {
// FK without any check of q (callers guarantee size and unit quaternions). Hot path of IK.
void ForwardKinematicsUnchecked(const Model& model, Workspace& ws, const double* q);
// The same for `frame` and its ancestors only (a hand of a humanoid: its arm, not the legs);
// the other entries of ws.world_T_frame are left as they were.
void ForwardKinematicsToFrameUnchecked(const Model& model, Workspace& ws, const double* q,
                                       int frame);
// CheckConfiguration, and that ws was built for model.
absl::Status CheckConfigurationAndWorkspace(const Model& model, const Workspace& ws,
                                            const Eigen::Ref<const Eigen::VectorXd>& q);
// Motion of one joint: joint_T_child for the joint of frame i given the model's q.
Pose JointMotion(const Model& model, int i, const double* q);
}  // namespace internal

}  // namespace kin

#endif  // KINEMATICS_FORWARD_KINEMATICS_H_
