// SPDX-License-Identifier: Apache-2.0
// File: kinematics/ik/analytic_geometry.h
//
// Internal to kin_lib: the chain geometry the closed form works on (analytic_geometry.cc) and
// the solvers over it (analytic.cc). A chain is read as lines: each moving joint's axis (unit
// direction and a point, world coordinates) at the chain's zero configuration (every other joint
// at its seed value), and the tool's world pose there; forward kinematics is then the product of
// exponentials T(q) = exp(xi_1 q_1) ... exp(xi_n q_n) M.

#ifndef KINEMATICS_IK_ANALYTIC_GEOMETRY_H_
#define KINEMATICS_IK_ANALYTIC_GEOMETRY_H_

#include <array>
#include <string>

#include <Eigen/Core>

#include "kinematics/ik/analytic.h"
#include "kinematics/ik/ik_workspace.h"
#include "kinematics/model.h"
#include "kinematics/pose.h"

namespace kin {
namespace ik_internal {

// A joint axis: unit direction and a point on it.
struct Line {
  Eigen::Vector3d h = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

// ChainLines: the moving joints of a one-target chain, base to tip.
struct ChainLines {
  int n = 0;                     // moving joints (6, or 7 for a redundant arm)
  std::array<Line, 7> lines;     // base to tip
  std::array<int32_t, 7> col;    // their columns in IkWorkspace::columns
  std::array<int32_t, 7> frame;  // the frames their joints move
  Pose tool;                     // world pose of the tool at the zero configuration
};

// Kin6: the kinematic parameters a 6R solver reads (IK-Geo's H and P): unit axes h[i] at the
// zero configuration, p[0] from the world origin to a point on axis 1, p[i] from the point on
// axis i to the point on axis i+1, p[6] from axis 6 to the tool point, and the tool rotation at
// zero, so that R_0T = rot(h1, t1) ... rot(h6, t6) r6t and
// p_0T = p[0] + R_01 p[1] + ... + R_06 p[6]. Points are chosen (snapped within the tolerance)
// so that meeting axes share theirs and parallel axes are made exactly parallel; a joint whose
// axis was flipped to match has sign -1 (joint value = sign * t).
struct Kin6 {
  ChainGeometry geometry = ChainGeometry::kNone;
  std::array<Eigen::Vector3d, 6> h;
  std::array<Eigen::Vector3d, 7> p;
  Eigen::Matrix3d r6t = Eigen::Matrix3d::Identity();
  std::array<double, 6> sign = {1, 1, 1, 1, 1, 1};
};

// Classification of six lines; `reversed`: read from the tip.
struct Classified {
  ChainGeometry geometry = ChainGeometry::kNone;
  bool reversed = false;
};

// ReadChainLines
//
// The lines of the moving joints of ws.tasks[0]'s path from ws.q_seed with the moving joints at
// 0, except column `fixed_col` (-1: none) set to `fixed_value` and left out of the lines. False
// with `why` when a moving joint is not an independent revolute joint or the path does not
// hold all the moving joints.
bool ReadChainLines(const Model& model, IkWorkspace& ws, int fixed_col, double fixed_value,
                    ChainLines* out, std::string* why);

// Classify
//
// The closed form of six lines (and the tool pose), forward first, then reversed. When none
// applies and `reason` is not null, it receives every property that failed with its measured
// value (axes numbered 1..6 from the base).
Classified Classify(const std::array<Line, 6>& lines, std::string* reason);

// MakeKin6
//
// The solver's parameters for six lines and the tool pose under classification `c` (reversed
// chains are inverted: axes tip to base, the tool's inverse as the tool).
Kin6 MakeKin6(const std::array<Line, 6>& lines, const Pose& tool, const Classified& c);

// Solve6
//
// Every solution t (the solver's joint values, Kin6 order) of R_0T, p_0T; `fallback` are the
// solver-order values used for joints on a continuum (their seeds). Returns the count (<= 16);
// continuum[i] says candidate i used a fallback.
int Solve6(const Kin6& kin, const Eigen::Matrix3d& rotation, const Eigen::Vector3d& position,
           const std::array<double, 6>& fallback, std::array<std::array<double, 6>, 16>& out,
           std::array<bool, 16>& continuum);

}  // namespace ik_internal
}  // namespace kin

#endif  // KINEMATICS_IK_ANALYTIC_GEOMETRY_H_
