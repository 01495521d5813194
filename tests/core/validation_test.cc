// SPDX-License-Identifier: Apache-2.0
// File: tests/core/validation_test.cc
//
// Every rule of ValidateSkeleton / CompileSkeleton gives exactly kInvalidArgument with a message
// naming the frame and the field (and the bad value where there is one); the argument checks of
// CheckConfiguration, ForwardKinematics, ComputeFramePose, ComputeJacobian and the name lookups
// give their exact codes.

#include <algorithm>
#include <cmath>
#include <functional>
#include <initializer_list>
#include <limits>
#include <memory>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Core>

#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/jacobian.h"
#include "kinematics/model.h"
#include "kinematics/skeleton.h"
#include "kinematics/workspace.h"
#include "tests/core/test_support.h"

namespace kin {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

FrameSpec Frame(const char* name, const char* parent, JointType type) {
  FrameSpec f;
  f.name = name;
  f.parent = parent;
  f.type = type;
  f.position = Eigen::Vector3d(0.1, 0.2, 0.3);
  return f;
}

// A valid skeleton with every joint type. Frames: world, base (free), arm (revolute, limits),
// slider (prismatic), ball, follower (mimics arm), tip (fixed).
Skeleton ValidSkeleton() {
  Skeleton s;
  s.name = "valid";
  FrameSpec world;
  world.name = "world";
  s.frames.push_back(world);
  s.frames.push_back(Frame("base", "world", JointType::kFree));
  FrameSpec arm = Frame("arm", "base", JointType::kRevolute);
  arm.joint_name = "arm_joint";
  arm.axis = Eigen::Vector3d(0, 1, 1);
  arm.lower = {-1.0};
  arm.upper = {1.0};
  s.frames.push_back(arm);
  FrameSpec slider = Frame("slider", "arm", JointType::kPrismatic);
  slider.axis = Eigen::Vector3d::UnitX();
  s.frames.push_back(slider);
  FrameSpec ball = Frame("ball", "slider", JointType::kBall);
  ball.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()));
  ball.lower = {-1, -1, -1};
  ball.upper = {1, 1, 1};
  s.frames.push_back(ball);
  FrameSpec follower = Frame("follower", "ball", JointType::kRevolute);
  follower.mimic = Mimic{"arm_joint", 2.0, 0.1};
  s.frames.push_back(follower);
  s.frames.push_back(Frame("tip", "follower", JointType::kFixed));
  return s;
}

FrameSpec& Find(Skeleton& s, const std::string& name) {
  for (FrameSpec& f : s.frames) {
    if (f.name == name) return f;
  }
  ADD_FAILURE() << "no frame " << name;
  return s.frames[0];
}

struct Rule {
  const char* name;
  std::function<void(Skeleton&, ValidationOptions&)> break_it;
  std::vector<std::string> substrings;  // all must appear in the message (case-insensitive)
};

void PrintTo(const Rule& r, std::ostream* os) { *os << r.name; }

