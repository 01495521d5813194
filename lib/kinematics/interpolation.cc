// SPDX-License-Identifier: Apache-2.0
#include "kinematics/interpolation.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/rotation.h"
#include "kinematics/text.h"

namespace kin {
namespace {

// Natural cubic spline through (t_i, y_i): second derivatives at the knots (zero at both ends),
// by the Thomas algorithm on the tridiagonal system.
std::vector<double> SplineSecondDerivatives(const std::vector<double>& t,
                                            const std::vector<double>& y) {
  const size_t n = t.size();
  std::vector<double> m(n, 0.0);
  if (n < 3) return m;
  std::vector<double> c(n, 0.0), d(n, 0.0);
  for (size_t i = 1; i + 1 < n; ++i) {
    const double h0 = t[i] - t[i - 1], h1 = t[i + 1] - t[i];
    const double a = h0 / 6.0, b = (h0 + h1) / 3.0, cc = h1 / 6.0;
    const double r = (y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0;
    const double denom = b - a * c[i - 1];
    c[i] = cc / denom;
    d[i] = (r - a * d[i - 1]) / denom;
  }
  for (size_t i = n - 2; i >= 1; --i) {
    m[i] = d[i] - c[i] * m[i + 1];
    if (i == 1) break;
  }
  return m;
}

struct ScalarSample {
  double value, velocity, acceleration;
};

ScalarSample EvalScalar(const std::vector<double>& t, const std::vector<double>& y,
                        const std::vector<double>& m, size_t seg, double time, bool cubic) {
  const double h = t[seg + 1] - t[seg];
  const double a = t[seg + 1] - time, b = time - t[seg];
  if (!cubic) {
    const double slope = (y[seg + 1] - y[seg]) / h;
    return {y[seg] + slope * b, slope, 0.0};
  }
  const double m0 = m[seg], m1 = m[seg + 1];
  const double value = m0 * a * a * a / (6 * h) + m1 * b * b * b / (6 * h) +
                       (y[seg] / h - m0 * h / 6) * a + (y[seg + 1] / h - m1 * h / 6) * b;
  const double velocity = -m0 * a * a / (2 * h) + m1 * b * b / (2 * h) - (y[seg] / h - m0 * h / 6) +
                          (y[seg + 1] / h - m1 * h / 6);
  const double acceleration = m0 * a / h + m1 * b / h;
  return {value, velocity, acceleration};
}

// Slerp from q0 to q1 along the arc their signs give (Shoemake's slerp: no shortest-arc flip).
// q0^-1 q1 = (cos(a/2), sin(a/2) n) with a in [0, 2 pi]: a > pi (a negative dot product) takes
// the long way round. Choosing the shortest arc here instead is what made squad jump: squad's
// inner and outer slerps must follow their operands continuously, whatever their dot product.
Eigen::Quaterniond Slerp(const Eigen::Quaterniond& q0, const Eigen::Quaterniond& q1, double u) {
  const Eigen::Quaterniond rel = q0.conjugate() * q1;
  const double vn = rel.vec().norm();
  if (vn < 1e-12) {
    // q1 = +-q0 within 1e-12: the same rotation all along (for -q0 the arc has no defined
    // axis; its two ends are one rotation, so only the sign is chosen).
    return rel.w() >= 0 || u < 0.5 ? q0 : q1;
  }
  const double angle = 2.0 * std::atan2(vn, rel.w());  // in (0, 2 pi)
  return q0 * QuatExp((u * angle / vn) * rel.vec());
}

// One rotational track: keys made sign-continuous, squad control points.
struct RotationTrack {
  std::vector<Eigen::Quaterniond> keys;      // sign-chained: keys[k] . keys[k + 1] >= 0
  std::vector<double> sign;                  // +1 or -1: keys[k] = sign[k] * (the key as given)
  std::vector<Eigen::Quaterniond> controls;  // squad only, from the sign-chained keys
};

Eigen::Quaterniond EvalRotation(const RotationTrack& track, size_t seg, double u, bool squad) {
  const Eigen::Quaterniond& q0 = track.keys[seg];
  const Eigen::Quaterniond& q1 = track.keys[seg + 1];
  if (!squad) return Slerp(q0, q1, u);
  return Slerp(Slerp(q0, q1, u), Slerp(track.controls[seg], track.controls[seg + 1], u),
               2 * u * (1 - u));
}

// InterpolateKeyframes' phases.

// Finite key times at least kMinKeySpacing apart, each key a valid configuration of `model`.
absl::Status CheckKeys(const Model& model, absl::Span<const Keyframe> keys) {
  for (size_t k = 0; k < keys.size(); ++k) {
    if (!std::isfinite(keys[k].time)) {
      return absl::InvalidArgumentError(
          absl::StrCat("keyframes[", k, "].time = ", keys[k].time, " is not finite"));
    }
    if (k > 0 && !(keys[k].time - keys[k - 1].time >= kMinKeySpacing)) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "keyframes[%d].time = %s is not at least %s s after keyframes[%d].time = %s: key "
          "times must increase",
          k, FormatDouble(keys[k].time), FormatDouble(kMinKeySpacing), k - 1,
          FormatDouble(keys[k - 1].time)));
    }
    if (absl::Status s = CheckConfiguration(model, keys[k].q); !s.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("keyframes[", k, "].", s.message()));
    }
  }
  return absl::OkStatus();
}

