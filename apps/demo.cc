// SPDX-License-Identifier: Apache-2.0
// kin-demo: compiles the built-in UR5 (from its DH parameters), prints the pose of every frame
// and the tip Jacobian for one configuration. A smoke test of the library without the server.

#include <cstdio>

#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/jacobian.h"
#include "kinematics/model.h"
#include "kinematics/samples.h"

int main() {
  auto model_or = kin::CompileSkeleton(kin::samples::Ur5Dh());
  if (!model_or.ok()) {
    std::fprintf(stderr, "%s\n", model_or.status().ToString().c_str());
    return 1;
  }
  const kin::Model& model = **model_or;
  kin::Workspace ws(model);
  Eigen::VectorXd q(model.nq);
  q << 0.1, -1.2, 1.4, -0.3, 1.57, 0.2;
  std::printf("skeleton %s: %d frames, nq=%d, nv=%d\nq =", model.skeleton.name.c_str(),
              model.num_frames(), model.nq, model.nv);
  for (int i = 0; i < q.size(); ++i) std::printf(" %.3f", q[i]);
  std::printf("\n\nforward kinematics (world frame, metres):\n");
  if (auto s = kin::ForwardKinematics(model, ws, q); !s.ok()) {
    std::fprintf(stderr, "%s\n", s.ToString().c_str());
    return 1;
  }
  for (int f = 0; f < model.num_frames(); ++f) {
    const kin::Pose& p = ws.world_T_frame[f];
    const Eigen::Quaterniond r = p.Quaternion();
    std::printf("  %-10s p = (% .5f, % .5f, % .5f)  q(wxyz) = (% .5f, % .5f, % .5f, % .5f)\n",
                model.frame_names[f].c_str(), p.translation.x(), p.translation.y(),
                p.translation.z(), r.w(), r.x(), r.y(), r.z());
  }
  const kin::FrameIndex tip = *model.FindFrame("tool0");
  Eigen::MatrixXd jacobian(6, model.nv);
  if (auto s = kin::ComputeJacobian(model, ws, q, tip, Eigen::Vector3d::Zero(), kin::kRootFrame,
                                    jacobian);
      !s.ok()) {
    std::fprintf(stderr, "%s\n", s.ToString().c_str());
    return 1;
  }
  std::printf("\nJacobian of tool0 (world frame; rows vx vy vz wx wy wz):\n");
  for (int r = 0; r < 6; ++r) {
    std::printf(" ");
    for (int c = 0; c < model.nv; ++c) std::printf(" % .5f", jacobian(r, c));
    std::printf("\n");
  }
  return 0;
}
