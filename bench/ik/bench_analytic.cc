// SPDX-License-Identifier: Apache-2.0
// File: bench/ik/bench_analytic.cc
//
// Mode "analytic": the closed form (IkMethod::kAnalytic, every solution) at a tight tolerance
// (--tolerance, default 1e-10 m and rad per component), next to our iterative solver and
// Orocos KDL in the same run. Chains: the DH samples ur5_dh, puma560_dh, iiwa14_dh and the
// shared chains of docs/ik.md (or the chains of --urdf / --chains). Per chain, rows ("variant"):
//
//   describe        DescribeChain's class (geometry, reversed, max_solutions, redundancy joint)
//                   or the reason no closed form applies, and the largest deviation between our
//                   FK and KDL's FK on the sampled configurations. A chain without a closed form
//                   gets this row only (plus what SolveIk kAnalytic answers on its first target).
//   analytic        6 DOF: N configurations uniform within the limits, target = our FK
//   (base_T_tip),
//                   seed = another random configuration. Per target: at least one solution
//                   ("has_solution"), every returned solution re-verified here by our FK and by
//                   KDL's FK within the tolerance and within the limits ("all_verified",
//                   independent of the solver's own error report), the generating configuration
//                   among them (every joint within 1e-6 modulo 2 pi: "generating_found"); success
//                   = all three. Solutions per target (returned and distinct: differ by > 1e-6 on
//                   some joint modulo 2 pi), whether the first is the nearest to the seed, CPU µs
//                   per solve (mean of a separate timing pass without the checks, and the
//                   per-solve median / p99 / max, less the CPU clock's own cost, about 1 µs per
//                   reading on this machine, measured once: "clock_overhead_us").
//   analytic_7dof   7 DOF with redundancy_samples values of the redundancy joint (which joint, and
//                   the class of the six left, depend on the seed: "redundancy_classes" counts
//                   them over the samples): solutions per
//                   target, coverage of the self-motion (the fraction of sampled values that gave
//                   at least one verified solution, counted as distinct values of that joint
//                   among the verified solutions), the distance from the generating
//                   configuration to the nearest solution (Euclidean and largest joint, median,
//                   p90) and the rate at which that nearest one lies within one sample spacing
//                   of the redundancy joint on every joint.
//   numeric_count   6 DOF: the numeric solver (damped_least_squares, closed_form = false) solving
//                   the same target again and again from random seeds within a CPU budget per
//                   target: first the analytic method's mean time, then --numeric_budget_us
//                   (default 1000); the distinct verified solutions it found, how many of them
//                   the closed form did not return (farther than 1e-6 from all its solutions:
//                   "not_in_analytic") and how many of those are farther than 1e-3 ("missed_by_
//                   analytic", must be 0: a miss of the closed form; the others are the same
//                   solution twice near a singularity, where configurations ~1e-6 apart reach the
//                   pose within 1e-10). A solve that ends past the budget does not count; the
//                   checks are not charged.
//   default         our default request (damped_least_squares, closed_form = true) and the same
//                   with closed_form = false: success at the tolerance (converged, verified by
//                   FK, within the limits), the share answered by the closed form, CPU µs.
//   kdl_*           ChainIkSolverPos_LMA (eps = tolerance^2: LMA compares eps with the squared
//                   error) and _NR_JL (eps = the tolerance, per twist component), from the same
//                   random seeds, single shot, and "_rr" with random restarts within --budget_ms
//                   on --slow_samples targets: success (KDL's FK and ours within the tolerance,
//                   within the limits, whatever KDL's return code: LMA may stop on its joint
//                   increment test at a pose that is within the tolerance), CPU µs for one
//                   solution, and the median of the smallest deviation (largest position or
//                   rotation component) its answers reached. Every KDL frame is compared by our
//                   metric (RotationDeviation): KDL::diff reports a zero rotation below about
//                   1e-8 rad, so KDL's solvers, which iterate on it, cannot see a smaller
//                   orientation error.
//   failure         up to 5 failing samples per chain (the generating configuration, the seed, the
//                   target, what failed) so that they can be replayed; --verbose prints every one
//                   on stderr.
// Without ../shared/models the shared chains are skipped with a "skipped" row and a message.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/chainiksolverpos_nr_jl.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "bench/ik/bench_common.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/ik/analytic.h"
#include "kinematics/workspace.h"

