#include "kinematics/skeleton.h"

#include <cmath>
#include <string>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace kin {

int JointNq(JointType type) {
  switch (type) {
    case JointType::kFixed: return 0;
    case JointType::kRevolute: return 1;
    case JointType::kPrismatic: return 1;
    case JointType::kBall: return 4;
    case JointType::kFree: return 7;
  }
  return 0;
}

int JointNv(JointType type) {
  switch (type) {
    case JointType::kFixed: return 0;
    case JointType::kRevolute: return 1;
    case JointType::kPrismatic: return 1;
    case JointType::kBall: return 3;
    case JointType::kFree: return 6;
  }
  return 0;
}

const char* JointTypeName(JointType type) {
  switch (type) {
    case JointType::kFixed: return "fixed";
    case JointType::kRevolute: return "revolute";
    case JointType::kPrismatic: return "prismatic";
    case JointType::kBall: return "ball";
    case JointType::kFree: return "free";
  }
  return "unknown";
}

namespace {

absl::Status Invalid(const FrameSpec& f, absl::string_view field, absl::string_view what) {
  return absl::InvalidArgumentError(
      absl::StrCat("frame '", f.name, "': ", field, " ", what));
}

std::string Num(double v) { return absl::StrFormat("%.17g", v); }

absl::Status CheckFinite(const FrameSpec& f, absl::string_view field, const double* v, int n) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) {
      return Invalid(f, absl::StrCat(field, "[", i, "]"), absl::StrCat("= ", Num(v[i]), " is not finite"));
    }
  }
  return absl::OkStatus();
}

bool IsScalar(JointType t) { return t == JointType::kRevolute || t == JointType::kPrismatic; }

}  // namespace

