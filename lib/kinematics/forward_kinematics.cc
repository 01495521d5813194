// SPDX-License-Identifier: Apache-2.0
#include "kinematics/forward_kinematics.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "kinematics/fk_kernel.h"
#include "kinematics/text.h"

namespace kin {
namespace {

// Scalar value of joint i (revolute angle or prismatic offset), mimics included.
inline double ScalarValue(const Model& m, int i, const double* q) {
  const double v = q[m.idx_q[i]];
  return m.mimic_leader[i] < 0 ? v : m.mimic_multiplier[i] * v + m.mimic_offset[i];
}

}  // namespace

namespace internal {

Pose JointMotion(const Model& m, int i, const double* q) {
  Pose motion;
  switch (m.joint_type[i]) {
    case JointType::kFixed: break;
    case JointType::kRevolute: motion.rotation = AxisAngle(m.axis[i], ScalarValue(m, i, q)); break;
    case JointType::kPrismatic: motion.translation = m.axis[i] * ScalarValue(m, i, q); break;
    case JointType::kBall: motion.rotation = QuaternionRotation(q + m.idx_q[i]); break;
    case JointType::kFree: {
      const double* p = q + m.idx_q[i];
      motion.translation = Eigen::Vector3d(p[0], p[1], p[2]);
      motion.rotation = QuaternionRotation(p + 3);
      break;
    }
  }
  return motion;
}

void ForwardKinematicsUnchecked(const Model& m, Workspace& ws, const double* q) {
  const int n = m.num_frames();
  Pose* out = ws.world_T_frame.data();
  const FkStep* steps = m.fk_steps.data();
  out[0] = Pose();
  for (int i = 1; i < n; ++i) UpdateFrame(steps[i], out[steps[i].parent], q, out[i]);
}

void ForwardKinematicsToFrameUnchecked(const Model& m, Workspace& ws, const double* q, int frame) {
  // Frames are numbered parents first, so the path from the root is the parent chain read
  // backwards. ws.path has room for every frame.
  Pose* out = ws.world_T_frame.data();
  const FkStep* steps = m.fk_steps.data();
  out[0] = Pose();
  if (steps[frame].chain_prefix) {  // every frame before it is an ancestor: no walk needed
    for (int i = 1; i <= frame; ++i) UpdateFrame(steps[i], out[steps[i].parent], q, out[i]);
    return;
  }
  int* path = ws.path.data();
  int depth = 0;
  for (int i = frame; i > 0; i = steps[i].parent) path[depth++] = i;
  while (depth > 0) {
    const int i = path[--depth];
    UpdateFrame(steps[i], out[steps[i].parent], q, out[i]);
  }
}

}  // namespace internal

absl::Status CheckConfiguration(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                                double tolerance) {
  if (q.size() != model.nq) {
    return absl::InvalidArgumentError(absl::StrCat("configuration has ", q.size(),
                                                   " values; skeleton '", model.skeleton.name,
                                                   "' expects nq = ", model.nq));
  }
  for (int k = 0; k < model.nq; ++k) {
    if (!(std::abs(q[k]) <= kMaxConfigurationValue)) {  // also NaN
      // Name the joint owning index k.
      std::string joint;
      for (int f : model.actuated_frames) {
        const int nq = JointNq(model.joint_type[f]);
        if (k >= model.idx_q[f] && k < model.idx_q[f] + nq) joint = model.joint_names[f];
      }
      return absl::InvalidArgumentError(absl::StrFormat(
          "configuration[%d] = %s (joint %s) %s", k, FormatDouble(q[k]), Echo(joint),
          std::isfinite(q[k]) ? absl::StrCat("is larger in magnitude than the limit ",
                                             FormatDouble(kMaxConfigurationValue))
                              : std::string("is not finite")));
    }
  }
  if (!model.has_quaternions) return absl::OkStatus();
  for (int f : model.actuated_frames) {
    const JointType t = model.joint_type[f];
    if (t != JointType::kBall && t != JointType::kFree) continue;
    const int start = model.idx_q[f] + (t == JointType::kFree ? 3 : 0);
    const double norm = q.segment<4>(start).norm();
    if (std::abs(norm - 1.0) > tolerance) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "configuration[%d..%d] (quaternion of joint '%s') has norm %.9g: must be a unit "
          "quaternion (w, x, y, z)",
          start, start + 3, model.joint_names[f], norm));
    }
  }
  return absl::OkStatus();
}

