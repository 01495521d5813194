// File: bench/ik/ik_bench.cc
//
// kin-ikbench: the TRAC-IK benchmark protocol on the shared robot chains, for our IK methods and
// Orocos KDL's ChainIkSolverPos_NR_JL and ChainIkSolverPos_LMA in the same process.
//
// Per chain: N configurations drawn uniformly within the joint limits of the chain's joints
// (continuous joints in [-pi, pi]; every other joint at mid-range), target = FK of the tip in
// the chain's base frame, seed = the mid-range configuration, a 5 ms budget per solve. A success
// is re-verified independently of the solver: the core library's ComputeFramePose (ours) or KDL's
// ChainFkSolverPos_recursive (peers) at the returned configuration, every component of the
// position difference (m) and of the rotation difference log(R_target^T R) (rad) within 1e-5, and
// every joint within its limits. Joints not on the chain are locked (ours) / absent (KDL).
//
// Usage: kin-ikbench [--samples N] [--slow_samples N] [--json] [--models DIR] [--chain NAME]
//                    [--method NAME] [--budget_ms MS] [--seed S]
//   --method: one of ours (damped_least_squares, pseudoinverse, jacobian_transpose, ccd, fabrik,
//   analytic_2link), kdl_nr_jl, kdl_nr_jl_rr, kdl_lma, kdl_lma_rr ("_rr": random restarts until
//   the budget), or "all" (default). Methods jacobian_transpose, ccd and fabrik run on
//   --slow_samples samples (default min(N, 1000)), as pose and as position-only targets.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/chainiksolverpos_nr_jl.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>
#include <kdl/frames.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include <Eigen/Geometry>

#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/ik/ik.h"
#include "kinematics/model.h"
#include "kinematics/rotation.h"
#include "kinematics/samples.h"
#include "kinematics/urdf.h"
#include "kinematics/workspace.h"

#ifndef KIN_DEFAULT_MODELS_DIR
#define KIN_DEFAULT_MODELS_DIR "../shared/models"
#endif

namespace {

constexpr double kTolerance = 1e-5;

// CPU time of this thread, microseconds (excludes time the thread was not running: a loaded
// machine inflates wall times, not this).
double ThreadCpuUs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}
using ::kin::kPi;

struct ChainSpec {
  std::string name;
  std::string file;  // urdf file name, empty for a built-in sample
  std::string base;
  std::string tip;
};

struct Options {
  int samples = 10000;
  int slow_samples = -1;
  bool json = false;
  std::string models;
  std::string chain;
  std::string method = "all";
  double budget_ms = 5.0;
  uint64_t seed = 42;
};

struct Stats {
  std::string chain;
  std::string method;
  std::string mode;  // "pose" or "position"
  int dof = 0;
  std::vector<double> times_us;  // all samples, wall clock
  std::vector<double> cpu_us;    // all samples, thread CPU time
  std::vector<char> ok;
  double iterations = 0.0;
  double restarts = 0.0;
};

void Print(const Stats& s, bool json) {
  const int n = static_cast<int>(s.times_us.size());
  int successes = 0;
  double sum_ok = 0.0;
  double sum_all = 0.0;
  double sum_cpu = 0.0;
  double max_cpu = 0.0;
  for (double c : s.cpu_us) {
    sum_cpu += c;
    max_cpu = std::max(max_cpu, c);
  }
  const double cpu_all = n ? sum_cpu / n : 0.0;
  std::vector<double> ok_times;
  for (int i = 0; i < n; ++i) {
    sum_all += s.times_us[i];
    if (s.ok[i]) {
      ++successes;
      sum_ok += s.times_us[i];
      ok_times.push_back(s.times_us[i]);
    }
  }
  std::sort(ok_times.begin(), ok_times.end());
  const double median = ok_times.empty() ? 0.0 : ok_times[ok_times.size() / 2];
  const double rate = n ? 100.0 * successes / n : 0.0;
  const double mean_ok = successes ? sum_ok / successes : 0.0;
  const double mean_all = n ? sum_all / n : 0.0;
  if (json) {
    std::printf(
        "{\"chain\":\"%s\",\"method\":\"%s\",\"mode\":\"%s\",\"dof\":%d,\"samples\":%d,"
        "\"successes\":%d,\"success_rate\":%.4f,\"mean_us\":%.2f,\"median_us\":%.2f,"
        "\"mean_all_us\":%.2f,\"cpu_mean_all_us\":%.2f,\"cpu_max_us\":%.1f,"
        "\"mean_iterations\":%.2f,\"mean_restarts\":%.3f}\n",
        s.chain.c_str(), s.method.c_str(), s.mode.c_str(), s.dof, n, successes, rate, mean_ok,
        median, mean_all, cpu_all, max_cpu, n ? s.iterations / n : 0.0, n ? s.restarts / n : 0.0);
  } else {
    std::printf("%-16s %-24s %-8s %3d %6d %9.3f%% %10.1f %10.1f %10.1f %10.1f %9.1f %8.2f\n",
                s.chain.c_str(), s.method.c_str(), s.mode.c_str(), s.dof, n, rate, mean_ok, median,
                mean_all, cpu_all, n ? s.iterations / n : 0.0, n ? s.restarts / n : 0.0);
  }
  std::fflush(stdout);
}

