// SPDX-License-Identifier: Apache-2.0
// File: bench/core/core_bench.cc
//
// Core benchmarks, ours against Orocos KDL in the same run, on the main chain of every shared
// robot (../shared/models/SOURCES.md):
//   ChainBench/OursFk          kin::ForwardKinematics, every frame of the chain (checked q)
//   ChainBench/OursFkUnchecked kin::internal::ForwardKinematicsUnchecked (the IK hot path)
//   ChainBench/KdlFkTip        KDL::ChainFkSolverPos_recursive::JntToCart to the tip
//   ChainBench/KdlFkAll        the same, every segment (std::vector<KDL::Frame>)
//   ChainBench/OursJacobian    kin::ComputeJacobian of the tip (runs FK itself)
//   ChainBench/KdlJacobian     KDL::ChainJntToJacSolver::JntToJac (runs FK itself)
// The argument is the chain index; the label names the chain. Our model is the chain alone
// (base as root, the frames from base to tip), built from the same URDF as KDL's chain, so
// both compute the same poses. Configurations cycle through 64 seeded random ones.
//   WholeTreeBench/OursJacobian   kin::ComputeJacobian of one end frame of a whole robot tree
//                              (what the service computes: TALOS' left gripper, ANYmal's LF
//                              foot), which runs FK on the frame's ancestors only
//   WholeTreeBench/OursFkAll      kin::ForwardKinematics of every frame of that tree (the cost
//                              the Jacobian avoids)
//   WholeTreeBench/KdlTreeJacobian KDL::TreeJntToJacSolver::JntToJac on KDL's tree of the same
//                              URDF, same segment
//   TreeBench/OursFk/N/0       kin::ForwardKinematics on seeded random trees of N joints
//                              (every joint type), with Complexity(oN).
//   TreeBench/OursFkRevoluteOnly/N/1  the same with revolute joints only (URDF-like arms).
// Fixtures build the Model and Workspace (and KDL's solvers) in SetUp.

#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <Eigen/Core>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/tree.hpp>
#include <kdl/treejnttojacsolver.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include "absl/strings/str_cat.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/jacobian.h"
#include "kinematics/model.h"
#include "kinematics/urdf.h"
#include "kinematics/workspace.h"
#include "tests/core/random_skeleton.h"

#ifndef KIN_DEFAULT_MODELS_DIR
#define KIN_DEFAULT_MODELS_DIR "../shared/models"
#endif

namespace kin {
namespace {

struct ChainSpec {
  const char* name;
  const char* file;
  const char* base;
  const char* tip;
};

const ChainSpec kChains[] = {
    {"ur5", "ur5.urdf", "base_link", "tool0"},
    {"panda", "panda.urdf", "panda_link0", "panda_link8"},
    {"iiwa14", "iiwa14.urdf", "iiwa_link_0", "iiwa_link_ee"},
    {"talos_arm", "talos_full_v2.urdf", "torso_2_link", "gripper_left_base_link"},
    {"talos_leg", "talos_full_v2.urdf", "base_link", "left_sole_link"},
    {"anymal_leg", "anymal_c.urdf", "base", "LF_FOOT"},
};
constexpr int kNumChains = sizeof(kChains) / sizeof(kChains[0]);
constexpr int kNumConfigs = 64;

std::string ModelsDir() {
  const char* env = std::getenv("KIN_MODELS_DIR");
  return (env != nullptr && *env != '\0') ? env : KIN_DEFAULT_MODELS_DIR;
}

// The frames from `base` to `tip` of `full`, with `base` as the root.
absl::StatusOr<Skeleton> ChainSkeleton(const Skeleton& full, const std::string& base,
                                       const std::string& tip) {
  std::vector<const FrameSpec*> path;
  std::string name = tip;
  while (name != base) {
    const FrameSpec* f = nullptr;
    for (const FrameSpec& g : full.frames) {
      if (g.name == name) f = &g;
    }
    if (f == nullptr || f->parent.empty()) {
      return absl::NotFoundError("no path from " + base + " to " + tip);
    }
    path.push_back(f);
    name = f->parent;
  }
  Skeleton chain;
  chain.name = full.name + ":" + base + "->" + tip;
  FrameSpec root;
  root.name = base;
  chain.frames.push_back(root);
  for (auto it = path.rbegin(); it != path.rend(); ++it) {
    FrameSpec f = **it;
    f.mimic.reset();  // none of the benchmarked chains has one
    chain.frames.push_back(f);
  }
  return chain;
}

// What ChainBench and WholeTreeBench share: our compiled model with its workspace and the
// frame whose pose / Jacobian is measured, seeded configurations for us and the same ones for
// KDL, the skip-with-error label, and our FK / Jacobian loops.
class RobotBench : public benchmark::Fixture {
 public:
  void TearDown(const benchmark::State&) override {
    ws_.reset();
    model_.reset();
  }

