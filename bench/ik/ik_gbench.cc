// SPDX-License-Identifier: Apache-2.0
// File: bench/ik/ik_gbench.cc
//
// kin-ik-gbench: per-solve timing with Google Benchmark, ours against Orocos KDL in the same
// run. Fixtures build the Model / IkWorkspace (and the KDL chain and solvers) in SetUp; each
// benchmark cycles over 256 reachable targets (FK of configurations drawn within the limits,
// fixed seed) from the mid-range seed. Counters: "success" (fraction converged). KDL calls are
// single shot (no restarts); ours use the default request (restarts within 5 ms), either with
// the joints off the chain locked by hand and world targets (OursDampedLeastSquares) or through
// the chain API, IkRequest.base / tips and the targets in the base frame (OursChainApi).
//
// The closed form (chain API, tolerances 1e-10, mid-range seed): OursAnalytic (IkMethod::kAnalytic,
// every solution; counter "solutions" per target; ur5 and iiwa14, whose 7th joint is sampled 32
// times), next to the default request at the same tolerance (OursDefaultTight, closed_form true:
// counter "closed_form", the share answered by the closed form) and the same iterating
// (OursIterativeTight, closed_form false), on ur5. Since the closed form landed, OursChainApi and
// OursDampedLeastSquares (default request) on ur5 are answered by the closed form too.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/chainiksolverpos_nr_jl.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include "absl/time/clock.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/ik/ik.h"
#include "kinematics/urdf.h"

#ifndef KIN_DEFAULT_MODELS_DIR
#define KIN_DEFAULT_MODELS_DIR "../shared/models"
#endif

namespace {

struct ChainDef {
  const char* file;
  const char* base;
  const char* tip;
};
const ChainDef kChains[] = {{"ur5.urdf", "base_link", "tool0"},
                            {"panda.urdf", "panda_link0", "panda_link8"},
                            {"iiwa14.urdf", "iiwa_link_0", "iiwa_link_ee"}};

std::string ModelsDir() {
  const char* env = std::getenv("KIN_MODELS_DIR");
  return env ? env : KIN_DEFAULT_MODELS_DIR;
}

class IkFixture : public benchmark::Fixture {
 public:
  void SetUp(const benchmark::State& state) override {
    const ChainDef& c = kChains[state.range(0)];
    const std::string path = ModelsDir() + "/urdf/" + c.file;
    absl::StatusOr<kin::Skeleton> s = kin::LoadUrdfFile(path);
    if (!s.ok()) return;
    model_ = *kin::CompileSkeleton(*s);
    ws_ = std::make_unique<kin::IkWorkspace>(*model_);
    kin::Workspace fk(*model_);
    const int tip = model_->FindFrame(c.tip)->value;
    const int base = model_->FindFrame(c.base)->value;
    std::vector<int> chain;
    for (int g = tip; g != base; g = model_->parent[g]) {
      if (model_->idx_v[g] >= 0 && model_->joint_type[g] != kin::JointType::kFixed) {
        chain.insert(chain.begin(), g);
      }
    }
    request_.seed = kin::MidRangeConfiguration(*model_);
    for (int f : model_->actuated_frames) {
      if (std::find(chain.begin(), chain.end(), f) == chain.end()) {
        request_.locked_joints.push_back(model_->joint_names[f]);
      }
    }
    KDL::Tree tree;
    kdl_parser::treeFromFile(path, tree);
    tree.getChain(c.base, c.tip, kdl_chain_);
    const unsigned nj = kdl_chain_.getNrOfJoints();
    kdl_min_.resize(nj);
    kdl_max_.resize(nj);
    kdl_seed_.resize(nj);
    for (unsigned k = 0; k < nj; ++k) {
      const int f = chain[k];
      const int v = model_->idx_v[f];
      kdl_min_(k) = model_->lower[v];
      kdl_max_(k) = model_->upper[v];
      kdl_seed_(k) = request_.seed[model_->idx_q[f]];
    }
    kin::Rng rng(42);
    for (int i = 0; i < 256; ++i) {
      Eigen::VectorXd q = request_.seed;
      for (int f : chain) {
        const int v = model_->idx_v[f];
        q[model_->idx_q[f]] = rng.Uniform(model_->lower[v], model_->upper[v]);
      }
      const kin::Pose w = *kin::ComputeFramePose(*model_, fk, q, kin::FrameIndex(tip));
      const kin::Pose b =
          *kin::ComputeFramePose(*model_, fk, q, kin::FrameIndex(tip), kin::FrameIndex(base));
      world_.push_back(w);
      base_.push_back(b);
      KDL::Frame frame;
      for (int r = 0; r < 3; ++r) {
        frame.p(r) = b.translation[r];
        for (int col = 0; col < 3; ++col) frame.M(r, col) = b.rotation(r, col);
      }
      goals_.push_back(frame);
    }
    request_.targets.resize(1);
    request_.targets[0].frame = c.tip;
    chain_request_.seed = request_.seed;
    chain_request_.base = c.base;
    chain_request_.tips = {c.tip};
    chain_request_.targets = request_.targets;
  }
  void TearDown(const benchmark::State&) override {
    ws_.reset();
    model_.reset();
    world_.clear();
    base_.clear();
    goals_.clear();
    request_ = kin::IkRequest();
    chain_request_ = kin::IkRequest();
  }

