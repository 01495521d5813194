// SPDX-License-Identifier: Apache-2.0
// Fuzz target: URDF text -> import -> compile -> FK and Jacobian at the neutral, a random and
// the extreme (every bounded joint at a limit) configurations.
//
// The first byte chooses how the rest is decoded (so libFuzzer reaches each hostile class of
// issue 11 by itself, not only malformed values):
//   0..3  the rest is the document, as is
//   4     deep nesting: depth from 3 bytes (up to ~16M... capped at 5000: past the depth limit of
//   64, cheap enough for thousands of runs a second), element text from
//         the rest, inside a valid robot
//   5     a name: the rest, as raw bytes or as character references (per byte choice), becomes
//         a link and joint name
//   6     many small elements / attributes: counts from 2 bytes each
//   7     numbers: a chain of links whose origins, limits and mimic multiplier are decoded
//         doubles (1e300 and friends included)
//   8     declared size: N links (from 2 bytes, up to 400: past the fuzzer's max_frames of 256) of
//   a chain
// Oracles (abort on violation): an OK import has only valid-UTF-8 names without controls; a
// compiled model gives finite FK and Jacobians for in-limit configurations; any status is
// otherwise fine; crashes, leaks, UB and blow-ups (-rss_limit_mb / -malloc_limit_mb) are not.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <fuzzer/FuzzedDataProvider.h>

#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/jacobian.h"
#include "kinematics/model.h"
#include "kinematics/text.h"
#include "kinematics/urdf.h"

