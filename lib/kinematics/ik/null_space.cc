// SPDX-License-Identifier: Apache-2.0
// File: kinematics/ik/null_space.cc
//
// The null-space phase of a solve: once the first priority level has converged, the lower levels
// and the secondary objectives are improved without disturbing the levels above them. Each
// iteration builds the prioritized step of Siciliano & Slotine (1991) / Baerlocher & Boulic
// (2004):
//   dq_0 = J_0^+ e_0,            N_0 = I - J_0^+ J_0
//   dq_k = dq_{k-1} + (J_k N_{k-1})^+_damped (e_k - J_k dq_{k-1}),
//   N_k  = N_{k-1} - (J_k N_{k-1})^+ (J_k N_{k-1})
// then adds the objectives' descent direction projected by the last N, and takes the longest of
// the steps t * dq (t = 1, 1/2, ... 1/16) whose configuration, brought back onto level 0 by a
// few Gauss-Newton corrections (the null space is first order only), keeps level 0 within
// tolerance and is lexicographically better: a lower level may only improve when every level above
// it is unchanged (or within tolerance), the objectives only when every level is. The first-order
// null space makes the step cheap to accept; the acceptance test makes "never degrades a higher
// level" exact rather than first order. The phase stops when no step is accepted, at
// IkObjectives::max_iterations or when the solve's budget ends.
//
// This phase is not the hot path (only requests with priorities or objectives run it): it uses
// Eigen's dense decompositions and may allocate.

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Cholesky>

#include "kinematics/ik/common.h"
#include "kinematics/rotation.h"

