// SPDX-License-Identifier: Apache-2.0
// File: kinematics/ik/pseudoinverse.cc
//
// pseudoinverse: the lecture's iteration q <- q + gamma J^+ e with
//   J^+ = J^T (J J^T)^-1 when n >= m,  (J^T J)^-1 J^T when n < m
// (through a Cholesky factorization of the smaller normal matrix, with a relative 1e-12
// regularization so that it stays defined at singularities) and the lecture's column removal at
// joint limits. As a safeguard against the huge steps near singularities the lecture warns about,
// a step whose largest component exceeds 0.5 (rad or m) is scaled down to it.

#include <algorithm>
#include <cmath>

#include "kinematics/ik/common.h"

namespace kin {
namespace ik_internal {

AttemptStop RunPseudoinverse(const Model& model, IkWorkspace& ws, const Settings& settings,
                             Budget& budget) {
  constexpr double kMaxStep = 0.5;
  AttemptLoop loop(settings, budget, /*window=*/16, /*decrease=*/0.9);
  if (!loop.Start(model, ws)) return loop.stop();
  while (loop.Next()) {
    TaskJacobian(model, ws);
    ws.limit_holds += SolveStep(ws, ws.q, 0.0, settings.respect_limits);
    double scale = settings.step_length;
    const double largest = ws.step.head(ws.cols).cwiseAbs().maxCoeff() * scale;
    if (largest > kMaxStep) scale *= kMaxStep / largest;
    ws.step *= scale;
    if (!loop.StepAndEnd(model, ws)) return loop.stop();
  }
  return loop.stop();
}

}  // namespace ik_internal
}  // namespace kin
