// Fuzz target: arbitrary bytes as URDF text -> import -> compile -> FK and Jacobian at a
// neutral and a random configuration. Any status is fine; crashes, leaks and UB are not.

#include <cstddef>
#include <cstdint>
#include <string>

#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/jacobian.h"
#include "kinematics/model.h"
#include "kinematics/urdf.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto skeleton = kin::SkeletonFromUrdf(text);
  if (!skeleton.ok()) return 0;
  auto model = kin::CompileSkeleton(*skeleton);
  if (!model.ok()) return 0;
  const kin::Model& m = **model;
  kin::Workspace ws(m);
  kin::Rng rng(size);
  Eigen::MatrixXd jacobian(6, m.nv);
  for (const Eigen::VectorXd& q : {kin::NeutralConfiguration(m), kin::RandomConfiguration(m, rng)}) {
    if (!kin::ForwardKinematics(m, ws, q).ok()) __builtin_trap();  // valid q must work
    const kin::FrameIndex last(m.num_frames() - 1);
    if (!kin::ComputeJacobian(m, ws, q, last, Eigen::Vector3d(0.1, 0, 0), kin::kRootFrame, jacobian).ok()) {
      __builtin_trap();
    }
  }
  return 0;
}