namespace kin_bench {
namespace {

using Eigen::VectorXd;
using ::kin::kPi;

// Two configurations are the same solution when every joint agrees within this (rad, modulo
// 2 pi for revolute joints).
constexpr double kSameSolution = 1e-6;
// The goal of the issue: all solutions within 5 µs CPU on UR5.
constexpr double kGoalCpuUs = 5.0;
// A numeric solution farther than this (rad, largest joint, modulo 2 pi) from every closed-form
// solution is one the closed form missed; between kSameSolution and this, the two are the same
// solution seen twice near a singularity (both within 1e-10 of the pose, up to ~1e-6 apart).
constexpr double kMissed = 1e-3;
// Failure rows printed per chain.
constexpr int kFailureRows = 5;

// The cost of one reading of the thread's CPU clock (a system call, about 1 µs here), measured
// once (the median of back-to-back readings) and taken off every per-solve figure.
double ClockOverheadUs() {
  static const double overhead = [] {
    std::vector<double> d;
    for (int i = 0; i < 1001; ++i) {
      const double a = ThreadCpuUs();
      d.push_back(ThreadCpuUs() - a);
    }
    return Median(d);
  }();
  return overhead;
}

// CPU µs since the reading c0, less the clock's own cost (never negative).
double CpuSince(double c0) { return std::max(0.0, ThreadCpuUs() - c0 - ClockOverheadUs()); }

// Largest per-joint |a - b| over the chain's joints, revolute joints modulo 2 pi.
double ModDifference(const Problem& p, const VectorXd& a, const VectorXd& b) {
  const kin::Model& model = *p.model;
  double largest = 0.0;
  for (int f : p.chain_frames) {
    const int i = model.idx_q[f];
    double d = a[i] - b[i];
    if (model.joint_type[f] == kin::JointType::kRevolute) d = std::remainder(d, 2.0 * kPi);
    largest = std::max(largest, std::abs(d));
  }
  return largest;
}

// The smallest ModDifference between q and a member of `set` (infinity when empty).
double Nearest(const Problem& p, const std::vector<VectorXd>& set, const VectorXd& q) {
  double best = std::numeric_limits<double>::infinity();
  for (const VectorXd& s : set) best = std::min(best, ModDifference(p, s, q));
  return best;
}

bool Contains(const Problem& p, const std::vector<VectorXd>& set, const VectorXd& q) {
  for (const VectorXd& s : set) {
    if (ModDifference(p, s, q) <= kSameSolution) return true;
  }
  return false;
}

int CountDistinct(const Problem& p, const std::vector<VectorXd>& solutions) {
  std::vector<VectorXd> kept;
  for (const VectorXd& s : solutions) {
    if (!Contains(p, kept, s)) kept.push_back(s);
  }
  return static_cast<int>(kept.size());
}

// A configuration with the chain's joints uniform within their limits, the rest at mid-range.
VectorXd RandomChainConfiguration(const Problem& p, kin::Rng& rng) {
  VectorXd q = p.mid;
  for (int f : p.chain_frames) q[p.model->idx_q[f]] = SampleJoint(*p.model, f, rng.Uniform01());
  return q;
}

// The chain's joint values of q, base to tip (the other joints of a failure row's configurations
// are at mid-range).
VectorXd ChainJoints(const Problem& p, const VectorXd& q) {
  VectorXd v(p.dof());
  for (int k = 0; k < p.dof(); ++k) v[k] = q[p.model->idx_q[p.chain_frames[k]]];
  return v;
}

std::string Vec(const VectorXd& v) {
  std::string s = "[";
  for (int i = 0; i < v.size(); ++i) absl::StrAppendFormat(&s, "%s%.17g", i ? ", " : "", v[i]);
  return s + "]";
}

std::string Quat(const Eigen::Matrix3d& r) {
  const Eigen::Quaterniond q = Eigen::Quaterniond(r).normalized();
  return absl::StrFormat("[%.17g, %.17g, %.17g, %.17g]", q.w(), q.x(), q.y(), q.z());
}

// The FK checks of an answer, computed here: ours (ComputeFramePose base_T_tip) and KDL's.
class Checker {
 public:
  explicit Checker(const Problem& p)
      : p_(p), ws_(*p.model), kdl_fk_(p.kdl_chain), kq_(p.kdl_chain.getNrOfJoints()) {}

  struct Check {
    double position = 0.0;  // largest position component of the deviation, m
    double rotation = 0.0;  // largest component of log(R_target^T R), rad
    bool kdl = true;        // KDL's FK within the tolerance (true without a KDL chain)
    bool limits = true;     // within the chain's joint limits
    bool off_chain = true;  // no joint off the chain moved from `seed`
    bool Ok(double tol) const {
      return position <= tol && rotation <= tol && kdl && limits && off_chain;
    }
  };

  Check Run(const VectorXd& q, const VectorXd& seed, int sample, double tol) {
    Check c;
    absl::StatusOr<kin::Pose> got =
        kin::ComputeFramePose(*p_.model, ws_, q, kin::FrameIndex(p_.tip), kin::FrameIndex(p_.base));
    if (!got.ok()) {
      c.position = c.rotation = std::numeric_limits<double>::infinity();
    } else {
      c.position = PositionDeviation(*got, p_.base_T_tip[sample]);
      c.rotation = RotationDeviation(*got, p_.base_T_tip[sample]);
      if (!std::isfinite(c.position) || !std::isfinite(c.rotation)) {
        c.position = c.rotation = std::numeric_limits<double>::infinity();
      }
    }
    if (p_.has_kdl) {
      ToKdlJoints(p_, q, kq_);
      KDL::Frame frame;
      const kin::Pose& want = p_.base_T_tip[sample];
      c.kdl = kdl_fk_.JntToCart(kq_, frame) >= 0 &&
              PositionDeviation(FromKdlFrame(frame), want) <= tol &&
              RotationDeviation(FromKdlFrame(frame), want) <= tol;
    }
    c.limits = WithinChainLimits(p_, q);
    c.off_chain = OffChainMotion(p_, q, seed) == 0.0;
    return c;
  }

