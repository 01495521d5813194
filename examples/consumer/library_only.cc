// SPDX-License-Identifier: Apache-2.0
// library_only: the installed kinematics library, FK and the Jacobian of a 2-link planar arm
// (links 1.0 and 0.7 m) checked against their closed forms. Exit 0 when they agree to 1e-12.
// Built with CMake (kinematics::kin) and with pkg-config (kinematics.pc) by
// scripts/package-test.sh.

#include <cmath>
#include <cstdio>

#include "kinematics/forward_kinematics.h"
#include "kinematics/jacobian.h"
#include "kinematics/model.h"
#include "kinematics/samples.h"
#include "kinematics/version.h"

int main() {
  const double l1 = 1.0, l2 = 0.7, q1 = 0.5, q2 = 0.8;
  absl::StatusOr<std::shared_ptr<const kin::Model>> model =
      kin::CompileSkeleton(kin::samples::PlanarTwoLink(l1, l2));
  if (!model.ok()) {
    std::fprintf(stderr, "compile: %s\n", model.status().ToString().c_str());
    return 1;
  }
  kin::Workspace ws(**model);
  Eigen::VectorXd q(2);
  q << q1, q2;
  if (absl::Status s = kin::ForwardKinematics(**model, ws, q); !s.ok()) {
    std::fprintf(stderr, "fk: %s\n", s.ToString().c_str());
    return 1;
  }
  absl::StatusOr<kin::FrameIndex> tip = (*model)->FindFrame("tip");
  if (!tip.ok()) {
    std::fprintf(stderr, "%s\n", tip.status().ToString().c_str());
    return 1;
  }
  const Eigen::Vector3d p = ws.world_T_frame[tip->value].translation;
  const double x = l1 * std::cos(q1) + l2 * std::cos(q1 + q2);
  const double y = l1 * std::sin(q1) + l2 * std::sin(q1 + q2);
  Eigen::MatrixXd jacobian(6, 2);
  if (absl::Status s = kin::ComputeJacobian(**model, ws, q, *tip, Eigen::Vector3d::Zero(),
                                            kin::kRootFrame, jacobian);
      !s.ok()) {
    std::fprintf(stderr, "jacobian: %s\n", s.ToString().c_str());
    return 1;
  }
  // d(x, y)/dq1 = (-y, x); d(x, y)/dq2 = (-l2 sin(q1 + q2), l2 cos(q1 + q2)).
  const double error = std::fabs(p.x() - x) + std::fabs(p.y() - y) + std::fabs(p.z()) +
                       std::fabs(jacobian(0, 0) + y) + std::fabs(jacobian(1, 0) - x) +
                       std::fabs(jacobian(0, 1) + l2 * std::sin(q1 + q2)) +
                       std::fabs(jacobian(1, 1) - l2 * std::cos(q1 + q2));
  std::printf("kinematics %s: tip (%.6f, %.6f), closed form (%.6f, %.6f), error %.1e\n",
              kin::kVersion, p.x(), p.y(), x, y, error);
  return error < 1e-12 ? 0 : 1;
}