absl::Status ValidateSkeleton(const Skeleton& skeleton, const ValidationOptions& options) {
  const int n = static_cast<int>(skeleton.frames.size());
  if (n == 0) return absl::InvalidArgumentError("skeleton.frames is empty: a skeleton needs a root frame");
  if (n - 1 > options.max_joints) {
    return absl::InvalidArgumentError(absl::StrCat("skeleton.frames: ", n - 1,
                                                   " joints exceed the maximum of ",
                                                   options.max_joints));
  }
  absl::flat_hash_map<std::string, int> by_name;
  absl::flat_hash_map<std::string, int> by_joint;
  by_name.reserve(n);
  int root = -1;
  for (int i = 0; i < n; ++i) {
    const FrameSpec& f = skeleton.frames[i];
    if (f.name.empty()) {
      return absl::InvalidArgumentError(absl::StrCat("skeleton.frames[", i, "].name is empty"));
    }
    if (!by_name.emplace(f.name, i).second) {
      return absl::InvalidArgumentError(
          absl::StrCat("skeleton.frames[", i, "].name '", f.name, "' is a duplicate frame name"));
    }
    if (f.parent.empty()) {
      if (root >= 0) {
        return absl::InvalidArgumentError(absl::StrCat(
            "frames '", skeleton.frames[root].name, "' and '", f.name,
            "' both have no parent: a skeleton has exactly one root"));
      }
      root = i;
      if (f.type != JointType::kFixed) {
        return Invalid(f, "type", absl::StrCat("= ", JointTypeName(f.type),
                                               ": the root frame has no joint (must be fixed)"));
      }
      if (f.mimic) return Invalid(f, "mimic", "is set on the root frame, which has no joint");
      // The root is the world frame: a placement there would be silently meaningless.
      if (auto s = CheckFinite(f, "position", f.position.data(), 3); !s.ok()) return s;
      if (auto s = CheckFinite(f, "orientation", f.orientation.coeffs().data(), 4); !s.ok()) return s;
      if (!f.position.isZero(0.0)) {
        return Invalid(f, "position", absl::StrFormat(
            "= (%g, %g, %g) is set on the root frame, which is the world frame: it must be zero "
            "(attach a fixed child frame to place things)", f.position.x(), f.position.y(),
            f.position.z()));
      }
      if (std::abs(f.orientation.w()) != 1.0 || !f.orientation.vec().isZero(0.0)) {
        return Invalid(f, "orientation", absl::StrFormat(
            "= (%g, %g, %g, %g) is set on the root frame, which is the world frame: it must be the "
            "identity", f.orientation.w(), f.orientation.x(), f.orientation.y(), f.orientation.z()));
      }
      if (!f.lower.empty() || !f.upper.empty()) {
        return Invalid(f, "lower/upper", "are set on the root frame, which has no joint");
      }
    }
  }
  if (root < 0) {
    return absl::InvalidArgumentError(
        "skeleton has no root: every frame has a parent (exactly one frame must have an empty "
        "parent)");
  }
  for (int i = 0; i < n; ++i) {
    const FrameSpec& f = skeleton.frames[i];
    if (f.parent.empty()) continue;
    if (!by_name.contains(f.parent)) {
      return Invalid(f, "parent", absl::StrCat("'", f.parent, "' is not a frame of the skeleton"));
    }
    if (f.parent == f.name) return Invalid(f, "parent", "is the frame itself (a cycle)");
    const std::string& jn = f.joint_name.empty() ? f.name : f.joint_name;
    if (!by_joint.emplace(jn, i).second) {
      return Invalid(f, "joint_name", absl::StrCat("'", jn, "' is a duplicate joint name"));
    }
    if (auto s = CheckFinite(f, "position", f.position.data(), 3); !s.ok()) return s;
    if (auto s = CheckFinite(f, "orientation", f.orientation.coeffs().data(), 4); !s.ok()) return s;
    const double qn = f.orientation.norm();
    if (std::abs(qn - 1.0) > options.unit_quaternion_tolerance) {
      return Invalid(f, "orientation", absl::StrCat("has norm ", Num(qn),
                                                    ": must be a unit quaternion"));
    }
    if (IsScalar(f.type)) {
      if (auto s = CheckFinite(f, "axis", f.axis.data(), 3); !s.ok()) return s;
      const double axis_norm = f.axis.stableNorm();  // no overflow for huge finite axes
      if (!(axis_norm >= 1e-12) || !std::isfinite(axis_norm)) {
        return Invalid(f, "axis", absl::StrFormat("= (%g, %g, %g) is zero", f.axis.x(),
                                                  f.axis.y(), f.axis.z()));
      }
    }
    const size_t nv = JointNv(f.type);
    if (f.lower.size() != f.upper.size() || (!f.lower.empty() && f.lower.size() != nv)) {
      return Invalid(f, "lower/upper",
                     absl::StrCat("have sizes ", f.lower.size(), "/", f.upper.size(),
                                  ": a ", JointTypeName(f.type), " joint takes 0 or ", nv,
                                  " limits each"));
    }
    // One-sided limits: lower may be -inf and upper +inf; NaN and the other infinities are
    // errors.
    for (size_t k = 0; k < f.lower.size(); ++k) {
      if (std::isnan(f.lower[k]) || f.lower[k] == HUGE_VAL) {
        return Invalid(f, absl::StrCat("lower[", k, "]"),
                       absl::StrCat("= ", Num(f.lower[k]), " is not a number or -inf"));
      }
      if (std::isnan(f.upper[k]) || f.upper[k] == -HUGE_VAL) {
        return Invalid(f, absl::StrCat("upper[", k, "]"),
                       absl::StrCat("= ", Num(f.upper[k]), " is not a number or +inf"));
      }
    }
    for (size_t k = 0; k < f.lower.size(); ++k) {
      if (f.lower[k] > f.upper[k]) {
        return Invalid(f, absl::StrCat("lower[", k, "]"),
                       absl::StrCat("= ", Num(f.lower[k]), " is greater than upper[", k, "] = ",
                                    Num(f.upper[k])));
      }
    }
    // A ball (or a free joint's rotation) is limited by a box on its rotation vector, whose
    // norm is at most pi for every rotation: a box with no such point admits no configuration.
    if ((f.type == JointType::kBall || f.type == JointType::kFree) && !f.lower.empty()) {
      const size_t r0 = f.type == JointType::kBall ? 0 : 3;
      double closest2 = 0;  // squared norm of the box's point nearest the origin
      for (size_t k = r0; k < r0 + 3; ++k) {
        const double c = f.lower[k] > 0 ? f.lower[k] : (f.upper[k] < 0 ? f.upper[k] : 0.0);
        closest2 += c * c;
      }
      if (!(std::sqrt(closest2) < kMaxLimitedRotation)) {
        return Invalid(
            f, absl::StrCat("lower/upper[", r0, "..", r0 + 2, "]"),
            absl::StrFormat("bound the rotation vector to a box whose nearest point to zero has "
                            "norm %.17g: a rotation vector's norm (the angle) is at most pi, so "
                            "no rotation satisfies these limits",
                            std::sqrt(closest2)));
      }
    }
    if (f.mimic) {
      if (!IsScalar(f.type)) {
        return Invalid(f, "mimic", absl::StrCat("is set on a ", JointTypeName(f.type),
                                                " joint: only revolute and prismatic joints mimic"));
      }
      if (!std::isfinite(f.mimic->multiplier)) {
        return Invalid(f, "mimic.multiplier", absl::StrCat("= ", Num(f.mimic->multiplier), " is not finite"));
      }
      if (!std::isfinite(f.mimic->offset)) {
        return Invalid(f, "mimic.offset", absl::StrCat("= ", Num(f.mimic->offset), " is not finite"));
      }
    }
  }
  // Mimic leaders (needs the full joint-name map).
  for (int i = 0; i < n; ++i) {
    const FrameSpec& f = skeleton.frames[i];
    if (f.parent.empty() || !f.mimic) continue;
    auto it = by_joint.find(f.mimic->leader);
    if (it == by_joint.end()) {
      return Invalid(f, "mimic.leader", absl::StrCat("'", f.mimic->leader, "' is not a joint of the skeleton"));
    }
    const FrameSpec& leader = skeleton.frames[it->second];
    if (it->second == i) return Invalid(f, "mimic.leader", "is the joint itself");
    if (leader.mimic) {
      return Invalid(f, "mimic.leader", absl::StrCat("'", f.mimic->leader,
                                                     "' is itself a mimic joint"));
    }
    if (!IsScalar(leader.type)) {
      return Invalid(f, "mimic.leader", absl::StrCat("'", f.mimic->leader, "' is a ",
                                                     JointTypeName(leader.type),
                                                     " joint: a leader must be revolute or prismatic"));
    }
  }
  // Cycles: walk up from every frame; a walk longer than n frames is a cycle. Memoized via
  // depth so the whole check is O(n).
  std::vector<int> state(n, 0);  // 0 unvisited, 1 on the current path, 2 reaches the root
  std::vector<int> path;
  for (int i = 0; i < n; ++i) {
    int cur = i;
    path.clear();
    while (state[cur] == 0) {
      state[cur] = 1;
      path.push_back(cur);
      const FrameSpec& f = skeleton.frames[cur];
      if (f.parent.empty()) break;
      cur = by_name.at(f.parent);
    }
    if (state[cur] == 1 && !skeleton.frames[cur].parent.empty()) {
      return Invalid(skeleton.frames[cur], "parent",
                     absl::StrCat("'", skeleton.frames[cur].parent,
                                  "' closes a cycle: the frames do not form a tree"));
    }
    for (int p : path) state[p] = 2;
  }
  return absl::OkStatus();
}

}  // namespace kin