namespace kin {
namespace ik_internal {
namespace {

// State of a configuration in the lexicographic order of the phase.
struct Merit {
  bool primary = false;         // level 0 within tolerance
  std::vector<double> costs;    // 0.5 |e_l|^2 of each lower level
  std::vector<char> converged;  // each lower level within tolerance
  double objective = 0.0;
};

// With A^+_mu = A^T (A A^T + mu I)^-1 = (A^T A + mu I)^-1 A^T (A: m x n), the step A^+_mu r
// (mu: `step_damping`) and the projector A^+_nu A (nu: `projector_damping`), each damping
// relative to 1 + the largest diagonal entry, through the smaller of the two systems (a level
// may have many more rows than columns) and without forming A^+ itself.
void DampedSolve(const Eigen::MatrixXd& a, const Eigen::VectorXd& r, double step_damping,
                 double projector_damping, Eigen::VectorXd* step, Eigen::MatrixXd* projector) {
  const bool by_rows = a.rows() <= a.cols();
  const Eigen::MatrixXd g =
      by_rows ? Eigen::MatrixXd(a * a.transpose()) : Eigen::MatrixXd(a.transpose() * a);
  const double scale = 1.0 + (g.rows() > 0 ? g.diagonal().maxCoeff() : 0.0);
  const auto damped = [&](double lambda) {
    Eigen::MatrixXd d = g;
    d.diagonal().array() += lambda * scale;
    return Eigen::LDLT<Eigen::MatrixXd>(d);
  };
  const Eigen::LDLT<Eigen::MatrixXd> for_step = damped(step_damping);
  const Eigen::LDLT<Eigen::MatrixXd> for_projector = damped(projector_damping);
  if (by_rows) {
    *step = a.transpose() * for_step.solve(r);
    *projector = a.transpose() * for_projector.solve(a);
  } else {
    *step = for_step.solve(a.transpose() * r);
    *projector = for_projector.solve(g);
  }
}

// Gradient of the posture and limit-centering objectives over the columns, and the diagonal of
// their Hessian (for a Newton-like step length).
void SimpleGradient(const IkWorkspace& ws, const IkRequest& request, const Eigen::VectorXd& q,
                    Eigen::VectorXd& g, Eigen::VectorXd& h, double* value = nullptr) {
  const IkObjectives& o = request.objectives;
  const Eigen::VectorXd& posture = o.posture.size() != 0 ? o.posture : ws.q_seed;
  g.setZero(ws.cols);
  h.setZero(ws.cols);
  for (int c = 0; c < ws.cols; ++c) {
    const Column& col = ws.columns[c];
    const bool scalar = col.type == JointType::kRevolute || col.type == JointType::kPrismatic ||
                        (col.type == JointType::kFree && col.sub < 3);
    if (o.posture_weight > 0.0) {
      double d = 0.0;
      if (scalar) {
        d = q[col.q + col.sub] - posture[col.q + col.sub];
        if (col.type == JointType::kRevolute && !col.bounded) d = WrapAngle(d);
      } else {
        const int off = col.type == JointType::kFree ? 3 : 0;
        const int k = col.sub - off;  // 0..2 within the rotation
        const Eigen::Quaterniond a = LoadQuaternion(q.data() + col.q + off).normalized();
        const Eigen::Quaterniond b = LoadQuaternion(posture.data() + col.q + off).normalized();
        d = QuatLog(b.conjugate() * a)[k];
      }
      g[c] += o.posture_weight * d;
      h[c] += o.posture_weight;
      if (value != nullptr) *value += 0.5 * o.posture_weight * d * d;
    }
    if (o.limit_centering_weight > 0.0 && scalar && std::isfinite(col.lower) &&
        std::isfinite(col.upper) && col.upper > col.lower) {
      const double range = col.upper - col.lower;
      const double mid = 0.5 * (col.lower + col.upper);
      const double x = (q[col.q + col.sub] - mid) / range;
      g[c] += o.limit_centering_weight * x / range;
      h[c] += o.limit_centering_weight / (range * range);
      if (value != nullptr) *value += 0.5 * o.limit_centering_weight * x * x;
    }
  }
}

// -log det(J_0 J_0^T + eps I) at the poses of the last Evaluate (Jacobian computed here).
double LogManipulability(const Model& model, IkWorkspace& ws) {
  TaskJacobian(model, ws);
  const Eigen::MatrixXd jj =
      ws.jacobian.topRows(ws.rows) * ws.jacobian.topRows(ws.rows).transpose();
  Eigen::LDLT<Eigen::MatrixXd> ldlt(jj + 1e-12 * Eigen::MatrixXd::Identity(jj.rows(), jj.rows()));
  double log_det = 0.0;
  const Eigen::VectorXd d = ldlt.vectorD();
  for (int i = 0; i < d.size(); ++i) log_det += std::log(std::max(d[i], 1e-300));
  return -log_det;
}

// Evaluates q: level 0 (into ws.error), the lower levels, the objectives.
Merit Measure(const Model& model, IkWorkspace& ws, const Settings& settings,
              const IkRequest& request, const Eigen::VectorXd& q) {
  Merit m;
  m.primary = Evaluate(model, ws, settings, q, ws.error).converged;
  Eigen::VectorXd e;
  for (size_t l = 1; l < ws.levels.size(); ++l) {
    const Level& level = ws.levels[l];
    e.setZero(std::max(level.rows, 1));
    m.converged.push_back(EvaluateTasks(ws, settings, level.task_begin, level.task_end, e));
    m.costs.push_back(0.5 * e.squaredNorm());
  }
  m.objective = ObjectiveValue(model, ws, request, q);
  return m;
}

// True when `b` is lexicographically better than `a` (see the file comment).
bool Better(const Merit& b, const Merit& a) {
  if (!b.primary) return false;
  for (size_t l = 0; l < a.costs.size(); ++l) {
    if (a.converged[l] && b.converged[l]) continue;  // tie: both within tolerance
    const double slack = 1e-12 * (1.0 + a.costs[l]);
    if (b.costs[l] < a.costs[l] - slack) return true;
    if (b.costs[l] > a.costs[l] + slack) return false;
  }
  return b.objective < a.objective - 1e-12 * (1.0 + std::abs(a.objective));
}

// Gradient of the manipulability objective over the columns by forward differences.
void ManipulabilityGradient(const Model& model, IkWorkspace& ws, const Settings& settings,
                            const Eigen::VectorXd& q, double weight, Eigen::VectorXd& g) {
  constexpr double kStep = 1e-6;
  Evaluate(model, ws, settings, q, ws.error);
  const double h0 = LogManipulability(model, ws);
  Eigen::VectorXd dq = Eigen::VectorXd::Zero(ws.cols);
  Eigen::VectorXd qh(q.size());
  for (int c = 0; c < ws.cols; ++c) {
    dq[c] = kStep;
    IntegrateColumns(ws, q, dq, /*respect_limits=*/false, qh);
    dq[c] = 0.0;
    Evaluate(model, ws, settings, qh, ws.error);
    g[c] += weight * (LogManipulability(model, ws) - h0) / kStep;
  }
}

// The prioritized step at q, with the objectives' projected descent when `with_objectives`.
Eigen::VectorXd PrioritizedStep(const Model& model, IkWorkspace& ws, const Settings& settings,
                                const IkRequest& request, const Eigen::VectorXd& q,
                                bool with_objectives) {
  const int n = ws.cols;
  Evaluate(model, ws, settings, q, ws.error);
  TaskJacobian(model, ws);
  const Eigen::MatrixXd j0 = ws.jacobian.topRows(ws.rows);
  Eigen::MatrixXd nullspace = Eigen::MatrixXd::Identity(n, n);
  Eigen::VectorXd dq = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd step;
  Eigen::MatrixXd projector;
  if (ws.rows > 0) {
    DampedSolve(j0, ws.error.head(ws.rows), 1e-10, 1e-10, &step, &projector);
    dq = step;
    nullspace -= projector;
  }
  Eigen::VectorXd e;
  Eigen::MatrixXd jl;
  for (size_t l = 1; l < ws.levels.size(); ++l) {
    const Level& level = ws.levels[l];
    if (level.rows == 0) continue;
    e.setZero(level.rows);
    jl.setZero(level.rows, n);
    EvaluateTasks(ws, settings, level.task_begin, level.task_end, e);
    TaskRows(model, ws, level.task_begin, level.task_end, jl);
    const Eigen::MatrixXd a = jl * nullspace;
    DampedSolve(a, e - jl * dq, 1e-6, 1e-10, &step, &projector);
    dq += step;
    nullspace -= projector;
  }
  const IkObjectives& o = request.objectives;
  if (with_objectives) {
    Eigen::VectorXd g, h;
    SimpleGradient(ws, request, q, g, h);
    if (o.manipulability_weight > 0.0) {
      ManipulabilityGradient(model, ws, settings, q, o.manipulability_weight, g);
      h.array() += o.manipulability_weight;
    }
    Eigen::VectorXd descent = -(g.array() / (h.array() + 1e-12)).matrix();
    const double largest = descent.cwiseAbs().maxCoeff();
    if (largest > 0.5) descent *= 0.5 / largest;  // radians / metres per iteration
    dq += nullspace * descent;
  }
  return dq;
}

// Brings q back within tolerance of level 0 after a null-space step moved it off to second
// order: a few Gauss-Newton steps on level 0 alone (with the lecture's column removal at
// limits). True when level 0 is within tolerance.
bool CorrectLevelZero(const Model& model, IkWorkspace& ws, const Settings& settings,
                      Eigen::VectorXd& q) {
  constexpr int kCorrections = 6;
  for (int k = 0; k < kCorrections; ++k) {
    if (Evaluate(model, ws, settings, q, ws.error).converged) return true;
    TaskJacobian(model, ws);
    SolveStep(ws, q, 0.0, settings.respect_limits);
    IntegrateColumns(ws, q, ws.step, settings.respect_limits, q);
  }
  return Evaluate(model, ws, settings, q, ws.error).converged;
}

}  // namespace

double ObjectiveValue(const Model& model, IkWorkspace& ws, const IkRequest& request,
                      const Eigen::VectorXd& q) {
  const IkObjectives& o = request.objectives;
  double value = 0.0;
  if (o.posture_weight > 0.0 || o.limit_centering_weight > 0.0) {
    Eigen::VectorXd g, h;
    SimpleGradient(ws, request, q, g, h, &value);
  }
  if (o.manipulability_weight > 0.0) {
    Settings settings;
    Evaluate(model, ws, settings, q, ws.error);
    value += o.manipulability_weight * LogManipulability(model, ws);
  }
  return value;
}

double LowerLevelsCost(const Model& model, IkWorkspace& ws, const Settings& settings,
                       const Eigen::VectorXd& q, bool* converged) {
  ChainFk(model, ws, q);
  *converged = true;
  double cost = 0.0;
  Eigen::VectorXd e;
  for (size_t l = 1; l < ws.levels.size(); ++l) {
    const Level& level = ws.levels[l];
    e.setZero(std::max(level.rows, 1));
    if (!EvaluateTasks(ws, settings, level.task_begin, level.task_end, e)) *converged = false;
    cost += 0.5 * e.squaredNorm();
  }
  return cost;
}

int RefineInNullSpace(const Model& model, IkWorkspace& ws, const Settings& settings,
                      const IkRequest& request, Budget& budget) {
  if (ws.cols == 0) return 0;
  Eigen::VectorXd q = ws.q_found;
  Eigen::VectorXd trial(q.size());
  Merit current = Measure(model, ws, settings, request, q);
  // Two stages: the lower levels alone until they converge or stop improving, then the
  // objectives too. A large objective step added to a level's correction could otherwise make
  // every step length fail the level's test and stall it.
  const bool has_objectives = request.objectives.posture_weight > 0.0 ||
                              request.objectives.limit_centering_weight > 0.0 ||
                              request.objectives.manipulability_weight > 0.0;
  const auto all_levels = [](const Merit& m) {
    for (char c : m.converged) {
      if (!c) return false;
    }
    return true;
  };
  bool objectives = !has_objectives ? false : all_levels(current);
  // Stall rule: the total lower-level cost plus objective must fall by 1e-6 (relative) every
  // kWindow iterations
  constexpr int kWindow = 10;
  // (the levels' cost alone in the first stage: the objectives may rise meanwhile).
  const auto total = [&objectives](const Merit& m) {
    double t = objectives ? m.objective : 0.0;
    for (double c : m.costs) t += c;
    return t;
  };
  double window_start = total(current);
  int iterations = 0;
  // The clock is read every step length here: one costs a few Jacobians and dense
  // decompositions, far more than a solver iteration.
  while (iterations < request.objectives.max_iterations && budget.Tick() && !budget.Expired()) {
    ++iterations;
    const Eigen::VectorXd step = PrioritizedStep(model, ws, settings, request, q, objectives);
    bool accepted = false;
    for (double t = 1.0; t >= 1.0 / 16.0 && !accepted && !budget.Expired(); t *= 0.5) {
      IntegrateColumns(ws, q, t * step, settings.respect_limits, trial);
      if (!CorrectLevelZero(model, ws, settings, trial)) continue;
      if (ws.max_joint_step > 0.0 && MaxJointStep(ws, trial, ws.q_seed) > ws.max_joint_step) {
        continue;  // the request's bound on the change from the seed holds here too
      }
      Merit next = Measure(model, ws, settings, request, trial);
      if (Better(next, current)) {
        q = trial;
        current = std::move(next);
        accepted = true;
      }
    }
    bool stalled = !accepted;
    if (accepted && iterations % kWindow == 0) {
      const double now = total(current);
      stalled = !(now < window_start - 1e-6 * std::abs(window_start));
      window_start = now;
    }
    if (stalled) {
      if (objectives || !has_objectives) break;
      objectives = true;  // the levels are done: the objectives' stage
      window_start = total(current);
    } else if (!objectives && has_objectives && all_levels(current)) {
      objectives = true;
      window_start = total(current);
    }
  }
  ws.q_found = q;
  return iterations;
}

}  // namespace ik_internal
}  // namespace kin
