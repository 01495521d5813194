// SPDX-License-Identifier: Apache-2.0
// File: tests/core/urdf_test.cc
//
// URDF import: the five shared robots load and compile with the counts of SOURCES.md; small
// inline documents check each joint kind, origin xyz / rpy (R = Rz(yaw) Ry(pitch) Rx(roll), the
// URDF convention), limits and mimic (a mimic's own limits narrowing its leader's); planar joints
// and malformed XML are kInvalidArgument.

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Core>

#include "absl/strings/str_cat.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/model.h"
#include "kinematics/urdf.h"
#include "kinematics/workspace.h"
#include "tests/core/test_support.h"

namespace kin {
namespace {

using ::kin::testing::MaxAbs;
using ::kin::testing::Rx;
using ::kin::testing::Ry;
using ::kin::testing::Rz;

struct RobotCounts {
  const char* file;
  const char* root;
  int links;
  int joints;  // XML joint elements
  int movable;
  int mimic;
};

void PrintTo(const RobotCounts& r, std::ostream* os) { *os << r.file; }

// From SOURCES.md ("links / joints (XML count)", "movable joints", mimic joints).
const RobotCounts kRobots[] = {
    {"ur5.urdf", "world", 11, 10, 6, 0},      {"panda.urdf", "panda_link0", 13, 12, 9, 1},
    {"iiwa14.urdf", "base", 11, 10, 7, 0},    {"talos_full_v2.urdf", "base_link", 60, 59, 44, 12},
    {"anymal_c.urdf", "base", 78, 77, 12, 0},
};

class SharedUrdfTest : public ::testing::TestWithParam<RobotCounts> {};

TEST_P(SharedUrdfTest, LoadsAndCompilesWithTheDocumentedCounts) {
  KIN_SKIP_IF_NO_MODELS(models);
  const RobotCounts r = GetParam();
  auto skeleton = LoadUrdfFile(models + "/urdf/" + r.file);
  ASSERT_TRUE(skeleton.ok()) << skeleton.status();
  EXPECT_EQ(static_cast<int>(skeleton->frames.size()), r.links);
  auto compiled = CompileSkeleton(*skeleton);
  ASSERT_TRUE(compiled.ok()) << compiled.status();
  const Model& m = **compiled;
  EXPECT_EQ(m.num_frames(), r.links);
  EXPECT_EQ(m.frame_names[0], r.root);
  int fixed = 0, movable = 0, mimic = 0;
  for (int i = 1; i < m.num_frames(); ++i) {
    if (m.joint_type[i] == JointType::kFixed) {
      ++fixed;
    } else {
      ++movable;
      EXPECT_TRUE(m.joint_type[i] == JointType::kRevolute ||
                  m.joint_type[i] == JointType::kPrismatic)
          << m.joint_names[i];
    }
    if (m.mimic_leader[i] >= 0) ++mimic;
  }
  EXPECT_EQ(fixed + movable, r.joints);
  EXPECT_EQ(movable, r.movable);
  EXPECT_EQ(mimic, r.mimic);
  EXPECT_EQ(m.nv, r.movable - r.mimic);
  EXPECT_EQ(m.nq, r.movable - r.mimic);  // no ball / free joints in these files
  EXPECT_EQ(static_cast<int>(m.dof_joint_names.size()), m.nv);
  // Neutral and random configurations are accepted by FK.
  Workspace ws(m);
  KIN_ASSERT_OK(ForwardKinematics(m, ws, NeutralConfiguration(m)));
  Rng rng(7);
  KIN_ASSERT_OK(ForwardKinematics(m, ws, RandomConfiguration(m, rng)));
}

INSTANTIATE_TEST_SUITE_P(SharedRobots, SharedUrdfTest, ::testing::ValuesIn(kRobots),
                         [](const ::testing::TestParamInfo<RobotCounts>& info) {
                           std::string name = info.param.file;
                           return name.substr(0, name.find('.'));
                         });

TEST(SharedUrdfTest, TalosHasTwelveMimicGrippersAndPandaItsFinger) {
  KIN_SKIP_IF_NO_MODELS(models);
  auto talos = LoadUrdfFile(models + "/urdf/talos_full_v2.urdf");
  ASSERT_TRUE(talos.ok()) << talos.status();
  auto tm = CompileSkeleton(*talos);
  ASSERT_TRUE(tm.ok()) << tm.status();
  EXPECT_EQ((*tm)->nv, 32);
  EXPECT_EQ((*tm)->nq, 32);
  auto panda = LoadUrdfFile(models + "/urdf/panda.urdf");
  ASSERT_TRUE(panda.ok()) << panda.status();
  auto pm = CompileSkeleton(*panda);
  ASSERT_TRUE(pm.ok()) << pm.status();
  const Model& m = **pm;
  auto f2 = m.FindJoint("panda_finger_joint2");
  auto f1 = m.FindJoint("panda_finger_joint1");
  ASSERT_TRUE(f1.ok() && f2.ok());
  EXPECT_EQ(m.mimic_leader[f2->value], f1->value);
  EXPECT_EQ(m.idx_q[f2->value], m.idx_q[f1->value]);
  EXPECT_EQ(m.joint_type[f2->value], JointType::kPrismatic);
}

TEST(UrdfTest, MissingFileIsNotFound) {
  EXPECT_STATUS(LoadUrdfFile("/nonexistent/robot.urdf").status(), absl::StatusCode::kNotFound,
                {"/nonexistent/robot.urdf"});
}

TEST(UrdfTest, MalformedXmlIsInvalidArgument) {
  EXPECT_STATUS(SkeletonFromUrdf("<robot name=\"r\"><link name=\"a\">").status(),
                absl::StatusCode::kInvalidArgument, {"urdf"});
  EXPECT_STATUS(SkeletonFromUrdf("this is not xml").status(), absl::StatusCode::kInvalidArgument);
  EXPECT_STATUS(SkeletonFromUrdf("").status(), absl::StatusCode::kInvalidArgument);
  EXPECT_STATUS(SkeletonFromUrdf("<notarobot/>").status(), absl::StatusCode::kInvalidArgument);
  // A joint whose child link does not exist.
  EXPECT_STATUS(SkeletonFromUrdf(R"(<robot name="r"><link name="a"/>
      <joint name="j" type="fixed"><parent link="a"/><child link="zz"/></joint></robot>)")
                    .status(),
                absl::StatusCode::kInvalidArgument);
}

// The link graph must be a tree. urdfdom alone lets a second parent joint silently win, keeps
// (leaks) the links of a rejected cyclic document, and leaves links of a cycle that hangs off
// no root out of the model: each is refused here, naming the links and joints.
TEST(UrdfTest, LinkGraphThatIsNotATreeIsInvalidArgumentNamingTheLinks) {
  auto robot = [](const std::string& joints) {
    return R"(<robot name="r"><link name="a"/><link name="b"/><link name="c"/><link name="d"/>)" +
           joints + "</robot>";
  };
  auto joint = [](const std::string& name, const std::string& parent, const std::string& child) {
    return "<joint name=\"" + name + "\" type=\"fixed\"><parent link=\"" + parent +
           "\"/><child link=\"" + child + "\"/></joint>";
  };
  // A link that is its own parent.
  EXPECT_STATUS(SkeletonFromUrdf(robot(joint("j1", "a", "b") + joint("j2", "b", "c") +
                                       joint("j3", "c", "d") + joint("self", "d", "d")))
                    .status(),
                absl::StatusCode::kInvalidArgument, {"link 'd'", "'j3'", "'self'"});
  // A cycle away from the root a: b -> c -> d -> b.
  EXPECT_STATUS(
      SkeletonFromUrdf(robot(joint("j1", "b", "c") + joint("j2", "c", "d") + joint("j3", "d", "b")))
          .status(),
      absl::StatusCode::kInvalidArgument, {"cycle", "'b' -> 'c' -> 'd' -> 'b'"});
  // A link with two parent joints.
  EXPECT_STATUS(SkeletonFromUrdf(robot(joint("j1", "a", "b") + joint("j2", "a", "c") +
                                       joint("j3", "b", "d") + joint("j4", "c", "d")))
                    .status(),
                absl::StatusCode::kInvalidArgument, {"link 'd'", "two joints", "'j3'", "'j4'"});
  // The same links as a proper tree load, every link present.
  absl::StatusOr<Skeleton> tree = SkeletonFromUrdf(
      robot(joint("j1", "a", "b") + joint("j2", "b", "c") + joint("j3", "a", "d")));
  ASSERT_TRUE(tree.ok()) << tree.status();
  EXPECT_EQ(tree->frames.size(), 4u);
}

TEST(UrdfTest, PlanarJointIsInvalidArgumentNamingTheJoint) {
  const char* urdf = R"(<?xml version="1.0"?>
<robot name="planar_bot">
  <link name="base"/>
  <link name="slider"/>
  <joint name="the_planar_joint" type="planar">
    <parent link="base"/><child link="slider"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
  </joint>
</robot>)";
  EXPECT_STATUS(SkeletonFromUrdf(urdf).status(), absl::StatusCode::kInvalidArgument,
                {"the_planar_joint", "planar"});
}

TEST(UrdfTest, EveryJointKindOriginAndLimits) {
  const char* urdf = R"(<?xml version="1.0"?>
<robot name="kinds">
  <link name="world"/>
  <link name="body"/>
  <link name="l1"/>
  <link name="l2"/>
  <link name="l3"/>
  <link name="l4"/>
  <link name="tool"/>
  <joint name="float" type="floating">
    <parent link="world"/><child link="body"/>
    <origin xyz="0.1 0.2 0.3" rpy="0.1 0.2 0.3"/>
  </joint>
  <joint name="rev" type="revolute">
    <parent link="body"/><child link="l1"/>
    <origin xyz="0.5 -0.1 0.2" rpy="-0.4 0.7 1.1"/><axis xyz="0 0 2"/>
    <limit lower="-1.5" upper="2.5" effort="1" velocity="1"/>
  </joint>
  <joint name="cont" type="continuous">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0 0.3 0" rpy="0 0 0"/><axis xyz="1 1 0"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="l2"/><child link="l3"/>
    <origin xyz="0 0 0.1" rpy="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.2" upper="0.4" effort="1" velocity="1"/>
  </joint>
  <joint name="follow" type="revolute">
    <parent link="l3"/><child link="l4"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
    <mimic joint="rev" multiplier="-0.5" offset="0.25"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="l4"/><child link="tool"/>
    <origin xyz="0 0 0.05" rpy="0 1.5707963267948966 0"/>
  </joint>
</robot>)";
  auto skeleton = SkeletonFromUrdf(urdf);
  ASSERT_TRUE(skeleton.ok()) << skeleton.status();
  EXPECT_EQ(skeleton->name, "kinds");
  auto compiled = CompileSkeleton(*skeleton);
  ASSERT_TRUE(compiled.ok()) << compiled.status();
  const Model& m = **compiled;
  EXPECT_EQ(m.nq, 7 + 1 + 1 + 1);
  EXPECT_EQ(m.nv, 6 + 1 + 1 + 1);
  auto idx = [&](const char* joint) {
    auto f = m.FindJoint(joint);
    EXPECT_TRUE(f.ok()) << f.status();
    return f.ok() ? f->value : 0;
  };
  EXPECT_EQ(m.joint_type[idx("float")], JointType::kFree);
  EXPECT_EQ(m.joint_type[idx("rev")], JointType::kRevolute);
  EXPECT_EQ(m.joint_type[idx("cont")], JointType::kRevolute);
  EXPECT_EQ(m.joint_type[idx("slide")], JointType::kPrismatic);
  EXPECT_EQ(m.joint_type[idx("follow")], JointType::kRevolute);
  EXPECT_EQ(m.joint_type[idx("tool_joint")], JointType::kFixed);
  EXPECT_EQ(m.mimic_leader[idx("follow")], idx("rev"));
  EXPECT_DOUBLE_EQ(m.mimic_multiplier[idx("follow")], -0.5);
  EXPECT_DOUBLE_EQ(m.mimic_offset[idx("follow")], 0.25);
  EXPECT_EQ(m.lower[m.idx_v[idx("rev")]], -1.5);
  EXPECT_EQ(m.upper[m.idx_v[idx("rev")]], 2.5);
  EXPECT_EQ(m.lower[m.idx_v[idx("slide")]], -0.2);
  EXPECT_EQ(m.upper[m.idx_v[idx("slide")]], 0.4);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(m.lower[m.idx_v[idx("cont")]], -kInf);
  EXPECT_EQ(m.upper[m.idx_v[idx("cont")]], kInf);
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(m.lower[m.idx_v[idx("float")] + k], -kInf);
    EXPECT_EQ(m.upper[m.idx_v[idx("float")] + k], kInf);
  }

  // FK of the tool against the URDF semantics written out here.
  auto rpy = [](double r, double p, double y) -> Eigen::Matrix3d { return Rz(y) * Ry(p) * Rx(r); };
  auto axis_angle = [](Eigen::Vector3d a, double t) -> Eigen::Matrix3d {
    return Eigen::AngleAxisd(t, a.normalized()).toRotationMatrix();
  };
  const Eigen::Vector3d p_float(0.3, -0.2, 0.7);
  const Eigen::Quaterniond q_float =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, 2, 3).normalized()));
  const double rev = 0.8, cont = -2.0, slide = 0.15;
  Eigen::VectorXd q(m.nq);
  const int iq_float = m.idx_q[idx("float")];
  q.segment<3>(iq_float) = p_float;
  q.segment<4>(iq_float + 3) << q_float.w(), q_float.x(), q_float.y(), q_float.z();
  q[m.idx_q[idx("rev")]] = rev;
  q[m.idx_q[idx("cont")]] = cont;
  q[m.idx_q[idx("slide")]] = slide;
  // world_T_x = product of origin * motion, as 4x4 matrices.
  auto T = [](const Eigen::Matrix3d& r, const Eigen::Vector3d& p) -> Eigen::Matrix4d {
    Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
    t.topLeftCorner<3, 3>() = r;
    t.topRightCorner<3, 1>() = p;
    return t;
  };
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  const Eigen::Matrix3d id = Eigen::Matrix3d::Identity();
  const Eigen::Matrix4d expected =
      T(rpy(0.1, 0.2, 0.3), Eigen::Vector3d(0.1, 0.2, 0.3)) *
      T(q_float.toRotationMatrix(), p_float) *
      T(rpy(-0.4, 0.7, 1.1), Eigen::Vector3d(0.5, -0.1, 0.2)) *
      T(axis_angle(Eigen::Vector3d(0, 0, 1), rev), zero) * T(id, Eigen::Vector3d(0, 0.3, 0)) *
      T(axis_angle(Eigen::Vector3d(1, 1, 0), cont), zero) *
      T(rpy(0.3, 0, 0), Eigen::Vector3d(0, 0, 0.1)) * T(id, Eigen::Vector3d(0, slide, 0)) *
      T(id, Eigen::Vector3d(0.2, 0, 0)) *
      T(axis_angle(Eigen::Vector3d(1, 0, 0), -0.5 * rev + 0.25), zero) *
      T(rpy(0, M_PI / 2, 0), Eigen::Vector3d(0, 0, 0.05));
  Workspace ws(m);
  auto tool = m.FindFrame("tool");
  ASSERT_TRUE(tool.ok());
  auto pose = ComputeFramePose(m, ws, q, *tool);
  ASSERT_TRUE(pose.ok()) << pose.status();
  EXPECT_LT(MaxAbs(pose->rotation - expected.topLeftCorner<3, 3>()), 1e-12);
  EXPECT_LT((pose->translation - expected.topRightCorner<3, 1>()).norm(), 1e-12);
}