// Every sample time inside [t_first, t_last].
absl::Status CheckTimes(absl::Span<const double> times, double t_first, double t_last) {
  for (size_t i = 0; i < times.size(); ++i) {
    if (!std::isfinite(times[i]) || times[i] < t_first || times[i] > t_last) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "times[%d] = %g is outside the keyframes' span [%g, %g]", i, times[i], t_first, t_last));
    }
  }
  return absl::OkStatus();
}

// What every track reads: the keys and their times, the sample times and each sample's
// segment (keys seg[i] and seg[i] + 1; 0 with a single key).
struct Samples {
  absl::Span<const Keyframe> keys;
  std::vector<double> kt;
  absl::Span<const double> times;
  std::vector<size_t> seg;
};

Samples MakeSamples(absl::Span<const Keyframe> keys, absl::Span<const double> times) {
  Samples in{keys, std::vector<double>(keys.size()), times, std::vector<size_t>(times.size(), 0)};
  for (size_t k = 0; k < keys.size(); ++k) in.kt[k] = keys[k].time;
  if (keys.size() == 1) return in;
  for (size_t i = 0; i < times.size(); ++i) {
    const auto it = std::upper_bound(in.kt.begin(), in.kt.end(), times[i]);
    size_t s = static_cast<size_t>(it - in.kt.begin());
    in.seg[i] = std::min(s == 0 ? 0 : s - 1, keys.size() - 2);
  }
  return in;
}

// A scalar track: q index `iq`, v index `v`.
void InterpolateScalar(const Samples& in, bool cubic, int iq, int v, Trajectory* out) {
  const size_t n_keys = in.keys.size();
  std::vector<double> y(n_keys);
  for (size_t k = 0; k < n_keys; ++k) y[k] = in.keys[k].q[iq];
  const std::vector<double> m =
      cubic ? SplineSecondDerivatives(in.kt, y) : std::vector<double>(n_keys, 0.0);
  for (size_t i = 0; i < in.times.size(); ++i) {
    if (n_keys == 1) {
      out->positions(iq, i) = y[0];
      continue;
    }
    const ScalarSample s = EvalScalar(in.kt, y, m, in.seg[i], in.times[i], cubic);
    out->positions(iq, i) = s.value;
    out->velocities(v, i) = s.velocity;
    out->accelerations(v, i) = s.acceleration;
  }
}

