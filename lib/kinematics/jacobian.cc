// SPDX-License-Identifier: Apache-2.0
#include "kinematics/jacobian.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/jacobian_kernel.h"

namespace kin {
namespace internal {

void JacobianFromPoses(const Model& m, const Workspace& ws, int frame,
                       const Eigen::Vector3d& point_world, Eigen::Ref<Eigen::MatrixXd> jacobian) {
  // Raw column pointers: column v starts at base + v * stride (6 rows, contiguous).
  double* base = jacobian.data();
  const Eigen::Index stride = jacobian.outerStride();
  for (Eigen::Index c = 0; c < jacobian.cols(); ++c) std::fill_n(base + c * stride, 6, 0.0);
  auto add = [](double* col, const Eigen::Vector3d& lin, const Eigen::Vector3d& ang, double g) {
    col[0] += g * lin.x();
    col[1] += g * lin.y();
    col[2] += g * lin.z();
    col[3] += g * ang.x();
    col[4] += g * ang.y();
    col[5] += g * ang.z();
  };
  auto set = [](double* col, const Eigen::Vector3d& lin, const Eigen::Vector3d& ang) {
    col[0] = lin.x();
    col[1] = lin.y();
    col[2] = lin.z();
    col[3] = ang.x();
    col[4] = ang.y();
    col[5] = ang.z();
  };
  const FkStep* steps = m.fk_steps.data();
  for (int i = frame; i > 0; i = steps[i].parent) {
    const FkStep& st = steps[i];
    if (st.type == JointType::kFixed) continue;
    const Pose& pose = ws.world_T_frame[i];
    const Pose& parent = ws.world_T_frame[st.parent];
    double* col = base + m.idx_v[i] * stride;
    if (st.type == JointType::kRevolute || st.type == JointType::kPrismatic) {
      // Mimic joints add to their leader's column, hence "+=" for scalar joints.
      const double gain = st.mimic ? st.mimic_multiplier : 1.0;
      JointJacobianColumns(st, pose, parent, point_world,
                           [&](int, const Eigen::Vector3d& lin, const Eigen::Vector3d& ang) {
                             add(col, lin, ang, gain);
                           });
    } else {
      JointJacobianColumns(st, pose, parent, point_world,
                           [&](int k, const Eigen::Vector3d& lin, const Eigen::Vector3d& ang) {
                             set(col + k * stride, lin, ang);
                           });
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
    return absl::OutOfRangeError(
        absl::StrCat("frame index ", frame.value, " is outside [0, ", n, ")"));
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
  if (absl::Status s = internal::CheckConfigurationAndWorkspace(model, ws, q); !s.ok()) return s;
  // Only the joints between the root and `frame` move it: FK of that path alone (on TALOS, 9
  // of 60 frames for a hand), and of expressed_in's.
  internal::ForwardKinematicsToFrameUnchecked(model, ws, q.data(), frame.value);
  if (expressed_in != kRootFrame) {
    internal::ForwardKinematicsToFrameUnchecked(model, ws, q.data(), expressed_in.value);
  }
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