// Per-component check of base_T_tip(q) against the target.
bool PoseMatches(const kin::Pose& got, const kin::Pose& want, bool position_only) {
  const Eigen::Vector3d dp = got.translation - want.translation;
  if (dp.cwiseAbs().maxCoeff() > kTolerance) return false;
  if (position_only) return true;
  const Eigen::AngleAxisd aa(Eigen::Matrix3d(want.rotation.transpose() * got.rotation));
  const Eigen::Vector3d w = aa.axis() * aa.angle();
  return w.cwiseAbs().maxCoeff() <= kTolerance;
}

bool FrameMatches(const KDL::Frame& got, const KDL::Frame& want) {
  const KDL::Twist d = KDL::diff(want, got);
  for (int i = 0; i < 6; ++i) {
    if (std::abs(d[i]) > kTolerance) return false;
  }
  return true;
}

struct Problem {
  ChainSpec spec;
  std::shared_ptr<const kin::Model> model;
  int base = 0;
  int tip = 0;
  std::vector<int> chain_frames;         // joint frames on the chain, base to tip
  std::vector<std::string> locked;       // every other joint
  Eigen::VectorXd mid;                   // seed
  std::vector<Eigen::VectorXd> samples;  // sampled configurations
  std::vector<kin::Pose> base_T_tip;     // target of each sample (chain base frame)
  std::vector<kin::Pose> world_T_tip;    // the same in the world frame
  kin::Pose world_T_base;
  // KDL.
  bool has_kdl = false;
  KDL::Chain kdl_chain;
  KDL::JntArray kdl_min, kdl_max;
  std::vector<int> kdl_q_index;  // KDL joint -> our q index
};

absl::Status Build(const ChainSpec& spec, const Options& opt, Problem* p) {
  p->spec = spec;
  kin::Skeleton skeleton;
  std::string path;
  if (spec.file.empty()) {
    skeleton = kin::samples::PlanarTwoLink();
  } else {
    path = opt.models + "/urdf/" + spec.file;
    absl::StatusOr<kin::Skeleton> s = kin::LoadUrdfFile(path);
    if (!s.ok()) return s.status();
    skeleton = *std::move(s);
  }
  absl::StatusOr<std::shared_ptr<const kin::Model>> m = kin::CompileSkeleton(skeleton);
  if (!m.ok()) return m.status();
  p->model = *m;
  const kin::Model& model = *p->model;
  absl::StatusOr<kin::FrameIndex> base = model.FindFrame(spec.base);
  if (!base.ok()) return base.status();
  absl::StatusOr<kin::FrameIndex> tip = model.FindFrame(spec.tip);
  if (!tip.ok()) return tip.status();
  p->base = base->value;
  p->tip = tip->value;
  std::vector<char> on_chain(model.num_frames(), 0);
  for (int g = p->tip; g != p->base; g = model.parent[g]) {
    if (g <= 0) return absl::InvalidArgumentError(spec.base + " is not an ancestor of " + spec.tip);
    if (model.idx_v[g] >= 0 && model.mimic_leader[g] < 0 &&
        model.joint_type[g] != kin::JointType::kFixed) {
      on_chain[g] = 1;
      p->chain_frames.insert(p->chain_frames.begin(), g);
    }
  }
  for (int f : model.actuated_frames) {
    if (!on_chain[f]) p->locked.push_back(model.joint_names[f]);
  }
  p->mid = kin::MidRangeConfiguration(model);
  kin::Workspace ws(model);
  kin::Rng rng(opt.seed);
  absl::StatusOr<kin::Pose> wb = kin::ComputeFramePose(model, ws, p->mid, base.value());
  if (!wb.ok()) return wb.status();
  p->world_T_base = *wb;
  const int n = std::max(opt.samples, opt.slow_samples);
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd q = p->mid;
    for (int f : p->chain_frames) {
      const int v = model.idx_v[f];
      double lo = model.lower[v], hi = model.upper[v];
      if (!std::isfinite(lo)) lo = -kPi;
      if (!std::isfinite(hi)) hi = kPi;
      q[model.idx_q[f]] = rng.Uniform(lo, hi);
    }
    p->samples.push_back(q);
    absl::StatusOr<kin::Pose> bt = kin::ComputeFramePose(model, ws, q, tip.value(), base.value());
    absl::StatusOr<kin::Pose> wt = kin::ComputeFramePose(model, ws, q, tip.value());
    if (!bt.ok()) return bt.status();
    p->base_T_tip.push_back(*bt);
    p->world_T_tip.push_back(*wt);
  }
  if (!path.empty()) {
    KDL::Tree tree;
    if (kdl_parser::treeFromFile(path, tree) && tree.getChain(spec.base, spec.tip, p->kdl_chain)) {
      p->has_kdl = true;
      const unsigned nj = p->kdl_chain.getNrOfJoints();
      p->kdl_min.resize(nj);
      p->kdl_max.resize(nj);
      for (const KDL::Segment& seg : p->kdl_chain.segments) {
        const KDL::Joint& joint = seg.getJoint();
        if (joint.getType() == KDL::Joint::None) continue;
        absl::StatusOr<kin::FrameIndex> f = model.FindJoint(joint.getName());
        if (!f.ok()) return f.status();
        const int v = model.idx_v[f->value];
        const int k = static_cast<int>(p->kdl_q_index.size());
        p->kdl_q_index.push_back(model.idx_q[f->value]);
        p->kdl_min(k) = std::isfinite(model.lower[v]) ? model.lower[v] : -kPi;
        p->kdl_max(k) = std::isfinite(model.upper[v]) ? model.upper[v] : kPi;
      }
    }
  }
  return absl::OkStatus();
}

