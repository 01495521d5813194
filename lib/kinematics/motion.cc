// SPDX-License-Identifier: Apache-2.0
#include "kinematics/motion.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <numeric>

#include <Eigen/Geometry>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/rotation.h"
#include "kinematics/text.h"
#include "kinematics/workspace.h"

namespace kin {
namespace {

// Tolerance of MirrorMotion's rest-symmetry checks.
constexpr double kSymmetryTolerance = 1e-9;

absl::Status CheckFrameTime(double frame_time, absl::string_view field) {
  if (!std::isfinite(frame_time) || !(frame_time > 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, " = ", FormatDouble(frame_time), " must be finite and > 0 (seconds)"));
  }
  return absl::OkStatus();
}

std::string Vec(const Eigen::Vector3d& v) {
  return absl::StrCat("(", FormatDouble(v.x()), ", ", FormatDouble(v.y()), ", ",
                      FormatDouble(v.z()), ")");
}

// a * exp(w log(a^-1 b)) for the quaternions stored at a and b, into out.
void SlerpStored(const double* a, const double* b, double w, double* out) {
  const Eigen::Quaterniond qa = LoadQuaternion(a).normalized();
  const Eigen::Quaterniond qb = LoadQuaternion(b).normalized();
  const Eigen::Quaterniond q = (qa * QuatExp(w * QuatLog(qa.conjugate() * qb))).normalized();
  StoreQuaternion(q, out);
}

// Swaps every occurrence of `x` and `y` in `name`; false when there is none.
bool SwapWords(const std::string& name, absl::string_view x, absl::string_view y,
               std::string* out) {
  out->clear();
  bool changed = false;
  const absl::string_view s(name);
  for (size_t i = 0; i < s.size();) {
    if (s.substr(i, x.size()) == x) {
      out->append(y.data(), y.size());
      i += x.size();
      changed = true;
    } else if (s.substr(i, y.size()) == y) {
      out->append(x.data(), x.size());
      i += y.size();
      changed = true;
    } else {
      out->push_back(s[i++]);
    }
  }
  return changed;
}

bool IsAsciiUpper(char c) { return c >= 'A' && c <= 'Z'; }
bool IsAsciiAlnum(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
}
char SwapSide(char c) {
  switch (c) {
    case 'l': return 'r';
    case 'r': return 'l';
    case 'L': return 'R';
    case 'R': return 'L';
    default: return c;
  }
}

// The mirror image M v of v across the plane with normal `axis`.
Eigen::Vector3d Reflect(const Eigen::Vector3d& v, int axis) {
  Eigen::Vector3d out = v;
  out[axis] = -out[axis];
  return out;
}
Eigen::Matrix3d ReflectRotation(const Eigen::Matrix3d& r, int axis) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  m(axis, axis) = -1.0;
  return m * r * m;
}

}  // namespace