const std::vector<Rule>& Rules() {
  static const auto* rules = new std::vector<Rule>{
      {"EmptySkeleton", [](Skeleton& s, ValidationOptions&) { s.frames.clear(); }, {}},
      {"EmptyName",
       [](Skeleton& s, ValidationOptions&) { Find(s, "slider").name = ""; },
       {"name", "empty"}},
      {"DuplicateName",
       [](Skeleton& s, ValidationOptions&) { Find(s, "tip").name = "slider"; },
       {"slider", "duplicate"}},
      {"DuplicateJointName",
       [](Skeleton& s, ValidationOptions&) { Find(s, "slider").joint_name = "arm_joint"; },
       {"arm_joint", "joint_name", "duplicate"}},
      {"UnknownParent",
       [](Skeleton& s, ValidationOptions&) { Find(s, "slider").parent = "nowhere"; },
       {"slider", "parent", "nowhere"}},
      {"Cycle",
       [](Skeleton& s, ValidationOptions&) {
         s.frames.push_back(Frame("loop_a", "loop_b", JointType::kFixed));
         s.frames.push_back(Frame("loop_b", "loop_a", JointType::kFixed));
       },
       {"loop_", "parent", "cycle"}},
      {"SelfParent",
       [](Skeleton& s, ValidationOptions&) { Find(s, "tip").parent = "tip"; },
       {"tip", "parent", "cycle"}},
      {"ZeroRoots",
       [](Skeleton& s, ValidationOptions&) { Find(s, "world").parent = "tip"; },
       {"root"}},
      {"TwoRoots",
       [](Skeleton& s, ValidationOptions&) { Find(s, "tip").parent = ""; },
       {"root", "world", "tip"}},
      {"RootWithAJoint",
       [](Skeleton& s, ValidationOptions&) { Find(s, "world").type = JointType::kRevolute; },
       {"world", "type", "revolute"}},
      {"NaNPosition",
       [](Skeleton& s, ValidationOptions&) { Find(s, "arm").position.y() = kNaN; },
       {"arm", "position", "nan"}},
      {"InfPosition",
       [](Skeleton& s, ValidationOptions&) { Find(s, "slider").position.z() = -kInf; },
       {"slider", "position", "inf"}},
      {"NaNOrientation",
       [](Skeleton& s, ValidationOptions&) { Find(s, "ball").orientation.x() = kNaN; },
       {"ball", "orientation", "nan"}},
      {"InfOrientation",
       [](Skeleton& s, ValidationOptions&) { Find(s, "tip").orientation.w() = kInf; },
       {"tip", "orientation", "inf"}},
      {"NaNAxis",
       [](Skeleton& s, ValidationOptions&) { Find(s, "slider").axis.x() = kNaN; },
       {"slider", "axis", "nan"}},
      {"InfAxis",
       [](Skeleton& s, ValidationOptions&) { Find(s, "arm").axis.z() = kInf; },
       {"arm", "axis", "inf"}},
      {"ZeroAxis",
       [](Skeleton& s, ValidationOptions&) { Find(s, "arm").axis = Eigen::Vector3d::Zero(); },
       {"arm", "axis = (0, 0, 0) is zero", "any finite non-zero length"}},
      {"ZeroPrismaticAxis",
       [](Skeleton& s, ValidationOptions&) { Find(s, "slider").axis = Eigen::Vector3d::Zero(); },
       {"slider", "axis", "zero"}},
      {"NonUnitQuaternion",
       [](Skeleton& s, ValidationOptions&) { Find(s, "ball").orientation.coeffs() *= 1.1; },
       {"ball", "orientation", "1.1"}},
      {"ZeroQuaternion",
       [](Skeleton& s, ValidationOptions&) { Find(s, "tip").orientation.coeffs().setZero(); },
       {"tip", "orientation"}},
      {"LowerAboveUpper",
       [](Skeleton& s, ValidationOptions&) {
         Find(s, "arm").lower = {0.5};
         Find(s, "arm").upper = {0.25};
       },
       {"arm", "lower", "0.5", "0.25"}},
      {"BallLowerAboveUpper",
       [](Skeleton& s, ValidationOptions&) { Find(s, "ball").lower[2] = 2.0; },
       {"ball", "lower[2]"}},
      {"NaNLower",
       [](Skeleton& s, ValidationOptions&) { Find(s, "arm").lower = {kNaN}; },
       {"arm", "lower", "nan"}},
      // One-sided limits are allowed (lower -inf, upper +inf), the other infinities are not.
      {"MinusInfUpper",
       [](Skeleton& s, ValidationOptions&) { Find(s, "arm").upper = {-kInf}; },
       {"arm", "upper", "inf"}},
      {"PlusInfLower",
       [](Skeleton& s, ValidationOptions&) {
         Find(s, "slider").lower = {kInf};
         Find(s, "slider").upper = {kInf};
       },
       {"slider", "lower", "inf"}},
      {"NaNBallUpper",
       [](Skeleton& s, ValidationOptions&) { Find(s, "ball").upper[1] = kNaN; },
       {"ball", "upper[1]", "nan"}},
      {"LimitSizeTwoForRevolute",
       [](Skeleton& s, ValidationOptions&) {
         Find(s, "arm").lower = {-1, -1};
         Find(s, "arm").upper = {1, 1};
       },
       {"arm", "lower", "upper"}},
      {"LowerWithoutUpper",
       [](Skeleton& s, ValidationOptions&) { Find(s, "arm").upper.clear(); },
       {"arm", "lower", "upper"}},
      {"BallWithOneLimit",
       [](Skeleton& s, ValidationOptions&) {
         Find(s, "ball").lower = {-1};
         Find(s, "ball").upper = {1};
       },
       {"ball", "lower", "upper"}},
      {"LimitsOnFixed",
       [](Skeleton& s, ValidationOptions&) {
         Find(s, "tip").lower = {-1};
         Find(s, "tip").upper = {1};
       },
       {"tip", "lower", "upper"}},
      {"NaNMimicMultiplier",
       [](Skeleton& s, ValidationOptions&) { Find(s, "follower").mimic->multiplier = kNaN; },
       {"follower", "mimic", "multiplier", "nan"}},
      {"InfMimicOffset",
       [](Skeleton& s, ValidationOptions&) { Find(s, "follower").mimic->offset = kInf; },
       {"follower", "mimic", "offset", "inf"}},
      {"MimicLeaderMissing",
       [](Skeleton& s, ValidationOptions&) { Find(s, "follower").mimic->leader = "ghost"; },
       {"follower", "mimic", "leader", "ghost"}},
      {"MimicLeaderIsAMimic",
       [](Skeleton& s, ValidationOptions&) {
         FrameSpec second = Frame("follower2", "tip", JointType::kPrismatic);
         second.mimic = Mimic{"follower", 1.0, 0.0};
         s.frames.push_back(second);
       },
       {"follower2", "mimic", "leader", "follower"}},
      {"MimicOnABall",
       [](Skeleton& s, ValidationOptions&) {
         Find(s, "ball").mimic = Mimic{"arm_joint", 1, 0};
       },
       {"ball", "mimic"}},
      {"MimicOnAFixedJoint",
       [](Skeleton& s, ValidationOptions&) {
         Find(s, "tip").mimic = Mimic{"arm_joint", 1, 0};
       },
       {"tip", "mimic"}},
      {"MimicLeaderIsABall",
       [](Skeleton& s, ValidationOptions&) { Find(s, "follower").mimic->leader = "ball"; },
       {"follower", "leader", "ball"}},
      {"MimicLeaderIsItself",
       [](Skeleton& s, ValidationOptions&) { Find(s, "follower").mimic->leader = "follower"; },
       {"follower", "leader"}},
      // A mimic's own limits narrow its leader's range (base: follower = 2 arm_joint + 0.1,
      // arm_joint in [-1, 1]); refused when nothing is left.
      {"MimicOwnLimitsMissTheLeader",
       [](Skeleton& s, ValidationOptions&) {
         FrameSpec& f = Find(s, "follower");
         f.mimic->offset = 0.0;
         f.lower = {4};  // 2 q in [4, 6]  <=>  q in [2, 3]
         f.upper = {6};
       },
       {"frame 'follower': lower/upper = [4, 6]", "joint 'follower' mimics 'arm_joint'",
        "map to leader range [2, 3]", "the leader's limits [-1, 1]"}},
      {"MimicHeldOutsideItsOwnLimits",
       [](Skeleton& s, ValidationOptions&) {
         FrameSpec& f = Find(s, "follower");
         f.mimic->multiplier = 0.0;
         f.lower = {0.5};
         f.upper = {1};
       },
       {"follower", "'arm_joint'", "[0.5, 1]", "do not contain 0.1"}},
      {"TwoMimicsLeaveTheLeaderNothing",
       [](Skeleton& s, ValidationOptions&) {
         FrameSpec& f = Find(s, "follower");
         f.mimic->offset = 0.0;
         f.lower = {-2};  // q in [-1, 0]
         f.upper = {0};
         FrameSpec second = Frame("follower2", "tip", JointType::kRevolute);
         second.mimic = Mimic{"arm_joint", 1.0, 0.0};
         second.lower = {0.5};  // q in [0.5, 1]: meets [-1, 1], not [-1, 0]
         second.upper = {1};
         s.frames.push_back(second);
       },
       {"follower2", "'arm_joint'", "map to leader range [0.5, 1]",
        "left by its other mimics [-1, 0]"}},
      {"TooManyJoints",
       [](Skeleton&, ValidationOptions& o) { o.max_joints = 5; },  // the skeleton has 6
       {"6", "5"}},
      // "A non-finite number anywhere": the root frame's numbers too.
      {"NaNRootPosition",
       [](Skeleton& s, ValidationOptions&) { Find(s, "world").position.x() = kNaN; },
       {"world", "position", "nan"}},
      {"NaNRootOrientation",
       [](Skeleton& s, ValidationOptions&) { Find(s, "world").orientation.w() = kNaN; },
       {"world", "orientation", "nan"}},
      // Names: valid UTF-8, no controls, bounded; the field is named (issue 11).
      {"FrameNameNotUtf8",
       [](Skeleton& s, ValidationOptions&) { Find(s, "tip").name = "ti\xFFp"; },
       {"skeleton.frames[6].name: byte 2 is not valid UTF-8", "'ti\\xFFp'"}},
      {"FrameNameWithNul",
       [](Skeleton& s, ValidationOptions&) { Find(s, "tip").name = std::string("ti\0p", 4); },
       {"skeleton.frames[6].name", "U+0000"}},
      {"ParentWithSurrogate",
       [](Skeleton& s, ValidationOptions&) { Find(s, "tip").parent = "\xED\xA0\x80"; },
       {"skeleton.frames[6].parent", "not valid UTF-8"}},
      {"JointNameWithC1Control",
       [](Skeleton& s, ValidationOptions&) { Find(s, "arm").joint_name = "arm\xC2\x85"; },
       {"skeleton.frames[2].joint_name", "U+0085"}},
      {"MimicLeaderTooLong",
       [](Skeleton& s, ValidationOptions&) {
         Find(s, "follower").mimic->leader = std::string(300, 'x');
       },
       {"skeleton.frames[5].mimic.leader", "300 bytes", "maximum of 256"}},
      {"SkeletonNameWithControl",
       [](Skeleton& s, ValidationOptions&) { s.name = "a\x1B[31m"; },
       {"skeleton.name", "U+001B"}},
      // Numeric closure (kMaxCoordinate).
      {"PositionBeyondTheBound",
       [](Skeleton& s, ValidationOptions&) { Find(s, "tip").position.y() = 1e300; },
       {"tip", "position[1] = 1e+300", "1e+09"}},
      {"PathReachBeyondTheBound",
       [](Skeleton& s, ValidationOptions&) {
         Find(s, "arm").position = {6e8, 0, 0};
         Find(s, "tip").position = {6e8, 0, 0};
       },
       {"tip", "path from the root", "1e+09"}},
      {"PrismaticLimitBeyondTheBound",
       [](Skeleton& s, ValidationOptions&) {
         Find(s, "slider").lower = {0};
         Find(s, "slider").upper = {2e9};
       },
       {"slider", "upper[0] = 2e+09", "1e+09"}},
      {"PrismaticRangeMakesThePathTooLong",
       [](Skeleton& s, ValidationOptions&) {
         Find(s, "slider").lower = {-9e8};
         Find(s, "slider").upper = {0};
         Find(s, "tip").position = {2e8, 0, 0};
       },
       {"tip", "path from the root"}},
      {"MimicMultiplierHuge",
       [](Skeleton& s, ValidationOptions&) { Find(s, "follower").mimic->multiplier = 1e300; },
       {"follower", "mimic.multiplier = 1e+300"}},
      {"MimicRangeOverLeaderLimits",
       [](Skeleton& s, ValidationOptions&) {
         Find(s, "arm").lower = {-1e9};
         Find(s, "arm").upper = {1};
         Find(s, "follower").mimic->multiplier = 10;
       },
       {"follower", "leader 'arm_joint'", "= 10000000000.1"}},
  };
  return *rules;
}

