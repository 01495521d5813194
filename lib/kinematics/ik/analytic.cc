// SPDX-License-Identifier: Apache-2.0
// File: kinematics/ik/analytic.cc
//
// Method analytic (ik.h) and DescribeChain (analytic.h): the request's one full-pose target and
// chain are read as lines (analytic_geometry.cc), classified, solved by subproblems, and every
// candidate is brought into the joint limits (the representative nearest the seed), polished by
// at most kPolishIterations damped least-squares iterations on the real model, verified by its
// forward kinematics within the request's tolerances, de-duplicated and sorted by distance to
// the seed. A 7-joint chain is solved for several values of one joint (its redundancy joint).

#include "kinematics/ik/analytic.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include <Eigen/SVD>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "kinematics/configuration.h"
#include "kinematics/ik/analytic_geometry.h"
#include "kinematics/ik/common.h"
#include "kinematics/ik/ik.h"
#include "kinematics/rotation.h"

namespace kin {

const char* ChainGeometryName(ChainGeometry geometry) {
  switch (geometry) {
    case ChainGeometry::kNone: return "none";
    case ChainGeometry::kTwoLinkPlanar: return "two_link_planar";
    case ChainGeometry::kSphericalWristParallel: return "spherical_wrist_parallel";
    case ChainGeometry::kSphericalWristIntersecting: return "spherical_wrist_intersecting";
    case ChainGeometry::kThreeParallel: return "three_parallel";
  }
  return "unknown";
}

namespace ik_internal {
namespace {

// Damped least-squares iterations allowed to bring a closed-form candidate within the
// tolerances (the recognized geometry is exact only within kAnalytic*Tolerance).
constexpr int kPolishIterations = 8;
// Candidates closer than this on every joint are one solution.
constexpr double kSameSolution = 1e-6;
// IkRequest::redundancy_samples' upper bound (also of the finer second pass).
constexpr int kMaxRedundancySamples = 4096;

std::array<Line, 6> FirstSix(const ChainLines& lines) {
  std::array<Line, 6> six;
  for (int i = 0; i < 6; ++i) six[i] = lines.lines[i];
  return six;
}

// The world pose the tool must reach, when the request's target is one the closed form takes
// (ws.world_T_frame current for the reference frame); otherwise false and `why` (when not null:
// the default method's attempt passes none, so a target it does not take costs no allocation).
bool FullPoseTarget(const IkWorkspace& ws, Pose* target, std::string* why) {
  if (ws.tasks.size() != 1) {
    if (why != nullptr)
      *why = absl::StrCat("the closed form takes one target, got ", ws.tasks.size());
    return false;
  }
  const Task& t = ws.tasks[0];
  if (!t.has_position || !t.has_orientation) {
    if (why != nullptr) *why = "targets[0] needs both position and orientation (a full pose)";
    return false;
  }
  if (t.general) {
    const bool boxed =
        (t.position_lower.array() != 0.0).any() || (t.position_upper.array() != 0.0).any() ||
        (t.orientation_lower.array() != 0.0).any() || (t.orientation_upper.array() != 0.0).any() ||
        t.position_axes != 7 || t.orientation_axes != 7;
    if (t.has_cone || t.has_look_at || boxed) {
      if (why != nullptr)
        *why = "targets[0] has bounds, a cone or a look-at (the closed form solves exact poses)";
      return false;
    }
    if (t.ref_path_end != t.ref_path_begin) {
      if (why != nullptr) *why = "targets[0].reference_frame moves with the chain";
      return false;
    }
    const Pose& ref = ws.world_T_frame[t.ref];
    target->rotation = ref.rotation * t.rotation;
    target->translation = ref.rotation * t.position + ref.translation;
    return true;
  }
  target->rotation = t.rotation;
  target->translation = t.position;
  return true;
}

// Collects the verified solutions of a solve.
class Collector {
 public:
  Collector(const Model& model, IkWorkspace& ws, const Settings& settings, const IkRequest& request)
      : model_(model), ws_(ws), settings_(settings), request_(request) {
    solutions_.reserve(16);
    distances_.reserve(16);
  }

