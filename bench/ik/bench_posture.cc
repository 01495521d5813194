// SPDX-License-Identifier: Apache-2.0
// File: bench/ik/bench_posture.cc
//
// Mode "posture": null-space posture on redundant arms (by default the shared 7-DOF chains
// panda, iiwa14, talos_arm; or the chains of --urdf / --chains). The targets, seed and checks
// of the protocol (FK of random configurations in the base frame, seed = mid-range, verified by
// FK within 1e-5 and the limits), solved through the chain API:
//   ours           damped_least_squares, no objective
//   ours_posture   the same with objectives.posture_weight (--posture_weight, default 1) and
//                  objectives.posture = the rest posture
// The rest posture is the mid-range configuration (also the seed). Peers on the same targets,
// KDL's ChainIkSolverPos_NR_JL (maxiter 100, eps 1e-5) around three velocity solvers:
//   kdl_nr_jl       ChainIkSolverVel_pinv (no posture)
//   kdl_nr_jl_nso   ChainIkSolverVel_pinv_nso (Liegeois' null-space descent towards opt_pos =
//                   the rest posture, unit weights, alpha 0.25, KDL's default)
//   kdl_nr_jl_wdls  ChainIkSolverVel_wdls (damped least squares, lambda 0.01, identity weights;
//                   no posture)
// single shot, and "_rr" with random restarts until the budget.
//
// Per row: the primary success rate, the distance to the rest posture |q - rest| (Euclidean
// over the chain's joints, rad) over the successes, and, for a like-for-like comparison, the
// mean distance of ours and ours_posture on the targets this row solved. ours_posture also
// counts the samples where it ended farther from the rest posture than ours (it starts from the
// same converged configuration, so a descent should never do that).

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_nr_jl.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>
#include <kdl/chainiksolvervel_pinv_nso.hpp>
#include <kdl/chainiksolvervel_wdls.hpp>

#include "absl/time/clock.h"
#include "bench/ik/bench_common.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/workspace.h"