 protected:
  bool Ready(benchmark::State& state) {
    state.SetLabel(label_);
    if (!error_.empty()) state.SkipWithError(error_.c_str());
    return error_.empty();
  }
  // Compiles `skeleton` and measures frame `end`; false (with error_ set) when that fails.
  bool UseModel(const Skeleton& skeleton, const std::string& end) {
    auto compiled = CompileSkeleton(skeleton);
    if (!compiled.ok()) {
      error_ = compiled.status().ToString();
      return false;
    }
    model_ = *compiled;
    ws_ = std::make_unique<Workspace>(*model_);
    jac_.resize(6, model_->nv);
    end_ = *model_->FindFrame(end);
    return true;
  }
  // kNumConfigs seeded random configurations; KDL's joint j takes our q[kdl_to_q[j]] (a joint
  // we do not have, kdl_to_q[j] = -1, a random value: it changes no cost).
  void MakeConfigurations(const std::vector<int>& kdl_to_q, uint64_t seed) {
    Rng rng(seed);
    q_.clear();
    q_kdl_.clear();
    for (int k = 0; k < kNumConfigs; ++k) {
      q_.push_back(RandomConfiguration(*model_, rng));
      KDL::JntArray a(kdl_to_q.size());
      for (unsigned j = 0; j < a.rows(); ++j) {
        a(j) = kdl_to_q[j] >= 0 ? q_.back()[kdl_to_q[j]] : rng.Uniform(-1.0, 1.0);
      }
      q_kdl_.push_back(a);
    }
  }
  void RunOursFk(benchmark::State& state) {
    if (!Ready(state)) return;
    int k = 0;
    for (auto _ : state) {
      absl::Status s = ForwardKinematics(*model_, *ws_, q_[k]);
      benchmark::DoNotOptimize(s);
      benchmark::DoNotOptimize(ws_->world_T_frame.data());
      benchmark::ClobberMemory();
      k = (k + 1) & (kNumConfigs - 1);
    }
  }
  void RunOursJacobian(benchmark::State& state) {
    if (!Ready(state)) return;
    int k = 0;
    for (auto _ : state) {
      absl::Status s =
          ComputeJacobian(*model_, *ws_, q_[k], end_, Eigen::Vector3d::Zero(), kRootFrame, jac_);
      benchmark::DoNotOptimize(s);
      benchmark::DoNotOptimize(jac_.data());
      benchmark::ClobberMemory();
      k = (k + 1) & (kNumConfigs - 1);
    }
  }

  std::string label_, error_;
  std::shared_ptr<const Model> model_;
  std::unique_ptr<Workspace> ws_;
  Eigen::MatrixXd jac_;
  FrameIndex end_;
  std::vector<Eigen::VectorXd> q_;
  KDL::Jacobian kdl_jac_;
  std::vector<KDL::JntArray> q_kdl_;
};

class ChainBench : public RobotBench {
 public:
  void SetUp(const benchmark::State& state) override {
    const ChainSpec& c = kChains[state.range(0)];
    label_ = c.name;
    error_.clear();
    const std::string path = ModelsDir() + "/urdf/" + c.file;
    auto full = LoadUrdfFile(path);
    if (!full.ok()) {
      error_ = "shared models not found (set KIN_MODELS_DIR): " + full.status().ToString();
      return;
    }
    auto chain_skeleton = ChainSkeleton(*full, c.base, c.tip);
    if (!chain_skeleton.ok()) {
      error_ = chain_skeleton.status().ToString();
      return;
    }
    if (!UseModel(*chain_skeleton, c.tip)) return;

    KDL::Tree tree;
    if (!kdl_parser::treeFromFile(path, tree) || !tree.getChain(c.base, c.tip, chain_)) {
      error_ = "KDL could not build the chain";
      return;
    }
    const unsigned nj = chain_.getNrOfJoints();
    if (static_cast<int>(nj) != model_->nv) {
      error_ = "KDL and our chain disagree on the number of joints";
      return;
    }
    fk_ = std::make_unique<KDL::ChainFkSolverPos_recursive>(chain_);
    jac_solver_ = std::make_unique<KDL::ChainJntToJacSolver>(chain_);
    kdl_jac_ = KDL::Jacobian(nj);
    kdl_frames_.assign(chain_.getNrOfSegments(), KDL::Frame());
    // The same configurations for both, KDL's mapped by joint name.
    std::vector<int> kdl_to_q;
    for (const KDL::Segment& s : chain_.segments) {
      if (s.getJoint().getType() == KDL::Joint::Fixed) continue;
      kdl_to_q.push_back(model_->idx_q[model_->FindJoint(s.getJoint().getName())->value]);
    }
    MakeConfigurations(kdl_to_q, 1234);
  }
  void TearDown(const benchmark::State& state) override {
    fk_.reset();
    jac_solver_.reset();
    RobotBench::TearDown(state);
  }