  // Brings candidate q into the limits, polishes, verifies and keeps it unless it repeats one.
  void Accept(Eigen::VectorXd& q, bool continuum) {
    for (const Column& c : ws_.columns) {
      const bool limited = settings_.respect_limits;
      double v = 0.0;
      if (!FitAngle(q[c.q], ws_.q_seed[c.q], limited ? c.lower : -INFINITY,
                    limited ? c.upper : INFINITY, &v)) {
        ++outside_;
        return;
      }
      q[c.q] = v;
    }
    ws_.q = q;
    // Verified by the model's forward kinematics; polished only when that fails.
    if (!Evaluate(model_, ws_, settings_, ws_.q, ws_.error).converged) {
      Settings polish = settings_;
      polish.attempt_iterations = kPolishIterations;
      Budget budget(kPolishIterations, absl::InfiniteFuture(), 8);
      ws_.best_cost = std::numeric_limits<double>::infinity();
      const AttemptStop stop = RunDampedLeastSquares(model_, ws_, polish, budget);
      iterations_ += budget.used();
      if (stop != AttemptStop::kConverged) {
        ++unverified_;
        return;
      }
    }
    WrapContinuous(ws_, ws_.q_seed, ws_.q);
    if (request_.max_joint_step > 0.0 &&
        MaxJointStep(ws_, ws_.q, ws_.q_seed) > request_.max_joint_step) {
      ++outside_;
      return;
    }
    // Solutions of different six-joint solves (7 joints: other values of the sampled joint)
    // differ in that joint.
    for (size_t i = group_; i < solutions_.size(); ++i) {
      const Eigen::VectorXd& s = solutions_[i];
      double d = 0.0;
      for (const Column& c : ws_.columns) d = std::max(d, std::abs(s[c.q] - ws_.q[c.q]));
      if (d < kSameSolution) return;
    }
    solutions_.push_back(ws_.q);
    distances_.push_back(SeedDistance(ws_, ws_.q, ws_.q_seed));
    continuum_ = continuum_ || continuum;
  }

  // The solutions nearest to the seed first, into result (q = the first; the seed when none).
  void Finish(IkResult* result) {
    std::vector<int> order(solutions_.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return distances_[a] < distances_[b]; });
    result->solutions.clear();
    result->solutions.reserve(order.size());
    for (int i : order) result->solutions.push_back(std::move(solutions_[i]));
    result->q = result->solutions.empty() ? ws_.q_seed : result->solutions[0];
    result->solutions_outside_limits = outside_;
    result->solution_continuum = continuum_;
    result->iterations = iterations_;
    result->restarts = 0;
    result->stop_reason =
        result->solutions.empty() ? StopReason::kUnreachable : StopReason::kConverged;
  }

  bool empty() const { return solutions_.empty(); }
  // The candidates that follow come from one six-joint solve.
  void BeginGroup() { group_ = solutions_.size(); }