namespace internal {

std::vector<std::vector<int>> ChildrenOf(const Model& model) {
  std::vector<std::vector<int>> children(model.num_frames());
  for (int f = 1; f < model.num_frames(); ++f) children[model.parent[f]].push_back(f);
  return children;
}

namespace {
// "<bone>:<channel>" -> bone; false when `name` does not end with a BVH channel suffix.
bool ChannelBone(const std::string& name, std::string* bone) {
  constexpr size_t kSuffix = 10;  // ":Xposition"
  if (name.size() <= kSuffix) return false;
  const absl::string_view s = absl::string_view(name).substr(name.size() - kSuffix);
  const bool ok = s[0] == ':' && (s[1] == 'X' || s[1] == 'Y' || s[1] == 'Z') &&
                  (s.substr(2) == "position" || s.substr(2) == "rotation");
  if (!ok) return false;
  *bone = name.substr(0, name.size() - kSuffix);
  return true;
}
}  // namespace

int ChannelChainEnd(const Model& model, int frame, const std::vector<std::vector<int>>& children) {
  std::string bone;
  if (!ChannelBone(model.frame_names[frame], &bone)) return -1;
  for (int f = frame;;) {
    if (children[f].size() != 1) return -1;
    const int c = children[f][0];
    const std::string& name = model.frame_names[c];
    if (name == bone) return c;
    std::string b;
    if (!ChannelBone(name, &b) || b != bone) return -1;
    f = c;
  }
}

Eigen::Vector3d EulerAngles(const Eigen::Matrix3d& r, const std::array<int, 3>& axes,
                            const Eigen::Vector3d& reference) {
  const Eigen::Vector3d principal = r.eulerAngles(axes[0], axes[1], axes[2]);
  const Eigen::Vector3d other(principal[0] + kPi, kPi - principal[1], principal[2] + kPi);
  Eigen::Vector3d best;
  double best_distance = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& candidate : {principal, other}) {
    Eigen::Vector3d shifted;
    for (int k = 0; k < 3; ++k) {
      shifted[k] = reference[k] + WrapAngle(candidate[k] - reference[k]);
    }
    const double distance = (shifted - reference).squaredNorm();
    if (distance < best_distance) {
      best_distance = distance;
      best = shifted;
    }
  }
  return best;
}

}  // namespace internal

absl::Status CheckMotion(const Model& model, const Motion& motion) {
  if (absl::Status s = CheckFrameTime(motion.frame_time, "frame_time"); !s.ok()) return s;
  if (motion.frames.rows() != model.nq) {
    return absl::InvalidArgumentError(absl::StrCat("frames has ", motion.frames.rows(),
                                                   " rows; skeleton '", model.skeleton.name,
                                                   "' expects nq = ", model.nq));
  }
  if (motion.frames.cols() == 0) {
    return absl::InvalidArgumentError("frames has 0 columns: a motion needs at least one frame");
  }
  for (int k = 0; k < motion.frame_count(); ++k) {
    if (absl::Status s = CheckConfiguration(model, motion.frames.col(k)); !s.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("frames[", k, "].", s.message()));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<Motion> ResampleMotion(const Model& model, const Motion& motion, double rate_hz,
                                      const InterpolationOptions& options) {
  if (absl::Status s = CheckMotion(model, motion); !s.ok()) return s;
  if (!std::isfinite(rate_hz) || !(rate_hz > 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("rate_hz = ", FormatDouble(rate_hz), " must be finite and > 0"));
  }
  const int n = motion.frame_count();
  const double duration = (n - 1) * motion.frame_time;
  const double step = 1.0 / rate_hz;
  // Frames j with j * step <= duration, allowing 1e-9 of a step for rounding.
  const double count = std::floor(duration / step + 1e-9) + 1.0;
  if (!(count <= kMaxMotionFrames)) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "resampling ", FormatDouble(duration), " s at rate_hz = ", FormatDouble(rate_hz), " gives ",
        FormatDouble(count), " frames, more than kMaxMotionFrames = ", kMaxMotionFrames));
  }
  const int m = static_cast<int>(count);
  std::vector<Keyframe> keys(n);
  for (int k = 0; k < n; ++k) {
    keys[k].time = k * motion.frame_time;
    keys[k].q = motion.frames.col(k);
  }
  std::vector<double> times(m);
  for (int j = 0; j < m; ++j) times[j] = std::min(j * step, keys.back().time);
  absl::StatusOr<Trajectory> trajectory = InterpolateKeyframes(model, keys, times, options);
  if (!trajectory.ok()) return trajectory.status();
  Motion out;
  out.frame_time = step;
  out.frames = std::move(trajectory->positions);
  return out;
}