bool WithinChainLimits(const Problem& p, const Eigen::VectorXd& q) {
  const kin::Model& model = *p.model;
  for (int f : p.chain_frames) {
    const int v = model.idx_v[f];
    const double x = q[model.idx_q[f]];
    if (x < model.lower[v] - 1e-12 || x > model.upper[v] + 1e-12) return false;
  }
  return true;
}

void RunOurs(const Problem& p, kin::IkMethod method, bool position_only, int samples,
             const Options& opt) {
  const kin::Model& model = *p.model;
  kin::IkWorkspace ws(model);
  kin::Workspace check(model);
  Stats stats;
  stats.chain = p.spec.name;
  stats.method = kin::IkMethodName(method);
  stats.mode = position_only ? "position" : "pose";
  stats.dof = static_cast<int>(p.chain_frames.size());
  kin::IkRequest request;
  request.method = method;
  request.seed = p.mid;
  request.locked_joints = p.locked;
  request.position_tolerance = kTolerance;
  request.orientation_tolerance = kTolerance;
  request.targets.resize(1);
  request.targets[0].frame = p.spec.tip;
  const absl::Duration budget = absl::Microseconds(static_cast<int64_t>(opt.budget_ms * 1000));
  for (int i = 0; i < samples; ++i) {
    const kin::Pose& goal = p.world_T_tip[i];
    request.targets[0].position = goal.translation;
    if (position_only) {
      request.targets[0].orientation.reset();
    } else {
      request.targets[0].orientation = Eigen::Quaterniond(goal.rotation).normalized();
    }
    request.random_seed = opt.seed + i;
    const double c0 = ThreadCpuUs();
    const auto t0 = std::chrono::steady_clock::now();
    if (opt.budget_ms > 0) {
      request.deadline = absl::Now() + budget;
    } else {
      request.max_iterations = 5000;  // deterministic runs (for tuning): no deadline
    }
    absl::StatusOr<kin::IkResult> r = kin::SolveIk(model, ws, request);
    const auto t1 = std::chrono::steady_clock::now();
    stats.cpu_us.push_back(ThreadCpuUs() - c0);
    const double us = std::chrono::duration<double, std::micro>(t1 - t0).count();
    bool ok = r.ok() && r->converged;
    if (ok) {
      absl::StatusOr<kin::Pose> got = kin::ComputeFramePose(
          model, check, r->q, kin::FrameIndex(p.tip), kin::FrameIndex(p.base));
      ok = got.ok() && PoseMatches(*got, p.base_T_tip[i], position_only) &&
           WithinChainLimits(p, r->q);
    }
    if (r.ok()) {
      stats.iterations += r->iterations;
      stats.restarts += r->restarts;
    } else if (i == 0) {
      std::fprintf(stderr, "%s %s: %s\n", p.spec.name.c_str(), stats.method.c_str(),
                   std::string(r.status().message()).c_str());
    }
    if (!ok && std::getenv("KIN_IKBENCH_VERBOSE") != nullptr && r.ok()) {
      std::fprintf(stderr,
                   "fail %s %s #%d: converged %d stop %s pos %.3g rot %.3g it %d rs %d elapsed "
                   "%.0f us wall %.0f us\n",
                   p.spec.name.c_str(), stats.method.c_str(), i, r->converged,
                   kin::StopReasonName(r->stop_reason), r->position_error, r->orientation_error,
                   r->iterations, r->restarts, absl::ToDoubleMicroseconds(r->elapsed), us);
    }
    stats.times_us.push_back(us);
    stats.ok.push_back(ok);
  }
  Print(stats, opt.json);
}

