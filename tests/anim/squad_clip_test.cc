// SPDX-License-Identifier: Apache-2.0
// Issue 18: squad is continuous on real motion capture. Every span of the CMU clip (imported
// with one ball joint per BVH joint, keys every 10th frame) is sampled densely; the rotation
// between consecutive samples is bounded by the angular speed the interpolation itself reports
// (and by the keys' own speed) times the step times a small factor. The shortest-arc squad this
// replaces flipped by up to pi between samples 1 ms apart while reporting small velocities.
// Also: at a key time the output is the key as given, whatever sign the keys alternate.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "kinematics/bvh.h"
#include "kinematics/interpolation.h"
#include "kinematics/model.h"
#include "kinematics/rotation.h"

namespace kin {
namespace {

std::string ClipPath() {
  const char* dir = std::getenv("KIN_MODELS_DIR");
  return std::string(dir ? dir : KIN_DEFAULT_MODELS_DIR) + "/bvh/cmu_131_01.bvh";
}

// Rotation angle between two unit quaternions (either sign), radians.
double Angle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return 2.0 * std::acos(std::min(1.0, std::abs(a.dot(b))));
}

TEST(SquadClipTest, EverySpanOfARealClipIsContinuous) {
  if (!std::ifstream(ClipPath()).good()) {
    GTEST_SKIP() << "shared models folder absent (" << ClipPath()
                 << "): set KIN_MODELS_DIR to run the squad clip test";
  }
  BvhOptions options;
  options.joints = BvhJoints::kBall;
  auto clip = LoadBvhFile(ClipPath(), options);
  ASSERT_TRUE(clip.ok()) << clip.status();
  auto model = CompileSkeleton(clip->skeleton);
  ASSERT_TRUE(model.ok()) << model.status();
  const Model& m = **model;
  constexpr int kKeyStride = 10, kSamplesPerSpan = 64;
  std::vector<Keyframe> keys;
  for (int k = 0; k < clip->frame_count; k += kKeyStride) {
    keys.push_back({k * clip->frame_time, clip->frames.col(k)});
  }
  std::vector<double> times;
  for (size_t s = 0; s + 1 < keys.size(); ++s) {
    for (int i = 0; i < kSamplesPerSpan; ++i) {
      times.push_back(keys[s].time + (keys[s + 1].time - keys[s].time) * i / kSamplesPerSpan);
    }
  }
  times.push_back(keys.back().time);
  InterpolationOptions opt;
  opt.scalar = ScalarInterpolation::kCubic;
  opt.rotation = RotationInterpolation::kSquad;
  auto traj = InterpolateKeyframes(m, keys, times, opt);
  ASSERT_TRUE(traj.ok()) << traj.status();

  int rotations = 0, checked = 0;
  double worst_reported = 0, worst_keys = 0;  // largest angle / (speed * dt) seen
  for (int f : m.actuated_frames) {
    if (m.joint_type[f] != JointType::kBall && m.joint_type[f] != JointType::kFree) continue;
    ++rotations;
    const int iq = m.idx_q[f] + (m.joint_type[f] == JointType::kFree ? 3 : 0);
    const int v = m.idx_v[f] + (m.joint_type[f] == JointType::kFree ? 3 : 0);
    // Average angular speed of each key span.
    std::vector<double> key_speed(keys.size() - 1);
    for (size_t s = 0; s + 1 < keys.size(); ++s) {
      key_speed[s] =
          Angle(LoadQuaternion(keys[s].q.data() + iq), LoadQuaternion(keys[s + 1].q.data() + iq)) /
          (keys[s + 1].time - keys[s].time);
    }
    for (size_t i = 0; i + 1 < times.size(); ++i) {
      const double dt = times[i + 1] - times[i];
      const double angle = Angle(LoadQuaternion(&traj->positions(iq, i)),
                                 LoadQuaternion(&traj->positions(iq, i + 1)));
      const double reported = std::max(traj->velocities.col(i).segment<3>(v).norm(),
                                       traj->velocities.col(i + 1).segment<3>(v).norm());
      const size_t s = std::min(i / kSamplesPerSpan, keys.size() - 2);
      double nearby = key_speed[s];
      if (s > 0) nearby = std::max(nearby, key_speed[s - 1]);
      if (s + 1 < key_speed.size()) nearby = std::max(nearby, key_speed[s + 1]);
      const double slack = 1e-9;  // rounding on joints that barely move
      EXPECT_LE(angle, 1.5 * reported * dt + slack)
          << m.frame_names[f] << " between samples " << i << " and " << i + 1
          << " (t = " << times[i] << " s): turns " << angle << " rad, the reported speed allows "
          << reported * dt;
      EXPECT_LE(angle, 4.0 * nearby * dt + slack)
          << m.frame_names[f] << " between samples " << i << " and " << i + 1 << ": turns " << angle
          << " rad, the keys' speed around it allows " << nearby * dt;
      if (angle > 1e-6) {
        worst_reported = std::max(worst_reported, angle / (reported * dt));
        worst_keys = std::max(worst_keys, angle / (nearby * dt));
        ++checked;
      }
      if (HasFailure()) return;  // one message is enough
    }
  }
  EXPECT_EQ(rotations, 31);
  EXPECT_GT(checked, 100000);
  std::printf(
      "squad on %d rotations, %d steps: angle / (reported speed * dt) <= %.3f, "
      "angle / (keys' speed * dt) <= %.3f\n",
      rotations, checked, worst_reported, worst_keys);
}

// Keys of alternating sign (the same rotations as their negations): sampled at the key times,
// slerp and squad return each key exactly as given.
TEST(SquadClipTest, KeysComeBackAsGivenWhateverTheirSign) {
  Skeleton s;
  s.name = "ball";
  FrameSpec root;
  root.name = "root";
  FrameSpec ball;
  ball.name = "ball";
  ball.parent = "root";
  ball.type = JointType::kBall;
  s.frames = {root, ball};
  auto model = CompileSkeleton(s);
  ASSERT_TRUE(model.ok());
  std::vector<Keyframe> keys;
  std::vector<double> times;
  for (int k = 0; k < 6; ++k) {
    Eigen::Quaterniond q(Eigen::AngleAxisd(0.4 * k, Eigen::Vector3d(1, 2, 3).normalized()));
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    if (k % 2 == 1) q.coeffs() = -q.coeffs();  // w < 0 on odd keys
    Eigen::VectorXd config(4);
    StoreQuaternion(q, config.data());
    keys.push_back({0.5 * k, config});
    times.push_back(0.5 * k);
  }
  for (RotationInterpolation rotation :
       {RotationInterpolation::kSlerp, RotationInterpolation::kSquad}) {
    InterpolationOptions opt;
    opt.rotation = rotation;
    auto traj = InterpolateKeyframes(**model, keys, times, opt);
    ASSERT_TRUE(traj.ok()) << traj.status();
    for (size_t k = 0; k < keys.size(); ++k) {
      EXPECT_LT((traj->positions.col(k) - keys[k].q).norm(), 1e-12)
          << "key " << k << (rotation == RotationInterpolation::kSquad ? " squad" : " slerp");
    }
  }
}

}  // namespace
}  // namespace kin