 private:
  const Model& model_;
  IkWorkspace& ws_;
  const Settings& settings_;
  const IkRequest& request_;
  std::vector<Eigen::VectorXd> solutions_;
  std::vector<double> distances_;
  int outside_ = 0;
  int unverified_ = 0;
  int iterations_ = 0;
  size_t group_ = 0;
  bool continuum_ = false;
};

// Solves the six lines of `lines` (the chain with column `fixed_col` at `fixed_value`, or none)
// for `target`; candidates go to `collector`. Returns the classification (kNone: not solved).
Classified SolveSix(IkWorkspace& ws, const ChainLines& lines, const Pose& target, int fixed_col,
                    double fixed_value, Collector& collector) {
  const std::array<Line, 6> six = FirstSix(lines);
  const Classified c = Classify(six, nullptr);
  if (c.geometry == ChainGeometry::kNone) return c;
  const Kin6 kin = MakeKin6(six, lines.tool, c);
  Eigen::Matrix3d rotation = target.rotation;
  Eigen::Vector3d position = target.translation;
  if (c.reversed) {
    rotation = target.rotation.transpose();
    position = -(rotation * target.translation);
  }
  // Solver index i is chain joint i, or 5 - i when reversed.
  std::array<int32_t, 6> col;
  std::array<double, 6> fallback;
  for (int i = 0; i < 6; ++i) {
    col[i] = lines.col[c.reversed ? 5 - i : i];
    fallback[i] = kin.sign[i] * ws.q_seed[ws.columns[col[i]].q];
  }
  std::array<std::array<double, 6>, 16> candidates;
  std::array<bool, 16> continuum;
  const int n = Solve6(kin, rotation, position, fallback, candidates, continuum);
  collector.BeginGroup();
  Eigen::VectorXd q;
  for (int k = 0; k < n; ++k) {
    q = ws.q_seed;
    if (fixed_col >= 0) q[ws.columns[fixed_col].q] = fixed_value;
    for (int i = 0; i < 6; ++i) q[ws.columns[col[i]].q] = kin.sign[i] * candidates[k][i];
    collector.Accept(q, continuum[k]);
  }
  return c;
}

// Sampled values of a redundancy column: the seed's value, then evenly over its range.
double RedundancyValue(const IkWorkspace& ws, int column, int k, int samples, bool limited) {
  const Column& c = ws.columns[column];
  if (k == 0) return ws.q_seed[c.q];
  double lower = -kPi;
  double upper = kPi;
  if (limited && std::isfinite(c.lower) && std::isfinite(c.upper)) {
    lower = c.lower;
    upper = c.upper;
  }
  return lower + (k - 0.5) * (upper - lower) / (samples - 1);
}

std::string JointNames(const Model& model, const ChainLines& lines) {
  std::string out;
  for (int i = 0; i < lines.n; ++i) {
    absl::StrAppend(&out, i == 0 ? "" : ", ", "'", model.joint_names[lines.frame[i]], "'");
  }
  return out;
}

// The redundancy column of a 7-joint chain: the request's; or, among the joints whose locking
// at their seed value leaves a closed form, the one that moves most along the self-motion at the
// seed (largest component of the unit null vector of the 6 x 7 Jacobian: a joint the
// self-motion hardly moves, like an elbow between a spherical shoulder and wrist, would need its
// exact value). -1 and `why` (or `status` for a bad request) when none.
int ChooseRedundancyColumn(const Model& model, IkWorkspace& ws, const Settings& settings,
                           const std::string& requested, std::string* why, absl::Status* status) {
  ChainLines all;
  if (!ReadChainLines(model, ws, -1, 0.0, &all, why)) return -1;
  if (!requested.empty()) {
    absl::StatusOr<FrameIndex> f = model.FindJoint(requested);
    if (!f.ok()) {
      *status = absl::NotFoundError(
          absl::StrCat("redundancy_joint: no joint or frame called '", requested, "'"));
      return -1;
    }
    for (int i = 0; i < all.n; ++i) {
      if (all.frame[i] == f->value) return all.col[i];
    }
    *status = absl::InvalidArgumentError(absl::StrCat("redundancy_joint: '", requested,
                                                      "' is not one of the chain's moving joints (",
                                                      JointNames(model, all), ")"));
    return -1;
  }
  Evaluate(model, ws, settings, ws.q_seed, ws.error);
  TaskJacobian(model, ws);
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(ws.jacobian, Eigen::ComputeFullV);
  const Eigen::VectorXd null = svd.matrixV().col(ws.cols - 1);
  std::string last;
  int best = -1;
  for (int i = 0; i < all.n; ++i) {
    ChainLines six;
    const double value = ws.q_seed[ws.columns[all.col[i]].q];
    if (!ReadChainLines(model, ws, all.col[i], value, &six, why)) return -1;
    last.clear();
    if (Classify(FirstSix(six), &last).geometry == ChainGeometry::kNone) continue;
    if (best < 0 || std::abs(null[all.col[i]]) > std::abs(null[best])) best = all.col[i];
  }
  if (best < 0) {
    *why = absl::StrCat("locking any one of the 7 joints (", JointNames(model, all),
                        ") leaves no closed form; with the last locked: ", last);
  }
  return best;
}

}  // namespace

absl::Status SolveAnalytic(const Model& model, IkWorkspace& ws, const Settings& settings,
                           const IkRequest& request, bool required, IkResult* result) {
  const auto refuse = [&](const std::string& why) {
    return absl::InvalidArgumentError(absl::StrCat("method analytic: ", why));
  };
  if (required && ws.cols == 2 && ws.tasks.size() == 1 && !ws.tasks[0].has_orientation) {
    // The lecture's planar arm: the 2-link closed form, both elbow branches.
    absl::Status s = Analytic2Link(model, ws, settings, result);
    result->method = IkMethod::kAnalytic;
    return s;
  }
  if (ws.cols != 6 && ws.cols != 7) {
    if (!required) return absl::CancelledError();
    return refuse(absl::StrCat(ws.cols,
                               " degrees of freedom move; the closed form needs 6 revolute joints "
                               "(7 with a sampled redundancy joint)"));
  }
  std::string why;
  ChainLines lines;
  std::string* explain = required ? &why : nullptr;
  if (!ReadChainLines(model, ws, -1, 0.0, &lines, explain)) {
    return required ? refuse(why) : absl::CancelledError();
  }
  Pose target;
  if (!FullPoseTarget(ws, &target, explain)) {
    return required ? refuse(why) : absl::CancelledError();
  }
  Collector collector(model, ws, settings, request);
  bool stopped = false;  // 7 joints: the deadline or a cancellation ended the sampling
  if (ws.cols == 6) {
    const Classified c = SolveSix(ws, lines, target, -1, 0.0, collector);
    if (c.geometry == ChainGeometry::kNone) {
      if (!required) return absl::CancelledError();
      std::string reason;
      Classify(FirstSix(lines), &reason);
      return absl::InvalidArgumentError(
          absl::StrCat("method analytic: no closed form for the chain of joints ",
                       JointNames(model, lines), ": ", reason));
    }
    result->geometry = c.geometry;
    result->geometry_reversed = c.reversed;
  } else {
    if (!required) return absl::CancelledError();  // 7 joints: the iterative default is nearer
    absl::Status status;
    const int column =
        ChooseRedundancyColumn(model, ws, settings, request.redundancy_joint, &why, &status);
    if (!status.ok()) return status;
    if (column < 0) return refuse(why);
    result->redundancy_joint = model.joint_names[ws.columns[column].frame];
    // When no sampled value reaches the pose (the self-motion may span a narrow range of the
    // sampled joint), a second pass tries kFinerPass times as many values.
    constexpr int kFinerPass = 8;
    const int first = request.redundancy_samples;
    const int second = std::min(kMaxRedundancySamples, first * kFinerPass);
    // The deadline and the caller's cancellation are checked every few samples (a sample costs
    // a six-joint solve, ~5-10 us): the solutions found so far are returned.
    constexpr int kClockPeriod = 8;
    for (int pass = 0; pass < 2 && !stopped; ++pass) {
      const int samples = pass == 0 ? first : second;
      if (pass == 1 && (!collector.empty() || first <= 1 || second <= first)) break;
      for (int k = pass == 0 ? 0 : 1; k < samples; ++k) {
        if (k % kClockPeriod == 0 && k > 0 &&
            (absl::Now() >= request.deadline || (request.cancelled && request.cancelled()))) {
          stopped = true;
          break;
        }
        const double value = RedundancyValue(ws, column, k, samples, settings.respect_limits);
        ChainLines six;
        if (!ReadChainLines(model, ws, column, value, &six, &why)) return refuse(why);
        const Classified c = SolveSix(ws, six, target, column, value, collector);
        if (c.geometry != ChainGeometry::kNone && result->geometry == ChainGeometry::kNone) {
          result->geometry = c.geometry;
          result->geometry_reversed = c.reversed;
        }
      }
    }
  }
  collector.Finish(result);
  if (stopped && result->solutions.empty()) result->stop_reason = StopReason::kDeadline;
  result->method = IkMethod::kAnalytic;
  return absl::OkStatus();
}

}  // namespace ik_internal

