// SPDX-License-Identifier: Apache-2.0
#include "kinematics/configuration.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"
#include "kinematics/rotation.h"

namespace kin {
namespace {

// Clamps a rotation vector into its per-component limits, 1e-12 rad inside them, so that the
// quaternion stored afterwards (exp, then log again when checked) stays within the limits
// despite rounding.
bool Clamp3(const Model& m, int v, Eigen::Vector3d& x) {
  constexpr double kMargin = 1e-12;
  bool changed = false;
  for (int k = 0; k < 3; ++k) {
    const double lo = m.lower[v + k], hi = m.upper[v + k];
    if (x[k] >= lo && x[k] <= hi) continue;
    const double c =
        hi - lo > 2 * kMargin ? std::clamp(x[k], lo + kMargin, hi - kMargin) : 0.5 * (lo + hi);
    if (c != x[k]) {
      x[k] = c;
      changed = true;
    }
  }
  return changed;
}

bool HasLimits3(const Model& m, int v) {
  for (int k = 0; k < 3; ++k) {
    if (std::isfinite(m.lower[v + k]) || std::isfinite(m.upper[v + k])) return true;
  }
  return false;
}

double BoundedOr(Rng& rng, double lo, double hi, double dlo, double dhi) {
  const double l = std::isfinite(lo) ? lo : (std::isfinite(hi) ? std::min(hi, dlo) : dlo);
  const double h = std::isfinite(hi) ? hi : (std::isfinite(lo) ? std::max(lo, dhi) : dhi);
  return rng.Uniform(l, h);
}

}  // namespace

namespace internal {

// A box corner can lie farther than pi from zero, and such a vector names a rotation whose own
// (shorter) rotation vector is outside the box. Then the clamped vector is pulled back along the
// segment to the box's point nearest zero (which validation keeps within kMaxLimitedRotation),
// staying in the box.
bool ClampBallRotation(const Model& m, int v, double* quat_storage) {
  if (!HasLimits3(m, v)) return false;
  Eigen::Vector3d w = QuatLog(LoadQuaternion(quat_storage).normalized());
  if (!Clamp3(m, v, w)) return false;
  const double r = kMaxLimitedRotation - 1e-9;
  if (w.squaredNorm() > r * r) {
    Eigen::Vector3d c;
    for (int k = 0; k < 3; ++k) c[k] = std::clamp(0.0, m.lower[v + k], m.upper[v + k]);
    const Eigen::Vector3d d = w - c;
    // |c + t d| = r, the root in [0, 1].
    const double a = d.squaredNorm(), b = c.dot(d), cc = c.squaredNorm() - r * r;
    const double t = a > 0 ? (-b + std::sqrt(std::max(0.0, b * b - a * cc))) / a : 0.0;
    w = c + std::clamp(t, 0.0, 1.0) * d;
  }
  StoreQuaternion(QuatExp(w), quat_storage);
  return true;
}

}  // namespace internal

Eigen::Quaterniond RandomQuaternion(Rng& rng) {
  // Shoemake's uniform sampling of SO(3).
  const double u1 = rng.Uniform01(), u2 = rng.Uniform01(), u3 = rng.Uniform01();
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  return CanonicalQuaternion(
      Eigen::Quaterniond(a * std::sin(2 * kPi * u2), a * std::cos(2 * kPi * u2),
                         b * std::sin(2 * kPi * u3), b * std::cos(2 * kPi * u3)));
}

double Rng::Normal() {
  double u1 = Uniform01();
  while (u1 <= 0.0) u1 = Uniform01();
  const double u2 = Uniform01();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2 * kPi * u2);
}

Eigen::VectorXd NeutralConfiguration(const Model& model) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq);
  for (int f : model.actuated_frames) {
    if (model.joint_type[f] == JointType::kBall) q[model.idx_q[f]] = 1.0;
    if (model.joint_type[f] == JointType::kFree) q[model.idx_q[f] + 3] = 1.0;
  }
  return q;
}