class ValidationRuleTest : public ::testing::TestWithParam<Rule> {};

TEST_P(ValidationRuleTest, ValidateAndCompileGiveInvalidArgumentNamingTheField) {
  const Rule& rule = GetParam();
  Skeleton s = ValidSkeleton();
  ValidationOptions options;
  rule.break_it(s, options);
  const absl::Status validated = ValidateSkeleton(s, options);
  const absl::Status compiled = CompileSkeleton(s, options).status();
  auto check = [&](const absl::Status& st) {
    ::testing::AssertionResult r =
        ::kin::testing::HasCodeAndMessage(st, absl::StatusCode::kInvalidArgument, {});
    if (!r) return r;
    const std::string message = absl::AsciiStrToLower(st.message());
    for (const std::string& sub : rule.substrings) {
      if (!absl::StrContains(message, absl::AsciiStrToLower(sub))) {
        return ::testing::AssertionFailure() << st << " does not name \"" << sub << "\"";
      }
    }
    return ::testing::AssertionSuccess();
  };
  EXPECT_TRUE(check(validated)) << "ValidateSkeleton";
  EXPECT_TRUE(check(compiled)) << "CompileSkeleton";
}

INSTANTIATE_TEST_SUITE_P(Rules, ValidationRuleTest, ::testing::ValuesIn(Rules()),
                         [](const ::testing::TestParamInfo<Rule>& info) {
                           return std::string(info.param.name);
                         });

