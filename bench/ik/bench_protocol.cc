// SPDX-License-Identifier: Apache-2.0
// File: bench/ik/bench_protocol.cc
//
// The TRAC-IK protocol (mode "protocol", the default): per chain, N configurations within the
// limits, target = FK of the tip, seed = mid-range, a --budget_ms budget per solve, every answer
// re-verified by FK (every position component within 1e-5 m, every component of
// log(R_target^T R) within 1e-5 rad) and the joint limits.
//
// Two ways to pose the problem (--protocol chain|world|both):
//   chain  the chain API: IkRequest.base / tips = the chain's base and tip, the target in the
//          base frame (base_T_tip); the library locks every joint off the chain. Also checked:
//          no joint off the chain moved.
//   world  the protocol before the chain API: every joint off the chain listed in
//          locked_joints by hand and the target transformed into the world at the seed.
// KDL peers (ChainIkSolverPos_NR_JL and _LMA, single shot and with random restarts "_rr" until
// the budget) solve the same base_T_tip targets on KDL's base -> tip chain.
//
// --method analytic (only when named; not part of "all") runs the closed form through the same
// protocol; --mode analytic (bench_analytic.cc) is its full benchmark at 1e-10.
//
// --free_axis=z adds, for our methods, 5-DOF targets: the same poses with the rotation about the
// tip's z axis free (IkTarget.orientation_bounds z in (-inf, inf), x and y 0), verified by FK:
// position components within 1e-5 m and the angle between the tip's z axis and the target's
// within 1e-5 rad.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/chainiksolverpos_nr_jl.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "bench/ik/bench_common.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/workspace.h"

