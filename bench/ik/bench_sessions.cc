// SPDX-License-Identifier: Apache-2.0
// File: bench/ik/bench_sessions.cc
//
// Mode "sessions": what an IK session does, through the library. On each chain (by default the
// shared 7-DOF arms panda, iiwa14 and talos_arm), a smooth joint-space path of --steps steps,
//   q_j(k) = mid_j + 0.8 * half_range_j * sin(2 pi k / P_j + 1.3 j),  P_j = 1000 (1 + 0.29 j)
// (unbounded joints: half range pi), gives its FK poses (tip in the base frame) as consecutive
// full-pose targets. Step 0 is seeded with the path's first configuration, every later step
// with the previous answer (converged or not, as a session does), continuity NEAREST_TO_SEED
// unless said otherwise, the chain API, a --budget_ms budget per step. Variants (peers in the
// same run, on the same path):
//   restarts4              max_restarts 4, no continuity radius: the session before issue 13
//                          (every step spends all its restarts, the nearest answer is kept)
//   radius0.5              + continuity_radius 0.5 (stop at the first answer within 0.5 rad)
//   radius0.5+step0.5      + max_joint_step 0.5 (refuse answers farther than 0.5 rad)
//   first_solution         continuity FIRST_SOLUTION, default restarts (a plain solve)
//   ...+centering          radius0.5 (and radius0.5+step0.5) with
//                          objectives.limit_centering_weight 1: does keeping the arm away from
//                          its limits (where the tracked branch ends) avoid the jumps?
// Per variant: steps converged (verified by FK within 1e-5 and the limits), joint jumps (the
// largest per-joint change between consecutive answers) above 0.5 rad per 1000 steps, the
// largest jump, steps whose answer is more than 0.5 rad from the path (drift along the arm's
// self-motion, not a jump), the longest run of consecutive steps not converged and their mean
// position error, time per step, and max_joint_step_violations: answers farther from their seed
// than the request's max_joint_step (the library promises none).

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "absl/time/clock.h"
#include "bench/ik/bench_common.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/workspace.h"

