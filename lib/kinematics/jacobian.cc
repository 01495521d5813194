#include "kinematics/jacobian.h"

#include "absl/strings/str_cat.h"
#include "kinematics/forward_kinematics.h"

namespace kin {
namespace internal {

void JacobianFromPoses(const Model& m, const Workspace& ws, int frame,
                       const Eigen::Vector3d& point_world, Eigen::Ref<Eigen::MatrixXd> jacobian) {
  jacobian.setZero();
  for (int i = frame; i > 0; i = m.parent[i]) {
    const JointType type = m.joint_type[i];
    if (type == JointType::kFixed) continue;
    const Pose& pose = ws.world_T_frame[i];
    const int v = m.idx_v[i];
    const double gain = m.mimic_leader[i] < 0 ? 1.0 : m.mimic_multiplier[i];
    const Eigen::Vector3d r = point_world - pose.translation;
    switch (type) {
      case JointType::kFixed:
        break;
      case JointType::kRevolute: {
        const Eigen::Vector3d w = pose.rotation * m.axis[i];
        jacobian.col(v).head<3>() += gain * w.cross(r);
        jacobian.col(v).tail<3>() += gain * w;
        break;
      }
      case JointType::kPrismatic:
        jacobian.col(v).head<3>() += gain * (pose.rotation * m.axis[i]);
        break;
      case JointType::kFree: {
        // Translations along the parent-side joint frame's axes (before the joint's rotation).
        const Eigen::Matrix3d world_R_joint =
            ws.world_T_frame[m.parent[i]].rotation * m.parent_T_joint[i].rotation;
        jacobian.block<3, 3>(0, v) = world_R_joint;
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector3d e = pose.rotation.col(k);
          jacobian.col(v + 3 + k).head<3>() = e.cross(r);
          jacobian.col(v + 3 + k).tail<3>() = e;
        }
        break;
      }
      case JointType::kBall:
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector3d e = pose.rotation.col(k);
          jacobian.col(v + k).head<3>() = e.cross(r);
          jacobian.col(v + k).tail<3>() = e;
        }
        break;
    }
  }
}

}  // namespace internal

absl::Status ComputeJacobian(const Model& model, Workspace& ws,
                             const Eigen::Ref<const Eigen::VectorXd>& q, FrameIndex frame,
                             const Eigen::Vector3d& point_in_frame, FrameIndex expressed_in,
                             Eigen::Ref<Eigen::MatrixXd> jacobian) {
  const int n = model.num_frames();
  if (frame.value < 0 || frame.value >= n) {
    return absl::OutOfRangeError(absl::StrCat("frame index ", frame.value, " is outside [0, ", n, ")"));
  }
  if (expressed_in.value < 0 || expressed_in.value >= n) {
    return absl::OutOfRangeError(
        absl::StrCat("expressed_in frame index ", expressed_in.value, " is outside [0, ", n, ")"));
  }
  if (jacobian.rows() != 6 || jacobian.cols() != model.nv) {
    return absl::InvalidArgumentError(absl::StrCat("jacobian is ", jacobian.rows(), " x ",
                                                   jacobian.cols(), "; expected 6 x nv = 6 x ",
                                                   model.nv));
  }
  if (!point_in_frame.allFinite()) {
    return absl::InvalidArgumentError("point is not finite");
  }
  if (absl::Status s = ForwardKinematics(model, ws, q); !s.ok()) return s;
  const Eigen::Vector3d point_world = ws.world_T_frame[frame.value].Act(point_in_frame);
  internal::JacobianFromPoses(model, ws, frame.value, point_world, jacobian);
  if (expressed_in != kRootFrame) {
    const Eigen::Matrix3d r_t = ws.world_T_frame[expressed_in.value].rotation.transpose();
    for (int c = 0; c < model.nv; ++c) {
      const Eigen::Vector3d lin = r_t * jacobian.col(c).head<3>();
      const Eigen::Vector3d ang = r_t * jacobian.col(c).tail<3>();
      jacobian.col(c).head<3>() = lin;
      jacobian.col(c).tail<3>() = ang;
    }
  }
  return absl::OkStatus();
}

}  // namespace kin
