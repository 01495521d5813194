// Fuzz target: a skeleton built from fuzzed choices (parents, joint types, every number,
// including NaN and infinities), validated and compiled; when valid, FK, the Jacobian,
// Integrate / Difference and clamping run on fuzzed configurations. Invariants checked: a
// compiled model's valid configuration gives finite poses; clamped configurations are within
// limits.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include <fuzzer/FuzzedDataProvider.h>

#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/jacobian.h"
#include "kinematics/model.h"

namespace {

double AnyDouble(FuzzedDataProvider& in) {
  switch (in.ConsumeIntegralInRange<int>(0, 7)) {
    case 0: return NAN;
    case 1: return INFINITY;
    case 2: return -INFINITY;
    case 3: return 0.0;
    default: return in.ConsumeFloatingPointInRange<double>(-10.0, 10.0);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  kin::Skeleton s;
  s.name = "fuzz";
  const int n = in.ConsumeIntegralInRange<int>(1, 24);
  for (int i = 0; i < n; ++i) {
    kin::FrameSpec f;
    f.name = in.ConsumeBool() ? std::to_string(i) : in.ConsumeRandomLengthString(4);
    if (i > 0 || in.ConsumeBool()) {
      f.parent = in.ConsumeBool() ? std::to_string(in.ConsumeIntegralInRange<int>(0, n)) : in.ConsumeRandomLengthString(3);
    }
    f.type = static_cast<kin::JointType>(in.ConsumeIntegralInRange<int>(0, 4));
    for (int k = 0; k < 3; ++k) f.position[k] = in.ConsumeBool() ? AnyDouble(in) : 0.1 * k;
    if (in.ConsumeBool()) {
      f.orientation = Eigen::Quaterniond(AnyDouble(in), AnyDouble(in), AnyDouble(in), AnyDouble(in));
      if (in.ConsumeBool() && f.orientation.coeffs().allFinite() && f.orientation.norm() > 0) f.orientation.normalize();
    }
    if (in.ConsumeBool()) f.axis = Eigen::Vector3d(AnyDouble(in), AnyDouble(in), AnyDouble(in));
    if (in.ConsumeBool()) {
      const int dofs = in.ConsumeIntegralInRange<int>(0, 6);
      for (int k = 0; k < dofs; ++k) {
        const double a = AnyDouble(in), b = AnyDouble(in);
        f.lower.push_back(std::isnan(a) || std::isnan(b) ? a : std::min(a, b));
        f.upper.push_back(std::isnan(a) || std::isnan(b) ? b : std::max(a, b));
      }
    }
    if (in.ConsumeIntegralInRange<int>(0, 5) == 0) {
      f.mimic = kin::Mimic{std::to_string(in.ConsumeIntegralInRange<int>(0, n)), AnyDouble(in), AnyDouble(in)};
    }
    s.frames.push_back(std::move(f));
  }
  auto model = kin::CompileSkeleton(s);
  if (!model.ok()) return 0;
  const kin::Model& m = **model;
  kin::Workspace ws(m);
  kin::Rng rng(in.ConsumeIntegral<uint64_t>());
  Eigen::VectorXd q = kin::RandomConfiguration(m, rng);
  if (!kin::WithinLimits(m, q, 1e-9)) __builtin_trap();
  if (!kin::ForwardKinematics(m, ws, q).ok()) __builtin_trap();
  for (const kin::Pose& p : ws.world_T_frame) {
    if (!p.rotation.allFinite() || !p.translation.allFinite()) __builtin_trap();
  }
  Eigen::VectorXd dq(m.nv);
  for (int k = 0; k < m.nv; ++k) dq[k] = in.ConsumeFloatingPointInRange<double>(-5.0, 5.0);
  Eigen::VectorXd q2(m.nq);
  kin::Integrate(m, q, dq, q2);
  kin::ClampToLimits(m, q2);
  if (!kin::WithinLimits(m, q2, 1e-9)) __builtin_trap();
  kin::Difference(m, q, q2, dq);
  // Arbitrary configurations: errors are fine, crashes are not.
  Eigen::VectorXd raw(m.nq);
  for (int k = 0; k < m.nq; ++k) raw[k] = AnyDouble(in);
  Eigen::MatrixXd jacobian(6, m.nv);
  const kin::FrameIndex frame(in.ConsumeIntegralInRange<int>(-1, m.num_frames()));
  const kin::FrameIndex ref(in.ConsumeIntegralInRange<int>(-1, m.num_frames()));
  (void)kin::ComputeJacobian(m, ws, raw, frame, Eigen::Vector3d(AnyDouble(in), 0, 0), ref, jacobian);
  (void)kin::ComputeJacobian(m, ws, q, frame, Eigen::Vector3d::Zero(), ref, jacobian);
  (void)kin::ComputeFramePose(m, ws, q, frame, ref);
  return 0;
}