namespace kin_bench {
namespace {

// One solver's answers on every sample.
struct Run {
  std::string method;
  double posture_weight = 0.0;
  std::vector<char> ok;
  std::vector<double> distance;   // |q - rest|, rad (successes only meaningful)
  std::vector<double> deviation;  // max_j |q_j - rest_j|, rad
  std::vector<double> cpu_us, wall_us;
  double objective_iterations = 0.0;
  double restarts = 0.0;
};

void Record(const Problem& p, const Eigen::VectorXd& q, const Eigen::VectorXd& rest, bool ok,
            double cpu_us, double wall_us, Run& run) {
  run.ok.push_back(ok);
  run.distance.push_back(ChainDistance(p, q, rest));
  run.deviation.push_back(ChainMaxDifference(p, q, rest));
  run.cpu_us.push_back(cpu_us);
  run.wall_us.push_back(wall_us);
}

Run RunOurs(const Problem& p, double posture_weight, const Options& opt) {
  const kin::Model& model = *p.model;
  kin::IkWorkspace ws(model);
  kin::Workspace check(model);
  Run run;
  run.method = posture_weight > 0.0 ? "ours_posture" : "ours";
  run.posture_weight = posture_weight;
  kin::IkRequest request;
  request.seed = p.mid;
  request.base = p.spec.base;
  request.tips = {p.spec.tip};
  request.position_tolerance = kTolerance;
  request.orientation_tolerance = kTolerance;
  request.objectives.posture_weight = posture_weight;
  request.objectives.posture = p.mid;
  request.targets.resize(1);
  request.targets[0].frame = p.spec.tip;
  for (int i = 0; i < opt.samples; ++i) {
    const kin::Pose& goal = p.base_T_tip[i];
    request.targets[0].position = goal.translation;
    request.targets[0].orientation = Eigen::Quaterniond(goal.rotation).normalized();
    request.random_seed = opt.seed + i;
    const double c0 = ThreadCpuUs();
    const auto t0 = std::chrono::steady_clock::now();
    ApplyBudget(opt, request);
    absl::StatusOr<kin::IkResult> r = kin::SolveIk(model, ws, request);
    const auto t1 = std::chrono::steady_clock::now();
    const double cpu = ThreadCpuUs() - c0;
    if (!r.ok()) {
      std::fprintf(stderr, "%s %s: %s\n", p.spec.name.c_str(), run.method.c_str(),
                   std::string(r.status().message()).c_str());
      return run;
    }
    bool ok = r->converged;
    if (ok) {
      absl::StatusOr<kin::Pose> got = kin::ComputeFramePose(
          model, check, r->q, kin::FrameIndex(p.tip), kin::FrameIndex(p.base));
      ok = got.ok() && PositionDeviation(*got, goal) <= kTolerance &&
           RotationDeviation(*got, goal) <= kTolerance && WithinChainLimits(p, r->q);
    }
    run.objective_iterations += r->objective_iterations;
    run.restarts += r->restarts;
    Record(p, r->q, p.mid, ok, cpu, std::chrono::duration<double, std::micro>(t1 - t0).count(),
           run);
  }
  return run;
}

enum class KdlVel { kPinv, kPinvNso, kWdls };

// Damping of ChainIkSolverVel_wdls (its default, 0, makes it the plain pseudo-inverse).
constexpr double kWdlsLambda = 0.01;

Run RunKdl(const Problem& p, KdlVel kind, bool restarts, const Options& opt) {
  Run run;
  const char* names[] = {"kdl_nr_jl", "kdl_nr_jl_nso", "kdl_nr_jl_wdls"};
  run.method = std::string(names[static_cast<int>(kind)]) + (restarts ? "_rr" : "");
  const unsigned nj = p.kdl_chain.getNrOfJoints();
  KDL::JntArray rest(nj), weights(nj), seed(nj), q_init(nj), q_out(nj);
  ToKdlJoints(p, p.mid, rest);
  seed = rest;
  for (unsigned k = 0; k < nj; ++k) weights(k) = 1.0;
  KDL::ChainFkSolverPos_recursive fk(p.kdl_chain);
  KDL::ChainIkSolverVel_pinv pinv(p.kdl_chain);
  KDL::ChainIkSolverVel_pinv_nso nso(p.kdl_chain, rest, weights);
  KDL::ChainIkSolverVel_wdls wdls(p.kdl_chain);
  wdls.setLambda(kWdlsLambda);
  KDL::ChainIkSolverVel* vel = kind == KdlVel::kPinv ? static_cast<KDL::ChainIkSolverVel*>(&pinv)
                               : kind == KdlVel::kPinvNso
                                   ? static_cast<KDL::ChainIkSolverVel*>(&nso)
                                   : static_cast<KDL::ChainIkSolverVel*>(&wdls);
  KDL::ChainIkSolverPos_NR_JL nr(p.kdl_chain, p.kdl_min, p.kdl_max, fk, *vel, 100, kTolerance);
  kin::Rng rng(opt.seed);
  const auto budget = std::chrono::microseconds(BudgetUs(opt));
  Eigen::VectorXd q = p.mid;
  for (int i = 0; i < opt.samples; ++i) {
    const KDL::Frame goal = ToKdl(p.base_T_tip[i]);
    const double c0 = ThreadCpuUs();
    const auto t0 = std::chrono::steady_clock::now();
    q_init = seed;
    bool ok = false;
    int attempts = 0;
    while (true) {
      ++attempts;
      if (nr.CartToJnt(q_init, goal, q_out) >= 0) {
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
    const double cpu = ThreadCpuUs() - c0;
    run.restarts += attempts - 1;
    FromKdl(p, q_out, q);
    Record(p, q, p.mid, ok, cpu, std::chrono::duration<double, std::micro>(t1 - t0).count(), run);
  }
  return run;
}

// Mean of `values` over the samples where every mask in `masks` holds.
double MaskedMean(const std::vector<double>& values, std::initializer_list<const Run*> masks) {
  double sum = 0.0;
  int n = 0;
  for (size_t i = 0; i < values.size(); ++i) {
    bool all = true;
    for (const Run* m : masks) all = all && i < m->ok.size() && m->ok[i];
    if (!all) continue;
    sum += values[i];
    ++n;
  }
  return n ? sum / n : std::nan("");
}

void Print(const Problem& p, const Run& run, const Run& ours, const Run& ours_posture,
           const Options& opt) {
  const int n = static_cast<int>(run.ok.size());
  int successes = 0;
  for (char c : run.ok) successes += c;
  Row row;
  row.Add("bench", "posture")
      .Add("chain", p.spec.name)
      .Add("method", run.method)
      .Add("dof", p.dof())
      .Add("posture_weight", run.posture_weight, 2)
      .Add("samples", n)
      .Add("success_rate", n ? 100.0 * successes / n : 0.0, 3)
      .Add("dist_mean", MaskedMean(run.distance, {&run}), 3);
  std::vector<double> ok_distance;
  for (int i = 0; i < n; ++i) {
    if (run.ok[i]) ok_distance.push_back(run.distance[i]);
  }
  row.Add("dist_median", Median(ok_distance), 3)
      .Add("maxdev_mean", MaskedMean(run.deviation, {&run}), 3)
      .Add("ours_dist_same", MaskedMean(ours.distance, {&run, &ours}), 3)
      .Add("ours_posture_dist_same", MaskedMean(ours_posture.distance, {&run, &ours_posture}), 3)
      .Add("cpu_mean_all_us", Mean(run.cpu_us), 1)
      .Add("cpu_max_us", Max(run.cpu_us), 0)
      .Add("mean_all_us", Mean(run.wall_us), 1)
      .Add("wall_max_us", Max(run.wall_us), 0)
      .Add("mean_restarts", n ? run.restarts / n : 0.0, 3)
      .Add("mean_objective_iterations", n ? run.objective_iterations / n : 0.0, 1);
  if (&run == &ours_posture) {
    int worse = 0;
    for (int i = 0; i < n; ++i) {
      worse += run.ok[i] && ours.ok[i] && run.distance[i] > ours.distance[i] + 1e-9;
    }
    row.Add("farther_than_ours", worse);
  } else {
    row.AddNull("farther_than_ours");
  }
  row.Print(opt.json);
}

}  // namespace

int RunPosture(const Options& opt) {
  std::vector<ChainSpec> chains;
  if (absl::Status s = CommandLineChains(opt, &chains); !s.ok()) {
    std::fprintf(stderr, "%s\n", std::string(s.message()).c_str());
    return 2;
  }
  const bool shared = chains.empty();
  if (shared) {
    for (const ChainSpec& c : SharedChains(opt.models)) {
      if (c.name == "panda" || c.name == "iiwa14" || c.name == "talos_arm") chains.push_back(c);
    }
  }
  int failures = 0;
  for (const ChainSpec& spec : chains) {
    if (!opt.chain.empty() && opt.chain != spec.name) continue;
    Problem p;
    if (absl::Status s = BuildProblem(spec, opt.samples, opt.seed, &p); !s.ok()) {
      std::fprintf(stderr, "%s %s: %s\n", shared ? "skipping" : "error in chain", spec.name.c_str(),
                   std::string(s.message()).c_str());
      ++failures;
      continue;
    }
    std::vector<Run> runs;
    runs.push_back(RunOurs(p, 0.0, opt));
    runs.push_back(RunOurs(p, opt.posture_weight, opt));
    if (p.has_kdl) {
      for (bool restarts : {false, true}) {
        runs.push_back(RunKdl(p, KdlVel::kPinv, restarts, opt));
        runs.push_back(RunKdl(p, KdlVel::kPinvNso, restarts, opt));
      }
      runs.push_back(RunKdl(p, KdlVel::kWdls, false, opt));
    }
    for (const Run& run : runs) Print(p, run, runs[0], runs[1], opt);
  }
  return shared || failures == 0 ? 0 : 1;
}

}  // namespace kin_bench
