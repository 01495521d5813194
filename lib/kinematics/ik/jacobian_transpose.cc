// SPDX-License-Identifier: Apache-2.0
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
  AttemptLoop loop(settings, budget, /*window=*/64, /*decrease=*/0.98);
  if (!loop.Start(model, ws)) return loop.stop();
  const int n = ws.cols;
  while (loop.Next()) {
    TaskJacobian(model, ws);
    ws.step.head(n).noalias() = ws.jacobian.transpose() * ws.error;
    if (ws.weighted) {  // the weighted metric: dq = W^-1 J^T e
      ws.step.head(n).array() *= ws.column_scale.head(n).array().square();
    }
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
    if (!loop.StepAndEnd(model, ws)) return loop.stop();
  }
  return loop.stop();
}

}  // namespace ik_internal
}  // namespace kin