// Brings revolute values into the limits by multiples of 2 pi when possible (LMA ignores limits).
void WrapIntoLimits(const Problem& p, KDL::JntArray& q) {
  for (unsigned k = 0; k < q.rows(); ++k) {
    double x = q(k);
    const double lo = p.kdl_min(k), hi = p.kdl_max(k);
    while (x > hi && x - 2 * kPi >= lo) x -= 2 * kPi;
    while (x < lo && x + 2 * kPi <= hi) x += 2 * kPi;
    q(k) = x;
  }
}

void RunKdl(const Problem& p, bool lma, bool restarts, int samples, const Options& opt) {
  if (!p.has_kdl) return;
  const unsigned nj = p.kdl_chain.getNrOfJoints();
  KDL::ChainFkSolverPos_recursive fk(p.kdl_chain);
  KDL::ChainIkSolverVel_pinv vel(p.kdl_chain);
  KDL::ChainIkSolverPos_NR_JL nr(p.kdl_chain, p.kdl_min, p.kdl_max, fk, vel, 100, kTolerance);
  Eigen::Matrix<double, 6, 1> weights = Eigen::Matrix<double, 6, 1>::Ones();
  KDL::ChainIkSolverPos_LMA lm(p.kdl_chain, weights, kTolerance, 500, 1e-15);
  Stats stats;
  stats.chain = p.spec.name;
  stats.method = std::string(lma ? "kdl_lma" : "kdl_nr_jl") + (restarts ? "_rr" : "");
  stats.mode = "pose";
  stats.dof = static_cast<int>(nj);
  KDL::JntArray seed(nj), q_out(nj), q_init(nj), q_sample(nj);
  for (unsigned k = 0; k < nj; ++k) seed(k) = p.mid[p.kdl_q_index[k]];
  kin::Rng rng(opt.seed);
  const auto budget = std::chrono::microseconds(static_cast<int64_t>(opt.budget_ms * 1000));
  for (int i = 0; i < samples; ++i) {
    for (unsigned k = 0; k < nj; ++k) q_sample(k) = p.samples[i][p.kdl_q_index[k]];
    KDL::Frame goal;
    fk.JntToCart(q_sample, goal);
    const double c0 = ThreadCpuUs();
    const auto t0 = std::chrono::steady_clock::now();
    const auto deadline = t0 + budget;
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
        bool in = true;
        for (unsigned k = 0; k < nj; ++k) {
          if (q_out(k) < p.kdl_min(k) - 1e-12 || q_out(k) > p.kdl_max(k) + 1e-12) in = false;
        }
        if (in && FrameMatches(got, goal)) {
          ok = true;
          break;
        }
      }
      if (!restarts || std::chrono::steady_clock::now() >= deadline) break;
      for (unsigned k = 0; k < nj; ++k) q_init(k) = rng.Uniform(p.kdl_min(k), p.kdl_max(k));
    }
    const auto t1 = std::chrono::steady_clock::now();
    stats.cpu_us.push_back(ThreadCpuUs() - c0);
    stats.times_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    stats.ok.push_back(ok);
    stats.restarts += attempts - 1;
  }
  Print(stats, opt.json);
}

