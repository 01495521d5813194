// SPDX-License-Identifier: Apache-2.0
// Inputs the fuzzers found crashing or leaking, replayed as ordinary tests.

#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "kinematics/configuration.h"
#include "kinematics/model.h"
#include "kinematics/urdf.h"

namespace kin {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

// fuzz_skeleton: a mimic set on the root frame passed validation (which skipped the root) and
// CompileSkeleton then threw std::out_of_range looking its leader up.
TEST(FuzzRegressionTest, MimicOnTheRootIsInvalidNotACrash) {
  Skeleton s;
  FrameSpec root;
  root.name = "root";
  root.mimic = Mimic{"j", 1.0, 0.0};
  s.frames.push_back(root);
  FrameSpec child;
  child.name = "child";
  child.parent = "root";
  child.joint_name = "j";
  child.type = JointType::kRevolute;
  s.frames.push_back(child);
  auto model = CompileSkeleton(s);
  ASSERT_FALSE(model.ok());
  EXPECT_EQ(model.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(model.status().message()), HasSubstr("frame 'root': mimic"));
  root.mimic.reset();
  root.lower = {0.0};
  root.upper = {1.0};
  s.frames[0] = root;
  EXPECT_EQ(CompileSkeleton(s).status().code(), absl::StatusCode::kInvalidArgument);
}

// fuzz_urdf: a joint whose parent and child are the same link. urdfdom rejected it but leaked
// the links it had tied together; the importer now refuses it before urdfdom sees it (there is
// no LSan suppression any more, so under ASan this test also checks the leak is gone).
TEST(FuzzRegressionTest, UrdfLinkThatIsItsOwnChild) {
  std::ifstream in(std::string(KIN_FUZZ_CORPUS_DIR) + "/urdf/regression-self-parent.urdf");
  ASSERT_TRUE(in.good());
  std::stringstream text;
  text << in.rdbuf();
  auto skeleton = SkeletonFromUrdf(text.str());
  ASSERT_FALSE(skeleton.ok());
  EXPECT_EQ(skeleton.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(skeleton.status().message()),
              HasSubstr("link 'l1' is the child of two joints, 'j1' and 'j2'"));
}

// fuzz_skeleton: ball limits that are a box on the rotation vector, (2.31, 2.31, [0, 2.31]).
// Every vector in it is longer than pi, so no rotation has its rotation vector there: random
// configurations came out "outside the limits". Such a box is now refused; and a box that does
// hold short vectors but whose corners are farther than pi from zero ([0, 3]^3 here) must give
// random and clamped configurations inside it.
Skeleton BallSkeleton(std::vector<double> lower, std::vector<double> upper) {
  Skeleton s;
  FrameSpec root;
  root.name = "root";
  s.frames.push_back(root);
  FrameSpec ball;
  ball.name = "ball";
  ball.parent = "root";
  ball.joint_name = "b";
  ball.type = JointType::kBall;
  ball.lower = std::move(lower);
  ball.upper = std::move(upper);
  s.frames.push_back(ball);
  return s;
}

TEST(FuzzRegressionTest, BallLimitsThatHoldNoRotationAreInvalid) {
  const double a = 2.3137254901960791;
  auto model = CompileSkeleton(BallSkeleton({a, a, 0.0}, {a, a, a}));
  ASSERT_FALSE(model.ok());
  EXPECT_EQ(model.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(model.status().message()),
              AllOf(HasSubstr("frame 'ball'"), HasSubstr("lower/upper[0..2]"),
                    HasSubstr("no rotation satisfies")));
  // Free joints: the rotation is components 3..5.
  Skeleton free = BallSkeleton({-1, -1, -1, a, a, 0.0}, {1, 1, 1, a, a, a});
  free.frames[1].type = JointType::kFree;
  EXPECT_THAT(std::string(CompileSkeleton(free).status().message()),
              HasSubstr("lower/upper[3..5]"));
  // Just inside: the nearest point (1.5, 1.5, 0) has norm 2.12 < pi.
  EXPECT_TRUE(CompileSkeleton(BallSkeleton({1.5, 1.5, 0.0}, {a, a, a})).ok());
}

TEST(FuzzRegressionTest, BallBoxWithCornersPastPiGivesConfigurationsInside) {
  for (const auto& [lo, hi] : {std::pair<double, double>{0.0, 3.0}, {1.5, 3.0}, {-3.0, -1.0}}) {
    auto model = CompileSkeleton(BallSkeleton({lo, lo, lo}, {hi, hi, hi}));
    ASSERT_TRUE(model.ok()) << model.status();
    const Model& m = **model;
    Rng rng(20261213);
    for (int i = 0; i < 2000; ++i) {
      Eigen::VectorXd q = RandomConfiguration(m, rng);
      ASSERT_TRUE(WithinLimits(m, q, 1e-9))
          << "box [" << lo << ", " << hi << "], sample " << i << ": q = " << q.transpose();
      // Any rotation, clamped.
      Eigen::Quaterniond r = Eigen::Quaterniond::UnitRandom();
      q << r.w(), r.x(), r.y(), r.z();
      ClampToLimits(m, q);
      ASSERT_TRUE(WithinLimits(m, q, 1e-9)) << "clamped, box [" << lo << ", " << hi << "]";
      ASSERT_NEAR(q.norm(), 1.0, 1e-12);
    }
  }
}

}  // namespace
}  // namespace kin