absl::StatusOr<Motion> CutMotion(const Motion& motion, int first_frame, int frame_count) {
  if (absl::Status s = CheckFrameTime(motion.frame_time, "frame_time"); !s.ok()) return s;
  const int n = motion.frame_count();
  if (first_frame < 0 || first_frame >= n) {
    return absl::InvalidArgumentError(absl::StrCat(
        "first_frame = ", first_frame, " is outside [0, ", n, ") (the clip has ", n, " frames)"));
  }
  if (frame_count < 0 || frame_count > n - first_frame) {
    return absl::InvalidArgumentError(
        absl::StrCat("frame_count = ", frame_count, " from first_frame = ", first_frame,
                     " is outside [0, ", n - first_frame, "] (the clip has ", n, " frames)"));
  }
  const int count = frame_count == 0 ? n - first_frame : frame_count;
  Motion out;
  out.frame_time = motion.frame_time;
  out.frames = motion.frames.middleCols(first_frame, count);
  return out;
}

double SmoothStep(double x) {
  const double t = std::clamp(x, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

Eigen::VectorXd BlendConfigurations(const Model& model, const Eigen::VectorXd& a,
                                    const Eigen::VectorXd& b, double w) {
  assert(a.size() == model.nq && b.size() == model.nq);
  Eigen::VectorXd out = a;
  for (const int f : model.actuated_frames) {
    const int i = model.idx_q[f];
    switch (model.joint_type[f]) {
      case JointType::kFixed: break;
      case JointType::kRevolute:
      case JointType::kPrismatic: out[i] = (1.0 - w) * a[i] + w * b[i]; break;
      case JointType::kBall: SlerpStored(a.data() + i, b.data() + i, w, out.data() + i); break;
      case JointType::kFree:
        for (int k = 0; k < 3; ++k) out[i + k] = (1.0 - w) * a[i + k] + w * b[i + k];
        SlerpStored(a.data() + i + 3, b.data() + i + 3, w, out.data() + i + 3);
        break;
    }
  }
  return out;
}

absl::StatusOr<Motion> LoopMotion(const Model& model, const Motion& motion, int blend_frames) {
  if (absl::Status s = CheckMotion(model, motion); !s.ok()) return s;
  const int n = motion.frame_count();
  const int b = blend_frames;
  if (b < 0 || b > n / 2) {
    return absl::InvalidArgumentError(absl::StrCat("blend_frames = ", b, " is outside [0, ", n / 2,
                                                   "] (half of the clip's ", n, " frames)"));
  }
  Motion out;
  out.frame_time = motion.frame_time;
  out.frames = motion.frames.leftCols(n - b);
  for (int i = 0; i < b; ++i) {
    const double w = SmoothStep((i + 1.0) / (b + 1.0));
    out.frames.col(i) =
        BlendConfigurations(model, motion.frames.col(n - b + i), motion.frames.col(i), w);
  }
  return out;
}

absl::StatusOr<Motion> CrossfadeMotions(const Model& model, const Motion& a, const Motion& b,
                                        int blend_frames) {
  if (absl::Status s = CheckMotion(model, a); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("a: ", s.message()));
  }
  if (absl::Status s = CheckMotion(model, b); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("b: ", s.message()));
  }
  if (std::abs(a.frame_time - b.frame_time) > 1e-9 * std::max(a.frame_time, b.frame_time)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "a.frame_time = ", FormatDouble(a.frame_time),
        " and b.frame_time = ", FormatDouble(b.frame_time), " differ: resample one of them first"));
  }
  const int na = a.frame_count();
  const int nb = b.frame_count();
  const int k = blend_frames;
  if (k < 0 || k > std::min(na, nb)) {
    return absl::InvalidArgumentError(absl::StrCat("blend_frames = ", k, " is outside [0, ",
                                                   std::min(na, nb), "] (a has ", na, " frames, b ",
                                                   nb, ")"));
  }
  Motion out;
  out.frame_time = a.frame_time;
  out.frames.resize(model.nq, na + nb - k);
  out.frames.leftCols(na - k) = a.frames.leftCols(na - k);
  for (int i = 0; i < k; ++i) {
    const double w = SmoothStep((i + 1.0) / (k + 1.0));
    out.frames.col(na - k + i) =
        BlendConfigurations(model, a.frames.col(na - k + i), b.frames.col(i), w);
  }
  out.frames.rightCols(nb - k) = b.frames.rightCols(nb - k);
  return out;
}