// The keys' quaternions at q index `iq`, normalized and sign-continuous, with squad's control
// points when `squad`.
RotationTrack MakeRotationTrack(absl::Span<const Keyframe> keys, int iq, bool squad) {
  const size_t n_keys = keys.size();
  RotationTrack track;
  for (size_t k = 0; k < n_keys; ++k) {
    const double* p = keys[k].q.data() + iq;
    Eigen::Quaterniond quat(p[0], p[1], p[2], p[3]);
    quat.normalize();
    double sign = 1.0;
    if (k > 0 && track.keys.back().dot(quat) < 0) {
      quat.coeffs() = -quat.coeffs();
      sign = -1.0;
    }
    track.keys.push_back(quat);
    track.sign.push_back(sign);
  }
  if (squad) {
    for (size_t k = 0; k < n_keys; ++k) {
      if (k == 0 || k + 1 == n_keys) {
        track.controls.push_back(track.keys[k]);
        continue;
      }
      const Eigen::Quaterniond inv = track.keys[k].conjugate();
      const Eigen::Vector3d w = QuatLog(inv * track.keys[k + 1]) + QuatLog(inv * track.keys[k - 1]);
      track.controls.push_back(track.keys[k] * QuatExp(-0.25 * w));
    }
  }
  return track;
}

// Squad has no simple closed-form derivative: central differences in segment `s`'s parameter
// `u` (one-sided at its ends; `h` the segment's duration), local angular velocity and
// acceleration into sample `i` at v index `v`.
void SquadDerivatives(const RotationTrack& track, size_t s, double u, double h, int v, size_t i,
                      Trajectory* out) {
  const double du = 1e-4;
  const double ua = std::max(0.0, u - du), ub = std::min(1.0, u + du);
  const Eigen::Quaterniond qa = EvalRotation(track, s, ua, true);
  const Eigen::Quaterniond qb = EvalRotation(track, s, ub, true);
  out->velocities.col(i).segment<3>(v) = QuatLog(qa.conjugate() * qb) / ((ub - ua) * h);
  const double uc = std::clamp(u, du, 1.0 - du);
  const Eigen::Quaterniond q_m = EvalRotation(track, s, uc - du, true);
  const Eigen::Quaterniond q_0 = EvalRotation(track, s, uc, true);
  const Eigen::Quaterniond q_p = EvalRotation(track, s, uc + du, true);
  const Eigen::Vector3d w1 = QuatLog(q_m.conjugate() * q_0) / (du * h);
  const Eigen::Vector3d w2 = QuatLog(q_0.conjugate() * q_p) / (du * h);
  out->accelerations.col(i).segment<3>(v) = (w2 - w1) / (du * h);
}

// A rotational track (w, x, y, z at q index `iq`, 3 tangent values at v index `v`).
void InterpolateRotation(const Samples& in, bool squad, int iq, int v, Trajectory* out) {
  const RotationTrack track = MakeRotationTrack(in.keys, iq, squad);
  for (size_t i = 0; i < in.times.size(); ++i) {
    Eigen::Quaterniond quat = track.keys[0];
    double sign = track.sign[0];
    if (in.keys.size() > 1) {
      const size_t s = in.seg[i];
      const double h = in.kt[s + 1] - in.kt[s];
      const double u = (in.times[i] - in.kt[s]) / h;
      quat = EvalRotation(track, s, u, squad);
      // The sign of the key the sample belongs to, as the caller gave it: a sample at a key
      // time is that key exactly (not its negation), and a span is continuous in sign.
      sign = track.sign[u >= 1.0 ? s + 1 : s];
      if (u >= 1.0) quat = track.keys[s + 1];
      if (!squad) {
        out->velocities.col(i).segment<3>(v) =
            QuatLog(track.keys[s].conjugate() * track.keys[s + 1]) / h;
      } else {
        SquadDerivatives(track, s, u, h, v, i, out);
      }
    }
    quat.coeffs() *= sign;
    out->positions(iq, i) = quat.w();
    out->positions(iq + 1, i) = quat.x();
    out->positions(iq + 2, i) = quat.y();
    out->positions(iq + 3, i) = quat.z();
  }
}