TEST(ValidationTest, TheBaseSkeletonIsValid) {
  const Skeleton s = ValidSkeleton();
  KIN_ASSERT_OK(ValidateSkeleton(s));
  auto m = CompileSkeleton(s);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ((*m)->nq, 7 + 1 + 1 + 4);
  EXPECT_EQ((*m)->nv, 6 + 1 + 1 + 3);
}

// The proto promises an axis of any non-zero length: 1e-200 (whose squared norm underflows)
// and denormals are accepted and normalized exactly; only an exact zero is refused.
TEST(ValidationTest, TinyAxesAreAcceptedAndNormalized) {
  for (const Eigen::Vector3d& axis :
       {Eigen::Vector3d(0, 1e-200, 1e-200), Eigen::Vector3d(4.9e-324, 0, 0),
        Eigen::Vector3d(1e300, 1e300, 0)}) {
    Skeleton s = ValidSkeleton();
    Find(s, "arm").axis = axis;
    KIN_ASSERT_OK(ValidateSkeleton(s));
    auto m = CompileSkeleton(s);
    ASSERT_TRUE(m.ok()) << m.status();
    const Eigen::Vector3d unit = (*m)->axis[(*(*m)->FindFrame("arm")).value];
    const Eigen::Vector3d expected = (axis / axis.cwiseAbs().maxCoeff()).normalized();
    EXPECT_NEAR((unit - expected).norm(), 0.0, 1e-15) << unit.transpose();
  }
}