std::string MirrorPartnerName(const std::string& name) {
  std::string out;
  if (SwapWords(name, "Left", "Right", &out)) return out;
  if (SwapWords(name, "left", "right", &out)) return out;
  if (name.size() >= 2 && (name[0] == 'L' || name[0] == 'R') && IsAsciiUpper(name[1])) {
    out = name;
    out[0] = SwapSide(out[0]);
    return out;
  }
  if (name.size() >= 2 && name[1] == '_' &&
      (name[0] == 'l' || name[0] == 'r' || name[0] == 'L' || name[0] == 'R')) {
    out = name;
    out[0] = SwapSide(out[0]);
    return out;
  }
  out = name;
  bool changed = false;
  for (size_t i = 0; i + 1 < out.size(); ++i) {
    const char c = out[i + 1];
    if (out[i] != '_' || !(c == 'l' || c == 'r' || c == 'L' || c == 'R')) continue;
    if (i + 2 < out.size() && IsAsciiAlnum(out[i + 2])) continue;
    out[i + 1] = SwapSide(c);
    changed = true;
  }
  return changed ? out : name;
}

namespace {

// partner[f] for every frame (f itself when unpaired), from the options or the name rule.
absl::StatusOr<std::vector<int>> MirrorPartners(const Model& model, const MirrorOptions& options) {
  const int nf = model.num_frames();
  std::vector<int> partner(nf);
  std::iota(partner.begin(), partner.end(), 0);
  if (options.pairs.empty()) {
    for (int f = 0; f < nf; ++f) {
      const std::string name = MirrorPartnerName(model.frame_names[f]);
      if (name == model.frame_names[f]) continue;
      const auto it = model.frame_by_name.find(name);
      if (it != model.frame_by_name.end()) partner[f] = it->second;
    }
    for (int f = 0; f < nf; ++f) {
      if (partner[partner[f]] != f) {
        return absl::InvalidArgumentError(absl::StrCat(
            "mirror pairs by name are not symmetric: frame ", Echo(model.frame_names[f]),
            " pairs with ", Echo(model.frame_names[partner[f]]), " but that one with ",
            Echo(model.frame_names[partner[partner[f]]]), ": give options.pairs"));
      }
    }
    return partner;
  }
  auto pair_up = [&](int a, int b, const std::string& what) -> absl::Status {
    if (a == b) {
      return absl::InvalidArgumentError(
          absl::StrCat(what, " names frame ", Echo(model.frame_names[a]), " twice"));
    }
    for (const int f : {a, b}) {
      if (partner[f] != f) {
        return absl::InvalidArgumentError(absl::StrCat(what, ": frame ", Echo(model.frame_names[f]),
                                                       " is already paired with ",
                                                       Echo(model.frame_names[partner[f]])));
      }
    }
    partner[a] = b;
    partner[b] = a;
    return absl::OkStatus();
  };
  static constexpr const char* kChannels[] = {":Xposition", ":Yposition", ":Zposition",
                                              ":Xrotation", ":Yrotation", ":Zrotation"};
  for (size_t p = 0; p < options.pairs.size(); ++p) {
    const std::string what = absl::StrCat("options.pairs[", p, "]");
    int index[2];
    for (int side = 0; side < 2; ++side) {
      const std::string& name = side == 0 ? options.pairs[p].first : options.pairs[p].second;
      const auto it = model.frame_by_name.find(name);
      if (it == model.frame_by_name.end()) {
        return absl::NotFoundError(absl::StrCat(what, ": no frame named ", Echo(name),
                                                " in skeleton ", Echo(model.skeleton.name)));
      }
      index[side] = it->second;
    }
    if (absl::Status s = pair_up(index[0], index[1], what); !s.ok()) return s;
    for (const char* channel : kChannels) {
      const auto a = model.frame_by_name.find(absl::StrCat(options.pairs[p].first, channel));
      const auto b = model.frame_by_name.find(absl::StrCat(options.pairs[p].second, channel));
      if (a == model.frame_by_name.end() || b == model.frame_by_name.end()) continue;
      if (absl::Status s = pair_up(a->second, b->second, what); !s.ok()) return s;
    }
  }
  return partner;
}

// Checks that frames f and g = partner[f] are mirror images across the plane normal to
// `axis`; for scalar joints, returns the sign with which f's value maps to g's (else 1).
absl::StatusOr<double> CheckMirrorPair(const Model& model, const std::vector<int>& partner, int f,
                                       int axis) {
  const char* plane = axis == 0 ? "x = 0" : axis == 1 ? "y = 0" : "z = 0";
  const int g = partner[f];
  const std::string pair = absl::StrCat("mirror pair (", Echo(model.frame_names[f]), ", ",
                                        Echo(model.frame_names[g]), ")");
  const int pf = model.parent[f];
  const int pg = model.parent[g];
  if (partner[pf] != pg) {
    return absl::InvalidArgumentError(absl::StrCat(pair, ": parents ", Echo(model.frame_names[pf]),
                                                   " and ", Echo(model.frame_names[pg]),
                                                   " are not mirror partners"));
  }
  if (model.joint_type[f] != model.joint_type[g]) {
    return absl::InvalidArgumentError(absl::StrCat(pair, ": joint types ",
                                                   JointTypeName(model.joint_type[f]), " and ",
                                                   JointTypeName(model.joint_type[g]), " differ"));
  }
  const Eigen::Vector3d& p_f = model.parent_T_joint[f].translation;
  const Eigen::Vector3d& p_g = model.parent_T_joint[g].translation;
  const Eigen::Vector3d expected = Reflect(p_f, axis);
  if ((p_g - expected).norm() > kSymmetryTolerance * std::max(1.0, p_f.norm())) {
    return absl::InvalidArgumentError(absl::StrCat(
        pair, ": rest position of ", Echo(model.frame_names[g]), " ", Vec(p_g),
        " is not the mirror image across the plane ", plane, " of ", Echo(model.frame_names[f]),
        "'s ", Vec(p_f), " (expected ", Vec(expected), ")"));
  }
  const Eigen::Matrix3d r_expected = ReflectRotation(model.parent_T_joint[f].rotation, axis);
  const double r_error = (model.parent_T_joint[g].rotation - r_expected).cwiseAbs().maxCoeff();
  if (r_error > kSymmetryTolerance) {
    return absl::InvalidArgumentError(
        absl::StrCat(pair, ": rest orientation of ", Echo(model.frame_names[g]),
                     " is not the mirror image M R M of ", Echo(model.frame_names[f]),
                     "'s (largest difference ", FormatDouble(r_error), ")"));
  }
  if (!IsScalarJoint(model.joint_type[f])) return 1.0;
  const Eigen::Vector3d m_axis = Reflect(model.axis[f], axis);
  const double s = model.axis[g].dot(m_axis) >= 0 ? 1.0 : -1.0;
  if ((model.axis[g] - s * m_axis).norm() > kSymmetryTolerance) {
    return absl::InvalidArgumentError(
        absl::StrCat(pair, ": axis of ", Echo(model.frame_names[g]), " ", Vec(model.axis[g]),
                     " is not +- the mirror image of ", Echo(model.frame_names[f]), "'s ",
                     Vec(model.axis[f]), " (expected +-", Vec(m_axis), ")"));
  }
  // M Rot(a, t) M = Rot(M a, -t); M Trans(d a) M = Trans(d M a).
  return model.joint_type[f] == JointType::kRevolute ? -s : s;
}

// Checks that the mimic joints of every mirror pair correspond (given the pairs' signs).
absl::Status CheckMirrorMimics(const Model& model, const std::vector<int>& partner,
                               const std::vector<double>& sign) {
  for (int f = 1; f < model.num_frames(); ++f) {
    const int g = partner[f];
    const int lf = model.mimic_leader[f];
    const int lg = model.mimic_leader[g];
    if (lf < 0 && lg < 0) continue;
    const std::string pair = absl::StrCat("mirror pair (", Echo(model.frame_names[f]), ", ",
                                          Echo(model.frame_names[g]), ")");
    // value_g' = m_g * leader_g' + c_g must equal sign_f * (m_f * leader_f + c_f), with
    // leader_g' = sign_lf * leader_f.
    const bool ok = lf >= 0 && lg >= 0 && partner[lf] == lg &&
                    model.mimic_multiplier[f] == model.mimic_multiplier[g] &&
                    model.mimic_offset[g] == sign[f] * model.mimic_offset[f] &&
                    (model.mimic_multiplier[f] == 0.0 || sign[lf] == sign[f]);
    if (!ok) {
      return absl::InvalidArgumentError(absl::StrCat(
          pair,
          ": mimic joints are not mirror images (leaders, multipliers, offsets and axis "
          "signs must correspond)"));
    }
  }
  return absl::OkStatus();
}

// The mirrored motion: each frame's joint values moved to the partners and reflected.
Motion MirrorFrames(const Model& model, const Motion& motion, const std::vector<int>& partner,
                    const std::vector<double>& sign, int axis) {
  Motion out;
  out.frame_time = motion.frame_time;
  out.frames.resize(model.nq, motion.frame_count());
  for (int k = 0; k < motion.frame_count(); ++k) {
    const auto q = motion.frames.col(k);
    auto q_out = out.frames.col(k);
    for (const int f : model.actuated_frames) {
      const int g = partner[f];
      const int i = model.idx_q[f];
      const int j = model.idx_q[g];
      auto mirror_quaternion = [&](int from, int to) {
        const Eigen::Vector3d v =
            -Reflect(Eigen::Vector3d(q[from + 1], q[from + 2], q[from + 3]), axis);
        q_out[to] = q[from];
        q_out.segment<3>(to + 1) = v;
      };
      switch (model.joint_type[f]) {
        case JointType::kFixed: break;
        case JointType::kRevolute:
        case JointType::kPrismatic: q_out[j] = sign[f] * q[i]; break;
        case JointType::kBall: mirror_quaternion(i, j); break;
        case JointType::kFree:
          q_out.segment<3>(j) = Reflect(q.segment<3>(i), axis);
          mirror_quaternion(i + 3, j + 3);
          break;
      }
    }
  }
  return out;
}

}  // namespace