  // Largest deviation (m or rad, any component) between KDL's FK and ours on the samples;
  // NaN without a KDL chain.
  double KdlAgreement() {
    if (!p_.has_kdl) return std::numeric_limits<double>::quiet_NaN();
    double largest = 0.0;
    for (size_t i = 0; i < p_.samples.size(); ++i) {
      ToKdlJoints(p_, p_.samples[i], kq_);
      KDL::Frame frame;
      kdl_fk_.JntToCart(kq_, frame);
      const kin::Pose got = FromKdlFrame(frame);
      largest = std::max({largest, PositionDeviation(got, p_.base_T_tip[i]),
                          RotationDeviation(got, p_.base_T_tip[i])});
    }
    return largest;
  }

 private:
  const Problem& p_;
  kin::Workspace ws_;
  KDL::ChainFkSolverPos_recursive kdl_fk_;
  KDL::JntArray kq_;
};

// A chain request (base / tips, one full-pose target in the base frame) at the tolerance.
kin::IkRequest ChainRequest(const Problem& p, const Options& opt) {
  kin::IkRequest request;
  request.base = p.spec.base;
  request.tips = {p.spec.tip};
  request.position_tolerance = opt.tolerance;
  request.orientation_tolerance = opt.tolerance;
  request.targets.resize(1);
  request.targets[0].frame = p.spec.tip;
  return request;
}

void SetTarget(const kin::Pose& goal, kin::IkRequest& request) {
  request.targets[0].position = goal.translation;
  request.targets[0].orientation = Eigen::Quaterniond(goal.rotation).normalized();
}

Row Head(const Problem& p, const std::string& variant, const std::string& method) {
  Row row;
  row.Add("bench", "analytic")
      .Add("chain", p.spec.name)
      .Add("dof", p.dof())
      .Add("variant", variant)
      .Add("method", method);
  return row;
}

void AddCpu(const std::vector<double>& cpu_us, Row& row) {
  row.Add("cpu_median_us", Median(cpu_us), 2)
      .Add("cpu_p99_us", Percentile(cpu_us, 0.99), 2)
      .Add("cpu_max_us", Max(cpu_us), 0)
      .Add("clock_overhead_us", ClockOverheadUs(), 2);
}

double Rate(int count, int n) { return n ? 100.0 * count / n : 0.0; }

// The failing samples of one chain: the first kFailureRows become rows, --verbose prints all.
class Failures {
 public:
  Failures(const Problem& p, const Options& opt) : p_(p), opt_(opt) {}

  // `extra`: another configuration to show (the numeric solver's); `returned`: the closed
  // form's solutions.
  void Add(const std::string& variant, int sample, const std::string& what, const VectorXd& seed,
           int solutions, double position, double rotation, const VectorXd* extra = nullptr,
           const std::vector<VectorXd>* returned = nullptr) {
    ++count_;
    const kin::Pose& goal = p_.base_T_tip[sample];
    Row row = Head(p_, "failure", variant);
    row.Add("sample", sample)
        .Add("what", what)
        .Add("solutions", solutions)
        .Add("worst_position_m", position, 17)
        .Add("worst_rotation_rad", rotation, 17)
        .Add("q_generating", Vec(ChainJoints(p_, p_.samples[sample])))
        .Add("seed", Vec(ChainJoints(p_, seed)))
        .Add("target_position", Vec(goal.translation))
        .Add("target_orientation_wxyz", Quat(goal.rotation));
    if (extra != nullptr) row.Add("q_other", Vec(ChainJoints(p_, *extra)));
    std::string all;
    if (returned != nullptr) {
      for (const VectorXd& q : *returned) {
        absl::StrAppend(&all, all.empty() ? "" : "; ", Vec(ChainJoints(p_, q)));
      }
      row.Add("solutions_returned", all);
    }
    if (opt_.verbose) {
      std::fprintf(stderr,
                   "fail %s %s #%d: %s (%d solutions, worst %.3g m %.3g rad)\n  q_generating %s\n"
                   "  seed %s\n  target position %s orientation (w, x, y, z) %s\n",
                   p_.spec.name.c_str(), variant.c_str(), sample, what.c_str(), solutions, position,
                   rotation, Vec(ChainJoints(p_, p_.samples[sample])).c_str(),
                   Vec(ChainJoints(p_, seed)).c_str(), Vec(goal.translation).c_str(),
                   Quat(goal.rotation).c_str());
      if (extra != nullptr) {
        std::fprintf(stderr, "  q_other %s\n", Vec(ChainJoints(p_, *extra)).c_str());
      }
      if (returned != nullptr) std::fprintf(stderr, "  returned %s\n", all.c_str());
    }
    if (static_cast<int>(rows_.size()) < kFailureRows) rows_.push_back(std::move(row));
  }

  void Print() const {
    for (const Row& row : rows_) row.Print(opt_.json);
  }

