// SPDX-License-Identifier: Apache-2.0
// Fuzz target: a skeleton built from fuzzed choices (parents, joint types, every number,
// including NaN, infinities and overflow-prone magnitudes such as 1e300, 1e9 + eps, denormals;
// names made of arbitrary bytes, so invalid UTF-8, NUL and controls; optionally a long chain of
// up to 600 frames hung below), validated and compiled; when valid, FK, the Jacobian,
// Integrate / Difference and clamping run on fuzzed configurations. Invariants checked: a
// refusal is kInvalidArgument with a bounded message; a compiled model has clean names
// (valid UTF-8, no controls) and its valid configurations -- random and at the limits -- give
// finite poses and Jacobians; clamped configurations are within limits.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include <fuzzer/FuzzedDataProvider.h>

#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/jacobian.h"
#include "kinematics/model.h"
#include "kinematics/text.h"

namespace {

double AnyDouble(FuzzedDataProvider& in) {
  switch (in.ConsumeIntegralInRange<int>(0, 11)) {
    case 0: return NAN;
    case 1: return INFINITY;
    case 2: return -INFINITY;
    case 3: return 0.0;
    case 4: {  // overflow-prone magnitudes
      static const double big[] = {1e300, -1e300, 1e9,      1.0000001e9,           5e8,
                                   1e150, 1e-300, 4.9e-324, 1.7976931348623157e308};
      return big[in.ConsumeIntegralInRange<int>(0, 8)];
    }
    default: return in.ConsumeFloatingPointInRange<double>(-10.0, 10.0);
  }
}

bool Clean(const std::string& name) {
  return kin::CheckName(name, "fuzz", static_cast<size_t>(-1)).ok() &&
         std::memchr(name.data(), 0, name.size()) == nullptr;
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
      f.parent = in.ConsumeBool() ? std::to_string(in.ConsumeIntegralInRange<int>(0, n))
                                  : in.ConsumeRandomLengthString(3);
    }
    f.type = static_cast<kin::JointType>(in.ConsumeIntegralInRange<int>(0, 4));
    for (int k = 0; k < 3; ++k) f.position[k] = in.ConsumeBool() ? AnyDouble(in) : 0.1 * k;
    if (in.ConsumeBool()) {
      f.orientation =
          Eigen::Quaterniond(AnyDouble(in), AnyDouble(in), AnyDouble(in), AnyDouble(in));
      if (in.ConsumeBool() && f.orientation.coeffs().allFinite() && f.orientation.norm() > 0)
        f.orientation.normalize();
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
      f.mimic = kin::Mimic{std::to_string(in.ConsumeIntegralInRange<int>(0, n)), AnyDouble(in),
                           AnyDouble(in)};
    }
    s.frames.push_back(std::move(f));
  }
  if (in.ConsumeIntegralInRange<int>(0, 7) == 0) {  // a long chain below the last frame
    const int extra = in.ConsumeIntegralInRange<int>(1, 600);
    const double step = AnyDouble(in);
    for (int i = 0; i < extra; ++i) {
      kin::FrameSpec f;
      f.name = "chain" + std::to_string(i);
      f.parent = i == 0 ? s.frames.back().name : "chain" + std::to_string(i - 1);
      f.type = i % 2 ? kin::JointType::kRevolute : kin::JointType::kPrismatic;
      f.position = Eigen::Vector3d(step, 0, 0);
      if (f.type == kin::JointType::kPrismatic && i % 4 == 0) {
        f.lower = {-std::abs(step)};
        f.upper = {std::abs(step)};
      }
      s.frames.push_back(std::move(f));
    }
  }
  if (in.ConsumeIntegralInRange<int>(0, 7) == 0) {  // a long name of arbitrary bytes
    const size_t length = in.ConsumeIntegralInRange<size_t>(0, 1 << 14);  // past the 256-byte limit
    std::string name = in.ConsumeBytesAsString(std::min<size_t>(length, 64));
    name.resize(length, 'n');
    s.frames[in.ConsumeIntegralInRange<size_t>(0, s.frames.size() - 1)].name = name;
  }
  kin::ValidationOptions options;
  options.max_joints = 8192;
  auto model = kin::CompileSkeleton(s, options);
  if (!model.ok()) {
    if (model.status().code() != absl::StatusCode::kInvalidArgument) __builtin_trap();
    if (model.status().message().size() > 1024) __builtin_trap();  // bounded messages
    return 0;
  }
  const kin::Model& m = **model;
  if (!Clean(m.skeleton.name)) __builtin_trap();
  for (const std::string& name : m.frame_names) {
    if (!Clean(name)) __builtin_trap();
  }
  for (const std::string& name : m.joint_names) {
    if (!Clean(name)) __builtin_trap();
  }
  kin::Workspace ws(m);
  kin::Rng rng(in.ConsumeIntegral<uint64_t>());
  Eigen::VectorXd q = kin::RandomConfiguration(m, rng);
  if (!kin::WithinLimits(m, q, 1e-9)) __builtin_trap();
  if (!kin::ForwardKinematics(m, ws, q).ok()) __builtin_trap();
  for (const kin::Pose& p : ws.world_T_frame) {
    if (!p.rotation.allFinite() || !p.translation.allFinite()) __builtin_trap();
  }
  // Every bounded scalar at a limit: the largest reach validation allows.
  Eigen::MatrixXd corner_jacobian(6, m.nv);
  for (int corner = 0; corner < 2; ++corner) {
    Eigen::VectorXd qc = kin::NeutralConfiguration(m);
    for (int f : m.actuated_frames) {
      if (m.joint_type[f] != kin::JointType::kRevolute &&
          m.joint_type[f] != kin::JointType::kPrismatic)
        continue;
      const double b = corner ? m.upper[m.idx_v[f]] : m.lower[m.idx_v[f]];
      if (std::isfinite(b)) qc[m.idx_q[f]] = b;
    }
    if (!kin::ForwardKinematics(m, ws, qc).ok()) __builtin_trap();
    for (const kin::Pose& p : ws.world_T_frame) {
      if (!p.rotation.allFinite() || !p.translation.allFinite()) __builtin_trap();
    }
    if (!kin::ComputeJacobian(m, ws, qc, kin::FrameIndex(m.num_frames() - 1),
                              Eigen::Vector3d::Zero(), kin::kRootFrame, corner_jacobian)
             .ok() ||
        !corner_jacobian.allFinite()) {
      __builtin_trap();
    }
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
  (void)kin::ComputeJacobian(m, ws, raw, frame, Eigen::Vector3d(AnyDouble(in), 0, 0), ref,
                             jacobian);
  (void)kin::ComputeJacobian(m, ws, q, frame, Eigen::Vector3d::Zero(), ref, jacobian);
  (void)kin::ComputeFramePose(m, ws, q, frame, ref);
  return 0;
}