absl::StatusOr<Motion> MirrorMotion(const Model& model, const Motion& motion,
                                    const MirrorOptions& options) {
  if (absl::Status s = CheckMotion(model, motion); !s.ok()) return s;
  const int axis = options.axis;
  if (axis < 0 || axis > 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("options.axis = ", axis, " must be 0 (x), 1 (y) or 2 (z)"));
  }
  absl::StatusOr<std::vector<int>> partners = MirrorPartners(model, options);
  if (!partners.ok()) return partners.status();
  const std::vector<int>& partner = *partners;
  const int nf = model.num_frames();
  if (partner[0] != 0) {
    return absl::InvalidArgumentError(absl::StrCat("the root frame ", Echo(model.frame_names[0]),
                                                   " cannot have a mirror partner"));
  }
  // value' of the partner = sign[f] * value of f, for scalar joints.
  std::vector<double> sign(nf, 1.0);
  for (int f = 1; f < nf; ++f) {
    absl::StatusOr<double> s = CheckMirrorPair(model, partner, f, axis);
    if (!s.ok()) return s.status();
    sign[f] = *s;
  }
  if (absl::Status s = CheckMirrorMimics(model, partner, sign); !s.ok()) return s;
  return MirrorFrames(model, motion, partner, sign, axis);
}

}  // namespace kin
