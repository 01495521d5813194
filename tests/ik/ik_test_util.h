// SPDX-License-Identifier: Apache-2.0
// File: tests/ik/ik_test_util.h
//
// Shared helpers of the IK tests: loading the shared robots (KIN_MODELS_DIR), chains, random
// configurations within the chain's limits, and an independent check of a solution with the
// core library's ComputeFramePose.

#ifndef KIN_TESTS_IK_IK_TEST_UTIL_H_
#define KIN_TESTS_IK_IK_TEST_UTIL_H_

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "gtest/gtest.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/ik/ik.h"
#include "kinematics/model.h"
#include "kinematics/urdf.h"
#include "kinematics/workspace.h"

#ifndef KIN_DEFAULT_MODELS_DIR
#define KIN_DEFAULT_MODELS_DIR "../shared/models"
#endif

namespace kin::iktest {

inline std::string ModelsDir() {
  const char* env = std::getenv("KIN_MODELS_DIR");
  return env != nullptr ? std::string(env) : std::string(KIN_DEFAULT_MODELS_DIR);
}

// The model of a shared URDF, or nullptr when the file is absent (the caller skips).
inline std::shared_ptr<const Model> LoadShared(const std::string& file) {
  const std::string path = ModelsDir() + "/urdf/" + file;
  if (!std::ifstream(path).good()) return nullptr;
  absl::StatusOr<Skeleton> s = LoadUrdfFile(path);
  if (!s.ok()) {
    ADD_FAILURE() << s.status();
    return nullptr;
  }
  absl::StatusOr<std::shared_ptr<const Model>> m = CompileSkeleton(*s);
  if (!m.ok()) {
    ADD_FAILURE() << m.status();
    return nullptr;
  }
  return *m;
}

inline std::shared_ptr<const Model> Compile(const Skeleton& s) {
  absl::StatusOr<std::shared_ptr<const Model>> m = CompileSkeleton(s);
  EXPECT_TRUE(m.ok()) << m.status();
  return m.ok() ? *m : nullptr;
}

// Joint frames (owning dofs) between base (exclusive) and tip.
inline std::vector<int> ChainFrames(const Model& model, const std::string& base,
                                    const std::string& tip) {
  std::vector<int> out;
  const int b = model.FindFrame(base)->value;
  for (int g = model.FindFrame(tip)->value; g != b && g > 0; g = model.parent[g]) {
    if (model.idx_v[g] >= 0 && model.mimic_leader[g] < 0 &&
        model.joint_type[g] != JointType::kFixed) {
      out.insert(out.begin(), g);
    }
  }
  return out;
}

// Names of every actuated joint not in `chain`.
inline std::vector<std::string> OtherJoints(const Model& model, const std::vector<int>& chain) {
  std::vector<std::string> out;
  for (int f : model.actuated_frames) {
    bool in = false;
    for (int c : chain) in = in || c == f;
    if (!in) out.push_back(model.joint_names[f]);
  }
  return out;
}

// `base` with the scalar joints of `frames` drawn uniformly within their limits ([-pi, pi] when
// unbounded).
inline Eigen::VectorXd RandomOn(const Model& model, const std::vector<int>& frames,
                                const Eigen::VectorXd& base, Rng& rng) {
  Eigen::VectorXd q = base;
  for (int f : frames) {
    const int v = model.idx_v[f];
    double lo = model.lower[v], hi = model.upper[v];
    if (!std::isfinite(lo)) lo = -M_PI;
    if (!std::isfinite(hi)) hi = M_PI;
    q[model.idx_q[f]] = rng.Uniform(lo, hi);
  }
  return q;
}

inline Pose WorldPose(const Model& model, const Eigen::VectorXd& q, const std::string& frame) {
  Workspace ws(model);
  absl::StatusOr<Pose> p = ComputeFramePose(model, ws, q, *model.FindFrame(frame));
  EXPECT_TRUE(p.ok()) << p.status();
  return p.ok() ? *p : Pose();
}

inline double AngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(Eigen::Matrix3d(a.transpose() * b)).angle();
}

// A target reproducing frame `frame`'s pose at q.
inline IkTarget TargetAt(const Model& model, const Eigen::VectorXd& q, const std::string& frame,
                         bool position, bool orientation) {
  const Pose p = WorldPose(model, q, frame);
  IkTarget t;
  t.frame = frame;
  if (position) t.position = p.translation;
  if (orientation) t.orientation = Eigen::Quaterniond(p.rotation).normalized();
  return t;
}

// Independent check of a result against the request's targets with ComputeFramePose.
inline void ExpectReaches(const Model& model, const IkRequest& request, const IkResult& result,
                          double slack = 1.0 + 1e-9) {
  ASSERT_EQ(result.q.size(), model.nq);
  for (size_t i = 0; i < request.targets.size(); ++i) {
    const IkTarget& t = request.targets[i];
    const Pose p = WorldPose(model, result.q, t.frame);
    if (t.position) {
      const Eigen::Vector3d point = p.rotation * t.point_in_frame + p.translation;
      EXPECT_LE((point - *t.position).norm(), request.position_tolerance * slack)
          << "target " << i << " (" << t.frame << ")";
    }
    if (t.orientation) {
      EXPECT_LE(AngleBetween(t.orientation->toRotationMatrix(), p.rotation),
                request.orientation_tolerance * slack)
          << "target " << i << " (" << t.frame << ")";
    }
  }
}

}  // namespace kin::iktest

#endif  // KIN_TESTS_IK_IK_TEST_UTIL_H_
