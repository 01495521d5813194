// SPDX-License-Identifier: Apache-2.0
// File: tests/core/kdl_compare_test.cc
//
// Forward kinematics and the Jacobian against Orocos KDL (Debian's liborocos-kdl-dev and
// libkdl-parser-dev), both built from the same URDF file, on the main chain of every shared
// robot (../shared/models/SOURCES.md), for 1000 seeded random configurations each, to 1e-10.
//
// KDL's chain solvers work relative to the chain's base segment: ChainFkSolverPos_recursive
// gives base_T_tip, and ChainJntToJacSolver the Jacobian of the tip origin relative to the
// base, in base coordinates, rows (v, w). Ours: ComputeFramePose(tip, reference = base), and
// ComputeJacobian(tip, point 0, expressed_in = base), whose columns for the chain's joints are
// the same (joints inside the chain do not move the base, so world-relative and base-relative
// velocities of the tip agree there; only columns of joints above the base differ and they are
// not compared). KDL joints are mapped to ours by joint name; a KDL joint that is a mimic in
// our model takes multiplier * leader + offset, and its column adds multiplier * KDL column into
// the leader's.

#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Core>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/jacobian.h"
#include "kinematics/model.h"
#include "kinematics/urdf.h"
#include "kinematics/workspace.h"
#include "tests/core/test_support.h"

