// SPDX-License-Identifier: Apache-2.0
// File: kinematics/ik/analytic.h
//
// Closed-form inverse kinematics of 6-axis arms by geometric subproblems (Paden-Kahan; the
// decomposition IK-Geo, Elias & Wen 2022, uses): the geometry of a chain is read from the
// compiled model (joint axes and points at the zero configuration of the chain, every other
// joint at its seed value), recognized within a tolerance, and the pose equation split into
// subproblems that each have 0, 1 or 2 exact solutions, so every solution is found:
//
//   kSphericalWristParallel     axes 4, 5, 6 meet in one point and axes 2, 3 are parallel
//                               (PUMA, ABB IRB, KUKA KR, Fanuc, Staubli): up to 8 solutions
//   kSphericalWristIntersecting axes 4, 5, 6 meet and axes 1, 2 meet: up to 8
//   kThreeParallel              axes 2, 3, 4 parallel and axes 5, 6 meet (the UR family): up to 8
//
// Each also read from the tip to the base (`reversed`: a spherical shoulder is a spherical wrist
// of the reversed chain). A 7-joint chain is parameterized by one joint (ChainDescription::
// redundancy_joint) whose locking leaves one of these. SolveIk's method kAnalytic (ik.h) is the
// entry point for solving; this header describes chains.
//
// Tolerance: axes are parallel when the sine of their angle is below 1e-6, lines meet when they
// pass within 1e-6 m of a common point; the closed form then solves the nearby exact geometry
// and each solution is polished on the real model by Gauss-Newton steps and verified by forward
// kinematics.

#ifndef KINEMATICS_IK_ANALYTIC_H_
#define KINEMATICS_IK_ANALYTIC_H_

#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "kinematics/model.h"

namespace kin {

// ChainGeometry: the class of closed form a chain admits.
enum class ChainGeometry {
  kNone,           // no closed form (ChainDescription::reason says which property is missing)
  kTwoLinkPlanar,  // two parallel revolute joints, position only (IkMethod::kAnalytic2Link)
  kSphericalWristParallel,
  kSphericalWristIntersecting,
  kThreeParallel,
};

// "none", "two_link_planar", "spherical_wrist_parallel", "spherical_wrist_intersecting",
// "three_parallel".
const char* ChainGeometryName(ChainGeometry geometry);

// Geometric tolerances of the recognition (see the file comment).
inline constexpr double kAnalyticAxisTolerance = 1e-6;   // sine of the angle between axes
inline constexpr double kAnalyticPointTolerance = 1e-6;  // metres

// ChainDescription: what DescribeChain found.
struct ChainDescription {
  ChainGeometry geometry = ChainGeometry::kNone;
  // The property holds for the chain read from the tip to the base; it is solved that way.
  bool reversed = false;
  std::vector<std::string> joints;  // the moving joints, base to tip
  // 7 joints: the joint whose value is sampled (the other six have the closed form).
  std::string redundancy_joint;
  int max_solutions = 0;  // per pose (per sampled value for 7 joints): 8, or 2 for two-link
  // kNone: why, naming each property checked with its measured value (for example "axes 4, 5,
  // 6 do not meet: they pass 0.0114 m from their nearest common point").
  std::string reason;
};

// DescribeChain
//
// The closed form SolveIk's method kAnalytic would use for the chain `base` -> `tip` (base
// empty: the root; names as IkRequest::base / tips), with the joints not on the chain (and
// those in `locked_joints`) at their values in `q` (size nq; empty: the zero configuration).
// Status codes: kNotFound for unknown frames or joints, kInvalidArgument when `base` is not an
// ancestor of `tip` or `q` has the wrong size. A chain without a closed form is not an error:
// geometry kNone and the reason.
[[nodiscard]] absl::StatusOr<ChainDescription> DescribeChain(
    const Model& model, std::string_view base, std::string_view tip,
    const Eigen::VectorXd& q = Eigen::VectorXd(),
    const std::vector<std::string>& locked_joints = {});

}  // namespace kin

#endif  // KINEMATICS_IK_ANALYTIC_H_
