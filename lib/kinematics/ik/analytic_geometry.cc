// SPDX-License-Identifier: Apache-2.0
// File: kinematics/ik/analytic_geometry.cc
//
// The geometry of a chain for the closed form (analytic_geometry.h): its lines, their
// classification, the solver parameters, and the three 6R solvers. Notation as in Kin6; below,
// axes are numbered 1..6 in comments and 0..5 in code, R_ij = rot(h_{i+1}, t_{i+1}) ...
// rot(h_j, t_j), and R_06 = R_0T r6t^T is known from the target.
//
//   three_parallel (h2 = h3 = h4, axes 5 and 6 meet: p[5] = 0). With w = p_0T - R_06 p[6] - p[0]
//   (the point where axes 5 and 6 meet, from axis 1's point):
//     h2 . rot(h1, -t1) w = h2 . (p[1] + p[2] + p[3] + p[4])      subproblem 4 -> t1 (2)
//     h2 . rot(h5, t5) h6 = h2 . R_01^T R_06 h6                   subproblem 4 -> t5 (2)
//     rot(h6, -t6) rot(h5, -t5) h2 = R_06^T R_01 h2               subproblem 1 -> t6
//     R_14 = R_01^T R_06 R_56^T R_45^T = rot(h2, t2 + t3 + t4)   subproblem 1 -> the sum
//     |p[2] + rot(h3, t3) p[3]| = |R_01^T w - p[1] - R_14 p[4]|   subproblem 3 -> t3 (2)
//     rot(h2, t2) (p[2] + R_23 p[3]) = that vector                subproblem 1 -> t2
//   spherical wrist (axes 4, 5, 6 meet: p[4] = p[5] = 0), wrist centre pw = p_0T - R_06 p[6] -
//   p[0]:
//     parallel (h2 = h3):
//       h2 . rot(h1, -t1) pw = h2 . (p[1] + p[2] + p[3])          subproblem 4 -> t1 (2)
//       |p[2] + rot(h3, t3) p[3]| = |rot(h1, -t1) pw - p[1]|      subproblem 3 -> t3 (2)
//       rot(h2, t2) (p[2] + R_23 p[3]) = rot(h1, -t1) pw - p[1]   subproblem 1 -> t2
//     intersecting (axes 1 and 2 meet: p[1] = 0):
//       |p[2] + rot(h3, t3) p[3]| = |pw|                          subproblem 3 -> t3 (2)
//       rot(h1, -t1) pw = rot(h2, t2) (p[2] + R_23 p[3])          subproblem 2 -> t1, t2 (2)
//     then the wrist, R_36 = R_03^T R_06:
//       rot(h4, -t4) R_36 h6 = rot(h5, t5) h6                     subproblem 2 -> t4, t5 (2)
//       rot(h6, t6) y = R_35^T R_36 y  (y orthogonal to h6)       subproblem 1 -> t6

#include "kinematics/ik/analytic_geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "kinematics/ik/common.h"
#include "kinematics/ik/subproblems.h"

namespace kin {
namespace ik_internal {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

using Lines6 = std::array<Line, 6>;

double AxisSine(const Line& a, const Line& b) { return a.h.cross(b.h).norm(); }
bool Parallel(const Line& a, const Line& b) { return AxisSine(a, b) < kAnalyticAxisTolerance; }

// Distance between two lines (parallel ones included).
double LineDistance(const Line& a, const Line& b) {
  const Vector3d d = b.point - a.point;
  const Vector3d n = a.h.cross(b.h);
  const double s = n.norm();
  if (s < kAnalyticAxisTolerance) return (d - a.h * a.h.dot(d)).norm();
  return std::abs(d.dot(n)) / s;
}

// Distance from point x to line l.
double PointLineDistance(const Vector3d& x, const Line& l) {
  const Vector3d d = x - l.point;
  return (d - l.h * l.h.dot(d)).norm();
}

// The point nearest (least squares) to the given non-parallel lines, and its largest distance
// to them.
Vector3d NearestPoint(const Line* const* lines, int n, double* max_distance) {
  Matrix3d a = Matrix3d::Zero();
  Vector3d b = Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    const Matrix3d proj = Matrix3d::Identity() - lines[i]->h * lines[i]->h.transpose();
    a += proj;
    b += proj * lines[i]->point;
  }
  Vector3d x = a.ldlt().solve(b);
  *max_distance = 0.0;
  for (int i = 0; i < n; ++i) {
    *max_distance = std::max(*max_distance, PointLineDistance(x, *lines[i]));
  }
  return x;
}

// Properties, each appending its failure to `why` (when not null) in the original numbering:
// `number` maps solver index 0..5 to the axis number the user sees.
struct Checker {
  const Lines6& l;
  const int* number;
  std::string* why;