absl::StatusOr<ChainDescription> DescribeChain(const Model& model, std::string_view base,
                                               std::string_view tip, const Eigen::VectorXd& q,
                                               const std::vector<std::string>& locked_joints) {
  IkWorkspace ws(model);
  IkRequest request;
  request.base = std::string(base);
  request.tips = {std::string(tip)};
  request.locked_joints = locked_joints;
  IkTarget target;
  target.frame = std::string(tip);
  target.position = Eigen::Vector3d::Zero();
  target.orientation = Eigen::Quaterniond::Identity();
  request.targets = {target};
  if (q.size() != 0 && q.size() != model.nq) {
    return absl::InvalidArgumentError(
        absl::StrCat("q has size ", q.size(), ", the model needs nq = ", model.nq));
  }
  if (absl::Status s = ik_internal::SetUp(model, ws, request); !s.ok()) return s;
  ws.q_seed = q.size() != 0 ? q : NeutralConfiguration(model);
  ChainDescription out;
  const ik_internal::Task& task = ws.tasks[0];
  for (int32_t k = task.path_end - 1; k >= task.path_begin; --k) {
    out.joints.push_back(model.joint_names[ws.path[k].frame]);
  }
  ik_internal::ChainLines lines;
  std::string why;
  if (ws.cols == 2 && task.path_end - task.path_begin == 2) {
    bool revolute = true;
    for (int32_t k = task.path_begin; k < task.path_end; ++k) {
      const int f = ws.path[k].frame;
      revolute =
          revolute && model.joint_type[f] == JointType::kRevolute && model.mimic_leader[f] < 0;
    }
    if (revolute) {
      out.geometry = ChainGeometry::kTwoLinkPlanar;
      out.max_solutions = 2;
      return out;
    }
  }
  if (ws.cols != 6 && ws.cols != 7) {
    out.reason = absl::StrCat(ws.cols,
                              " degrees of freedom move; the closed form needs 6 revolute joints "
                              "(7 with a sampled redundancy joint)");
    return out;
  }
  if (!ik_internal::ReadChainLines(model, ws, -1, 0.0, &lines, &why)) {
    out.reason = why;
    return out;
  }
  if (ws.cols == 6) {
    const ik_internal::Classified c = ik_internal::Classify(ik_internal::FirstSix(lines), &why);
    out.geometry = c.geometry;
    out.reversed = c.reversed;
    if (c.geometry == ChainGeometry::kNone) {
      out.reason = why;
    } else {
      out.max_solutions = 8;
    }
    return out;
  }
  absl::Status status;
  const int column =
      ik_internal::ChooseRedundancyColumn(model, ws, ik_internal::Settings(), "", &why, &status);
  if (column < 0) {
    out.reason = why;
    return out;
  }
  ik_internal::ChainLines six;
  const double value = ws.q_seed[ws.columns[column].q];
  ik_internal::ReadChainLines(model, ws, column, value, &six, &why);
  const ik_internal::Classified c = ik_internal::Classify(ik_internal::FirstSix(six), nullptr);
  out.geometry = c.geometry;
  out.reversed = c.reversed;
  out.redundancy_joint = model.joint_names[ws.columns[column].frame];
  out.max_solutions = 8;
  return out;
}

}  // namespace kin