// Bounds are inclusive, and a message prints numbers exactly (no rounding of 1e9 + 0.0001).
TEST(ValidationTest, CoordinateBoundIsInclusiveAndPrintedExactly) {
  Skeleton s = ValidSkeleton();
  Find(s, "slider").lower = {-kMaxCoordinate + 1};
  Find(s, "slider").upper = {0};
  Find(s, "base").position = {0, 0, 0};
  Find(s, "arm").position = {0, 0, 0};
  Find(s, "slider").position = {0, 0, 0};
  Find(s, "ball").position = {0, 0, 0};
  Find(s, "follower").position = {0, 0, 0};
  Find(s, "tip").position = {0, 0, 0};
  KIN_ASSERT_OK(ValidateSkeleton(s));
  Find(s, "slider").upper = {1e9 + 0.0001};
  Find(s, "slider").lower = {0};
  EXPECT_STATUS(ValidateSkeleton(s), absl::StatusCode::kInvalidArgument,
                {"upper[0] = 1000000000.0001"});
}

TEST(ValidationTest, LimitsAndToleranceBoundaries) {
  // Exactly max_joints joints is fine; lower == upper is fine; a quaternion off unit by less than
  // the tolerance is fine (and normalized by compilation).
  Skeleton s = ValidSkeleton();
  ValidationOptions options;
  options.max_joints = 6;
  Find(s, "arm").lower = {0.5};
  Find(s, "arm").upper = {0.5};
  Find(s, "tip").orientation.coeffs() *= 1.0 + 1e-8;
  KIN_ASSERT_OK(ValidateSkeleton(s, options));
  auto m = CompileSkeleton(s, options);
  ASSERT_TRUE(m.ok()) << m.status();
  // A looser tolerance accepts what the default rejects.
  Find(s, "tip").orientation.coeffs() *= 1.01;
  EXPECT_STATUS(ValidateSkeleton(s, options), absl::StatusCode::kInvalidArgument,
                {"tip", "orientation"});
  options.unit_quaternion_tolerance = 0.1;
  KIN_ASSERT_OK(ValidateSkeleton(s, options));
  // One-sided limits are fine.
  Skeleton one_sided = ValidSkeleton();
  Find(one_sided, "arm").lower = {-kInf};
  Find(one_sided, "arm").upper = {0.5};
  Find(one_sided, "ball").upper = {kInf, kInf, kInf};
  KIN_ASSERT_OK(ValidateSkeleton(one_sided));
  // Parents listed after their children are fine.
  Skeleton reversed = ValidSkeleton();
  std::reverse(reversed.frames.begin(), reversed.frames.end());
  auto r = CompileSkeleton(reversed);
  ASSERT_TRUE(r.ok()) << r.status();
  for (int i = 1; i < (*r)->num_frames(); ++i) EXPECT_LT((*r)->parent[i], i);
  EXPECT_EQ((*r)->frame_names[0], "world");
}