// Issue 11: DOCTYPE, a second <robot>, character references and the pre-scan's limits.
TEST(UrdfTest, DoctypeIsAcceptedOrRefusedClearly) {
  const std::string robot = R"(<robot name="r"><link name="a"/></robot>)";
  for (const char* doctype : {"<!DOCTYPE robot>", "<!DOCTYPE robot SYSTEM \"urdf.dtd\">"}) {
    absl::StatusOr<Skeleton> s = SkeletonFromUrdf(std::string(doctype) + "\n" + robot);
    ASSERT_TRUE(s.ok()) << doctype << ": " << s.status();
    EXPECT_EQ(s->frames.size(), 1u);
  }
  EXPECT_STATUS(SkeletonFromUrdf("<?xml version=\"1.0\"?>\n<!DOCTYPE robot [\n<!ENTITY big "
                                 "\"x\">\n]>\n" +
                                 robot)
                    .status(),
                absl::StatusCode::kInvalidArgument,
                {"urdf line 2", "DOCTYPE with an internal subset (entities) is not supported"});
}

TEST(UrdfTest, ASecondRobotIsRefusedNotIgnored) {
  EXPECT_STATUS(SkeletonFromUrdf(R"(<robot name="r"><link name="a"/></robot>
<robot name="s"><link name="b"/></robot>)")
                    .status(),
                absl::StatusCode::kInvalidArgument,
                {"urdf line 2", "a second top-level element <robot>"});
}

