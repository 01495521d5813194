// SPDX-License-Identifier: Apache-2.0
// FK(IK(FK(q))) round trips: for random configurations q within the limits, the target is the FK
// of q (ComputeFramePose, the core library), the solver starts from the mid-range seed, and the
// returned configuration is checked with ComputeFramePose again and against the joint limits.
// Every method that applies, on the built-in samples (always) and the shared robots (skipped when
// KIN_MODELS_DIR / ../shared/models is absent). Fixed seeds.

#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "ik_test_util.h"
#include "kinematics/ik/ik.h"
#include "kinematics/samples.h"

namespace kin {
namespace {

using iktest::ChainFrames;
using iktest::ExpectReaches;
using iktest::OtherJoints;
using iktest::RandomOn;
using iktest::TargetAt;

struct RoundTripCase {
  std::string name;
  std::string file;  // shared URDF, empty for a sample
  std::string base;
  std::string tip;
  IkMethod method;
  bool orientation;  // pose targets (else position only)
  int samples;
  double tolerance = 1e-5;  // position (m) and orientation (rad)
};

std::string CaseName(const testing::TestParamInfo<RoundTripCase>& info) {
  return info.param.name + "_" + IkMethodName(info.param.method) +
         (info.param.orientation ? "_pose" : "_position");
}

std::shared_ptr<const Model> ModelFor(const RoundTripCase& c) {
  if (!c.file.empty()) return iktest::LoadShared(c.file);
  if (c.name == "planar3") return iktest::Compile(samples::PlanarThreeLink());
  if (c.name == "ur5dh") return iktest::Compile(samples::Ur5Dh());
  if (c.name == "iiwa14dh") return iktest::Compile(samples::Iiwa14Dh());
  return nullptr;
}

class RoundTripTest : public testing::TestWithParam<RoundTripCase> {};

TEST_P(RoundTripTest, FkIkFk) {
  const RoundTripCase& c = GetParam();
  std::shared_ptr<const Model> model = ModelFor(c);
  if (model == nullptr) {
    if (!c.file.empty()) {
      GTEST_SKIP() << "shared model " << c.file << " not found under " << iktest::ModelsDir()
                   << " (set KIN_MODELS_DIR)";
    }
    FAIL() << "no model for " << c.name;
  }
  const std::vector<int> chain = ChainFrames(*model, c.base, c.tip);
  ASSERT_FALSE(chain.empty());
  IkWorkspace ws(*model);
  IkRequest request;
  request.method = c.method;
  // The iterative method itself (the default's closed-form path has its own tests).
  request.closed_form = false;
  request.locked_joints = OtherJoints(*model, chain);
  request.seed = MidRangeConfiguration(*model);
  request.position_tolerance = c.tolerance;
  request.orientation_tolerance = c.tolerance;
  request.max_iterations = 200000;  // deterministic: bounded by iterations, not by the clock
  Rng rng(1234);
  for (int i = 0; i < c.samples; ++i) {
    const Eigen::VectorXd q = RandomOn(*model, chain, request.seed, rng);
    request.targets = {TargetAt(*model, q, c.tip, true, c.orientation)};
    request.random_seed = i;
    absl::StatusOr<IkResult> r = SolveIk(*model, ws, request);
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_TRUE(r->converged) << "sample " << i << ": stop " << StopReasonName(r->stop_reason)
                              << " position error " << r->position_error << " orientation error "
                              << r->orientation_error;
    EXPECT_EQ(r->stop_reason, StopReason::kConverged);
    EXPECT_EQ(r->method, c.method);
    ExpectReaches(*model, request, *r);
    EXPECT_TRUE(WithinLimits(*model, r->q)) << "sample " << i;
    // Locked joints keep their seed values.
    for (int f : model->actuated_frames) {
      bool on_chain = false;
      for (int g : chain) on_chain = on_chain || g == f;
      if (!on_chain) {
        EXPECT_EQ(r->q[model->idx_q[f]], request.seed[model->idx_q[f]]);
      }
    }
  }
}

std::vector<RoundTripCase> Cases() {
  std::vector<RoundTripCase> out;
  struct Chain {
    std::string name, file, base, tip;
  };
  const std::vector<Chain> samples = {{"planar3", "", "base", "tip"},
                                      {"ur5dh", "", "base_link", "tool0"},
                                      {"iiwa14dh", "", "base_link", "flange"}};
  const std::vector<Chain> shared = {
      {"ur5", "ur5.urdf", "base_link", "tool0"},
      {"panda", "panda.urdf", "panda_link0", "panda_link8"},
      {"iiwa14", "iiwa14.urdf", "iiwa_link_0", "iiwa_link_ee"},
      {"talos_arm", "talos_full_v2.urdf", "torso_2_link", "gripper_left_base_link"},
      {"talos_torso_arm", "talos_full_v2.urdf", "base_link", "gripper_left_base_link"},
      {"talos_leg", "talos_full_v2.urdf", "base_link", "left_sole_link"},
      {"anymal_leg", "anymal_c.urdf", "base", "LF_FOOT"},
  };
  for (const Chain& ch : samples) {
    const bool planar = ch.name == "planar3";
    // The planar arm has 3 DOF in the plane: position targets for every method.
    for (IkMethod m : {IkMethod::kDampedLeastSquares, IkMethod::kPseudoinverse}) {
      out.push_back({ch.name, ch.file, ch.base, ch.tip, m, !planar, 20});
    }
    for (IkMethod m : {IkMethod::kJacobianTranspose, IkMethod::kCcd, IkMethod::kFabrik}) {
      out.push_back({ch.name, ch.file, ch.base, ch.tip, m, false, 8});
    }
  }
  for (const Chain& ch : shared) {
    for (IkMethod m : {IkMethod::kDampedLeastSquares, IkMethod::kPseudoinverse}) {
      out.push_back({ch.name, ch.file, ch.base, ch.tip, m, true, 20});
    }
    out.push_back({ch.name, ch.file, ch.base, ch.tip, IkMethod::kDampedLeastSquares, false, 10});
    for (IkMethod m : {IkMethod::kJacobianTranspose, IkMethod::kCcd, IkMethod::kFabrik}) {
      out.push_back({ch.name, ch.file, ch.base, ch.tip, m, false, 5});
    }
    // CCD also handles full poses (orientation alignment terms).
    // (ccd's slow tail: 1e-3 rather than 1e-5 for full poses).
    out.push_back({ch.name, ch.file, ch.base, ch.tip, IkMethod::kCcd, true, 2, 1e-3});
  }
  return out;
}

INSTANTIATE_TEST_SUITE_P(AllRobots, RoundTripTest, testing::ValuesIn(Cases()), CaseName);

}  // namespace
}  // namespace kin
