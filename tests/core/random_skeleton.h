// SPDX-License-Identifier: Apache-2.0
// File: tests/core/random_skeleton.h
//
// Seeded random skeletons for the core tests and benchmarks: trees whose frames hang from a
// random earlier frame, with random rest placements and, per option, every joint type (fixed,
// revolute with axis-aligned or general axes, prismatic, ball, free, mimic). Header-only so the
// benchmarks can share it.

#ifndef KIN_TESTS_CORE_RANDOM_SKELETON_H_
#define KIN_TESTS_CORE_RANDOM_SKELETON_H_

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "kinematics/configuration.h"
#include "kinematics/skeleton.h"

namespace kin::testing {

// RandomSkeletonOptions
//
// Relative weights of each joint kind, and how the tree is shaped.
struct RandomSkeletonOptions {
  double w_fixed = 1.0;
  double w_revolute_aligned = 2.0;  // axis exactly +x, +y or +z
  double w_revolute_general = 2.0;  // any direction, any length, also -x etc.
  double w_prismatic = 1.0;
  double w_ball = 1.0;
  double w_free = 0.5;
  double w_mimic = 1.0;  // revolute / prismatic following an earlier scalar joint
  // Probability that a frame hangs from the previous frame (long chains) rather than from any
  // earlier frame (bushy trees).
  double chain_probability = 0.6;
  double max_offset = 0.4;  // metres, each coordinate of a rest position
  bool with_limits = true;  // random finite limits on some scalar joints
  bool shuffle = true;      // list frames in random order (parents may follow children)
  // The first seven joints are one of each kind (fixed, aligned revolute, general revolute,
  // prismatic, ball, free, mimic), so that every tree exercises every joint type.
  bool every_kind = true;
};

inline Eigen::Quaterniond RandomUnitQuaternion(Rng& rng) {
  Eigen::Quaterniond q(rng.Normal(), rng.Normal(), rng.Normal(), rng.Normal());
  q.normalize();
  return q;
}

// RandomSkeleton
//
// A valid skeleton with root "root" and `num_joints` non-root frames "f1".."fN" (joints
// "j1".."jN"). Deterministic for a given rng state.
inline Skeleton RandomSkeleton(Rng& rng, int num_joints, const RandomSkeletonOptions& o = {}) {
  Skeleton s;
  s.name = "random" + std::to_string(num_joints);
  FrameSpec root;
  root.name = "root";
  s.frames.push_back(root);
  // Scalar, non-mimic joints that a mimic may follow: (name, type).
  std::vector<std::pair<std::string, JointType>> leaders;
  const double weights[] = {
      o.w_fixed, o.w_revolute_aligned, o.w_revolute_general, o.w_prismatic, o.w_ball, o.w_free,
      o.w_mimic};
  double total = 0;
  for (double w : weights) total += w;
  for (int i = 1; i <= num_joints; ++i) {
    FrameSpec f;
    f.name = "f" + std::to_string(i);
    f.joint_name = "j" + std::to_string(i);
    const int parent = (rng.Uniform01() < o.chain_probability)
                           ? i - 1
                           : static_cast<int>(rng.Next() % static_cast<uint64_t>(i));
    f.parent = s.frames[parent].name;
    f.position = Eigen::Vector3d(rng.Uniform(-o.max_offset, o.max_offset),
                                 rng.Uniform(-o.max_offset, o.max_offset),
                                 rng.Uniform(-o.max_offset, o.max_offset));
    f.orientation = RandomUnitQuaternion(rng);
    double pick = rng.Uniform01() * total;
    int kind = 0;
    while (kind < 6 && pick >= weights[kind]) pick -= weights[kind++];
    if (o.every_kind && i <= 7) kind = i - 1;
    if (kind == 6 && leaders.empty()) kind = 1;
    switch (kind) {
      case 0: f.type = JointType::kFixed; break;
      case 1:
      case 2:
      case 3: {
        f.type = kind == 3 ? JointType::kPrismatic : JointType::kRevolute;
        if (kind == 1) {
          f.axis = Eigen::Vector3d::Unit(static_cast<int>(rng.Next() % 3));
        } else if (rng.Uniform01() < 0.3) {
          f.axis = -Eigen::Vector3d::Unit(static_cast<int>(rng.Next() % 3));  // -x, -y, -z
        } else {
          f.axis = Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()) *
                   rng.Uniform(0.2, 3.0);  // any length > 0
        }
        if (o.with_limits && rng.Uniform01() < 0.5) {
          const double lo = rng.Uniform(-2.0, 0.0);
          f.lower = {lo};
          f.upper = {lo + rng.Uniform(0.1, 3.0)};
        }
        leaders.emplace_back(f.joint_name, f.type);
        break;
      }
      case 4: f.type = JointType::kBall; break;
      case 5: f.type = JointType::kFree; break;
      case 6: {
        const auto& leader = leaders[rng.Next() % leaders.size()];
        f.type = leader.second;
        f.axis = Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()).normalized();
        f.mimic = Mimic{leader.first, rng.Uniform(-2.0, 2.0), rng.Uniform(-0.5, 0.5)};
        break;
      }
    }
    s.frames.push_back(std::move(f));
  }
  if (o.shuffle) {
    for (int i = static_cast<int>(s.frames.size()) - 1; i > 0; --i) {
      std::swap(s.frames[i], s.frames[rng.Next() % static_cast<uint64_t>(i + 1)]);
    }
  }
  return s;
}

}  // namespace kin::testing

#endif  // KIN_TESTS_CORE_RANDOM_SKELETON_H_