// TinyXML reads a document without an encoding declaration as "legacy" text and used to
// truncate each character reference to one byte ("j&#x141;k" became "jAk"): names are now
// exactly what the document spells, or refused.
TEST(UrdfTest, CharacterReferencesAreDecodedExactlyOrRefused) {
  const auto doc = [](const std::string& joint) {
    return "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/><joint name=\"" + joint +
           "\" type=\"continuous\"><parent link=\"a\"/><child link=\"b\"/></joint></robot>";
  };
  absl::StatusOr<Skeleton> s = SkeletonFromUrdf(doc("j&#x141;k&#xE9;&#x1F600;&amp;"));
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->frames[1].joint_name, "j\xC5\x81k\xC3\xA9\xF0\x9F\x98\x80&");
  EXPECT_STATUS(SkeletonFromUrdf(doc("j&#xD800;")).status(), absl::StatusCode::kInvalidArgument,
                {"urdf line 1", "&#xD800;", "not an XML character"});
  EXPECT_STATUS(SkeletonFromUrdf(doc("j&#0;k")).status(), absl::StatusCode::kInvalidArgument,
                {"&#0;"});
  EXPECT_STATUS(SkeletonFromUrdf(doc("j&#x9;")).status(), absl::StatusCode::kInvalidArgument,
                {"urdf: <joint> name", "U+0009"});
  EXPECT_STATUS(SkeletonFromUrdf(doc(std::string("j\0k", 3))).status(),
                absl::StatusCode::kInvalidArgument, {"U+0000", "not allowed in XML"});
}