  bool Fail(const std::string& text) const {
    if (why != nullptr) {
      if (!why->empty()) absl::StrAppend(why, "; ");
      absl::StrAppend(why, text);
    }
    return false;
  }
  bool ParallelAxes(int i, int j) const {
    if (Parallel(l[i], l[j])) return true;
    return Fail(absl::StrFormat("axes %d, %d are not parallel (%.3g rad apart)", number[i],
                                number[j], std::asin(std::min(1.0, AxisSine(l[i], l[j])))));
  }
  bool NotParallel(int i, int j) const {
    if (!Parallel(l[i], l[j])) return true;
    return Fail(absl::StrFormat("axes %d, %d are parallel", number[i], number[j]));
  }
  bool Meet(int i, int j) const {
    if (!NotParallel(i, j)) return false;
    const double d = LineDistance(l[i], l[j]);
    if (d < kAnalyticPointTolerance) return true;
    return Fail(absl::StrFormat("axes %d, %d do not meet (%.4g m apart)", number[i], number[j], d));
  }
  // Consecutive axes i, j, k meet in one point (i and k may be parallel: that depends on j).
  bool Meet3(int i, int j, int k) const {
    if (!NotParallel(i, j) || !NotParallel(j, k)) return false;
    const Line* lines[3] = {&l[i], &l[j], &l[k]};
    double d = 0.0;
    NearestPoint(lines, 3, &d);
    if (d < kAnalyticPointTolerance) return true;
    return Fail(absl::StrFormat(
        "axes %d, %d, %d do not meet in one point (they pass %.4g m from their nearest common "
        "point)",
        number[i], number[j], number[k], d));
  }
  // Parallel axes i, j at a distance (subproblem 3 needs a link between them).
  bool Apart(int i, int j) const {
    const double d = LineDistance(l[i], l[j]);
    if (d >= kAnalyticPointTolerance) return true;
    return Fail(absl::StrFormat("axes %d, %d coincide", number[i], number[j]));
  }
  // The point where i, j, k meet is off axis m (else joint m cannot move it).
  bool Off(int i, int j, int k, int m) const {
    const Line* lines[3] = {&l[i], &l[j], &l[k]};
    double d = 0.0;
    const Vector3d x = NearestPoint(lines, 3, &d);
    if (PointLineDistance(x, l[m]) >= kAnalyticPointTolerance) return true;
    return Fail(absl::StrFormat("the point where axes %d, %d, %d meet is on axis %d", number[i],
                                number[j], number[k], number[m]));
  }
  bool OffPair(int i, int j, int m) const {
    const Line* lines[2] = {&l[i], &l[j]};
    double d = 0.0;
    const Vector3d x = NearestPoint(lines, 2, &d);
    if (PointLineDistance(x, l[m]) >= kAnalyticPointTolerance) return true;
    return Fail(absl::StrFormat("the point where axes %d, %d meet is on axis %d", number[i],
                                number[j], number[m]));
  }
};

// The first class whose properties hold (each class's first failing property in *why).
ChainGeometry ClassifyOrdered(const Lines6& l, const int* number, std::string* why) {
  std::string three;
  std::string wrist;
  const Checker c3{l, number, why == nullptr ? nullptr : &three};
  if (c3.ParallelAxes(1, 2) && c3.ParallelAxes(1, 3) && c3.NotParallel(0, 1) && c3.Meet(4, 5) &&
      c3.NotParallel(1, 4) && c3.Apart(1, 2) && c3.Apart(2, 3)) {
    return ChainGeometry::kThreeParallel;
  }
  const Checker cw{l, number, why == nullptr ? nullptr : &wrist};
  if (cw.Meet3(3, 4, 5) && cw.Off(3, 4, 5, 2)) {
    std::string parallel;
    std::string meet;
    const Checker cp{l, number, why == nullptr ? nullptr : &parallel};
    if (cp.ParallelAxes(1, 2) && cp.NotParallel(0, 1) && cp.Apart(1, 2)) {
      return ChainGeometry::kSphericalWristParallel;
    }
    const Checker ci{l, number, why == nullptr ? nullptr : &meet};
    if (ci.Meet(0, 1) && ci.OffPair(0, 1, 2)) return ChainGeometry::kSphericalWristIntersecting;
    if (why != nullptr) {
      absl::StrAppend(&wrist, "spherical wrist, but not ", parallel, " and not ", meet);
    }
  }
  if (why != nullptr) {
    *why = absl::StrCat("not three_parallel: ", three, "; no spherical wrist: ", wrist);
  }
  return ChainGeometry::kNone;
}

// The lines read from the tip: axes in reverse order, expressed in the tool frame at zero (the
// inverse chain's world), directions negated.
Lines6 Reverse(const Lines6& l, const Pose& tool) {
  Lines6 r;
  const Matrix3d rt = tool.rotation.transpose();
  for (int i = 0; i < 6; ++i) {
    r[i].h = -(rt * l[5 - i].h);
    r[i].point = rt * (l[5 - i].point - tool.translation);
  }
  return r;
}

Vector3d AnyOrthogonal(const Vector3d& k) {
  const Vector3d a = std::abs(k.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY();
  return k.cross(a).normalized();
}

// The solver's state while enumerating.
struct Enumeration {
  const Kin6& k;
  const Matrix3d& r06;
  const std::array<double, 6>& fb;
  std::array<std::array<double, 6>, 16>& out;
  std::array<bool, 16>& continuum;
  int count = 0;

  void Emit(const std::array<double, 6>& t, bool degenerate) {
    if (count >= 16) return;
    out[count] = t;
    continuum[count] = degenerate;
    ++count;
  }

  // Joints 4, 5, 6 of a spherical wrist, from t[0..2].
  void Wrist(std::array<double, 6> t, bool degenerate) {
    const Matrix3d r03 =
        AxisRotation(k.h[0], t[0]) * AxisRotation(k.h[1], t[1]) * AxisRotation(k.h[2], t[2]);
    const Matrix3d r36 = r03.transpose() * r06;
    double a[2];
    double b[2];
    bool deg = degenerate;
    const int n = Subproblem2(k.h[3], r36 * k.h[5], k.h[4], k.h[5], -fb[3], fb[4], a, b, &deg);
    for (int i = 0; i < n; ++i) {
      bool d = deg;
      t[3] = -a[i];
      t[4] = b[i];
      const Matrix3d r35 = AxisRotation(k.h[3], t[3]) * AxisRotation(k.h[4], t[4]);
      const Vector3d y = AnyOrthogonal(k.h[5]);
      t[5] = Subproblem1(k.h[5], y, r35.transpose() * r36 * y, fb[5], &d);
      Emit(t, d);
    }
  }

  void SphericalWristParallel(const Vector3d& pw) {
    const std::array<Vector3d, 7>& p = k.p;
    double s1[2];
    bool deg = false;
    const int n1 =
        Subproblem4(k.h[1], k.h[0], pw, k.h[1].dot(p[1] + p[2] + p[3]), -fb[0], s1, &deg);
    for (int i = 0; i < n1; ++i) {
      std::array<double, 6> t{};
      t[0] = -s1[i];
      const Vector3d u1 = AxisRotation(k.h[0], -t[0]) * pw - p[1];
      double s3[2];
      bool d3 = deg;
      const int n3 = Subproblem3(k.h[2], p[3], -p[2], u1.norm(), fb[2], s3, &d3);
      for (int j = 0; j < n3; ++j) {
        bool d2 = d3;
        t[2] = s3[j];
        const Vector3d v = p[2] + AxisRotation(k.h[2], t[2]) * p[3];
        t[1] = Subproblem1(k.h[1], v, u1, fb[1], &d2);
        Wrist(t, d2);
      }
    }
  }

  void SphericalWristIntersecting(const Vector3d& pw) {
    const std::array<Vector3d, 7>& p = k.p;
    double s3[2];
    bool deg = false;
    const int n3 = Subproblem3(k.h[2], p[3], -p[2], pw.norm(), fb[2], s3, &deg);
    for (int j = 0; j < n3; ++j) {
      std::array<double, 6> t{};
      t[2] = s3[j];
      const Vector3d v = p[2] + AxisRotation(k.h[2], t[2]) * p[3];
      double a[2];
      double b[2];
      bool d = deg;
      const int n = Subproblem2(k.h[0], pw, k.h[1], v, -fb[0], fb[1], a, b, &d);
      for (int i = 0; i < n; ++i) {
        t[0] = -a[i];
        t[1] = b[i];
        Wrist(t, d);
      }
    }
  }

  void ThreeParallel(const Vector3d& w) {
    const std::array<Vector3d, 7>& p = k.p;
    const Vector3d& h2 = k.h[1];
    double s1[2];
    bool deg = false;
    const int n1 = Subproblem4(h2, k.h[0], w, h2.dot(p[1] + p[2] + p[3] + p[4]), -fb[0], s1, &deg);
    for (int i = 0; i < n1; ++i) {
      std::array<double, 6> t{};
      t[0] = -s1[i];
      const Matrix3d r01 = AxisRotation(k.h[0], t[0]);
      const Matrix3d r16 = r01.transpose() * r06;
      double s5[2];
      bool d5 = deg;
      const int n5 = Subproblem4(h2, k.h[4], k.h[5], h2.dot(r16 * k.h[5]), fb[4], s5, &d5);
      for (int j = 0; j < n5; ++j) {
        bool d6 = d5;
        t[4] = s5[j];
        const Matrix3d r45 = AxisRotation(k.h[4], t[4]);
        t[5] = -Subproblem1(k.h[5], r45.transpose() * h2, r16.transpose() * h2, -fb[5], &d6);
        const Matrix3d r14 = r16 * AxisRotation(k.h[5], t[5]).transpose() * r45.transpose();
        const Vector3d y = AnyOrthogonal(h2);
        bool unused = false;
        const double sum = Subproblem1(h2, y, r14 * y, 0.0, &unused);
        const Vector3d u = r01.transpose() * w - p[1] - r14 * p[4];
        double s3[2];
        bool d3 = d6;
        const int n3 = Subproblem3(k.h[2], p[3], -p[2], u.norm(), fb[2], s3, &d3);
        for (int m = 0; m < n3; ++m) {
          bool d2 = d3;
          t[2] = s3[m];
          const Vector3d v = p[2] + AxisRotation(k.h[2], t[2]) * p[3];
          t[1] = Subproblem1(h2, v, u, fb[1], &d2);
          t[3] = std::remainder(sum - t[1] - t[2], 2.0 * kPi);
          Emit(t, d2);
        }
      }
    }
  }
};

}  // namespace

bool ReadChainLines(const Model& model, IkWorkspace& ws, int fixed_col, double fixed_value,
                    ChainLines* out, std::string* why) {
  const Task& task = ws.tasks[0];
  const int path_size = task.path_end - task.path_begin;
  if (path_size != ws.cols) {
    if (why != nullptr) {
      *why = absl::StrCat(ws.cols, " degrees of freedom move but ", path_size,
                          " are on the path to frame '", model.frame_names[task.frame], "'");
    }
    return false;
  }
  Eigen::VectorXd& q0 = ws.q_trial;
  q0 = ws.q_seed;
  for (const Column& c : ws.columns) q0[c.q] = 0.0;
  if (fixed_col >= 0) q0[ws.columns[fixed_col].q] = fixed_value;
  out->n = 0;
  // The path runs from the tip to the base.
  for (int32_t k = task.path_end - 1; k >= task.path_begin; --k) {
    const PathEntry& e = ws.path[k];
    if (model.joint_type[e.frame] != JointType::kRevolute || model.mimic_leader[e.frame] >= 0 ||
        e.multiplier != 1.0) {
      if (why != nullptr) {
        *why = absl::StrCat("joint '", model.joint_names[e.frame],
                            "' is not an independent revolute joint");
      }
      return false;
    }
    if (e.column == fixed_col) continue;
    if (out->n >= 7) return false;
    out->col[out->n] = e.column;
    out->frame[out->n] = e.frame;
    ++out->n;
  }
  ChainFk(model, ws, q0);
  for (int i = 0; i < out->n; ++i) {
    const Pose& pose = ws.world_T_frame[out->frame[i]];
    out->lines[i].h = (pose.rotation * model.axis[out->frame[i]]).normalized();
    out->lines[i].point = pose.translation;
  }
  const Pose& frame = ws.world_T_frame[task.frame];
  out->tool.rotation = frame.rotation * task.tool_rotation;
  out->tool.translation = frame.rotation * task.point + frame.translation;
  return true;
}

Classified Classify(const Lines6& lines, std::string* reason) {
  static constexpr int kForward[6] = {1, 2, 3, 4, 5, 6};
  static constexpr int kBackward[6] = {6, 5, 4, 3, 2, 1};
  std::string forward_why;
  Classified c;
  c.geometry = ClassifyOrdered(lines, kForward, reason == nullptr ? nullptr : &forward_why);
  if (c.geometry != ChainGeometry::kNone) return c;
  // The tool pose does not change the reversed lines' relations: any frame will do.
  std::string backward_why;
  c.geometry = ClassifyOrdered(Reverse(lines, Pose::Identity()), kBackward,
                               reason == nullptr ? nullptr : &backward_why);
  c.reversed = c.geometry != ChainGeometry::kNone;
  if (c.geometry == ChainGeometry::kNone && reason != nullptr) {
    *reason = absl::StrCat(forward_why, "; read from the tip: ", backward_why);
  }
  return c;
}

Kin6 MakeKin6(const Lines6& lines, const Pose& tool, const Classified& c) {
  Lines6 l = lines;
  Pose m = tool;
  if (c.reversed) {
    l = Reverse(lines, tool);
    m.rotation = tool.rotation.transpose();
    m.translation = -(m.rotation * tool.translation);
  }
  Kin6 k;
  k.geometry = c.geometry;
  for (int i = 0; i < 6; ++i) k.h[i] = l[i].h;
  std::array<Vector3d, 6> pt;
  for (int i = 0; i < 6; ++i) pt[i] = l[i].point;
  // Parallel axes made exactly parallel to the first of their set.
  const auto align = [&](int ref, int i) {
    k.sign[i] = k.h[i].dot(k.h[ref]) > 0.0 ? 1.0 : -1.0;
    k.h[i] = k.h[ref];
  };
  double unused = 0.0;
  if (c.geometry == ChainGeometry::kThreeParallel) {
    align(1, 2);
    align(1, 3);
    const Line* pair[2] = {&l[4], &l[5]};
    pt[4] = pt[5] = NearestPoint(pair, 2, &unused);
  } else {
    const Line* wrist[3] = {&l[3], &l[4], &l[5]};
    pt[3] = pt[4] = pt[5] = NearestPoint(wrist, 3, &unused);
    if (c.geometry == ChainGeometry::kSphericalWristParallel) {
      align(1, 2);
    } else {
      const Line* shoulder[2] = {&l[0], &l[1]};
      pt[0] = pt[1] = NearestPoint(shoulder, 2, &unused);
    }
  }
  k.p[0] = pt[0];
  for (int i = 1; i < 6; ++i) k.p[i] = pt[i] - pt[i - 1];
  k.p[6] = m.translation - pt[5];
  k.r6t = m.rotation;
  return k;
}

int Solve6(const Kin6& kin, const Matrix3d& rotation, const Vector3d& position,
           const std::array<double, 6>& fallback, std::array<std::array<double, 6>, 16>& out,
           std::array<bool, 16>& continuum) {
  const Matrix3d r06 = rotation * kin.r6t.transpose();
  Enumeration e{kin, r06, fallback, out, continuum};
  const Vector3d w = position - r06 * kin.p[6] - kin.p[0];
  switch (kin.geometry) {
    case ChainGeometry::kThreeParallel: e.ThreeParallel(w); break;
    case ChainGeometry::kSphericalWristParallel: e.SphericalWristParallel(w); break;
    case ChainGeometry::kSphericalWristIntersecting: e.SphericalWristIntersecting(w); break;
    default: break;
  }
  return e.count;
}

}  // namespace ik_internal
}  // namespace kin