namespace kin_bench {
namespace {

// What the target holds.
enum class TargetKind { kPose, kPosition, kPoseFreeAxis };

// The goals of issue 13 for the default method on the shared chains.
constexpr double kGoalSuccessPercent = 99.99;
constexpr double kGoalCpuUs = 50.0;

struct Stats {
  std::vector<double> wall_us, cpu_us;
  std::vector<char> ok;
  double iterations = 0.0;
  double restarts = 0.0;
  int off_chain_moved = 0;  // answers that moved a joint off the chain (must stay 0)
};

std::string ModeName(TargetKind kind, char free_axis) {
  switch (kind) {
    case TargetKind::kPose: return "pose";
    case TargetKind::kPosition: return "position";
    case TargetKind::kPoseFreeAxis: return absl::StrCat("pose_free_", std::string(1, free_axis));
  }
  return "?";
}

void PrintStats(const Problem& p, const std::string& method, const std::string& protocol,
                const std::string& mode, const Stats& s, bool ours, const Options& opt) {
  const int n = static_cast<int>(s.wall_us.size());
  std::vector<double> ok_wall;
  for (int i = 0; i < n; ++i) {
    if (s.ok[i]) ok_wall.push_back(s.wall_us[i]);
  }
  const int successes = static_cast<int>(ok_wall.size());
  const double rate = n ? 100.0 * successes / n : 0.0;
  const double cpu_mean = Mean(s.cpu_us);
  Row row;
  row.Add("bench", "protocol")
      .Add("chain", p.spec.name)
      .Add("method", method)
      .Add("protocol", protocol)
      .Add("mode", mode)
      .Add("dof", p.dof())
      .Add("samples", n)
      .Add("successes", successes)
      .Add("success_rate", rate, 3)
      .Add("mean_us", successes ? Mean(ok_wall) : 0.0, 1)
      .Add("median_us", successes ? Median(ok_wall) : 0.0, 1)
      .Add("mean_all_us", Mean(s.wall_us), 1)
      .Add("cpu_mean_all_us", cpu_mean, 1)
      .Add("cpu_max_us", Max(s.cpu_us), 0)
      .Add("mean_iterations", n ? s.iterations / n : 0.0, 2)
      .Add("mean_restarts", n ? s.restarts / n : 0.0, 3);
  if (ours) {
    row.Add("off_chain_moved", s.off_chain_moved);
  } else {
    row.AddNull("off_chain_moved");
  }
  if (ours && method == "damped_least_squares" && mode == "pose") {
    row.Add("goal_success", rate >= kGoalSuccessPercent).Add("goal_cpu", cpu_mean <= kGoalCpuUs);
  } else {
    row.AddNull("goal_success").AddNull("goal_cpu");
  }
  row.Print(opt.json);
}

void PrintUnsupported(const Problem& p, const std::string& method, const std::string& protocol,
                      const std::string& mode, const absl::Status& status, const Options& opt) {
  Row()
      .Add("bench", "protocol")
      .Add("chain", p.spec.name)
      .Add("method", method)
      .Add("protocol", protocol)
      .Add("mode", mode)
      .Add("dof", p.dof())
      .Add("error", std::string(status.message()))
      .Print(opt.json);
}

// One of our methods on `samples` samples of p.
void RunOurs(const Problem& p, kin::IkMethod method, TargetKind kind, bool chain_api, int samples,
             const Options& opt) {
  const kin::Model& model = *p.model;
  kin::IkWorkspace ws(model);
  kin::Workspace check(model);
  const std::string method_name = kin::IkMethodName(method);
  const std::string protocol = chain_api ? "chain" : "world";
  const std::string mode = ModeName(kind, opt.free_axis);
  kin::IkRequest request;
  request.method = method;
  request.seed = p.mid;
  request.position_tolerance = kTolerance;
  request.orientation_tolerance = kTolerance;
  if (chain_api) {
    request.base = p.spec.base;
    request.tips = {p.spec.tip};
  } else {
    request.locked_joints = p.locked;
  }
  request.targets.resize(1);
  kin::IkTarget& target = request.targets[0];
  target.frame = p.spec.tip;
  const int free = kind == TargetKind::kPoseFreeAxis ? opt.free_axis - 'x' : -1;
  if (free >= 0) {
    kin::AxisBounds bounds;
    bounds.lower[free] = -std::numeric_limits<double>::infinity();
    bounds.upper[free] = std::numeric_limits<double>::infinity();
    target.orientation_bounds = bounds;
  }
  Stats stats;
  for (int i = 0; i < samples; ++i) {
    const kin::Pose& goal = chain_api ? p.base_T_tip[i] : p.world_T_tip[i];
    target.position = goal.translation;
    if (kind == TargetKind::kPosition) {
      target.orientation.reset();
    } else {
      target.orientation = Eigen::Quaterniond(goal.rotation).normalized();
    }
    request.random_seed = opt.seed + i;
    const double c0 = ThreadCpuUs();
    const auto t0 = std::chrono::steady_clock::now();
    ApplyBudget(opt, request);
    absl::StatusOr<kin::IkResult> r = kin::SolveIk(model, ws, request);
    const auto t1 = std::chrono::steady_clock::now();
    stats.cpu_us.push_back(ThreadCpuUs() - c0);
    if (!r.ok()) {
      PrintUnsupported(p, method_name, protocol, mode, r.status(), opt);
      return;
    }
    bool ok = r->converged;
    if (ok) {
      absl::StatusOr<kin::Pose> got = kin::ComputeFramePose(
          model, check, r->q, kin::FrameIndex(p.tip), kin::FrameIndex(p.base));
      const kin::Pose& want = p.base_T_tip[i];
      ok = got.ok() && PositionDeviation(*got, want) <= kTolerance && WithinChainLimits(p, r->q);
      if (ok && kind == TargetKind::kPose) ok = RotationDeviation(*got, want) <= kTolerance;
      if (ok && free >= 0) ok = AxisDeviation(*got, want, free) <= kTolerance;
    }
    if (OffChainMotion(p, r->q, p.mid) > 0.0) {
      ++stats.off_chain_moved;
      ok = false;
    }
    stats.iterations += r->iterations;
    stats.restarts += r->restarts;
    const double us = std::chrono::duration<double, std::micro>(t1 - t0).count();
    if (!ok && std::getenv("KIN_IKBENCH_VERBOSE") != nullptr) {
      std::fprintf(stderr,
                   "fail %s %s %s %s #%d: converged %d stop %s pos %.3g rot %.3g it %d rs %d "
                   "wall %.0f us\n",
                   p.spec.name.c_str(), method_name.c_str(), protocol.c_str(), mode.c_str(), i,
                   r->converged, kin::StopReasonName(r->stop_reason), r->position_error,
                   r->orientation_error, r->iterations, r->restarts, us);
    }
    stats.wall_us.push_back(us);
    stats.ok.push_back(ok);
  }
  PrintStats(p, method_name, protocol, mode, stats, /*ours=*/true, opt);
}

void RunKdl(const Problem& p, bool lma, bool restarts, int samples, const Options& opt) {
  if (!p.has_kdl) return;
  const unsigned nj = p.kdl_chain.getNrOfJoints();
  KDL::ChainFkSolverPos_recursive fk(p.kdl_chain);
  KDL::ChainIkSolverVel_pinv vel(p.kdl_chain);
  KDL::ChainIkSolverPos_NR_JL nr(p.kdl_chain, p.kdl_min, p.kdl_max, fk, vel, 100, kTolerance);
  Eigen::Matrix<double, 6, 1> weights = Eigen::Matrix<double, 6, 1>::Ones();
  KDL::ChainIkSolverPos_LMA lm(p.kdl_chain, weights, kTolerance, 500, 1e-15);
  KDL::JntArray seed(nj), q_out(nj), q_init(nj);
  ToKdlJoints(p, p.mid, seed);
  kin::Rng rng(opt.seed);
  const auto budget = std::chrono::microseconds(BudgetUs(opt));
  Stats stats;
  for (int i = 0; i < samples; ++i) {
    const KDL::Frame goal = ToKdl(p.base_T_tip[i]);
    const double c0 = ThreadCpuUs();
    const auto t0 = std::chrono::steady_clock::now();
    q_init = seed;
    bool ok = false;
    int attempts = 0;
    while (true) {
      ++attempts;
      const int rc = lma ? lm.CartToJnt(q_init, goal, q_out) : nr.CartToJnt(q_init, goal, q_out);
      if (rc >= 0) {
        if (lma) WrapIntoLimits(p, q_out);
        KDL::Frame got;
        fk.JntToCart(q_out, got);
        if (KdlWithinLimits(p, q_out) && KdlFrameMatches(got, goal)) {
          ok = true;
          break;
        }
      }
      if (!restarts || std::chrono::steady_clock::now() - t0 >= budget) break;
      for (unsigned k = 0; k < nj; ++k) q_init(k) = rng.Uniform(p.kdl_min(k), p.kdl_max(k));
    }
    const auto t1 = std::chrono::steady_clock::now();
    stats.cpu_us.push_back(ThreadCpuUs() - c0);
    stats.wall_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    stats.ok.push_back(ok);
    stats.restarts += attempts - 1;
  }
  const std::string name = std::string(lma ? "kdl_lma" : "kdl_nr_jl") + (restarts ? "_rr" : "");
  PrintStats(p, name, "kdl_chain", "pose", stats, /*ours=*/false, opt);
}

bool Wants(const Options& opt, const std::string& method) {
  return opt.methods.empty() ||
         std::find(opt.methods.begin(), opt.methods.end(), method) != opt.methods.end();
}

// Our method in the protocols asked for.
void RunOursBoth(const Problem& p, kin::IkMethod method, TargetKind kind, int samples,
                 const Options& opt) {
  if (opt.protocol != "world") RunOurs(p, method, kind, /*chain_api=*/true, samples, opt);
  if (opt.protocol != "chain") RunOurs(p, method, kind, /*chain_api=*/false, samples, opt);
}

void RunChain(const Problem& p, const Options& opt) {
  if (p.spec.urdf.empty() && p.spec.sample.empty()) {
    // The lecture's planar arm: position targets only.
    for (kin::IkMethod m : {kin::IkMethod::kAnalytic2Link, kin::IkMethod::kDampedLeastSquares}) {
      if (Wants(opt, kin::IkMethodName(m)))
        RunOursBoth(p, m, TargetKind::kPosition, opt.samples, opt);
    }
    return;
  }
  for (kin::IkMethod m : {kin::IkMethod::kDampedLeastSquares, kin::IkMethod::kPseudoinverse}) {
    if (!Wants(opt, kin::IkMethodName(m))) continue;
    RunOursBoth(p, m, TargetKind::kPose, opt.samples, opt);
    if (opt.free_axis != 0) RunOursBoth(p, m, TargetKind::kPoseFreeAxis, opt.samples, opt);
  }
  // The closed form (every solution; q is the one nearest the seed) only when asked by name: a
  // chain without one gives a row with the error. --mode analytic has its full benchmark.
  if (std::find(opt.methods.begin(), opt.methods.end(), "analytic") != opt.methods.end()) {
    RunOursBoth(p, kin::IkMethod::kAnalytic, TargetKind::kPose, opt.samples, opt);
  }
  for (kin::IkMethod m :
       {kin::IkMethod::kJacobianTranspose, kin::IkMethod::kCcd, kin::IkMethod::kFabrik}) {
    if (!Wants(opt, kin::IkMethodName(m))) continue;
    RunOursBoth(p, m, TargetKind::kPose, opt.slow_samples, opt);
    if (opt.free_axis != 0) RunOursBoth(p, m, TargetKind::kPoseFreeAxis, opt.slow_samples, opt);
    RunOursBoth(p, m, TargetKind::kPosition, opt.slow_samples, opt);
  }
  if (Wants(opt, "damped_least_squares")) {
    RunOursBoth(p, kin::IkMethod::kDampedLeastSquares, TargetKind::kPosition, opt.samples, opt);
  }
  if (Wants(opt, "kdl_nr_jl")) RunKdl(p, false, false, opt.samples, opt);
  if (Wants(opt, "kdl_nr_jl_rr")) RunKdl(p, false, true, opt.samples, opt);
  if (Wants(opt, "kdl_lma")) RunKdl(p, true, false, opt.samples, opt);
  if (Wants(opt, "kdl_lma_rr")) RunKdl(p, true, true, opt.samples, opt);
}

}  // namespace

int RunProtocol(const Options& opt) {
  std::vector<ChainSpec> chains;
  if (absl::Status s = CommandLineChains(opt, &chains); !s.ok()) {
    std::fprintf(stderr, "%s\n", std::string(s.message()).c_str());
    return 2;
  }
  const bool shared = chains.empty();
  if (shared) chains = SharedChains(opt.models);
  int failures = 0;
  for (const ChainSpec& spec : chains) {
    if (!opt.chain.empty() && opt.chain != spec.name) continue;
    Problem p;
    const int n = std::max(opt.samples, opt.slow_samples);
    if (absl::Status s = BuildProblem(spec, n, opt.seed, &p); !s.ok()) {
      std::fprintf(stderr, "%s %s: %s\n", shared ? "skipping" : "error in chain", spec.name.c_str(),
                   std::string(s.message()).c_str());
      ++failures;
      continue;
    }
    RunChain(p, opt);
  }
  // The shared chains are skipped when the models are absent (the smoke test's case); a chain
  // the user named must build.
  return shared || failures == 0 ? 0 : 1;
}

}  // namespace kin_bench