TEST(UrdfTest, FrameLimitIsCheckedWhileScanning) {
  std::string doc = "<robot name=\"r\">\n";
  for (int i = 0; i < 5000; ++i) doc += "<link name=\"l" + std::to_string(i) + "\"/>\n";
  doc += "</robot>";
  EXPECT_STATUS(SkeletonFromUrdf(doc).status(), absl::StatusCode::kInvalidArgument,
                {"urdf line 4098", "more than 4096 <link> elements"});
  UrdfOptions options;
  options.max_frames = 5000;
  EXPECT_STATUS(SkeletonFromUrdf(doc, options).status(), absl::StatusCode::kInvalidArgument,
                {"not a valid urdf"});  // now urdfdom sees it: links without joints
}

// ---------------------------------------------------------------------------------------------
// A mimic's own limits narrow its leader's range (MimicLeaderRange). Each expected range below
// is solved by hand from lower_f <= multiplier * q + offset <= upper_f, on values exact in
// binary.
// ---------------------------------------------------------------------------------------------

// Two joints hanging from link "base" (so each child frame's world pose is its joint motion
// alone): `leader` and `follower`, which mimics it. `*_limit` are the attributes of the joint's
// <limit>, none when empty. Revolute joints turn about z, prismatic ones slide along x.
struct MimicPair {
  std::string leader = "leader_joint";
  std::string leader_type = "revolute";
  std::string leader_limit = R"(lower="-1" upper="2")";
  std::string follower = "follower_joint";
  std::string follower_type = "revolute";
  std::string follower_limit;
  double multiplier = 1.0;
  double offset = 0.0;
  bool follower_first = false;  // the follower's <joint> comes first in the document
};

