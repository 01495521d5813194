// SPDX-License-Identifier: Apache-2.0
// File: kinematics/ik/damped_least_squares.cc
//
// damped_least_squares: Levenberg-Marquardt on the weighted task error with adaptive damping.
// Each iteration solves (J^T J + lambda I) dq = J^T e through the smaller normal system, with the
// lecture's column removal at joint limits, evaluates the candidate and compares the actual cost
// decrease with the one the linear model predicts (gain ratio rho). Accepted steps shrink lambda
// by max(1/3, 1 - (2 rho - 1)^3), rejected ones grow it by nu (doubling), as in Nielsen (1999) /
// Madsen, Nielsen & Tingleff "Methods for non-linear least squares problems". An attempt counts
// as stalled after many consecutive rejections or when the cost stops falling; SolveIk then
// restarts from a random configuration.

#include <algorithm>
#include <cmath>

#include "kinematics/ik/common.h"

namespace kin {
namespace ik_internal {

AttemptStop RunDampedLeastSquares(const Model& model, IkWorkspace& ws, const Settings& settings,
                                  Budget& budget) {
  // The cost must fall below 70 % every 8 iterations.
  AttemptLoop loop(settings, budget, /*window=*/8, /*decrease=*/0.7);
  Evaluation ev;
  if (!loop.Start(model, ws, &ev)) return loop.stop();
  // Initial damping relative to the largest diagonal entry of J^T W J (tuned on kin-ikbench:
  // 1e-2 needs about half the iterations of the textbook 1e-3 on these arms).
  constexpr double kInitialDamping = 1e-2;
  TaskJacobian(model, ws);
  double max_diag = 0.0;
  for (int c = 0; c < ws.cols; ++c) {
    max_diag = std::max(max_diag, ws.jacobian.col(c).squaredNorm());
  }
  double lambda =
      settings.initial_damping > 0.0 ? settings.initial_damping : kInitialDamping * max_diag;
  lambda = std::max(lambda, 1e-12);
  double nu = 2.0;
  constexpr double kMaxNu = 1e5;  // ~16 rejections in a row: stalled
  while (loop.Next()) {
    ws.limit_holds += SolveStep(ws, ws.q, lambda, settings.respect_limits);
    ws.jdq.noalias() = ws.jacobian * ws.step;
    const double predicted = ws.error.dot(ws.jdq) - 0.5 * ws.jdq.squaredNorm();
    IntegrateColumns(ws, ws.q, ws.step, settings.respect_limits, ws.q_trial);
    const Evaluation trial = Evaluate(model, ws, settings, ws.q_trial, ws.error_trial);
    const double actual = ev.cost - trial.cost;
    if (actual > 0.0) {  // accepted: the gain ratio sets the next damping
      ws.q.swap(ws.q_trial);
      ws.error.swap(ws.error_trial);
      ev = trial;
      if (!ev.converged) {
        TaskJacobian(model, ws);
        const double rho = predicted > 0.0 ? actual / predicted : 1.0;
        const double t = 2.0 * rho - 1.0;
        lambda *= std::max(1.0 / 3.0, 1.0 - t * t * t);
        lambda = std::max(lambda, 1e-12);
        nu = 2.0;
      }
    } else {  // rejected: ws.q (and ev) stay, the damping grows
      lambda *= nu;
      nu *= 2.0;
      if (nu > kMaxNu || !std::isfinite(lambda)) return AttemptStop::kStalled;
    }
    if (!loop.End(ws, ev)) return loop.stop();
  }
  return loop.stop();
}

}  // namespace ik_internal
}  // namespace kin