 private:
  const Problem& p_;
  const Options& opt_;
  int count_ = 0;
  std::vector<Row> rows_;
};

// What the closed form returned on every sample (6 or 7 DOF).
struct AnalyticRun {
  std::vector<std::vector<VectorXd>> solutions;  // per sample, as returned
  double cpu_mean_us = 0.0;                      // the timing pass
};

// The timing pass: every target solved once more, no check, one CPU interval.
double TimingPass(const Problem& p, const std::vector<VectorXd>& seeds, kin::IkRequest request,
                  int n, const Options& opt) {
  kin::IkWorkspace ws(*p.model);
  for (int i = 0; i < std::min(n, 16); ++i) {  // warm-up: first-solve allocations
    request.seed = seeds[i];
    SetTarget(p.base_T_tip[i], request);
    (void)kin::SolveIk(*p.model, ws, request);
  }
  const double c0 = ThreadCpuUs();
  for (int i = 0; i < n; ++i) {
    request.seed = seeds[i];
    SetTarget(p.base_T_tip[i], request);
    request.random_seed = opt.seed + i;
    (void)kin::SolveIk(*p.model, ws, request);
  }
  return (ThreadCpuUs() - c0) / n;
}

AnalyticRun RunAnalytic6(const Problem& p, const kin::ChainDescription& description,
                         const std::vector<VectorXd>& seeds, Failures& failures,
                         const Options& opt) {
  const int n = opt.samples;
  kin::IkWorkspace ws(*p.model);
  Checker checker(p);
  kin::IkRequest request = ChainRequest(p, opt);
  request.method = kin::IkMethod::kAnalytic;
  AnalyticRun run;
  run.solutions.resize(n);
  run.cpu_mean_us = TimingPass(p, seeds, request, n, opt);
  int has = 0, verified = 0, kdl_verified = 0, found = 0, success = 0, errors = 0;
  int order_violations = 0, continuum = 0, limit_violations = 0;
  int min_solutions = 1 << 30, max_solutions = 0;
  double returned = 0.0, distinct = 0.0, outside_limits = 0.0;
  double worst_position = 0.0, worst_rotation = 0.0;
  std::vector<double> cpu;
  std::string first_error;
  kin::ChainGeometry geometry = kin::ChainGeometry::kNone;
  bool reversed = false;
  for (int i = 0; i < n; ++i) {
    request.seed = seeds[i];
    SetTarget(p.base_T_tip[i], request);
    request.random_seed = opt.seed + i;
    const double c0 = ThreadCpuUs();
    absl::StatusOr<kin::IkResult> r = kin::SolveIk(*p.model, ws, request);
    cpu.push_back(CpuSince(c0));
    if (!r.ok()) {
      ++errors;
      if (first_error.empty()) first_error = r.status().ToString();
      failures.Add("analytic", i, "error: " + r.status().ToString(), seeds[i], 0, NAN, NAN);
      min_solutions = 0;
      continue;
    }
    geometry = r->geometry;
    reversed = r->geometry_reversed;
    const std::vector<VectorXd>& sols = r->solutions;
    run.solutions[i] = sols;
    const int count = static_cast<int>(sols.size());
    returned += count;
    distinct += CountDistinct(p, sols);
    outside_limits += r->solutions_outside_limits;
    continuum += r->solution_continuum;
    min_solutions = std::min(min_solutions, count);
    max_solutions = std::max(max_solutions, count);
    bool all_ok = count > 0, all_kdl = count > 0;
    double position = 0.0, rotation = 0.0;
    for (const VectorXd& s : sols) {
      const Checker::Check c = checker.Run(s, seeds[i], i, opt.tolerance);
      position = std::max(position, c.position);
      rotation = std::max(rotation, c.rotation);
      all_ok = all_ok && c.position <= opt.tolerance && c.rotation <= opt.tolerance && c.limits &&
               c.off_chain;
      all_kdl = all_kdl && c.kdl;
      limit_violations += !c.limits;
    }
    worst_position = std::max(worst_position, position);
    worst_rotation = std::max(worst_rotation, rotation);
    // Nearest to the seed first (ik.h's metric: Euclidean over the moving joints).
    for (int k = 1; k < count; ++k) {
      if (ChainDistance(p, sols[k], seeds[i]) < ChainDistance(p, sols[0], seeds[i]) - 1e-12) {
        ++order_violations;
        break;
      }
    }
    const bool gen = Contains(p, sols, p.samples[i]);
    has += count > 0;
    verified += all_ok;
    kdl_verified += all_kdl;
    found += gen;
    const bool ok = count > 0 && all_ok && all_kdl && gen;
    success += ok;
    if (!ok) {
      const std::string what = count == 0 ? "no solution"
                               : !all_ok  ? "a solution fails our FK check or the limits"
                               : !all_kdl ? "a solution fails KDL's FK check"
                                          : absl::StrFormat(
                                                "generating configuration not among them (nearest "
                                                "returned: %.3g rad on its largest joint)",
                                                Nearest(p, sols, p.samples[i]));
      failures.Add("analytic", i, what, seeds[i], count, position, rotation, nullptr, &sols);
    }
  }
  if (n == 0) min_solutions = 0;
  const double rate = Rate(success, n);
  Row row = Head(p, "analytic", "analytic");
  row.Add("geometry", kin::ChainGeometryName(geometry))
      .Add("reversed", reversed)
      .Add("samples", n)
      .Add("tolerance", opt.tolerance, 12)
      .Add("success_rate", rate, 3)
      .Add("has_solution_rate", Rate(has, n), 3)
      .Add("all_verified_rate", Rate(verified, n), 3)
      .Add("kdl_verified_rate", p.has_kdl ? Rate(kdl_verified, n) : NAN, 3)
      .Add("generating_found_rate", Rate(found, n), 3)
      .Add("solutions_mean", n ? returned / n : 0.0, 3)
      .Add("distinct_mean", n ? distinct / n : 0.0, 3)
      .Add("solutions_min", min_solutions)
      .Add("solutions_max", max_solutions)
      .Add("max_solutions", description.max_solutions)
      .Add("outside_limits_mean", n ? outside_limits / n : 0.0, 3)
      .Add("continuum", continuum)
      .Add("limit_violations", limit_violations)
      .Add("order_violations", order_violations)
      .Add("errors", errors)
      .Add("worst_position_m", worst_position, 17)
      .Add("worst_rotation_rad", worst_rotation, 17)
      .Add("cpu_mean_us", run.cpu_mean_us, 2);
  AddCpu(cpu, row);
  row.Add("goal_success", rate >= 100.0);
  if (p.spec.name.rfind("ur5", 0) == 0) {
    row.Add("goal_cpu", run.cpu_mean_us <= kGoalCpuUs);
  } else {
    row.AddNull("goal_cpu");
  }
  if (!first_error.empty()) row.Add("error_example", first_error);
  row.Print(opt.json);
  return run;
}

void RunAnalytic7(const Problem& p, const kin::ChainDescription& description,
                  const std::vector<VectorXd>& seeds, Failures& failures, const Options& opt) {
  const kin::Model& model = *p.model;
  const int n = opt.samples;
  kin::IkWorkspace ws(model);
  Checker checker(p);
  kin::IkRequest request = ChainRequest(p, opt);
  request.method = kin::IkMethod::kAnalytic;
  request.redundancy_samples = opt.redundancy_samples;
  const double cpu_mean = TimingPass(p, seeds, request, n, opt);
  int has = 0, verified = 0, success = 0, errors = 0, near = 0, limit_violations = 0;
  double returned = 0.0, coverage = 0.0;
  double worst_position = 0.0, worst_rotation = 0.0;
  std::vector<double> cpu, nearest_distance, nearest_joint;
  std::string first_error, joint_name;
  // Per sample, the joint sampled and the class of the remaining six (both depend on the seed).
  std::map<std::string, int> classes;
  for (int i = 0; i < n; ++i) {
    request.seed = seeds[i];
    SetTarget(p.base_T_tip[i], request);
    request.random_seed = opt.seed + i;
    const double c0 = ThreadCpuUs();
    absl::StatusOr<kin::IkResult> r = kin::SolveIk(model, ws, request);
    cpu.push_back(CpuSince(c0));
    if (!r.ok()) {
      ++errors;
      if (first_error.empty()) first_error = r.status().ToString();
      failures.Add("analytic_7dof", i, "error: " + r.status().ToString(), seeds[i], 0, NAN, NAN);
      continue;
    }
    joint_name = r->redundancy_joint.empty() ? description.redundancy_joint : r->redundancy_joint;
    ++classes[absl::StrCat(joint_name, " ", kin::ChainGeometryName(r->geometry),
                           r->geometry_reversed ? " (reversed)" : "")];
    int joint_q = -1;
    double spacing = 2.0 * kPi / opt.redundancy_samples;
    if (absl::StatusOr<kin::FrameIndex> f = model.FindJoint(joint_name); f.ok()) {
      joint_q = model.idx_q[f->value];
      const int v = model.idx_v[f->value];
      if (std::isfinite(model.lower[v]) && std::isfinite(model.upper[v])) {
        spacing = (model.upper[v] - model.lower[v]) / opt.redundancy_samples;
      }
    }
    const std::vector<VectorXd>& sols = r->solutions;
    const int count = static_cast<int>(sols.size());
    returned += count;
    bool all_ok = count > 0;
    double position = 0.0, rotation = 0.0;
    std::vector<double> values;  // the redundancy joint's values among the verified solutions
    double best_distance = std::numeric_limits<double>::infinity();
    double best_joint = std::numeric_limits<double>::infinity();
    for (const VectorXd& s : sols) {
      const Checker::Check c = checker.Run(s, seeds[i], i, opt.tolerance);
      position = std::max(position, c.position);
      rotation = std::max(rotation, c.rotation);
      all_ok = all_ok && c.Ok(opt.tolerance);
      limit_violations += !c.limits;
      if (c.Ok(opt.tolerance) && joint_q >= 0) {
        bool seen = false;
        for (double x : values) seen = seen || std::abs(x - s[joint_q]) <= 1e-9;
        if (!seen) values.push_back(s[joint_q]);
      }
      const double d = ChainDistance(p, s, p.samples[i]);
      if (d < best_distance) {
        best_distance = d;
        best_joint = ModDifference(p, s, p.samples[i]);
      }
    }
    worst_position = std::max(worst_position, position);
    worst_rotation = std::max(worst_rotation, rotation);
    coverage += static_cast<double>(values.size()) / opt.redundancy_samples;
    if (count > 0) {
      nearest_distance.push_back(best_distance);
      nearest_joint.push_back(best_joint);
      near += best_joint <= spacing;
    }
    has += count > 0;
    verified += all_ok;
    success += count > 0 && all_ok;
    if (!(count > 0 && all_ok)) {
      failures.Add("analytic_7dof", i,
                   count == 0 ? "no solution" : "a solution fails an FK check or the limits",
                   seeds[i], count, count ? position : NAN, count ? rotation : NAN);
    }
  }
  // The classes, most frequent first: "joint geometry [(reversed)] count".
  std::vector<std::pair<int, std::string>> by_count;
  for (const auto& [name, count] : classes) by_count.push_back({-count, name});
  std::sort(by_count.begin(), by_count.end());
  std::string class_list;
  for (const auto& [count, name] : by_count) {
    absl::StrAppend(&class_list, class_list.empty() ? "" : ", ", name, " ", -count);
  }
  Row row = Head(p, "analytic_7dof", "analytic");
  row.Add("redundancy_classes", class_list)
      .Add("redundancy_samples", opt.redundancy_samples)
      .Add("samples", n)
      .Add("tolerance", opt.tolerance, 12)
      .Add("success_rate", Rate(success, n), 3)
      .Add("has_solution_rate", Rate(has, n), 3)
      .Add("all_verified_rate", Rate(verified, n), 3)
      .Add("solutions_mean", n ? returned / n : 0.0, 2)
      .Add("coverage_mean", n ? coverage / n : 0.0, 4)
      .Add("nearest_distance_median", Median(nearest_distance), 4)
      .Add("nearest_distance_p90", Percentile(nearest_distance, 0.9), 4)
      .Add("nearest_joint_median", Median(nearest_joint), 4)
      .Add("near_rate", Rate(near, n), 2)
      .Add("limit_violations", limit_violations)
      .Add("errors", errors)
      .Add("worst_position_m", worst_position, 17)
      .Add("worst_rotation_rad", worst_rotation, 17)
      .Add("cpu_mean_us", cpu_mean, 2);
  AddCpu(cpu, row);
  if (!first_error.empty()) row.Add("error_example", first_error);
  row.Print(opt.json);
}

// The numeric solver's distinct solutions per target within `budget_us` CPU (solves only).
void RunNumericCount(const Problem& p, const AnalyticRun& analytic, double budget_us,
                     const std::string& budget_name, int n, Failures& failures,
                     const Options& opt) {
  kin::IkWorkspace ws(*p.model);
  Checker checker(p);
  kin::IkRequest request = ChainRequest(p, opt);
  request.method = kin::IkMethod::kDampedLeastSquares;
  request.closed_form = false;
  kin::Rng rng(opt.seed + 1000003);
  double distinct = 0.0, solves = 0.0, analytic_distinct = 0.0;
  int max_distinct = 0, unverified = 0, not_in_analytic = 0, missed = 0, with_one = 0;
  uint64_t random_seed = opt.seed;
  for (int i = 0; i < n; ++i) {
    SetTarget(p.base_T_tip[i], request);
    std::vector<VectorXd> found;
    double spent = 0.0;
    while (spent < budget_us) {
      const VectorXd seed = RandomChainConfiguration(p, rng);
      request.seed = seed;
      request.random_seed = ++random_seed;
      request.deadline =
          absl::Now() + absl::Nanoseconds(static_cast<int64_t>((budget_us - spent) * 1000.0));
      const double c0 = ThreadCpuUs();
      absl::StatusOr<kin::IkResult> r = kin::SolveIk(*p.model, ws, request);
      spent += CpuSince(c0);
      if (spent > budget_us) break;  // ended past the budget: does not count
      solves += 1.0;
      if (!r.ok() || !r->converged) continue;
      if (!checker.Run(r->q, seed, i, opt.tolerance).Ok(opt.tolerance)) {
        ++unverified;
        continue;
      }
      if (Contains(p, found, r->q)) continue;
      found.push_back(r->q);
      const double nearest = Nearest(p, analytic.solutions[i], r->q);
      if (nearest > kSameSolution && nearest <= kMissed && opt.verbose) {
        std::fprintf(stderr,
                     "note %s numeric_count_%s #%d: a numeric solution %.3g rad from a returned "
                     "one (the same solution near a singularity)\n",
                     p.spec.name.c_str(), budget_name.c_str(), i, nearest);
      }
      not_in_analytic += nearest > kSameSolution;
      if (nearest > kMissed) {
        ++missed;
        failures.Add(absl::StrCat("numeric_count_", budget_name), i,
                     absl::StrFormat("the numeric solver found a verified solution the closed form "
                                     "did not return (nearest returned: %.3g rad on its largest "
                                     "joint)",
                                     nearest),
                     seed, static_cast<int>(analytic.solutions[i].size()), NAN, NAN, &r->q,
                     &analytic.solutions[i]);
      }
    }
    distinct += found.size();
    with_one += !found.empty();
    max_distinct = std::max(max_distinct, static_cast<int>(found.size()));
    analytic_distinct += CountDistinct(p, analytic.solutions[i]);
  }
  Row row = Head(p, "numeric_count", "damped_least_squares");
  row.Add("closed_form", false)
      .Add("budget", budget_name)
      .Add("budget_us", budget_us, 2)
      .Add("samples", n)
      .Add("distinct_mean", n ? distinct / n : 0.0, 3)
      .Add("distinct_max", max_distinct)
      .Add("at_least_one_rate", Rate(with_one, n), 3)
      .Add("solves_mean", n ? solves / n : 0.0, 2)
      .Add("converged_unverified", unverified)
      .Add("not_in_analytic", not_in_analytic)
      .Add("missed_by_analytic", missed)
      .Add("analytic_distinct_mean", n ? analytic_distinct / n : 0.0, 3);
  row.Print(opt.json);
}

// Our default request (closed_form true) or the same iterating (closed_form false).
void RunDefault(const Problem& p, const std::vector<VectorXd>& seeds, bool closed_form,
                const Options& opt) {
  const int n = opt.samples;
  kin::IkWorkspace ws(*p.model);
  Checker checker(p);
  kin::IkRequest request = ChainRequest(p, opt);
  request.closed_form = closed_form;
  int success = 0, by_closed_form = 0, errors = 0;
  std::vector<double> cpu;
  std::string first_error;
  for (int i = 0; i < n; ++i) {
    request.seed = seeds[i];
    SetTarget(p.base_T_tip[i], request);
    request.random_seed = opt.seed + i;
    const double c0 = ThreadCpuUs();
    ApplyBudget(opt, request);
    absl::StatusOr<kin::IkResult> r = kin::SolveIk(*p.model, ws, request);
    cpu.push_back(CpuSince(c0));
    if (!r.ok()) {
      ++errors;
      if (first_error.empty()) first_error = r.status().ToString();
      continue;
    }
    by_closed_form += r->method == kin::IkMethod::kAnalytic;
    success += r->converged && checker.Run(r->q, seeds[i], i, opt.tolerance).Ok(opt.tolerance);
  }
  Row row = Head(p, "default", "damped_least_squares");
  row.Add("closed_form", closed_form)
      .Add("samples", n)
      .Add("tolerance", opt.tolerance, 12)
      .Add("budget_ms", opt.budget_ms, 1)
      .Add("success_rate", Rate(success, n), 3)
      .Add("closed_form_share", Rate(by_closed_form, n), 3)
      .Add("errors", errors)
      .Add("cpu_mean_us", Mean(cpu), 2);
  AddCpu(cpu, row);
  if (!first_error.empty()) row.Add("error_example", first_error);
  row.Print(opt.json);
}

// KDL's LMA or NR_JL from the same random seeds at eps = the tolerance.
void RunKdlPeer(const Problem& p, const std::vector<VectorXd>& seeds, bool lma, bool restarts,
                int n, const Options& opt) {
  const unsigned nj = p.kdl_chain.getNrOfJoints();
  KDL::ChainFkSolverPos_recursive fk(p.kdl_chain);
  KDL::ChainIkSolverVel_pinv vel(p.kdl_chain);
  KDL::ChainIkSolverPos_NR_JL nr(p.kdl_chain, p.kdl_min, p.kdl_max, fk, vel, 100, opt.tolerance);
  Eigen::Matrix<double, 6, 1> weights = Eigen::Matrix<double, 6, 1>::Ones();
  KDL::ChainIkSolverPos_LMA lm(p.kdl_chain, weights, opt.tolerance * opt.tolerance, 500, 1e-15);
  KDL::JntArray q_init(nj), q_out(nj);
  Checker checker(p);
  kin::Rng rng(opt.seed + 2000003);
  const auto budget = std::chrono::microseconds(BudgetUs(opt));
  int success = 0;
  double attempts_total = 0.0;
  std::vector<double> cpu, final_deviation;
  VectorXd q = p.mid;
  for (int i = 0; i < n; ++i) {
    const KDL::Frame goal = ToKdl(p.base_T_tip[i]);
    const double c0 = ThreadCpuUs();
    const auto t0 = std::chrono::steady_clock::now();
    ToKdlJoints(p, seeds[i], q_init);
    bool ok = false;
    int attempts = 0;
    double best = std::numeric_limits<double>::infinity();
    while (true) {
      ++attempts;
      if (lma) {
        lm.CartToJnt(q_init, goal, q_out);
        WrapIntoLimits(p, q_out);
      } else {
        nr.CartToJnt(q_init, goal, q_out);
      }
      KDL::Frame frame;
      fk.JntToCart(q_out, frame);
      const kin::Pose got = FromKdlFrame(frame);
      const double deviation = std::max(PositionDeviation(got, p.base_T_tip[i]),
                                        RotationDeviation(got, p.base_T_tip[i]));
      best = std::min(best, deviation);
      if (KdlWithinLimits(p, q_out) && deviation <= opt.tolerance) {
        ok = true;
        break;
      }
      if (!restarts || std::chrono::steady_clock::now() - t0 >= budget) break;
      for (unsigned k = 0; k < nj; ++k) q_init(k) = rng.Uniform(p.kdl_min(k), p.kdl_max(k));
    }
    cpu.push_back(CpuSince(c0));
    attempts_total += attempts;
    final_deviation.push_back(best);
    if (ok) {
      FromKdl(p, q_out, q);  // and our FK agrees
      ok = checker.Run(q, p.mid, i, opt.tolerance).Ok(opt.tolerance);
    }
    success += ok;
  }
  const std::string name = std::string(lma ? "kdl_lma" : "kdl_nr_jl") + (restarts ? "_rr" : "");
  Row row = Head(p, name, name);
  row.Add("samples", n)
      .Add("tolerance", opt.tolerance, 12)
      .Add("budget_ms", restarts ? opt.budget_ms : 0.0, 1)
      .Add("success_rate", Rate(success, n), 3)
      .Add("attempts_mean", n ? attempts_total / n : 0.0, 2)
      .Add("deviation_median", Median(final_deviation), 17)
      .Add("cpu_mean_us", Mean(cpu), 2);
  AddCpu(cpu, row);
  row.Print(opt.json);
}

// DescribeChain's view of the chain; false when no closed form applies (after its row).
bool Describe(const Problem& p, const Options& opt, kin::ChainDescription* description) {
  absl::StatusOr<kin::ChainDescription> d =
      kin::DescribeChain(*p.model, p.spec.base, p.spec.tip, p.mid);
  Checker checker(p);
  Row row = Head(p, "describe", "analytic");
  row.Add("fk_kdl_max_deviation", checker.KdlAgreement(), 17);
  if (!d.ok()) {
    row.Add("error", d.status().ToString()).Print(opt.json);
    return false;
  }
  *description = *d;
  const bool applies = d->geometry != kin::ChainGeometry::kNone &&
                       d->geometry != kin::ChainGeometry::kTwoLinkPlanar &&
                       (p.dof() == 6 || p.dof() == 7);
  row.Add("geometry", kin::ChainGeometryName(d->geometry))
      .Add("reversed", d->reversed)
      .Add("max_solutions", d->max_solutions)
      .Add("redundancy_joint", d->redundancy_joint)
      .Add("applies", applies)
      .Add("reason", d->reason);
  if (!applies) {
    // What SolveIk kAnalytic answers on the first target (an error or no solution).
    kin::IkWorkspace ws(*p.model);
    kin::IkRequest request = ChainRequest(p, opt);
    request.method = kin::IkMethod::kAnalytic;
    request.seed = p.mid;
    SetTarget(p.base_T_tip[0], request);
    absl::StatusOr<kin::IkResult> r = kin::SolveIk(*p.model, ws, request);
    row.Add("solve_status", r.ok() ? absl::StrCat("OK, converged ", r->converged ? "true" : "false",
                                                  ", ", r->solutions.size(), " solutions")
                                   : r.status().ToString());
  }
  row.Print(opt.json);
  return applies;
}

void RunChain(const Problem& p, const Options& opt) {
  kin::ChainDescription description;
  if (!Describe(p, opt, &description)) return;
  const int n = std::max(opt.samples, opt.slow_samples);
  kin::Rng rng(opt.seed + 1);
  std::vector<VectorXd> seeds;
  for (int i = 0; i < n; ++i) seeds.push_back(RandomChainConfiguration(p, rng));
  Failures failures(p, opt);
  if (p.dof() == 6) {
    const AnalyticRun analytic = RunAnalytic6(p, description, seeds, failures, opt);
    RunNumericCount(p, analytic, analytic.cpu_mean_us, "analytic_mean", opt.samples, failures, opt);
    RunNumericCount(p, analytic, opt.numeric_budget_us, "fixed", opt.samples, failures, opt);
  } else {
    RunAnalytic7(p, description, seeds, failures, opt);
  }
  RunDefault(p, seeds, /*closed_form=*/true, opt);
  RunDefault(p, seeds, /*closed_form=*/false, opt);
  if (p.has_kdl) {
    RunKdlPeer(p, seeds, /*lma=*/true, /*restarts=*/false, opt.samples, opt);
    RunKdlPeer(p, seeds, /*lma=*/false, /*restarts=*/false, opt.samples, opt);
    RunKdlPeer(p, seeds, /*lma=*/true, /*restarts=*/true, opt.slow_samples, opt);
    RunKdlPeer(p, seeds, /*lma=*/false, /*restarts=*/true, opt.slow_samples, opt);
  }
  failures.Print();
}

}  // namespace

int RunAnalytic(const Options& opt) {
  std::vector<ChainSpec> chains;
  if (absl::Status s = CommandLineChains(opt, &chains); !s.ok()) {
    std::fprintf(stderr, "%s\n", std::string(s.message()).c_str());
    return 2;
  }
  const bool defaults = chains.empty();
  if (defaults) {
    chains = SampleChains();
    if (std::filesystem::is_directory(opt.models + "/urdf")) {
      for (const ChainSpec& c : SharedChains(opt.models)) chains.push_back(c);
    } else {
      const std::string why = absl::StrCat(opt.models, "/urdf not found (the shared robot models;",
                                           " --models DIR or KIN_MODELS_DIR)");
      std::fprintf(stderr, "SKIPPED the shared chains: %s\n", why.c_str());
      Row()
          .Add("bench", "analytic")
          .Add("chain", "shared chains")
          .Add("variant", "skipped")
          .Add("reason", why)
          .Print(opt.json);
    }
  }
  int failures = 0;
  for (const ChainSpec& spec : chains) {
    if (!opt.chain.empty() && opt.chain != spec.name) continue;
    Problem p;
    if (absl::Status s =
            BuildProblem(spec, std::max({opt.samples, opt.slow_samples, 1}), opt.seed, &p);
        !s.ok()) {
      std::fprintf(stderr, "error in chain %s: %s\n", spec.name.c_str(),
                   std::string(s.message()).c_str());
      Row()
          .Add("bench", "analytic")
          .Add("chain", spec.name)
          .Add("variant", "describe")
          .Add("error", std::string(s.message()))
          .Print(opt.json);
      ++failures;
      continue;
    }
    RunChain(p, opt);
  }
  // The default chains are skipped when they do not build; a chain the user named must build.
  return defaults || failures == 0 ? 0 : 1;
}

}  // namespace kin_bench