std::string JointXml(const std::string& name, const std::string& type, const std::string& child,
                     const std::string& limit, const std::string& mimic) {
  return "<joint name=\"" + name + "\" type=\"" + type +
         "\"><parent link=\"base\"/><child link=\"" + child + "\"/><axis xyz=\"" +
         (type == "prismatic" ? "1 0 0" : "0 0 1") + "\"/>" +
         (limit.empty() ? "" : "<limit " + limit + " effort=\"1\" velocity=\"1\"/>") + mimic +
         "</joint>\n";
}

std::string Urdf(const MimicPair& p) {
  const std::string leader = JointXml(p.leader, p.leader_type, "leader_link", p.leader_limit, "");
  const std::string follower =
      JointXml(p.follower, p.follower_type, "follower_link", p.follower_limit,
               "<mimic joint=\"" + p.leader + "\" multiplier=\"" + absl::StrCat(p.multiplier) +
                   "\" offset=\"" + absl::StrCat(p.offset) + "\"/>");
  return "<robot name=\"pair\"><link name=\"base\"/><link name=\"leader_link\"/>"
         "<link name=\"follower_link\"/>\n" +
         (p.follower_first ? follower + leader : leader + follower) + "</robot>";
}

absl::StatusOr<std::shared_ptr<const Model>> Compile(const MimicPair& p) {
  absl::StatusOr<Skeleton> skeleton = SkeletonFromUrdf(Urdf(p));
  if (!skeleton.ok()) return skeleton.status();
  return CompileSkeleton(*skeleton);
}

// The leader's limits in the model, [lower, upper].
std::pair<double, double> LeaderLimits(const Model& m, const MimicPair& p) {
  const int v = m.idx_v[m.FindJoint(p.leader)->value];
  return {m.lower[v], m.upper[v]};
}

