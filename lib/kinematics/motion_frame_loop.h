// SPDX-License-Identifier: Apache-2.0
// File: kinematics/motion_frame_loop.h (internal: shared by motion_ik.cc and motion_retarget.cc)
//
// The pieces SolveMotion (motion_ik.cc) and RetargetMotion (motion_retarget.cc) share: clip
// checks and frame look-ups, contact detection on a checked clip, and the per-frame solve loop
// (goals planned per frame, chunks solved warm-started, optionally on threads). Not part of the
// library's API.

#ifndef KINEMATICS_MOTION_FRAME_LOOP_H_
#define KINEMATICS_MOTION_FRAME_LOOP_H_

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "kinematics/ik/ik.h"
#include "kinematics/model.h"
#include "kinematics/motion_ik.h"

namespace kin::motion_internal {

// One goal resolved into per-frame values over clip frames [begin, end).
struct PlannedGoal {
  std::string frame;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  int begin = 0;
  int end = 0;
  Eigen::Matrix3Xd position;                    // world, column k - begin; empty: no position goal
  std::vector<Eigen::Quaterniond> orientation;  // world, index k - begin; empty: none
  std::optional<IkLookAt> look_at;              // world point
  double position_weight = 1.0;
  double orientation_weight = 1.0;
  int priority = 0;
};

// What the loop needs besides the goals.
struct FrameLoop {
  const Model* model = nullptr;
  // The reference clip: seeds advance by its changes, the first frame of a chunk is its
  // configuration, and clip_deviation is measured from it.
  const Eigen::MatrixXd* reference = nullptr;
  IkRequest ik;                       // template: restarts off, no seed, no targets
  bool posture_to_reference = false;  // objectives.posture = reference column k
  std::vector<PlannedGoal> goals;
};

// Summary of a solved clip.
struct LoopOutcome {
  Eigen::MatrixXd q;
  std::vector<MotionFrameResult> frames;
  std::vector<int> chunk_starts;
};

// `motion` is a clip of `model`: rows, frame time, every column a configuration. `field` names
// the clip in messages ("motion", "source_motion").
absl::Status CheckMotion(const Model& model, const Motion& motion, const char* field);
// The frame index of each name; kNotFound naming every unknown one.
absl::StatusOr<std::vector<int>> ResolveFrames(const Model& model,
                                               absl::Span<const std::string> names,
                                               const char* field);
// World positions of the origins of `frames` over a checked clip: one 3 x N matrix per frame.
std::vector<Eigen::Matrix3Xd> FramePositions(const Model& model, const Motion& motion,
                                             const std::vector<int>& frames);
// DetectContacts once the clip is known to be valid.
absl::StatusOr<std::vector<Contact>> DetectContactsChecked(const Model& model, const Motion& motion,
                                                           absl::Span<const std::string> frames,
                                                           const ContactOptions& options,
                                                           const char* field);
// Runs `loop` over all frames of its reference in `threads` contiguous chunks, then measures
// joint steps (across seams too) and clip deviations.
absl::StatusOr<LoopOutcome> RunFrames(const FrameLoop& loop, int threads);
// The template checks shared by SolveMotion and RetargetMotion; returns the per-frame template.
absl::StatusOr<IkRequest> FrameTemplate(const IkRequest& ik, double posture_weight);

}  // namespace kin::motion_internal

#endif  // KINEMATICS_MOTION_FRAME_LOOP_H_