bool Wants(const Options& opt, const std::string& method) {
  return opt.method == "all" || opt.method == method;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  const char* env = std::getenv("KIN_MODELS_DIR");
  opt.models = env != nullptr ? env : KIN_DEFAULT_MODELS_DIR;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "missing value after %s\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--samples") {
      opt.samples = std::atoi(next().c_str());
    } else if (a == "--slow_samples") {
      opt.slow_samples = std::atoi(next().c_str());
    } else if (a == "--json") {
      opt.json = true;
    } else if (a == "--models") {
      opt.models = next();
    } else if (a == "--chain") {
      opt.chain = next();
    } else if (a == "--method") {
      opt.method = next();
    } else if (a == "--budget_ms") {
      opt.budget_ms = std::atof(next().c_str());
    } else if (a == "--seed") {
      opt.seed = std::strtoull(next().c_str(), nullptr, 10);
    } else if (a == "--help" || a == "-h") {
      std::printf(
          "kin-ikbench [--samples N] [--slow_samples N] [--json] [--models DIR] [--chain NAME]\n"
          "            [--method NAME|all] [--budget_ms MS] [--seed S]\n");
      return 0;
    } else {
      std::fprintf(stderr, "unknown argument %s (try --help)\n", a.c_str());
      return 2;
    }
  }
  if (opt.samples <= 0) {
    std::fprintf(stderr, "--samples must be > 0\n");
    return 2;
  }
  if (opt.slow_samples < 0) opt.slow_samples = std::min(opt.samples, 1000);
  const std::vector<ChainSpec> chains = {
      {"ur5", "ur5.urdf", "base_link", "tool0"},
      {"panda", "panda.urdf", "panda_link0", "panda_link8"},
      {"iiwa14", "iiwa14.urdf", "iiwa_link_0", "iiwa_link_ee"},
      {"talos_arm", "talos_full_v2.urdf", "torso_2_link", "gripper_left_base_link"},
      {"talos_torso_arm", "talos_full_v2.urdf", "base_link", "gripper_left_base_link"},
      {"talos_leg", "talos_full_v2.urdf", "base_link", "left_sole_link"},
      {"anymal_leg", "anymal_c.urdf", "base", "LF_FOOT"},
      {"planar2", "", "base", "tip"},
  };
  if (!opt.json) {
    std::printf("%-16s %-24s %-8s %3s %6s %10s %10s %10s %10s %10s %9s %8s\n", "chain", "method",
                "mode", "dof", "n", "success", "mean_us", "median_us", "mean_all", "cpu_all",
                "iters", "restarts");
  }
  for (const ChainSpec& spec : chains) {
    if (!opt.chain.empty() && opt.chain != spec.name) continue;
    Problem p;
    if (absl::Status s = Build(spec, opt, &p); !s.ok()) {
      std::fprintf(stderr, "skipping %s: %s\n", spec.name.c_str(),
                   std::string(s.message()).c_str());
      continue;
    }
    if (spec.file.empty()) {
      // The lecture's planar arm: position targets only.
      if (Wants(opt, "analytic_2link")) {
        RunOurs(p, kin::IkMethod::kAnalytic2Link, true, opt.samples, opt);
      }
      if (Wants(opt, "damped_least_squares")) {
        RunOurs(p, kin::IkMethod::kDampedLeastSquares, true, opt.samples, opt);
      }
      continue;
    }
    if (Wants(opt, "damped_least_squares")) {
      RunOurs(p, kin::IkMethod::kDampedLeastSquares, false, opt.samples, opt);
    }
    if (Wants(opt, "pseudoinverse")) {
      RunOurs(p, kin::IkMethod::kPseudoinverse, false, opt.samples, opt);
    }
    for (kin::IkMethod m :
         {kin::IkMethod::kJacobianTranspose, kin::IkMethod::kCcd, kin::IkMethod::kFabrik}) {
      if (!Wants(opt, kin::IkMethodName(m))) continue;
      RunOurs(p, m, false, opt.slow_samples, opt);
      RunOurs(p, m, true, opt.slow_samples, opt);
    }
    if (Wants(opt, "damped_least_squares")) {
      RunOurs(p, kin::IkMethod::kDampedLeastSquares, true, opt.samples, opt);
    }
    if (Wants(opt, "kdl_nr_jl")) RunKdl(p, false, false, opt.samples, opt);
    if (Wants(opt, "kdl_nr_jl_rr")) RunKdl(p, false, true, opt.samples, opt);
    if (Wants(opt, "kdl_lma")) RunKdl(p, true, false, opt.samples, opt);
    if (Wants(opt, "kdl_lma_rr")) RunKdl(p, true, true, opt.samples, opt);
  }
  return 0;
}