namespace kin_bench {
namespace {

constexpr double kJump = 0.5;  // rad: a branch jump

struct Variant {
  std::string name;
  kin::Continuity continuity = kin::Continuity::kNearestToSeed;
  int max_restarts = 4;
  double continuity_radius = 0.0;
  double max_joint_step = 0.0;
  double limit_centering_weight = 0.0;  // IkObjectives::limit_centering_weight
};

// The path's configurations and the tip's pose at each, in the base frame.
void MakePath(const Problem& p, int steps, std::vector<Eigen::VectorXd>* path,
              std::vector<kin::Pose>* targets) {
  const kin::Model& model = *p.model;
  kin::Workspace ws(model);
  for (int k = 0; k < steps; ++k) {
    Eigen::VectorXd q = p.mid;
    for (int j = 0; j < p.dof(); ++j) {
      const int f = p.chain_frames[j];
      const int v = model.idx_v[f];
      const double lo = std::isfinite(model.lower[v]) ? model.lower[v] : -kin::kPi;
      const double hi = std::isfinite(model.upper[v]) ? model.upper[v] : kin::kPi;
      const double period = 1000.0 * (1.0 + 0.29 * j);
      q[model.idx_q[f]] =
          0.5 * (lo + hi) + 0.8 * 0.5 * (hi - lo) * std::sin(2.0 * kin::kPi * k / period + 1.3 * j);
    }
    path->push_back(q);
    targets->push_back(
        *kin::ComputeFramePose(model, ws, q, kin::FrameIndex(p.tip), kin::FrameIndex(p.base)));
  }
}

void RunVariant(const Problem& p, const std::vector<Eigen::VectorXd>& path,
                const std::vector<kin::Pose>& targets, const Variant& v, const Options& opt) {
  const kin::Model& model = *p.model;
  kin::IkWorkspace ws(model);
  kin::Workspace check(model);
  kin::IkRequest request;
  request.base = p.spec.base;
  request.tips = {p.spec.tip};
  request.position_tolerance = kTolerance;
  request.orientation_tolerance = kTolerance;
  request.continuity = v.continuity;
  request.max_restarts = v.max_restarts;
  request.continuity_radius = v.continuity_radius;
  request.max_joint_step = v.max_joint_step;
  request.objectives.limit_centering_weight = v.limit_centering_weight;
  request.targets.resize(1);
  request.targets[0].frame = p.spec.tip;
  Eigen::VectorXd previous = path[0];
  std::vector<double> cpu, wall;
  int converged = 0, jumps = 0, off_path = 0, exceeded = 0, run = 0, longest_run = 0;
  int bound_violations = 0;  // answers farther from their seed than max_joint_step
  double largest_jump = 0.0, restarts = 0.0, iterations = 0.0;
  std::vector<double> missed_error;  // position error (m) of the steps not converged
  const int steps = static_cast<int>(path.size());
  for (int k = 0; k < steps; ++k) {
    const kin::Pose& goal = targets[k];
    request.seed = previous;
    request.targets[0].position = goal.translation;
    request.targets[0].orientation = Eigen::Quaterniond(goal.rotation).normalized();
    request.random_seed = opt.seed + k;
    const double c0 = ThreadCpuUs();
    const auto t0 = std::chrono::steady_clock::now();
    ApplyBudget(opt, request);
    absl::StatusOr<kin::IkResult> r = kin::SolveIk(model, ws, request);
    const auto t1 = std::chrono::steady_clock::now();
    cpu.push_back(ThreadCpuUs() - c0);
    wall.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    if (!r.ok()) {
      std::fprintf(stderr, "%s %s: %s\n", p.spec.name.c_str(), v.name.c_str(),
                   std::string(r.status().message()).c_str());
      return;
    }
    bool ok = r->converged;
    if (ok) {
      const kin::Pose got = *kin::ComputeFramePose(model, check, r->q, kin::FrameIndex(p.tip),
                                                   kin::FrameIndex(p.base));
      ok = PositionDeviation(got, goal) <= kTolerance &&
           RotationDeviation(got, goal) <= kTolerance && WithinChainLimits(p, r->q);
    }
    converged += ok;
    if (!ok) missed_error.push_back(r->position_error);
    run = ok ? 0 : run + 1;
    longest_run = std::max(longest_run, run);
    exceeded += r->joint_step_exceeded;
    const double jump = ChainMaxDifference(p, r->q, previous);
    if (!ok && std::getenv("KIN_IKBENCH_VERBOSE") != nullptr) {
      std::fprintf(stderr,
                   "miss %s %s step %d: stop %s pos %.3g rot %.3g step %.3g exceeded %d it %d "
                   "rs %d\n",
                   p.spec.name.c_str(), v.name.c_str(), k, kin::StopReasonName(r->stop_reason),
                   r->position_error, r->orientation_error, jump, r->joint_step_exceeded,
                   r->iterations, r->restarts);
    }
    largest_jump = std::max(largest_jump, jump);
    if (v.max_joint_step > 0.0 && jump > v.max_joint_step + 1e-9) {
      ++bound_violations;
      if (std::getenv("KIN_IKBENCH_VERBOSE") != nullptr) {
        std::fprintf(stderr,
                     "max_joint_step violated %s %s step %d: jump %.6g converged %d reported "
                     "max_joint_step %.6g objective_iterations %d\n",
                     p.spec.name.c_str(), v.name.c_str(), k, jump, r->converged, r->max_joint_step,
                     r->objective_iterations);
        const Eigen::Quaterniond o = *request.targets[0].orientation;
        std::fprintf(stderr, "  seed");
        for (int i = 0; i < previous.size(); ++i) std::fprintf(stderr, " %.17g", previous[i]);
        std::fprintf(
            stderr,
            "\n  target position %.17g %.17g %.17g orientation wxyz %.17g %.17g %.17g %.17g\n",
            goal.translation.x(), goal.translation.y(), goal.translation.z(), o.w(), o.x(), o.y(),
            o.z());
      }
    }
    jumps += k > 0 && jump > kJump;
    off_path += ChainMaxDifference(p, r->q, path[k]) > kJump;
    restarts += r->restarts;
    iterations += r->iterations;
    previous = r->q;
  }
  double path_step = 0.0;
  for (int k = 1; k < steps; ++k) {
    path_step = std::max(path_step, ChainMaxDifference(p, path[k], path[k - 1]));
  }
  Row()
      .Add("bench", "sessions")
      .Add("chain", p.spec.name)
      .Add("variant", v.name)
      .Add("max_restarts", v.max_restarts)
      .Add("continuity_radius", v.continuity_radius, 2)
      .Add("max_joint_step", v.max_joint_step, 2)
      .Add("steps", steps)
      .Add("converged_rate", 100.0 * converged / steps, 3)
      .Add("jumps", jumps)
      .Add("jumps_per_1000", 1000.0 * jumps / (steps - 1), 2)
      .Add("max_jump_rad", largest_jump, 3)
      .Add("off_path_rate", 100.0 * off_path / steps, 2)
      .Add("step_exceeded", exceeded)
      .Add("max_joint_step_violations", bound_violations)
      .Add("longest_failure_run", longest_run)
      .Add("missed_pos_err_mean_m", Mean(missed_error), 4)
      .Add("cpu_mean_us", Mean(cpu), 1)
      .Add("cpu_median_us", Median(cpu), 1)
      .Add("cpu_max_us", Max(cpu), 0)
      .Add("wall_mean_us", Mean(wall), 1)
      .Add("wall_max_us", Max(wall), 0)
      .Add("mean_restarts", restarts / steps, 3)
      .Add("mean_iterations", iterations / steps, 1)
      .Add("path_step_max_rad", path_step, 4)
      .Print(opt.json);
}

}  // namespace

int RunSessions(const Options& opt) {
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
  const Variant variants[] = {
      {"restarts4", kin::Continuity::kNearestToSeed, 4, 0.0, 0.0},
      {"radius0.5", kin::Continuity::kNearestToSeed, 4, 0.5, 0.0},
      {"radius0.5+step0.5", kin::Continuity::kNearestToSeed, 4, 0.5, 0.5},
      {"first_solution", kin::Continuity::kFirstSolution, kin::IkRequest().max_restarts, 0.0, 0.0},
      {"radius0.5+centering", kin::Continuity::kNearestToSeed, 4, 0.5, 0.0, 1.0},
      {"radius0.5+step0.5+centering", kin::Continuity::kNearestToSeed, 4, 0.5, 0.5, 1.0},
  };
  int failures = 0;
  for (const ChainSpec& spec : chains) {
    if (!opt.chain.empty() && opt.chain != spec.name) continue;
    Problem p;
    if (absl::Status s = BuildProblem(spec, 0, opt.seed, &p); !s.ok()) {
      std::fprintf(stderr, "%s %s: %s\n", shared ? "skipping" : "error in chain", spec.name.c_str(),
                   std::string(s.message()).c_str());
      ++failures;
      continue;
    }
    std::vector<Eigen::VectorXd> path;
    std::vector<kin::Pose> targets;
    MakePath(p, opt.steps, &path, &targets);
    for (const Variant& v : variants) RunVariant(p, path, targets, v, opt);
  }
  return shared || failures == 0 ? 0 : 1;
}

}  // namespace kin_bench