 protected:
  KDL::Chain chain_;
  std::unique_ptr<KDL::ChainFkSolverPos_recursive> fk_;
  std::unique_ptr<KDL::ChainJntToJacSolver> jac_solver_;
  std::vector<KDL::Frame> kdl_frames_;
};

BENCHMARK_DEFINE_F(ChainBench, OursFk)(benchmark::State& state) { RunOursFk(state); }

BENCHMARK_DEFINE_F(ChainBench, OursFkUnchecked)(benchmark::State& state) {
  if (!Ready(state)) return;
  int k = 0;
  for (auto _ : state) {
    internal::ForwardKinematicsUnchecked(*model_, *ws_, q_[k].data());
    benchmark::DoNotOptimize(ws_->world_T_frame.data());
    benchmark::ClobberMemory();
    k = (k + 1) & (kNumConfigs - 1);
  }
}

BENCHMARK_DEFINE_F(ChainBench, KdlFkTip)(benchmark::State& state) {
  if (!Ready(state)) return;
  KDL::Frame out;
  int k = 0;
  for (auto _ : state) {
    int r = fk_->JntToCart(q_kdl_[k], out);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(out);
    benchmark::ClobberMemory();
    k = (k + 1) & (kNumConfigs - 1);
  }
}

BENCHMARK_DEFINE_F(ChainBench, KdlFkAll)(benchmark::State& state) {
  if (!Ready(state)) return;
  int k = 0;
  for (auto _ : state) {
    int r = fk_->JntToCart(q_kdl_[k], kdl_frames_);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(kdl_frames_.data());
    benchmark::ClobberMemory();
    k = (k + 1) & (kNumConfigs - 1);
  }
}

BENCHMARK_DEFINE_F(ChainBench, OursJacobian)(benchmark::State& state) { RunOursJacobian(state); }

BENCHMARK_DEFINE_F(ChainBench, KdlJacobian)(benchmark::State& state) {
  if (!Ready(state)) return;
  int k = 0;
  for (auto _ : state) {
    int r = jac_solver_->JntToJac(q_kdl_[k], kdl_jac_);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(kdl_jac_.data.data());
    benchmark::ClobberMemory();
    k = (k + 1) & (kNumConfigs - 1);
  }
}

BENCHMARK_REGISTER_F(ChainBench, OursFk)->DenseRange(0, kNumChains - 1);
BENCHMARK_REGISTER_F(ChainBench, OursFkUnchecked)->DenseRange(0, kNumChains - 1);
BENCHMARK_REGISTER_F(ChainBench, KdlFkTip)->DenseRange(0, kNumChains - 1);
BENCHMARK_REGISTER_F(ChainBench, KdlFkAll)->DenseRange(0, kNumChains - 1);
BENCHMARK_REGISTER_F(ChainBench, OursJacobian)->DenseRange(0, kNumChains - 1);
BENCHMARK_REGISTER_F(ChainBench, KdlJacobian)->DenseRange(0, kNumChains - 1);

struct TreeSpec {
  const char* name;
  const char* file;
  const char* end;
};
const TreeSpec kTrees[] = {
    {"talos", "talos_full_v2.urdf", "gripper_left_base_link"},
    {"anymal", "anymal_c.urdf", "LF_FOOT"},
};
constexpr int kNumTrees = sizeof(kTrees) / sizeof(kTrees[0]);

class WholeTreeBench : public RobotBench {
 public:
  void SetUp(const benchmark::State& state) override {
    const TreeSpec& t = kTrees[state.range(0)];
    error_.clear();
    const std::string path = ModelsDir() + "/urdf/" + t.file;
    auto skeleton = LoadUrdfFile(path);
    if (!skeleton.ok()) {
      error_ = "shared models not found (set KIN_MODELS_DIR): " + skeleton.status().ToString();
      return;
    }
    if (!UseModel(*skeleton, t.end)) return;
    label_ = absl::StrCat(t.name, " (", model_->num_frames(), " frames, nv ", model_->nv, ")");
    if (!kdl_parser::treeFromFile(path, tree_)) {
      error_ = "KDL could not read the tree";
      return;
    }
    kdl_solver_ = std::make_unique<KDL::TreeJntToJacSolver>(tree_);
    kdl_jac_ = KDL::Jacobian(tree_.getNrOfJoints());
    // KDL's q by its tree's q numbers, from ours by joint name (KDL ignores mimic joints: those
    // get their own value there).
    std::vector<int> kdl_to_q(tree_.getNrOfJoints(), -1);
    for (const auto& [name, element] : tree_.getSegments()) {
      const KDL::Joint& j = GetTreeElementSegment(element).getJoint();
      if (j.getType() == KDL::Joint::Fixed) continue;
      auto ours = model_->FindJoint(j.getName());
      if (ours.ok() && model_->idx_q[ours->value] >= 0) {
        kdl_to_q[GetTreeElementQNr(element)] = model_->idx_q[ours->value];
      }
    }
    MakeConfigurations(kdl_to_q, 99);
  }
  void TearDown(const benchmark::State& state) override {
    kdl_solver_.reset();
    RobotBench::TearDown(state);
  }