namespace {

void CheckNames(const kin::Skeleton& s) {
  auto clean = [](const std::string& name) {
    return kin::CheckName(name, "fuzz", static_cast<size_t>(-1)).ok() &&
           std::memchr(name.data(), 0, name.size()) == nullptr;
  };
  if (!clean(s.name)) __builtin_trap();
  for (const kin::FrameSpec& f : s.frames) {
    if (!clean(f.name) || !clean(f.parent) || !clean(f.joint_name)) __builtin_trap();
    if (f.mimic && !clean(f.mimic->leader)) __builtin_trap();
  }
}

void CheckFiniteFk(const kin::Skeleton& skeleton, uint64_t seed) {
  auto model = kin::CompileSkeleton(skeleton);
  if (!model.ok()) return;
  const kin::Model& m = **model;
  kin::Workspace ws(m);
  kin::Rng rng(seed);
  std::vector<Eigen::VectorXd> qs = {kin::NeutralConfiguration(m),
                                     kin::RandomConfiguration(m, rng)};
  for (int corner = 0; corner < 2; ++corner) {
    Eigen::VectorXd q = kin::NeutralConfiguration(m);
    for (int f : m.actuated_frames) {
      if (m.joint_type[f] != kin::JointType::kRevolute &&
          m.joint_type[f] != kin::JointType::kPrismatic)
        continue;
      const double b = corner ? m.upper[m.idx_v[f]] : m.lower[m.idx_v[f]];
      if (std::isfinite(b)) q[m.idx_q[f]] = b;
    }
    qs.push_back(q);
  }
  Eigen::MatrixXd jacobian(6, m.nv);
  for (const Eigen::VectorXd& q : qs) {
    if (!kin::ForwardKinematics(m, ws, q).ok()) __builtin_trap();  // valid q must work
    for (const kin::Pose& p : ws.world_T_frame) {
      if (!p.translation.allFinite() || !p.rotation.allFinite()) __builtin_trap();
    }
    const kin::FrameIndex last(m.num_frames() - 1);
    if (!kin::ComputeJacobian(m, ws, q, last, Eigen::Vector3d(0.1, 0, 0), kin::kRootFrame, jacobian)
             .ok() ||
        !jacobian.allFinite()) {
      __builtin_trap();
    }
  }
}

std::string Hex(uint32_t v) {
  static const char* digits = "0123456789ABCDEF";
  std::string s;
  do {
    s.insert(s.begin(), digits[v & 15]);
    v >>= 4;
  } while (v != 0);
  return s;
}

double DecodedDouble(FuzzedDataProvider& in) {
  static const double special[] = {0,
                                   1,
                                   -1,
                                   1e8,
                                   1e9,
                                   1.0000001e9,
                                   1e10,
                                   1e150,
                                   1e300,
                                   -1e300,
                                   1e-300,
                                   4.9e-324,
                                   1.7976931348623157e308,
                                   3.14159};
  if (in.ConsumeBool()) return special[in.ConsumeIntegralInRange<size_t>(0, 13)];
  return in.ConsumeFloatingPoint<double>();
}

std::string Chain(int links, const std::string& extra) {
  std::string s = "<robot name=\"r\">";
  for (int i = 0; i < links; ++i) {
    s += "<link name=\"l" + std::to_string(i) + "\">" + (i == 0 ? extra : "") + "</link>";
    if (i > 0) {
      s += "<joint name=\"j" + std::to_string(i) + "\" type=\"revolute\"><parent link=\"l" +
           std::to_string(i - 1) + "\"/><child link=\"l" + std::to_string(i) +
           "\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>";
    }
  }
  return s + "</robot>";
}

std::string Decode(const uint8_t* data, size_t size) {
  if (size == 0) return "";
  const uint8_t mode = data[0] % 16;
  FuzzedDataProvider in(data + 1, size - 1);
  switch (mode) {
    case 4: {
      const int depth = in.ConsumeIntegralInRange<int>(0, 5000);
      const std::string tag = in.ConsumeBool() ? "x" : "visual";
      std::string nested;
      for (int i = 0; i < depth; ++i) nested += "<" + tag + ">";
      nested += in.ConsumeRemainingBytesAsString();
      for (int i = 0; i < depth; ++i) nested += "</" + tag + ">";
      return Chain(2, nested);
    }
    case 5: {
      std::string name;
      while (in.remaining_bytes() > 0 && name.size() < 4096) {
        const uint8_t b = in.ConsumeIntegral<uint8_t>();
        if (in.ConsumeBool()) {
          name += static_cast<char>(b);  // raw byte (the scan must refuse what is not UTF-8)
        } else {                         // a character reference to a chosen code point
          const uint32_t cp =
              (static_cast<uint32_t>(b) << 16 | in.ConsumeIntegral<uint16_t>()) % 0x120000;
          name += "&#x" + Hex(cp) + ";";
        }
      }
      return "<robot name=\"r\"><link name=\"a\"/><link name=\"" + name + "\"/><joint name=\"" +
             name + "\" type=\"continuous\"><parent link=\"a\"/><child link=\"" + name +
             "\"/></joint></robot>";
    }
    case 6: {
      const int elements = in.ConsumeIntegralInRange<int>(0, 12000);  // past 9 216 nodes
      const int attributes = in.ConsumeIntegralInRange<int>(0, 8);
      std::string one = "<a";
      for (int k = 0; k < attributes; ++k) one += " a" + std::to_string(k) + "=''";
      one += "/>";
      std::string many;
      for (int i = 0; i < elements; ++i) many += one;
      return Chain(2, many);
    }
    case 7: {
      const int links = in.ConsumeIntegralInRange<int>(2, 40);
      std::string s = "<robot name=\"r\">";
      for (int i = 0; i < links; ++i) {
        s += "<link name=\"l" + std::to_string(i) + "\"/>";
        if (i == 0) continue;
        auto num = [&] { return std::to_string(DecodedDouble(in)); };
        const bool prismatic = in.ConsumeBool();
        s += "<joint name=\"j" + std::to_string(i) + "\" type=\"" +
             (prismatic ? "prismatic" : "revolute") + "\"><parent link=\"l" +
             std::to_string(i - 1) + "\"/><child link=\"l" + std::to_string(i) +
             "\"/><origin xyz=\"" + num() + " " + num() + " " + num() + "\" rpy=\"" + num() +
             " 0 0\"/>" + "<axis xyz=\"" + num() + " " + num() + " " + num() +
             "\"/><limit lower=\"-" + num() + "\" upper=\"" + num() +
             "\" effort=\"1\" velocity=\"1\"/>";
        if (i > 1 && in.ConsumeBool()) {
          s += "<mimic joint=\"j1\" multiplier=\"" + num() + "\" offset=\"" + num() + "\"/>";
        }
        s += "</joint>";
      }
      return s + "</robot>";
    }
    case 8: return Chain(in.ConsumeIntegralInRange<int>(1, 400), "");  // past max_frames 256
    default: return std::string(reinterpret_cast<const char*>(data), size);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = Decode(data, size);
  // Small limits (256 frames: 9 216 nodes, 18 432 attributes) so the generators cross every limit
  // with inputs small enough for thousands of runs a second; the defaults are exercised by the
  // tests (tests/core/hostile_parse_test.cc) and the hostile-client suite.
  kin::UrdfOptions options;
  options.max_frames = 256;  // the shared robot models (TALOS, ANYmal) fit
  auto skeleton = kin::SkeletonFromUrdf(text, options);
  if (!skeleton.ok()) {
    if (skeleton.status().code() != absl::StatusCode::kInvalidArgument) __builtin_trap();
    if (skeleton.status().message().size() > 1024) __builtin_trap();  // bounded messages
    return 0;
  }
  CheckNames(*skeleton);
  CheckFiniteFk(*skeleton, size);
  return 0;
}
