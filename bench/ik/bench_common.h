// SPDX-License-Identifier: Apache-2.0
// File: bench/ik/bench_common.h
//
// What the modes of kin-ikbench share: the options, the chains (a URDF, a base and a tip, or a
// built-in sample) with their sampled targets and their Orocos KDL twin, the independent checks
// of an answer (the core library's ComputeFramePose or KDL's FK, never the solver's own claim),
// the CPU clock and the output rows (an aligned text table or one JSON object per line).
//
// Frames: targets are base_T_tip, the tip's pose in the chain's base frame; positions in
// metres, rotations in radians. Times in microseconds: "cpu" is the thread's CPU time (what the
// computation costs, unaffected by other processes on a shared machine), "wall" the steady clock.

#ifndef BENCH_IK_BENCH_COMMON_H_
#define BENCH_IK_BENCH_COMMON_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <kdl/chain.hpp>
#include <kdl/frames.hpp>
#include <kdl/jntarray.hpp>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/time/time.h"
#include "kinematics/ik/ik.h"
#include "kinematics/model.h"
#include "kinematics/pose.h"
#include "kinematics/skeleton.h"

namespace kin_bench {

// Per-component tolerance of every success check (m, rad), as the TRAC-IK protocol.
inline constexpr double kTolerance = 1e-5;

// Options
//
// The command line (see ik_bench.cc for the flags).
struct Options {
  std::string mode = "protocol";  // protocol, posture, priorities, sessions, analytic
  int samples = 10000;
  int slow_samples = -1;  // resolved to min(samples, 1000)
  int steps = 10000;      // sessions: path length
  bool json = false;
  std::string models;                // directory holding urdf/
  std::string chain;                 // only the chain of this name (empty: all)
  std::vector<std::string> methods;  // protocol: the methods to run (empty: all)
  std::string protocol = "both";     // chain, world or both
  char free_axis = 0;                // 'x', 'y' or 'z': also run 5-DOF targets with it free
  double budget_ms = 5.0;            // 0: no clock, at most 5000 iterations per solve
  double posture_weight = 1.0;
  uint64_t seed = 42;
  // analytic: the success tolerance (m and rad, per component), the 7-DOF redundancy samples,
  // the fixed budget of the numeric solver's distinct-solution count (CPU microseconds), and
  // --verbose (every failing sample on stderr).
  double tolerance = 1e-10;
  int redundancy_samples = 32;
  double numeric_budget_us = 1000.0;
  bool verbose = false;
  // Chains given on the command line (--urdf / --base / --tip / --name, or --chains FILE);
  // when empty, the mode's shared chains.
  std::string urdf, base, tip, name, chains_file;
};

// ChainSpec: one chain to benchmark. `urdf` is a path; empty means the built-in sample named
// `sample` (SampleSkeleton), by default the planar 2-link arm (samples::PlanarTwoLink, base
// "base", tip "tip").
struct ChainSpec {
  std::string name;
  std::string urdf;
  std::string base;
  std::string tip;
  // With urdf empty: "" (planar 2-link), "ur5_dh", "puma560_dh" or "iiwa14_dh".
  std::string sample = "";
};

// The built-in DH samples as chains: ur5_dh, puma560_dh (6 DOF), iiwa14_dh (7 DOF), each from
// its root "base_link" to its tip.
std::vector<ChainSpec> SampleChains();

// The shared chains of docs/ik.md (models under `models`/urdf).
std::vector<ChainSpec> SharedChains(const std::string& models);
// The chains named on the command line: --urdf (one) or --chains (a TSV of name, urdf, base,
// tip; '#' starts a comment line; relative urdf paths are relative to the TSV's directory).
// Empty when neither is given. kInvalidArgument / kNotFound naming the line for a bad file.
absl::Status CommandLineChains(const Options& opt, std::vector<ChainSpec>* chains);

// Problem
//
// A compiled chain and its samples: configurations drawn uniformly within the limits of the
// chain's joints (unbounded revolute joints in [-pi, pi], every other joint at mid-range) and
// the tip's pose for each, in the base frame and in the world.
struct Problem {
  ChainSpec spec;
  std::shared_ptr<const kin::Model> model;
  int base = 0;
  int tip = 0;
  std::vector<int> chain_frames;    // moving joint frames on the chain, base to tip
  std::vector<std::string> locked;  // every other actuated joint (the old protocol's locks)
  Eigen::VectorXd mid;              // the seed (mid-range configuration)
  std::vector<Eigen::VectorXd> samples;
  std::vector<kin::Pose> base_T_tip;
  std::vector<kin::Pose> world_T_tip;
  // KDL's chain base -> tip: from kdl_parser for a URDF, built from the skeleton's frames for a
  // DH sample; absent for the planar sample or when kdl_parser fails.
  bool has_kdl = false;
  KDL::Chain kdl_chain;
  KDL::JntArray kdl_min, kdl_max;  // unbounded joints: [-pi, pi]
  std::vector<int> kdl_q_index;    // KDL joint k -> index in our q
  int dof() const { return static_cast<int>(chain_frames.size()); }
};

// Loads spec's model, finds the chain and draws `samples` configurations from Rng(seed).
absl::Status BuildProblem(const ChainSpec& spec, int samples, uint64_t seed, Problem* p);

// Uniform in [lower, upper] of joint frame f's single DOF ([-pi, pi] when unbounded).
double SampleJoint(const kin::Model& model, int f, double u01);

// Checks of an answer.
//
// Largest absolute position component (m) and rotation-vector component of
// log(want.R^T got.R) (rad).
double PositionDeviation(const kin::Pose& got, const kin::Pose& want);
double RotationDeviation(const kin::Pose& got, const kin::Pose& want);
// Angle (rad) between got's and want's axis `axis` (0 x, 1 y, 2 z): what a target with the
// rotation about that axis free must bring to 0.
double AxisDeviation(const kin::Pose& got, const kin::Pose& want, int axis);
// Every joint of the chain within its limits (1e-12 slack).
bool WithinChainLimits(const Problem& p, const Eigen::VectorXd& q);
// Largest |q - reference| over the actuated joints NOT on the chain (what the chain API must
// keep at the seed).
double OffChainMotion(const Problem& p, const Eigen::VectorXd& q, const Eigen::VectorXd& reference);
// Largest per-joint |a - b| and Euclidean |a - b| over the chain's joints (unbounded revolute
// joints modulo 2 pi), radians / metres.
double ChainMaxDifference(const Problem& p, const Eigen::VectorXd& a, const Eigen::VectorXd& b);
double ChainDistance(const Problem& p, const Eigen::VectorXd& a, const Eigen::VectorXd& b);

// KDL helpers.
KDL::Frame ToKdl(const kin::Pose& pose);
// Every component of KDL::diff(want, got) within `tolerance` (m, rad). KDL::diff reports a zero
// rotation below about 1e-8 rad (KDL 1.5): for tighter tolerances compare FromKdlFrame(got) with
// RotationDeviation instead.
bool KdlFrameMatches(const KDL::Frame& got, const KDL::Frame& want, double tolerance = kTolerance);
kin::Pose FromKdlFrame(const KDL::Frame& frame);
// KDL values into our q (the rest of `q` untouched) and back.
void FromKdl(const Problem& p, const KDL::JntArray& kq, Eigen::VectorXd& q);
void ToKdlJoints(const Problem& p, const Eigen::VectorXd& q, KDL::JntArray& kq);
// Revolute values brought into the limits by multiples of 2 pi when possible.
void WrapIntoLimits(const Problem& p, KDL::JntArray& q);
// Every KDL joint within its limits (1e-12 slack).
bool KdlWithinLimits(const Problem& p, const KDL::JntArray& q);

// CPU time of this thread, microseconds.
double ThreadCpuUs();
// The solve's deadline for `opt.budget_ms`: now + budget, or infinite (with
// request.max_iterations = 5000) when the budget is 0. Sets both on `request`.
void ApplyBudget(const Options& opt, kin::IkRequest& request);
// KDL's restart loops stop at this steady-clock duration (0: a single attempt).
int64_t BudgetUs(const Options& opt);

// Summary statistics of a sample.
double Mean(const std::vector<double>& v);
double Median(std::vector<double> v);
double Max(const std::vector<double>& v);
// The p-quantile (p in [0, 1], nearest rank) of v; NaN when empty.
double Percentile(std::vector<double> v, double p);

// Row
//
// One output line: ordered fields. Text output prints a header each time the set of field
// names changes, then aligned columns (the "bench" field, the mode's name, only in JSON); JSON
// output one object per line.
class Row {
 public:
  Row& Add(const std::string& key, const std::string& value);
  Row& Add(const std::string& key, const char* value) { return Add(key, std::string(value)); }
  Row& Add(const std::string& key, int value);
  Row& Add(const std::string& key, bool value);
  // A number with `precision` decimals (NaN and infinities print as JSON null / "-").
  Row& Add(const std::string& key, double value, int precision);
  // A field that does not apply to this row (JSON null, "-" in text).
  Row& AddNull(const std::string& key);
  void Print(bool json) const;

 private:
  struct Field {
    std::string key;
    std::string text;  // as printed in JSON (strings quoted)
    bool quoted = false;
  };
  std::vector<Field> fields_;
};

// The modes (one file each).
int RunProtocol(const Options& opt);    // bench_protocol.cc
int RunPosture(const Options& opt);     // bench_posture.cc
int RunPriorities(const Options& opt);  // bench_priorities.cc
int RunSessions(const Options& opt);    // bench_sessions.cc
int RunAnalytic(const Options& opt);    // bench_analytic.cc

}  // namespace kin_bench

#endif  // BENCH_IK_BENCH_COMMON_H_
