// SPDX-License-Identifier: Apache-2.0
// File: kinematics/ik/subproblems.cc
//
// See subproblems.h. Each subproblem is reduced to the one equation a cos + b sin = c in the
// plane orthogonal to the rotation axis.

#include "kinematics/ik/subproblems.h"

#include <algorithm>
#include <cmath>

namespace kin {
namespace ik_internal {
namespace {

// Relative closeness to a tangency accepted as the double root (see the header).
constexpr double kTangency = 1e-6;
// A vector shorter than this (relative to the problem's scale) is on the axis.
constexpr double kOnAxis = 1e-12;

// The part of v orthogonal to unit k.
Eigen::Vector3d Orthogonal(const Eigen::Vector3d& k, const Eigen::Vector3d& v) {
  return v - k * k.dot(v);
}

}  // namespace

Eigen::Matrix3d AxisRotation(const Eigen::Vector3d& k, double theta) {
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  const double t = 1.0 - c;
  Eigen::Matrix3d r;
  r << c + t * k.x() * k.x(), t * k.x() * k.y() - s * k.z(), t * k.x() * k.z() + s * k.y(),
      t * k.x() * k.y() + s * k.z(), c + t * k.y() * k.y(), t * k.y() * k.z() - s * k.x(),
      t * k.x() * k.z() - s * k.y(), t * k.y() * k.z() + s * k.x(), c + t * k.z() * k.z();
  return r;
}

double Subproblem1(const Eigen::Vector3d& k, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                   double fallback, bool* degenerate) {
  const Eigen::Vector3d a = Orthogonal(k, p1);
  const Eigen::Vector3d b = Orthogonal(k, p2);
  const double scale = std::max({1.0, p1.norm(), p2.norm()});
  if (a.norm() <= kOnAxis * scale || b.norm() <= kOnAxis * scale) {
    *degenerate = true;
    return fallback;
  }
  return std::atan2(k.dot(a.cross(b)), a.dot(b));
}

int SolveCosSin(double a, double b, double c, double fallback, double out[2], bool* degenerate) {
  const double r = std::hypot(a, b);
  const double scale = std::max({1.0, std::abs(c), r});
  if (r <= kOnAxis * scale) {
    *degenerate = true;
    if (std::abs(c) <= kTangency * scale) {
      out[0] = fallback;
      return 1;
    }
    return 0;
  }
  double x = c / r;
  if (std::abs(x) > 1.0) {
    if (std::abs(x) > 1.0 + kTangency) return 0;
    x = x > 0.0 ? 1.0 : -1.0;
  }
  const double phi = std::atan2(b, a);
  const double alpha = std::acos(x);
  out[0] = std::remainder(phi + alpha, 2.0 * M_PI);
  if (alpha == 0.0 || alpha == M_PI) return 1;
  out[1] = std::remainder(phi - alpha, 2.0 * M_PI);
  return 2;
}

int Subproblem3(const Eigen::Vector3d& k, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                double d, double fallback, double out[2], bool* degenerate) {
  // |R p1 - p2|^2 = |a|^2 + |b|^2 + (k.(p1 - p2))^2 - 2 (R a).b with a, b the orthogonal parts.
  const Eigen::Vector3d a = Orthogonal(k, p1);
  const Eigen::Vector3d b = Orthogonal(k, p2);
  const double along = k.dot(p1 - p2);
  const double c = 0.5 * (a.squaredNorm() + b.squaredNorm() + along * along - d * d);
  // (R a).b = cos a.b + sin (k x a).b
  return SolveCosSin(a.dot(b), k.cross(a).dot(b), c, fallback, out, degenerate);
}

int Subproblem4(const Eigen::Vector3d& h, const Eigen::Vector3d& k, const Eigen::Vector3d& p,
                double d, double fallback, double out[2], bool* degenerate) {
  // h . R p = (k.p)(h.k) + cos h.a + sin h.(k x p), a the orthogonal part of p.
  const Eigen::Vector3d a = Orthogonal(k, p);
  return SolveCosSin(h.dot(a), h.dot(k.cross(p)), d - k.dot(p) * h.dot(k), fallback, out,
                     degenerate);
}

int Subproblem2(const Eigen::Vector3d& k1, const Eigen::Vector3d& p1, const Eigen::Vector3d& k2,
                const Eigen::Vector3d& p2, double fallback1, double fallback2, double theta1[2],
                double theta2[2], bool* degenerate) {
  // The common point x: k1.x = k1.p1, k2.x = k2.p2, |x|^2 = n2; x = alpha k1 + beta k2 +
  // gamma (k1 x k2).
  const double a1 = k1.dot(p1);
  const double a2 = k2.dot(p2);
  const double c = k1.dot(k2);
  const Eigen::Vector3d n = k1.cross(k2);
  const double den = n.squaredNorm();  // 1 - c^2
  if (den <= kOnAxis) return 0;
  const double alpha = (a1 - c * a2) / den;
  const double beta = (a2 - c * a1) / den;
  const Eigen::Vector3d x0 = alpha * k1 + beta * k2;
  const double n2 = 0.5 * (p1.squaredNorm() + p2.squaredNorm());
  double g2 = (n2 - x0.squaredNorm()) / den;
  int count = 2;
  if (g2 <= 0.0) {
    if (g2 < -kTangency * std::max(1.0, n2) / den) return 0;
    g2 = 0.0;
    count = 1;
  }
  const double gamma = std::sqrt(g2);
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d x = x0 + (i == 0 ? gamma : -gamma) * n;
    theta1[i] = Subproblem1(k1, p1, x, fallback1, degenerate);
    theta2[i] = Subproblem1(k2, p2, x, fallback2, degenerate);
  }
  return count;
}

}  // namespace ik_internal
}  // namespace kin