// Every actuated joint's tracks.
void InterpolateJoints(const Model& model, const Samples& in, const InterpolationOptions& options,
                       Trajectory* out) {
  const bool cubic = options.scalar == ScalarInterpolation::kCubic;
  const bool squad = options.rotation == RotationInterpolation::kSquad;
  for (int f : model.actuated_frames) {
    const int iq = model.idx_q[f], v = model.idx_v[f];
    switch (model.joint_type[f]) {
      case JointType::kFixed: break;
      case JointType::kRevolute:
      case JointType::kPrismatic: InterpolateScalar(in, cubic, iq, v, out); break;
      case JointType::kBall: InterpolateRotation(in, squad, iq, v, out); break;
      case JointType::kFree:
        for (int k = 0; k < 3; ++k) InterpolateScalar(in, cubic, iq + k, v + k, out);
        InterpolateRotation(in, squad, iq + 3, v + 3, out);
        break;
    }
  }
}

// Limits: count every (sample, bounded value) outside — scalars, free-joint positions, ball /
// free rotation vectors — and clamp when asked.
void CheckLimits(const Model& model, absl::Span<const double> times,
                 const InterpolationOptions& options, Trajectory* out) {
  for (size_t i = 0; i < times.size(); ++i) {
    out->limit_violations += VisitLimitViolations(
        model, out->positions.col(i), 0.0, [&](const LimitViolation& violation) {
          if (out->first_violation.empty()) {
            out->first_violation = absl::StrFormat(
                "%s at t = %g s is outside [%g, %g]", Describe(model, violation), times[i],
                model.lower[violation.tangent_index], model.upper[violation.tangent_index]);
          }
          return true;
        });
    if (options.clamp_to_limits) ClampToLimits(model, out->positions.col(i));
  }
}

}  // namespace

absl::StatusOr<std::vector<double>> SampleTimes(double start, double end, double rate_hz,
                                                int max_samples) {
  if (!std::isfinite(start) || !std::isfinite(end)) {
    return absl::InvalidArgumentError(
        absl::StrCat("sample interval [", start, ", ", end, "] is not finite"));
  }
  if (!(rate_hz > 0) || !std::isfinite(rate_hz)) {
    return absl::InvalidArgumentError(
        absl::StrCat("rate_hz = ", rate_hz, " must be a finite number > 0"));
  }
  if (end < start) {
    return absl::InvalidArgumentError(
        absl::StrCat("end time ", end, " is before start time ", start));
  }
  const double count = std::floor((end - start) * rate_hz + 1e-9) + 1;
  if (count > max_samples) {
    return absl::InvalidArgumentError(absl::StrCat("rate_hz = ", rate_hz, " over ", end - start,
                                                   " s gives ", count, " samples, more than ",
                                                   max_samples));
  }
  std::vector<double> times;
  times.reserve(static_cast<size_t>(count) + 1);
  for (int i = 0; i < static_cast<int>(count); ++i) times.push_back(start + i / rate_hz);
  if (times.back() < end - 1e-12) times.push_back(end);
  times.back() = std::min(times.back(), end);
  return times;
}

absl::StatusOr<Trajectory> InterpolateKeyframes(const Model& model, absl::Span<const Keyframe> keys,
                                                absl::Span<const double> times,
                                                const InterpolationOptions& options) {
  if (keys.empty())
    return absl::InvalidArgumentError("keyframes is empty: at least one key is needed");
  if (absl::Status s = CheckKeys(model, keys); !s.ok()) return s;
  if (absl::Status s = CheckTimes(times, keys.front().time, keys.back().time); !s.ok()) return s;
  const size_t n = times.size();
  Trajectory out;
  out.times.assign(times.begin(), times.end());
  out.positions.resize(model.nq, n);
  out.velocities.setZero(model.nv, n);
  out.accelerations.setZero(model.nv, n);
  InterpolateJoints(model, MakeSamples(keys, times), options, &out);
  CheckLimits(model, times, options, &out);
  if (!out.positions.allFinite() || !out.velocities.allFinite() || !out.accelerations.allFinite()) {
    return absl::InvalidArgumentError(
        "keyframes: the interpolated curve is not finite (keys too close for the size of their "
        "values)");
  }
  return out;
}

}  // namespace kin
