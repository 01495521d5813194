// SPDX-License-Identifier: Apache-2.0
// File: kinematics/ik/subproblems.h
//
// The Paden-Kahan subproblems the closed-form solvers (analytic_6r.cc) are made of: rotations
// about known unit axes that bring vectors to known places. Each returns every exact solution
// (0, 1 or 2); none allocates. Internal to kin_lib (tests reach it for checks against
// constructed problems).
//
// `rot(k, theta)` below is the rotation by theta about unit axis k (right hand).
//
// Near a tangency (the two solutions merging) rounding can push a problem just past it; a
// problem within a relative 1e-6 of one is given its double root, so the caller's verification
// by forward kinematics (and polish) decides, rather than a solution being lost.
//
// Degenerate: when the angle is not determined (a vector on the rotation axis), the solution is
// a continuum; the functions then return the caller's `fallback` angle and set *degenerate.

#ifndef KINEMATICS_IK_SUBPROBLEMS_H_
#define KINEMATICS_IK_SUBPROBLEMS_H_

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace kin {
namespace ik_internal {

// rot(k, theta) for unit k (Rodrigues).
Eigen::Matrix3d AxisRotation(const Eigen::Vector3d& k, double theta);

// Subproblem 1: theta minimizing |rot(k, theta) p1 - p2| (exact when p1 and p2 have equal
// components along k and equal distances to it).
double Subproblem1(const Eigen::Vector3d& k, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                   double fallback, bool* degenerate);

// The angles theta with a cos(theta) + b sin(theta) = c, in (-pi, pi]; returns how many (0, 1,
// 2). a = b = 0: *degenerate set (every angle when c = 0; returns 1 with `fallback` then, 0
// otherwise).
int SolveCosSin(double a, double b, double c, double fallback, double out[2], bool* degenerate);

// Subproblem 3: theta with |rot(k, theta) p1 - p2| = d (d >= 0).
int Subproblem3(const Eigen::Vector3d& k, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                double d, double fallback, double out[2], bool* degenerate);

// Subproblem 4: theta with h . rot(k, theta) p = d.
int Subproblem4(const Eigen::Vector3d& h, const Eigen::Vector3d& k, const Eigen::Vector3d& p,
                double d, double fallback, double out[2], bool* degenerate);

// Subproblem 2: (theta1, theta2) with rot(k1, theta1) p1 = rot(k2, theta2) p2, k1 and k2 not
// parallel; p1 and p2 should have equal norms (their mean square norm is used). Returns the
// number of pairs (0, 1, 2). `fallback1` / `fallback2` for a vector on its axis.
int Subproblem2(const Eigen::Vector3d& k1, const Eigen::Vector3d& p1, const Eigen::Vector3d& k2,
                const Eigen::Vector3d& p2, double fallback1, double fallback2, double theta1[2],
                double theta2[2], bool* degenerate);

}  // namespace ik_internal
}  // namespace kin

#endif  // KINEMATICS_IK_SUBPROBLEMS_H_