 protected:
  std::shared_ptr<const kin::Model> model_;
  std::unique_ptr<kin::IkWorkspace> ws_;
  kin::IkRequest request_;        // world targets, joints off the chain locked by hand
  kin::IkRequest chain_request_;  // base / tips, targets in the base frame
  std::vector<kin::Pose> world_;
  std::vector<kin::Pose> base_;
  std::vector<KDL::Frame> goals_;
  KDL::Chain kdl_chain_;
  KDL::JntArray kdl_min_, kdl_max_, kdl_seed_;
};

BENCHMARK_DEFINE_F(IkFixture, OursDampedLeastSquares)(benchmark::State& state) {
  if (!model_) {
    state.SkipWithError("shared models not found (KIN_MODELS_DIR)");
    return;
  }
  size_t i = 0;
  int64_t ok = 0, n = 0;
  for (auto _ : state) {
    const kin::Pose& goal = world_[i++ % world_.size()];
    request_.targets[0].position = goal.translation;
    request_.targets[0].orientation = Eigen::Quaterniond(goal.rotation).normalized();
    request_.deadline = absl::Now() + absl::Milliseconds(5);
    absl::StatusOr<kin::IkResult> r = kin::SolveIk(*model_, *ws_, request_);
    ok += r.ok() && r->converged;
    ++n;
  }
  state.counters["success"] = n ? static_cast<double>(ok) / n : 0.0;
}

BENCHMARK_DEFINE_F(IkFixture, OursChainApi)(benchmark::State& state) {
  if (!model_) {
    state.SkipWithError("shared models not found (KIN_MODELS_DIR)");
    return;
  }
  size_t i = 0;
  int64_t ok = 0, n = 0;
  for (auto _ : state) {
    const kin::Pose& goal = base_[i++ % base_.size()];
    chain_request_.targets[0].position = goal.translation;
    chain_request_.targets[0].orientation = Eigen::Quaterniond(goal.rotation).normalized();
    chain_request_.deadline = absl::Now() + absl::Milliseconds(5);
    absl::StatusOr<kin::IkResult> r = kin::SolveIk(*model_, *ws_, chain_request_);
    ok += r.ok() && r->converged;
    ++n;
  }
  state.counters["success"] = n ? static_cast<double>(ok) / n : 0.0;
}

BENCHMARK_DEFINE_F(IkFixture, KdlLma)(benchmark::State& state) {
  if (!model_) {
    state.SkipWithError("shared models not found (KIN_MODELS_DIR)");
    return;
  }
  Eigen::Matrix<double, 6, 1> w = Eigen::Matrix<double, 6, 1>::Ones();
  KDL::ChainIkSolverPos_LMA lma(kdl_chain_, w, 1e-5, 500, 1e-15);
  KDL::JntArray out(kdl_chain_.getNrOfJoints());
  size_t i = 0;
  int64_t ok = 0, n = 0;
  for (auto _ : state) {
    ok += lma.CartToJnt(kdl_seed_, goals_[i++ % goals_.size()], out) >= 0;
    ++n;
  }
  state.counters["success"] = n ? static_cast<double>(ok) / n : 0.0;
}

BENCHMARK_DEFINE_F(IkFixture, KdlNrJl)(benchmark::State& state) {
  if (!model_) {
    state.SkipWithError("shared models not found (KIN_MODELS_DIR)");
    return;
  }
  KDL::ChainFkSolverPos_recursive fk(kdl_chain_);
  KDL::ChainIkSolverVel_pinv vel(kdl_chain_);
  KDL::ChainIkSolverPos_NR_JL nr(kdl_chain_, kdl_min_, kdl_max_, fk, vel, 100, 1e-5);
  KDL::JntArray out(kdl_chain_.getNrOfJoints());
  size_t i = 0;
  int64_t ok = 0, n = 0;
  for (auto _ : state) {
    ok += nr.CartToJnt(kdl_seed_, goals_[i++ % goals_.size()], out) >= 0;
    ++n;
  }
  state.counters["success"] = n ? static_cast<double>(ok) / n : 0.0;
}

// The chain request at tolerance 1e-10 with `method` and `closed_form`, over the 256 targets.
void RunChainTight(benchmark::State& state, const kin::Model& model, kin::IkWorkspace& ws,
                   kin::IkRequest request, const std::vector<kin::Pose>& goals) {
  request.position_tolerance = 1e-10;
  request.orientation_tolerance = 1e-10;
  size_t i = 0;
  int64_t ok = 0, n = 0, solutions = 0, closed_form = 0;
  for (auto _ : state) {
    const kin::Pose& goal = goals[i++ % goals.size()];
    request.targets[0].position = goal.translation;
    request.targets[0].orientation = Eigen::Quaterniond(goal.rotation).normalized();
    request.deadline = absl::Now() + absl::Milliseconds(5);
    absl::StatusOr<kin::IkResult> r = kin::SolveIk(model, ws, request);
    if (!r.ok()) {
      state.SkipWithError(std::string(r.status().message()).c_str());
      return;
    }
    ok += r->converged;
    solutions += static_cast<int64_t>(r->solutions.size());
    closed_form += r->method == kin::IkMethod::kAnalytic;
    ++n;
  }
  state.counters["success"] = n ? static_cast<double>(ok) / n : 0.0;
  state.counters["solutions"] = n ? static_cast<double>(solutions) / n : 0.0;
  state.counters["closed_form"] = n ? static_cast<double>(closed_form) / n : 0.0;
}

BENCHMARK_DEFINE_F(IkFixture, OursAnalytic)(benchmark::State& state) {
  if (!model_) {
    state.SkipWithError("shared models not found (KIN_MODELS_DIR)");
    return;
  }
  kin::IkRequest request = chain_request_;
  request.method = kin::IkMethod::kAnalytic;
  RunChainTight(state, *model_, *ws_, request, base_);
}

BENCHMARK_DEFINE_F(IkFixture, OursDefaultTight)(benchmark::State& state) {
  if (!model_) {
    state.SkipWithError("shared models not found (KIN_MODELS_DIR)");
    return;
  }
  RunChainTight(state, *model_, *ws_, chain_request_, base_);
}

BENCHMARK_DEFINE_F(IkFixture, OursIterativeTight)(benchmark::State& state) {
  if (!model_) {
    state.SkipWithError("shared models not found (KIN_MODELS_DIR)");
    return;
  }
  kin::IkRequest request = chain_request_;
  request.closed_form = false;
  RunChainTight(state, *model_, *ws_, request, base_);
}

BENCHMARK_REGISTER_F(IkFixture, OursDampedLeastSquares)
    ->DenseRange(0, 2)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_REGISTER_F(IkFixture, OursChainApi)->DenseRange(0, 2)->Unit(benchmark::kMicrosecond);
BENCHMARK_REGISTER_F(IkFixture, KdlLma)->DenseRange(0, 2)->Unit(benchmark::kMicrosecond);
BENCHMARK_REGISTER_F(IkFixture, KdlNrJl)->DenseRange(0, 2)->Unit(benchmark::kMicrosecond);
BENCHMARK_REGISTER_F(IkFixture, OursAnalytic)->Arg(0)->Arg(2)->Unit(benchmark::kMicrosecond);
BENCHMARK_REGISTER_F(IkFixture, OursDefaultTight)->Arg(0)->Unit(benchmark::kMicrosecond);
BENCHMARK_REGISTER_F(IkFixture, OursIterativeTight)->Arg(0)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