namespace kin {
namespace {

struct ChainCase {
  const char* name;
  const char* file;
  const char* base;
  const char* tip;
  int dof;
};

void PrintTo(const ChainCase& c, std::ostream* os) {
  *os << c.file << " " << c.base << " -> " << c.tip;
}

// The chains of SOURCES.md.
const ChainCase kChains[] = {
    {"ur5", "ur5.urdf", "base_link", "tool0", 6},
    {"panda", "panda.urdf", "panda_link0", "panda_link8", 7},
    {"iiwa14", "iiwa14.urdf", "iiwa_link_0", "iiwa_link_ee", 7},
    {"talos_arm", "talos_full_v2.urdf", "torso_2_link", "gripper_left_base_link", 7},
    {"talos_torso_arm", "talos_full_v2.urdf", "base_link", "gripper_left_base_link", 9},
    {"talos_leg", "talos_full_v2.urdf", "base_link", "left_sole_link", 6},
    {"anymal_leg", "anymal_c.urdf", "base", "LF_FOOT", 3},
};

constexpr double kTol = 1e-10;
constexpr int kConfigurations = 1000;

class KdlCompareTest : public ::testing::TestWithParam<ChainCase> {};

TEST_P(KdlCompareTest, FkAndJacobianEqualKdl) {
  KIN_SKIP_IF_NO_MODELS(models);
  const ChainCase c = GetParam();
  const std::string path = models + "/urdf/" + c.file;

  auto skeleton = LoadUrdfFile(path);
  ASSERT_TRUE(skeleton.ok()) << skeleton.status();
  auto compiled = CompileSkeleton(*skeleton);
  ASSERT_TRUE(compiled.ok()) << compiled.status();
  const Model& model = **compiled;

  KDL::Tree tree;
  ASSERT_TRUE(kdl_parser::treeFromFile(path, tree)) << path;
  KDL::Chain chain;
  ASSERT_TRUE(tree.getChain(c.base, c.tip, chain)) << c.base << " -> " << c.tip;
  ASSERT_EQ(static_cast<int>(chain.getNrOfJoints()), c.dof);

  // KDL joint j -> (our configuration index, multiplier, offset, our tangent index).
  struct Map {
    int iq, iv;
    double multiplier, offset;
  };
  std::vector<Map> map;
  for (const KDL::Segment& segment : chain.segments) {
    const KDL::Joint& joint = segment.getJoint();
    if (joint.getType() == KDL::Joint::Fixed) continue;
    auto frame = model.FindJoint(joint.getName());
    ASSERT_TRUE(frame.ok()) << frame.status();
    const int f = frame->value;
    ASSERT_GE(model.idx_q[f], 0) << joint.getName();
    const bool mimic = model.mimic_leader[f] >= 0;
    map.push_back({model.idx_q[f], model.idx_v[f], mimic ? model.mimic_multiplier[f] : 1.0,
                   mimic ? model.mimic_offset[f] : 0.0});
  }
  ASSERT_EQ(static_cast<int>(map.size()), c.dof);
  auto base = model.FindFrame(c.base);
  auto tip = model.FindFrame(c.tip);
  ASSERT_TRUE(base.ok()) << base.status();
  ASSERT_TRUE(tip.ok()) << tip.status();

  KDL::ChainFkSolverPos_recursive kdl_fk(chain);
  KDL::ChainJntToJacSolver kdl_jac_solver(chain);
  KDL::JntArray q_kdl(chain.getNrOfJoints());
  KDL::Frame kdl_pose;
  KDL::Jacobian kdl_jac(chain.getNrOfJoints());
  Workspace ws(model);
  Eigen::MatrixXd jac(6, model.nv);
  Rng rng(0xC0FFEE);
  double max_fk = 0, max_jac = 0;
  for (int n = 0; n < kConfigurations; ++n) {
    const Eigen::VectorXd q = RandomConfiguration(model, rng);
    for (size_t j = 0; j < map.size(); ++j) {
      q_kdl(j) = map[j].multiplier * q[map[j].iq] + map[j].offset;
    }
    ASSERT_GE(kdl_fk.JntToCart(q_kdl, kdl_pose), 0);
    ASSERT_GE(kdl_jac_solver.JntToJac(q_kdl, kdl_jac), 0);

    auto pose = ComputeFramePose(model, ws, q, *tip, *base);
    ASSERT_TRUE(pose.ok()) << pose.status();
    for (int r = 0; r < 3; ++r) {
      max_fk = std::max(max_fk, std::abs(pose->translation[r] - kdl_pose.p(r)));
      for (int k = 0; k < 3; ++k) {
        max_fk = std::max(max_fk, std::abs(pose->rotation(r, k) - kdl_pose.M(r, k)));
      }
    }

    KIN_ASSERT_OK(ComputeJacobian(model, ws, q, *tip, Eigen::Vector3d::Zero(), *base, jac));
    Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(6, model.nv);
    std::vector<bool> in_chain(model.nv, false);
    for (size_t j = 0; j < map.size(); ++j) {
      in_chain[map[j].iv] = true;
      for (int r = 0; r < 6; ++r) expected(r, map[j].iv) += map[j].multiplier * kdl_jac(r, j);
    }
    for (int v = 0; v < model.nv; ++v) {
      if (!in_chain[v]) continue;
      max_jac = std::max(max_jac, (jac.col(v) - expected.col(v)).cwiseAbs().maxCoeff());
    }
    if (max_fk > kTol || max_jac > kTol) {
      ADD_FAILURE() << c.name << " configuration " << n << ": |FK - KDL| = " << max_fk
                    << ", |J - KDL| = " << max_jac << "\nq = " << q.transpose();
      return;
    }
  }
  EXPECT_LE(max_fk, kTol);
  EXPECT_LE(max_jac, kTol);
  RecordProperty("max_fk_error", std::to_string(max_fk));
  RecordProperty("max_jacobian_error", std::to_string(max_jac));
}

// The same with the URDF given as text (kdl_parser::treeFromString / kin::SkeletonFromUrdf) on
// the first chain of each file: the two entry points read the same robot.
TEST_P(KdlCompareTest, FromStringMatchesFromFile) {
  KIN_SKIP_IF_NO_MODELS(models);
  const ChainCase c = GetParam();
  const std::string path = models + "/urdf/" + c.file;
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  KDL::Tree from_file, from_string;
  ASSERT_TRUE(kdl_parser::treeFromFile(path, from_file));
  ASSERT_TRUE(kdl_parser::treeFromString(text.str(), from_string));
  EXPECT_EQ(from_file.getNrOfSegments(), from_string.getNrOfSegments());
  EXPECT_EQ(from_file.getNrOfJoints(), from_string.getNrOfJoints());
  auto a = LoadUrdfFile(path);
  auto b = SkeletonFromUrdf(text.str());
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_TRUE(b.ok()) << b.status();
  ASSERT_EQ(a->frames.size(), b->frames.size());
  // KDL has one segment per non-root link; we have one frame per link.
  EXPECT_EQ(static_cast<size_t>(from_file.getNrOfSegments()) + 1, a->frames.size());
  for (size_t i = 0; i < a->frames.size(); ++i) EXPECT_EQ(a->frames[i].name, b->frames[i].name);
}

INSTANTIATE_TEST_SUITE_P(SharedRobots, KdlCompareTest, ::testing::ValuesIn(kChains),
                         [](const ::testing::TestParamInfo<ChainCase>& info) {
                           return std::string(info.param.name);
                         });

}  // namespace
}  // namespace kin
