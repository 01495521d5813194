// File: tests/core/urdf_test.cc
//
// URDF import: the five shared robots load and compile with the counts of SOURCES.md; small
// inline documents check each joint kind, origin xyz / rpy (R = Rz(yaw) Ry(pitch) Rx(roll), the
// URDF convention), limits and mimic; planar joints and malformed XML are kInvalidArgument.

#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Core>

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

}  // namespace
}  // namespace kin