Eigen::VectorXd MidRangeConfiguration(const Model& model) {
  Eigen::VectorXd q = NeutralConfiguration(model);
  for (int f : model.actuated_frames) {
    const JointType t = model.joint_type[f];
    if (t != JointType::kRevolute && t != JointType::kPrismatic) continue;
    const int v = model.idx_v[f];
    const double lo = model.lower[v], hi = model.upper[v];
    if (std::isfinite(lo) && std::isfinite(hi)) {
      q[model.idx_q[f]] = 0.5 * (lo + hi);
    } else if (std::isfinite(lo)) {
      q[model.idx_q[f]] = std::max(0.0, lo);
    } else if (std::isfinite(hi)) {
      q[model.idx_q[f]] = std::min(0.0, hi);
    }
  }
  return q;
}

void RandomConfiguration(const Model& model, Rng& rng, Eigen::Ref<Eigen::VectorXd> q) {
  for (int f : model.actuated_frames) {
    const int iq = model.idx_q[f], v = model.idx_v[f];
    switch (model.joint_type[f]) {
      case JointType::kFixed: break;
      case JointType::kRevolute:
        q[iq] = BoundedOr(rng, model.lower[v], model.upper[v], -kPi, kPi);
        break;
      case JointType::kPrismatic:
        q[iq] = BoundedOr(rng, model.lower[v], model.upper[v], -1.0, 1.0);
        break;
      case JointType::kBall:
        StoreQuaternion(RandomQuaternion(rng), q.data() + iq);
        internal::ClampBallRotation(model, v, q.data() + iq);
        break;
      case JointType::kFree:
        for (int k = 0; k < 3; ++k) {
          q[iq + k] = BoundedOr(rng, model.lower[v + k], model.upper[v + k], -1.0, 1.0);
        }
        StoreQuaternion(RandomQuaternion(rng), q.data() + iq + 3);
        internal::ClampBallRotation(model, v + 3, q.data() + iq + 3);
        break;
    }
  }
}

Eigen::VectorXd RandomConfiguration(const Model& model, Rng& rng) {
  Eigen::VectorXd q = NeutralConfiguration(model);
  RandomConfiguration(model, rng, q);
  return q;
}

void Integrate(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
               const Eigen::Ref<const Eigen::VectorXd>& dq, Eigen::Ref<Eigen::VectorXd> q_out) {
  for (int f : model.actuated_frames) {
    const int iq = model.idx_q[f], v = model.idx_v[f];
    switch (model.joint_type[f]) {
      case JointType::kFixed: break;
      case JointType::kRevolute:
      case JointType::kPrismatic: q_out[iq] = q[iq] + dq[v]; break;
      case JointType::kBall: {
        const Eigen::Quaterniond r = LoadQuaternion(q.data() + iq) * QuatExp(dq.segment<3>(v));
        StoreQuaternion(r.normalized(), q_out.data() + iq);
        break;
      }
      case JointType::kFree: {
        for (int k = 0; k < 3; ++k) q_out[iq + k] = q[iq + k] + dq[v + k];
        const Eigen::Quaterniond r =
            LoadQuaternion(q.data() + iq + 3) * QuatExp(dq.segment<3>(v + 3));
        StoreQuaternion(r.normalized(), q_out.data() + iq + 3);
        break;
      }
    }
  }
}

void Difference(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q0,
                const Eigen::Ref<const Eigen::VectorXd>& q1, Eigen::Ref<Eigen::VectorXd> dq) {
  for (int f : model.actuated_frames) {
    const int iq = model.idx_q[f], v = model.idx_v[f];
    switch (model.joint_type[f]) {
      case JointType::kFixed: break;
      case JointType::kRevolute: {
        const double d = q1[iq] - q0[iq];
        dq[v] = IsContinuousJoint(model, f) ? WrapAngle(d) : d;
        break;
      }
      case JointType::kPrismatic: dq[v] = q1[iq] - q0[iq]; break;
      case JointType::kBall:
        dq.segment<3>(v) = QuatLog(LoadQuaternion(q0.data() + iq).normalized().conjugate() *
                                   LoadQuaternion(q1.data() + iq).normalized());
        break;
      case JointType::kFree:
        for (int k = 0; k < 3; ++k) dq[v + k] = q1[iq + k] - q0[iq + k];
        dq.segment<3>(v + 3) = QuatLog(LoadQuaternion(q0.data() + iq + 3).normalized().conjugate() *
                                       LoadQuaternion(q1.data() + iq + 3).normalized());
        break;
    }
  }
}

