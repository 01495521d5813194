// File: kinematics/ik/jacobian_transpose.cc
//
// jacobian_transpose: the lecture's q <- q + gamma alpha J^T e, with the step length rule
// alpha = <e, J J^T e> / <J J^T e, J J^T e> (the exact minimizer of the linearized error along
// J^T e, Buss 2004). Joint limits: a joint at a limit whose step points outward has its column
// removed (step component zero, alpha recomputed, the lecture's rule); any other step that would
// pass a limit stops at the limit.

#include <algorithm>
#include <cmath>

#include "kinematics/ik/common.h"

namespace kin {
namespace ik_internal {

AttemptStop RunJacobianTranspose(const Model& model, IkWorkspace& ws, const Settings& settings,
                                 Budget& budget) {
  Evaluation ev = Evaluate(model, ws, settings, ws.q, ws.error);
  RecordBest(ws, ws.q, ev.cost);
  if (ev.converged) return AttemptStop::kConverged;
  if (ws.cols == 0) return AttemptStop::kStalled;
  constexpr int kWindow = 64;
  double window_cost = ev.cost;
  const int n = ws.cols;
  for (int it = 0; it < settings.attempt_iterations; ++it) {
    if (!budget.Tick()) return budget.stop();
    TaskJacobian(model, ws);
    ws.step.head(n).noalias() = ws.jacobian.transpose() * ws.error;
    if (settings.respect_limits) {
      for (int c = 0; c < n; ++c) {
        const Column& col = ws.columns[c];
        if (!col.bounded) continue;
        const double value = ws.q[col.q + col.sub];
        if ((value >= col.upper && ws.step[c] > 0.0) || (value <= col.lower && ws.step[c] < 0.0)) {
          ws.step[c] = 0.0;  // column removed
          ++ws.limit_holds;
        }
      }
    }
    ws.jdq.noalias() = ws.jacobian * ws.step;
    const double denom = ws.jdq.squaredNorm();
    if (!(denom > 0.0)) return AttemptStop::kStalled;
    const double alpha = ws.error.dot(ws.jdq) / denom;
    ws.step *= settings.step_length * alpha;
    IntegrateColumns(model, ws, ws.q, ws.step, settings.respect_limits, ws.q);
    ev = Evaluate(model, ws, settings, ws.q, ws.error);
    RecordBest(ws, ws.q, ev.cost);
    if (ev.converged) return AttemptStop::kConverged;
    if ((it + 1) % kWindow == 0) {
      if (!(ev.cost < 0.98 * window_cost)) return AttemptStop::kStalled;
      window_cost = ev.cost;
    }
  }
  return AttemptStop::kStalled;
}

}  // namespace ik_internal
}  // namespace kin