TEST(UrdfMimicLimitsTest, AFollowerTighterThanItsLeaderNarrowsTheLeader) {
  MimicPair p;  // leader [-1, 2]
  // 2 q + 0.5 in [-0.5, 1.5]  <=>  q in [-0.5, 0.5]: tighter on both sides.
  p.follower_limit = R"(lower="-0.5" upper="1.5")";
  p.multiplier = 2.0;
  p.offset = 0.5;
  auto m = Compile(p);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(LeaderLimits(**m, p), std::make_pair(-0.5, 0.5));
  // q + 0 in [0, 5]  <=>  q in [0, 5]: tighter below only, so [0, 2].
  p.follower_limit = R"(lower="0" upper="5")";
  p.multiplier = 1.0;
  p.offset = 0.0;
  m = Compile(p);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(LeaderLimits(**m, p), std::make_pair(0.0, 2.0));
  // A follower looser than its leader leaves it as it is.
  p.follower_limit = R"(lower="-10" upper="10")";
  m = Compile(p);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(LeaderLimits(**m, p), std::make_pair(-1.0, 2.0));
}

TEST(UrdfMimicLimitsTest, ANegativeMultiplierFlipsTheMappedRange) {
  MimicPair p;  // leader [-1, 2]
  // -2 q + 0.5 in [-2.5, 1.5]  <=>  q in [(1.5 - 0.5) / -2, (-2.5 - 0.5) / -2] = [-0.5, 1.5].
  p.follower_limit = R"(lower="-2.5" upper="1.5")";
  p.multiplier = -2.0;
  p.offset = 0.5;
  auto m = Compile(p);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(LeaderLimits(**m, p), std::make_pair(-0.5, 1.5));
}

TEST(UrdfMimicLimitsTest, AContinuousLeaderTakesTheMappedRange) {
  MimicPair p;
  p.leader_type = "continuous";
  p.leader_limit = "";
  // 0.5 q - 0.25 in [-0.75, 0.25]  <=>  q in [-1, 1].
  p.follower_limit = R"(lower="-0.75" upper="0.25")";
  p.multiplier = 0.5;
  p.offset = -0.25;
  auto m = Compile(p);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(LeaderLimits(**m, p), std::make_pair(-1.0, 1.0));
  // Now bounded, it no longer wraps: 0.9 - (-0.9) is 1.8, not 1.8 - 2 pi.
  EXPECT_FALSE(IsContinuousJoint(**m, (*m)->FindJoint(p.leader)->value));
  Eigen::VectorXd q0(1), q1(1), dq(1);
  q0 << -0.9;
  q1 << 0.9;
  Difference(**m, q0, q1, dq);
  EXPECT_DOUBLE_EQ(dq[0], 1.8);
  // With a continuous follower (no limits of its own) it stays continuous, unbounded.
  p.follower_type = "continuous";
  p.follower_limit = "";
  m = Compile(p);
  ASSERT_TRUE(m.ok()) << m.status();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(LeaderLimits(**m, p), std::make_pair(-kInf, kInf));
  EXPECT_TRUE(IsContinuousJoint(**m, (*m)->FindJoint(p.leader)->value));
}

TEST(UrdfMimicLimitsTest, LimitsThatDoNotMeetAreRefusedNamingBothJointsAndRanges) {
  // The PR2 gripper's shape: a revolute finger mimics the prismatic gap joint.
  MimicPair p;
  p.leader = "r_gripper_joint";
  p.leader_type = "prismatic";
  p.leader_limit = R"(lower="0" upper="0.09")";
  p.follower = "r_gripper_l_finger_joint";
  p.follower_limit = R"(lower="0.6" upper="0.8")";  // q in [0.6, 0.8]: misses [0, 0.09]
  absl::StatusOr<Skeleton> skeleton = SkeletonFromUrdf(Urdf(p));
  ASSERT_TRUE(skeleton.ok()) << skeleton.status();  // refused where skeletons are validated
  EXPECT_STATUS(CompileSkeleton(*skeleton).status(), absl::StatusCode::kInvalidArgument,
                {"joint 'r_gripper_l_finger_joint' mimics 'r_gripper_joint'", "[0.6, 0.8]",
                 "map to leader range [0.6, 0.8]", "the leader's limits [0, 0.09]"});
  EXPECT_STATUS(ValidateSkeleton(*skeleton), absl::StatusCode::kInvalidArgument,
                {"r_gripper_l_finger_joint", "r_gripper_joint"});
  // Flipped: -q + 0 in [0.6, 0.8]  <=>  q in [-0.8, -0.6], which misses [0, 0.09] too.
  p.multiplier = -1.0;
  EXPECT_STATUS(Compile(p).status(), absl::StatusCode::kInvalidArgument,
                {"map to leader range [-0.8, -0.6]", "[0, 0.09]"});
  // Touching at one point is enough: q + 0.6 in [0.6, 0.8]  <=>  q in [0, 0.2], met at [0, 0.09].
  p.multiplier = 1.0;
  p.offset = 0.6;
  auto m = Compile(p);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(LeaderLimits(**m, p), std::make_pair(0.0, 0.09));
  p.offset = 0.0;
  p.follower_limit = R"(lower="0.09" upper="0.8")";
  m = Compile(p);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(LeaderLimits(**m, p), std::make_pair(0.09, 0.09));
}