bool ClampToLimits(const Model& model, Eigen::Ref<Eigen::VectorXd> q) {
  bool changed = false;
  for (int f : model.actuated_frames) {
    const int iq = model.idx_q[f], v = model.idx_v[f];
    switch (model.joint_type[f]) {
      case JointType::kFixed: break;
      case JointType::kRevolute:
      case JointType::kPrismatic: {
        const double c = std::clamp(q[iq], model.lower[v], model.upper[v]);
        if (c != q[iq]) {
          q[iq] = c;
          changed = true;
        }
        break;
      }
      case JointType::kBall: changed |= internal::ClampBallRotation(model, v, q.data() + iq); break;
      case JointType::kFree: {
        for (int k = 0; k < 3; ++k) {
          const double c = std::clamp(q[iq + k], model.lower[v + k], model.upper[v + k]);
          if (c != q[iq + k]) {
            q[iq + k] = c;
            changed = true;
          }
        }
        changed |= internal::ClampBallRotation(model, v + 3, q.data() + iq + 3);
        break;
      }
    }
  }
  return changed;
}

int VisitLimitViolations(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                         double tolerance, absl::FunctionRef<bool(const LimitViolation&)> visit) {
  int count = 0;
  // Visits (and counts) when x is outside; false when the visitor asked to stop.
  auto check = [&](int f, int v, int component, double x) {
    if (x >= model.lower[v] - tolerance && x <= model.upper[v] + tolerance) return true;
    ++count;
    return visit(LimitViolation{f, v, component, x});
  };
  for (int f : model.actuated_frames) {
    const int iq = model.idx_q[f], v = model.idx_v[f];
    switch (model.joint_type[f]) {
      case JointType::kFixed: break;
      case JointType::kRevolute:
      case JointType::kPrismatic:
        if (!check(f, v, 0, q[iq])) return count;
        break;
      case JointType::kBall:
      case JointType::kFree: {
        const bool free = model.joint_type[f] == JointType::kFree;
        if (free) {
          for (int k = 0; k < 3; ++k) {
            if (!check(f, v + k, k, q[iq + k])) return count;
          }
        }
        const int vr = free ? v + 3 : v;
        if (!HasLimits3(model, vr)) break;
        const Eigen::Vector3d w =
            QuatLog(LoadQuaternion(q.data() + iq + (free ? 3 : 0)).normalized());
        for (int k = 0; k < 3; ++k) {
          if (!check(f, vr + k, (free ? 3 : 0) + k, w[k])) return count;
        }
        break;
      }
    }
  }
  return count;
}

bool WithinLimits(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                  double tolerance) {
  return VisitLimitViolations(model, q, tolerance, [](const LimitViolation&) { return false; }) ==
         0;
}

std::string Describe(const Model& model, const LimitViolation& violation) {
  const std::string& joint = model.joint_names[violation.frame];
  switch (model.joint_type[violation.frame]) {
    case JointType::kBall:
      return absl::StrFormat("joint '%s' rotation vector[%d] = %.9g", joint, violation.component,
                             violation.value);
    case JointType::kFree:
      return violation.component < 3
                 ? absl::StrFormat("joint '%s' position[%d] = %.9g", joint, violation.component,
                                   violation.value)
                 : absl::StrFormat("joint '%s' rotation vector[%d] = %.9g", joint,
                                   violation.component - 3, violation.value);
    default: return absl::StrFormat("joint '%s' = %.9g", joint, violation.value);
  }
}

void NormalizeQuaternions(const Model& model, Eigen::Ref<Eigen::VectorXd> q) {
  for (int f : model.actuated_frames) {
    const JointType t = model.joint_type[f];
    if (t != JointType::kBall && t != JointType::kFree) continue;
    double* p = q.data() + model.idx_q[f] + (t == JointType::kFree ? 3 : 0);
    Eigen::Quaterniond quat = LoadQuaternion(p).normalized();
    if (quat.w() < 0) quat.coeffs() = -quat.coeffs();
    StoreQuaternion(quat, p);
  }
}

}  // namespace kin