namespace internal {
absl::Status CheckConfigurationAndWorkspace(const Model& model, const Workspace& ws,
                                            const Eigen::Ref<const Eigen::VectorXd>& q) {
  if (absl::Status s = CheckConfiguration(model, q); !s.ok()) return s;
  if (ws.nq != model.nq || static_cast<int>(ws.world_T_frame.size()) != model.num_frames() ||
      ws.path.size() != ws.world_T_frame.size()) {
    return absl::InvalidArgumentError("workspace was not built for this model");
  }
  return absl::OkStatus();
}
}  // namespace internal

absl::Status ForwardKinematics(const Model& model, Workspace& ws,
                               const Eigen::Ref<const Eigen::VectorXd>& q) {
  if (absl::Status s = internal::CheckConfigurationAndWorkspace(model, ws, q); !s.ok()) return s;
  internal::ForwardKinematicsUnchecked(model, ws, q.data());
  return absl::OkStatus();
}

namespace {
absl::Status CheckFrame(const Model& model, FrameIndex f, absl::string_view field) {
  if (f.value < 0 || f.value >= model.num_frames()) {
    return absl::OutOfRangeError(
        absl::StrCat(field, " index ", f.value, " is outside [0, ", model.num_frames(), ")"));
  }
  return absl::OkStatus();
}
}  // namespace

absl::StatusOr<Pose> ComputeFramePose(const Model& model, Workspace& ws,
                                      const Eigen::Ref<const Eigen::VectorXd>& q, FrameIndex frame,
                                      FrameIndex reference) {
  if (absl::Status s = CheckFrame(model, frame, "frame"); !s.ok()) return s;
  if (absl::Status s = CheckFrame(model, reference, "reference frame"); !s.ok()) return s;
  if (absl::Status s = internal::CheckConfigurationAndWorkspace(model, ws, q); !s.ok()) return s;
  internal::ForwardKinematicsToFrameUnchecked(model, ws, q.data(), frame.value);
  if (reference == kRootFrame) return ws.world_T_frame[frame.value];
  internal::ForwardKinematicsToFrameUnchecked(model, ws, q.data(), reference.value);
  return ws.world_T_frame[reference.value].Inverse() * ws.world_T_frame[frame.value];
}

absl::Status ForwardKinematicsBatch(const Model& model, Workspace& ws,
                                    const Eigen::Ref<const Eigen::MatrixXd>& configurations,
                                    absl::Span<const FrameIndex> frames, FrameIndex reference,
                                    std::vector<Pose>* poses) {
  if (configurations.rows() != model.nq) {
    return absl::InvalidArgumentError(absl::StrCat("configurations have ", configurations.rows(),
                                                   " rows; skeleton '", model.skeleton.name,
                                                   "' expects nq = ", model.nq));
  }
  if (absl::Status s = CheckFrame(model, reference, "reference frame"); !s.ok()) return s;
  for (size_t j = 0; j < frames.size(); ++j) {
    if (absl::Status s = CheckFrame(model, frames[j], absl::StrCat("frames[", j, "]")); !s.ok()) {
      return s;
    }
  }
  const int num_frames = frames.empty() ? model.num_frames() : static_cast<int>(frames.size());
  const Eigen::Index count = configurations.cols();
  for (Eigen::Index k = 0; k < count; ++k) {
    if (absl::Status s = CheckConfiguration(model, configurations.col(k)); !s.ok()) {
      return absl::Status(s.code(), absl::StrCat("configurations[", k, "]: ", s.message()));
    }
  }
  poses->resize(static_cast<size_t>(count) * num_frames);
  Pose* out = poses->data();
  for (Eigen::Index k = 0; k < count; ++k) {
    internal::ForwardKinematicsUnchecked(model, ws, configurations.col(k).data());
    const bool world = reference == kRootFrame;
    const Pose reference_T_world = world ? Pose() : ws.world_T_frame[reference.value].Inverse();
    for (int j = 0; j < num_frames; ++j) {
      const int f = frames.empty() ? j : frames[j].value;
      *out++ = world ? ws.world_T_frame[f] : reference_T_world * ws.world_T_frame[f];
    }
  }
  return absl::OkStatus();
}

}  // namespace kin