TEST(UrdfMimicLimitsTest, MultiplierZeroHoldsTheFollowerAtItsOffset) {
  MimicPair p;  // leader [-1, 2]
  p.multiplier = 0.0;
  p.offset = 0.25;
  // The follower stays at 0.25, within [0, 0.5]: the leader is free within its own limits.
  p.follower_limit = R"(lower="0" upper="0.5")";
  auto m = Compile(p);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(LeaderLimits(**m, p), std::make_pair(-1.0, 2.0));
  // 0.25 is outside [0.5, 1]: no leader value helps.
  p.follower_limit = R"(lower="0.5" upper="1")";
  EXPECT_STATUS(Compile(p).status(), absl::StatusCode::kInvalidArgument,
                {"joint 'follower_joint' mimics 'leader_joint'", "[0.5, 1]",
                 "do not contain 0.25, the value multiplier 0 holds it at"});
}

TEST(UrdfMimicLimitsTest, AFollowerDeclaredAndOrderedBeforeItsLeader) {
  MimicPair p;  // leader [-1, 2]
  p.leader = "b_leader";
  p.follower = "a_follower";  // urdfdom orders a link's child joints by name: a_ first
  p.follower_first = true;
  // 2 q + 0.5 in [-0.5, 1.5]  <=>  q in [-0.5, 0.5].
  p.follower_limit = R"(lower="-0.5" upper="1.5")";
  p.multiplier = 2.0;
  p.offset = 0.5;
  absl::StatusOr<Skeleton> skeleton = SkeletonFromUrdf(Urdf(p));
  ASSERT_TRUE(skeleton.ok()) << skeleton.status();
  ASSERT_EQ(skeleton->frames.size(), 3u);
  EXPECT_EQ(skeleton->frames[1].joint_name, "a_follower");  // the case this test is about
  auto m = CompileSkeleton(*skeleton);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(LeaderLimits(**m, p), std::make_pair(-0.5, 0.5));
  p.follower_limit = R"(lower="5" upper="6")";
  EXPECT_STATUS(Compile(p).status(), absl::StatusCode::kInvalidArgument,
                {"'a_follower' mimics 'b_leader'"});
}

// urdfdom reads a <limit> without lower and upper as [0, 0] (URDF's default for each side);
// on a mimic that would pin the leader, so such a mimic keeps no limits of its own.
TEST(UrdfMimicLimitsTest, AMimicLimitStatingNoBoundDoesNotPinTheLeader) {
  const std::string plain = "<robot name=\"r\"><link name=\"base\"/><link name=\"leader_link\"/>" +
                            JointXml("j", "revolute", "leader_link", " ", "") + "</robot>";
  absl::StatusOr<Skeleton> s = SkeletonFromUrdf(plain);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->frames[1].lower, std::vector<double>{0.0});  // what urdfdom reads
  EXPECT_EQ(s->frames[1].upper, std::vector<double>{0.0});
  MimicPair p;             // leader [-1, 2]
  p.follower_limit = " ";  // <limit effort="1" velocity="1"/>
  p.multiplier = 2.0;
  p.offset = 0.5;
  auto m = Compile(p);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(LeaderLimits(**m, p), std::make_pair(-1.0, 2.0));
  // One stated side is a limit, the other side URDF's default 0: 2 q + 0.5 in [0, 1.5]
  // <=>  q in [-0.25, 0.5].
  p.follower_limit = R"(upper="1.5")";
  m = Compile(p);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(LeaderLimits(**m, p), std::make_pair(-0.25, 0.5));
}