// The rule the URDF importer relies on holds for any skeleton (a message's frames too): each
// mimic's own limits, one-sided ones included, narrow its leader; expected values by hand.
TEST(ValidationTest, MimicOwnLimitsNarrowTheLeader) {
  Skeleton s = ValidSkeleton();  // arm_joint in [-1, 1]
  FrameSpec& f = Find(s, "follower");
  f.mimic = Mimic{"arm_joint", 2.0, 0.5};
  f.lower = {-kInf};  // 2 q + 0.5 <= 1.5  <=>  q <= 0.5
  f.upper = {1.5};
  FrameSpec second = Frame("follower2", "tip", JointType::kPrismatic);
  second.mimic = Mimic{"arm_joint", -1.0, 0.0};
  second.lower = {-kInf};  // -q <= 0.75  <=>  q >= -0.75
  second.upper = {0.75};
  s.frames.push_back(second);
  auto m = CompileSkeleton(s);
  ASSERT_TRUE(m.ok()) << m.status();
  const int v = (*m)->idx_v[(*m)->FindJoint("arm_joint")->value];
  EXPECT_EQ((*m)->lower[v], -0.75);
  EXPECT_EQ((*m)->upper[v], 0.5);
  // The normalized skeleton keeps each frame's own limits (the narrowing is the model's), so
  // compiling it again narrows the same way.
  const std::vector<FrameSpec>& kept = (*m)->skeleton.frames;
  EXPECT_EQ(kept[(*m)->FindJoint("arm_joint")->value].lower, std::vector<double>{-1.0});
  EXPECT_EQ(kept[(*m)->FindJoint("follower2")->value].upper, std::vector<double>{0.75});
}

TEST(MimicLeaderRangeTest, MultiplierZeroInfiniteEndsAndTheCoordinateBound) {
  auto range = [](double multiplier, double offset, double lower, double upper) {
    return MimicLeaderRange(Mimic{"leader", multiplier, offset}, ScalarInterval{lower, upper});
  };
  const ScalarInterval all = range(0.0, 0.3, 0.0, 1.0);  // held at 0.3, within [0, 1]
  EXPECT_EQ(all.lower, -kInf);
  EXPECT_EQ(all.upper, kInf);
  EXPECT_TRUE(range(0.0, 1.5, 0.0, 1.0).empty());
  const ScalarInterval one_sided = range(-2.0, 0.0, -kInf, 1.0);  // -2 q <= 1  <=>  q >= -0.5
  EXPECT_EQ(one_sided.lower, -0.5);
  EXPECT_EQ(one_sided.upper, kInf);
  // 1e-12 q in [-1, 1] needs |q| <= 1e12, beyond any configuration value: no bound at all.
  const ScalarInterval beyond = range(-1e-12, 0.0, -1.0, 1.0);
  EXPECT_EQ(beyond.lower, -kInf);
  EXPECT_EQ(beyond.upper, kInf);
  // 1e-9 q in [2, 3] needs q in [2e9, 3e9]: no configuration value reaches it.
  EXPECT_TRUE(range(1e-9, 0.0, 2.0, 3.0).empty());
  EXPECT_TRUE(range(1.0, 0.0, 1.0, 0.0).empty());  // inverted own limits
  // 0 / -1 is -0, reported as 0.
  EXPECT_FALSE(std::signbit(range(-1.0, 0.0, 0.0, 1.0).upper));
}