 protected:
  KDL::Tree tree_;
  std::unique_ptr<KDL::TreeJntToJacSolver> kdl_solver_;
};

BENCHMARK_DEFINE_F(WholeTreeBench, OursJacobian)(benchmark::State& state) {
  RunOursJacobian(state);
}
BENCHMARK_DEFINE_F(WholeTreeBench, OursFkAll)(benchmark::State& state) { RunOursFk(state); }

BENCHMARK_DEFINE_F(WholeTreeBench, KdlTreeJacobian)(benchmark::State& state) {
  if (!Ready(state)) return;
  const std::string segment = kTrees[state.range(0)].end;
  int k = 0;
  for (auto _ : state) {
    int r = kdl_solver_->JntToJac(q_kdl_[k], kdl_jac_, segment);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(kdl_jac_.data.data());
    benchmark::ClobberMemory();
    k = (k + 1) & (kNumConfigs - 1);
  }
}

BENCHMARK_REGISTER_F(WholeTreeBench, OursJacobian)->DenseRange(0, kNumTrees - 1);
BENCHMARK_REGISTER_F(WholeTreeBench, OursFkAll)->DenseRange(0, kNumTrees - 1);
BENCHMARK_REGISTER_F(WholeTreeBench, KdlTreeJacobian)->DenseRange(0, kNumTrees - 1);

// Random trees of N joints with every joint type (the test suite's generator, fixed seed).
class TreeBench : public benchmark::Fixture {
 public:
  void SetUp(const benchmark::State& state) override {
    Rng rng(42);
    ::kin::testing::RandomSkeletonOptions options;
    if (state.range(1) == 1) {  // revolute joints only (aligned and general axes), no mimic
      options.every_kind = false;
      options.w_fixed = options.w_prismatic = options.w_ball = options.w_free = 0.0;
      options.w_mimic = 0.0;
    }
    auto compiled = CompileSkeleton(
        ::kin::testing::RandomSkeleton(rng, static_cast<int>(state.range(0)), options));
    ok_ = compiled.ok();
    if (!ok_) return;
    model_ = *compiled;
    ws_ = std::make_unique<Workspace>(*model_);
    q_.clear();
    for (int k = 0; k < 8; ++k) q_.push_back(RandomConfiguration(*model_, rng));
  }
  void TearDown(const benchmark::State&) override {
    ws_.reset();
    model_.reset();
  }

 protected:
  bool ok_ = false;
  std::shared_ptr<const Model> model_;
  std::unique_ptr<Workspace> ws_;
  std::vector<Eigen::VectorXd> q_;
};

BENCHMARK_DEFINE_F(TreeBench, OursFk)(benchmark::State& state) {
  if (!ok_) {
    state.SkipWithError("random tree did not compile");
    return;
  }
  int k = 0;
  for (auto _ : state) {
    absl::Status s = ForwardKinematics(*model_, *ws_, q_[k]);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(ws_->world_T_frame.data());
    benchmark::ClobberMemory();
    k = (k + 1) & 7;
  }
  state.SetComplexityN(state.range(0));
}
BENCHMARK_REGISTER_F(TreeBench, OursFk)
    ->Args({10, 0})
    ->Args({100, 0})
    ->Args({1000, 0})
    ->Complexity(benchmark::oN);
BENCHMARK_DEFINE_F(TreeBench, OursFkRevoluteOnly)(benchmark::State& state) {
  if (!ok_) {
    state.SkipWithError("random tree did not compile");
    return;
  }
  int k = 0;
  for (auto _ : state) {
    absl::Status s = ForwardKinematics(*model_, *ws_, q_[k]);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(ws_->world_T_frame.data());
    benchmark::ClobberMemory();
    k = (k + 1) & 7;
  }
  state.SetComplexityN(state.range(0));
}
BENCHMARK_REGISTER_F(TreeBench, OursFkRevoluteOnly)
    ->Args({10, 1})
    ->Args({100, 1})
    ->Args({1000, 1})
    ->Complexity(benchmark::oN);

}  // namespace
}  // namespace kin

BENCHMARK_MAIN();