// Every configuration that RandomConfiguration draws, and every one ClampToLimits brings into
// the limits, keeps each follower within its own URDF limits. The follower values are read off
// the FK (each child link's pose from "base" is its joint motion) and from the mimic formula.
TEST(UrdfMimicLimitsTest, RandomAndClampedConfigurationsKeepFollowersInTheirOwnLimits) {
  const char* urdf = R"(<robot name="fingers">
  <link name="base"/><link name="lead"/><link name="cont"/>
  <link name="f1"/><link name="f2"/><link name="f3"/><link name="f4"/>
  <joint name="lead" type="revolute"><parent link="base"/><child link="lead"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="2" effort="1" velocity="1"/></joint>
  <joint name="cont" type="continuous"><parent link="base"/><child link="cont"/>
    <axis xyz="0 0 1"/></joint>
  <joint name="f1" type="revolute"><parent link="base"/><child link="f1"/><axis xyz="0 0 1"/>
    <limit lower="-0.5" upper="2.5" effort="1" velocity="1"/>
    <mimic joint="lead" multiplier="2" offset="0.5"/></joint>
  <joint name="f2" type="prismatic"><parent link="base"/><child link="f2"/><axis xyz="1 0 0"/>
    <limit lower="-0.3" upper="0.7" effort="1" velocity="1"/>
    <mimic joint="lead" multiplier="-0.7" offset="0.1"/></joint>
  <joint name="f3" type="revolute"><parent link="base"/><child link="f3"/><axis xyz="0 0 1"/>
    <limit lower="-0.2" upper="0.9" effort="1" velocity="1"/>
    <mimic joint="cont" multiplier="0.3" offset="-0.05"/></joint>
  <joint name="f4" type="prismatic"><parent link="base"/><child link="f4"/><axis xyz="1 0 0"/>
    <limit lower="0.2" upper="0.35" effort="1" velocity="1"/>
    <mimic joint="cont" multiplier="-0.1" offset="0.25"/></joint>
</robot>)";
  auto skeleton = SkeletonFromUrdf(urdf);
  ASSERT_TRUE(skeleton.ok()) << skeleton.status();
  auto compiled = CompileSkeleton(*skeleton);
  ASSERT_TRUE(compiled.ok()) << compiled.status();
  const Model& m = **compiled;
  ASSERT_EQ(m.nq, 2);
  const int lead = m.idx_v[m.FindJoint("lead")->value], cont = m.idx_v[m.FindJoint("cont")->value];
  EXPECT_NEAR(m.lower[lead], -0.5, 1e-15);
  EXPECT_NEAR(m.upper[lead], 4.0 / 7.0, 1e-15);
  EXPECT_NEAR(m.lower[cont], -0.5, 1e-15);
  EXPECT_NEAR(m.upper[cont], 0.5, 1e-15);
  struct Follower {
    const char* joint;
    double lower, upper;  // the URDF's
  };
  // Each binds one side of its leader: lead in [-0.5 (f1), 4 / 7 (f2)], cont in [-0.5 (f3),
  // 0.5 (f4)].
  const Follower followers[] = {
      {"f1", -0.5, 2.5}, {"f2", -0.3, 0.7}, {"f3", -0.2, 0.9}, {"f4", 0.2, 0.35}};
  Workspace ws(m);
  // Checks every follower of q, read off the FK and from the formula.
  auto check = [&](const Eigen::VectorXd& q, int draw) {
    KIN_ASSERT_OK(ForwardKinematics(m, ws, q));
    for (const Follower& f : followers) {
      const int k = m.FindJoint(f.joint)->value;
      const Pose& pose = ws.world_T_frame[k];
      const double from_fk = m.joint_type[k] == JointType::kPrismatic
                                 ? pose.translation.x()
                                 : std::atan2(pose.rotation(1, 0), pose.rotation(0, 0));
      EXPECT_GE(from_fk, f.lower - 1e-12) << f.joint << " draw " << draw;
      EXPECT_LE(from_fk, f.upper + 1e-12) << f.joint << " draw " << draw;
      const double value = m.mimic_multiplier[k] * q[m.idx_q[k]] + m.mimic_offset[k];
      EXPECT_GE(value, f.lower) << f.joint << " draw " << draw;
      EXPECT_LE(value, f.upper) << f.joint << " draw " << draw;
    }
  };
  Rng rng(20240611);
  for (int draw = 0; draw < 2000; ++draw) {
    check(RandomConfiguration(m, rng), draw);
    Eigen::VectorXd wide(m.nq);
    for (int i = 0; i < m.nq; ++i) wide[i] = rng.Uniform(-10.0, 10.0);
    ClampToLimits(m, wide);
    check(wide, draw);
  }
  // The extremes themselves, where rounding would show.
  for (int side = 0; side < 4; ++side) {
    Eigen::VectorXd q(2);
    q << ((side & 1) ? m.upper[0] : m.lower[0]), ((side & 2) ? m.upper[1] : m.lower[1]);
    check(q, -1 - side);
  }
}

}  // namespace
}  // namespace kin