// The ends are moved inward past rounding: the mimic's value computed from either end, as FK
// computes it (multiplier * q + offset), is within its own limits; and they stay within a few
// ulps of the exact quotient.
TEST(MimicLeaderRangeTest, EndsKeepTheMimicWithinItsLimitsDespiteRounding) {
  Rng rng(41);
  for (int i = 0; i < 200000; ++i) {
    const double m = (rng.Uniform01() < 0.5 ? -1 : 1) * std::exp(rng.Uniform(-8.0, 3.0));
    const double c = rng.Uniform(-3.0, 3.0);
    const double lo = rng.Uniform(-3.0, 3.0), hi = lo + rng.Uniform(0.0, 2.0);
    const ScalarInterval r = MimicLeaderRange(Mimic{"leader", m, c}, ScalarInterval{lo, hi});
    if (r.empty()) continue;
    const double exact_lo = (m > 0 ? lo - c : hi - c) / m, exact_hi = (m > 0 ? hi - c : lo - c) / m;
    for (const auto& [end, exact] : {std::pair{r.lower, exact_lo}, std::pair{r.upper, exact_hi}}) {
      if (!std::isfinite(end)) continue;
      const double value = m * end + c;
      ASSERT_GE(value, lo) << "m " << m << " c " << c << " end " << end;
      ASSERT_LE(value, hi) << "m " << m << " c " << c << " end " << end;
      ASSERT_NEAR(end, exact, 1e-12 * std::max(1.0, std::abs(exact)));
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Configuration and call arguments.

class ArgumentTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto m = CompileSkeleton(ValidSkeleton());
    ASSERT_TRUE(m.ok()) << m.status();
    model_ = *m;
    ws_ = std::make_unique<Workspace>(*model_);
    q_ = NeutralConfiguration(*model_);
  }
  int Q(const char* joint) const { return model_->idx_q[model_->FindJoint(joint)->value]; }
  std::shared_ptr<const Model> model_;
  std::unique_ptr<Workspace> ws_;
  Eigen::VectorXd q_;
};

TEST_F(ArgumentTest, CheckConfigurationErrors) {
  KIN_ASSERT_OK(CheckConfiguration(*model_, q_));
  const Eigen::VectorXd short_q = q_.head(q_.size() - 1);
  EXPECT_STATUS(CheckConfiguration(*model_, short_q), absl::StatusCode::kInvalidArgument,
                {"12", "13"});
  Eigen::VectorXd long_q(q_.size() + 2);
  long_q.setZero();
  EXPECT_STATUS(CheckConfiguration(*model_, long_q), absl::StatusCode::kInvalidArgument, {"15"});
  Eigen::VectorXd q = q_;
  q[Q("slider")] = kNaN;
  EXPECT_STATUS(CheckConfiguration(*model_, q), absl::StatusCode::kInvalidArgument,
                {std::to_string(Q("slider")), "slider", "nan"});
  q = q_;
  q[Q("arm_joint")] = -kInf;
  EXPECT_STATUS(CheckConfiguration(*model_, q), absl::StatusCode::kInvalidArgument,
                {std::to_string(Q("arm_joint")), "arm_joint", "inf"});
  q = q_;
  q[Q("ball")] = 1.5;  // w of the ball's quaternion
  EXPECT_STATUS(CheckConfiguration(*model_, q), absl::StatusCode::kInvalidArgument,
                {"ball", "quaternion", "1.5"});
  q = q_;
  q.segment<4>(Q("base") + 3).setZero();  // free joint's quaternion
  EXPECT_STATUS(CheckConfiguration(*model_, q), absl::StatusCode::kInvalidArgument,
                {"base", "quaternion"});
  // Within the tolerance: fine, and a custom tolerance is honoured.
  q = q_;
  q[Q("ball")] = 1.0 + 1e-8;
  KIN_ASSERT_OK(CheckConfiguration(*model_, q));
  q[Q("ball")] = 1.01;
  KIN_ASSERT_OK(CheckConfiguration(*model_, q, 0.1));
}

TEST_F(ArgumentTest, FkAndJacobianPropagateBadConfigurations) {
  Eigen::VectorXd q = q_;
  q[Q("slider")] = kNaN;
  EXPECT_STATUS(ForwardKinematics(*model_, *ws_, q), absl::StatusCode::kInvalidArgument,
                {"slider"});
  EXPECT_STATUS(ComputeFramePose(*model_, *ws_, q, FrameIndex(2)).status(),
                absl::StatusCode::kInvalidArgument, {"slider"});
  Eigen::MatrixXd jac(6, model_->nv);
  EXPECT_STATUS(
      ComputeJacobian(*model_, *ws_, q, FrameIndex(2), Eigen::Vector3d::Zero(), kRootFrame, jac),
      absl::StatusCode::kInvalidArgument, {"slider"});
  const Eigen::VectorXd empty(0);
  EXPECT_STATUS(ForwardKinematics(*model_, *ws_, empty), absl::StatusCode::kInvalidArgument);
}

TEST_F(ArgumentTest, FrameIndicesOutOfRange) {
  const int n = model_->num_frames();
  Eigen::MatrixXd jac(6, model_->nv);
  for (int bad : {-1, n, n + 100}) {
    EXPECT_STATUS(ComputeFramePose(*model_, *ws_, q_, FrameIndex(bad)).status(),
                  absl::StatusCode::kOutOfRange, {std::to_string(bad)});
    EXPECT_STATUS(ComputeFramePose(*model_, *ws_, q_, FrameIndex(1), FrameIndex(bad)).status(),
                  absl::StatusCode::kOutOfRange, {std::to_string(bad)});
    EXPECT_STATUS(ComputeJacobian(*model_, *ws_, q_, FrameIndex(bad), Eigen::Vector3d::Zero(),
                                  kRootFrame, jac),
                  absl::StatusCode::kOutOfRange, {std::to_string(bad)});
    EXPECT_STATUS(ComputeJacobian(*model_, *ws_, q_, FrameIndex(1), Eigen::Vector3d::Zero(),
                                  FrameIndex(bad), jac),
                  absl::StatusCode::kOutOfRange, {std::to_string(bad)});
  }
}

TEST_F(ArgumentTest, JacobianOfTheWrongSizeOrNonFinitePoint) {
  Eigen::MatrixXd small(6, model_->nv - 1), tall(7, model_->nv);
  EXPECT_STATUS(
      ComputeJacobian(*model_, *ws_, q_, FrameIndex(3), Eigen::Vector3d::Zero(), kRootFrame, small),
      absl::StatusCode::kInvalidArgument, {"jacobian", "6 x 10"});
  EXPECT_STATUS(
      ComputeJacobian(*model_, *ws_, q_, FrameIndex(3), Eigen::Vector3d::Zero(), kRootFrame, tall),
      absl::StatusCode::kInvalidArgument, {"jacobian", "7 x 11"});
  Eigen::MatrixXd jac(6, model_->nv);
  EXPECT_STATUS(ComputeJacobian(*model_, *ws_, q_, FrameIndex(3), Eigen::Vector3d(kNaN, 0, 0),
                                kRootFrame, jac),
                absl::StatusCode::kInvalidArgument, {"point"});
}

TEST_F(ArgumentTest, NameLookups) {
  EXPECT_STATUS(model_->FindFrame("no_such_frame").status(), absl::StatusCode::kNotFound,
                {"no_such_frame"});
  EXPECT_STATUS(model_->FindJoint("no_such_joint").status(), absl::StatusCode::kNotFound,
                {"no_such_joint"});
  auto arm = model_->FindFrame("arm");
  ASSERT_TRUE(arm.ok());
  auto by_joint = model_->FindJoint("arm_joint");
  auto by_frame = model_->FindJoint("arm");
  ASSERT_TRUE(by_joint.ok() && by_frame.ok());
  EXPECT_EQ(*by_joint, *arm);
  EXPECT_EQ(*by_frame, *arm);
  EXPECT_EQ(model_->frame_name(*arm), "arm");
  // The root has no joint.
  EXPECT_STATUS(model_->FindJoint("world").status(), absl::StatusCode::kNotFound, {"world"});
}

TEST_F(ArgumentTest, BatchErrorsNameTheColumn) {
  std::vector<Pose> poses;
  Eigen::MatrixXd configs(model_->nq, 4);
  for (int k = 0; k < 4; ++k) configs.col(k) = q_;
  configs(Q("arm_joint"), 2) = kNaN;
  EXPECT_STATUS(ForwardKinematicsBatch(*model_, *ws_, configs, {}, kRootFrame, &poses),
                absl::StatusCode::kInvalidArgument, {"configurations[2]", "arm_joint"});
  Eigen::MatrixXd wrong_rows(model_->nq + 1, 2);
  wrong_rows.setZero();
  EXPECT_STATUS(ForwardKinematicsBatch(*model_, *ws_, wrong_rows, {}, kRootFrame, &poses),
                absl::StatusCode::kInvalidArgument, {"14"});
  configs.col(2) = q_;
  const FrameIndex bad[] = {FrameIndex(1), FrameIndex(99)};
  EXPECT_STATUS(ForwardKinematicsBatch(*model_, *ws_, configs, bad, kRootFrame, &poses),
                absl::StatusCode::kOutOfRange, {"99"});
  EXPECT_STATUS(ForwardKinematicsBatch(*model_, *ws_, configs, {}, FrameIndex(-3), &poses),
                absl::StatusCode::kOutOfRange, {"-3"});
}

}  // namespace
}  // namespace kin
