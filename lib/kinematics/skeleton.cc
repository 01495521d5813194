// SPDX-License-Identifier: Apache-2.0
#include "kinematics/skeleton.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "kinematics/text.h"

namespace kin {

int JointNq(JointType type) {
  switch (type) {
    case JointType::kFixed: return 0;
    case JointType::kRevolute:
    case JointType::kPrismatic: return 1;
    case JointType::kBall: return 4;
    case JointType::kFree: return 7;
  }
  return 0;
}

int JointNv(JointType type) {
  switch (type) {
    case JointType::kFixed: return 0;
    case JointType::kRevolute:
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

bool IsScalarJoint(JointType type) {
  return type == JointType::kRevolute || type == JointType::kPrismatic;
}

namespace {

// Moves `x` toward `inward` (+inf or -inf) until ok(x) holds: one ulp first, then doubling
// steps, so even a gap of many ulps closes in a few steps. `ok` is monotone along the way (a
// rounded multiplier * x + offset never goes back as x moves), so the first x found is where it
// starts to hold, give or take the last step.
template <typename Ok>
double NudgeInward(double x, double inward, Ok ok) {
  if (!std::isfinite(x)) return x;
  double step = std::abs(std::nextafter(x, inward) - x);
  for (int i = 0; i < 64 && !ok(x); ++i, step *= 2) x += std::copysign(step, inward);
  return x;
}

}  // namespace

ScalarInterval MimicLeaderRange(const Mimic& mimic, ScalarInterval own) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  constexpr ScalarInterval kNone{kInf, -kInf};
  const double m = mimic.multiplier, c = mimic.offset;
  if (own.empty()) return kNone;
  if (m == 0.0) return own.lower <= c && c <= own.upper ? ScalarInterval{} : kNone;
  ScalarInterval r{(own.lower - c) / m, (own.upper - c) / m};
  if (m < 0) std::swap(r.lower, r.upper);
  // The mimic's value grows with x when m > 0, so the lower end answers to own.lower; when
  // m < 0 it falls, and the lower end answers to own.upper.
  const auto value = [m, c](double x) { return m * x + c; };
  r.lower = NudgeInward(r.lower, kInf, [&](double x) {
    return m > 0 ? value(x) >= own.lower : value(x) <= own.upper;
  });
  r.upper = NudgeInward(r.upper, -kInf, [&](double x) {
    return m > 0 ? value(x) <= own.upper : value(x) >= own.lower;
  });
  if (r.lower > kMaxCoordinate || r.upper < -kMaxCoordinate) return kNone;
  if (r.lower < -kMaxCoordinate) r.lower = -kInf;
  if (r.upper > kMaxCoordinate) r.upper = kInf;
  // Adding +0 turns a -0 (from 0 / -m) into +0, which reads better in limits and messages.
  return {r.lower + 0.0, r.upper + 0.0};
}

namespace {

absl::Status Invalid(const FrameSpec& f, absl::string_view field, absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat("frame ", Echo(f.name), ": ", field, " ", what));
}

std::string Num(double v) { return FormatDouble(v); }

std::string FrameField(int i, absl::string_view field) {
  return absl::StrCat("skeleton.frames[", i, "].", field);
}

constexpr absl::string_view kBoundText = " (kMaxCoordinate, in the skeleton's units)";

absl::Status NotFinite(const FrameSpec& f, absl::string_view field, double v) {
  return Invalid(f, field, absl::StrCat("= ", Num(v), " is not finite"));
}

// `field` = v is beyond +-kMaxCoordinate; `hint` is appended to the message.
absl::Status BeyondBound(const FrameSpec& f, absl::string_view field, double v,
                         absl::string_view hint = "") {
  return Invalid(f, field,
                 absl::StrCat("= ", Num(v), " is beyond the bound of +-", Num(kMaxCoordinate),
                              kBoundText, hint));
}

absl::Status CheckFinite(const FrameSpec& f, absl::string_view field, const double* v, int n) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return NotFinite(f, absl::StrCat(field, "[", i, "]"), v[i]);
  }
  return absl::OkStatus();
}

// Every component within kMaxCoordinate (call after CheckFinite).
absl::Status CheckBounded(const FrameSpec& f, absl::string_view field, const double* v, int n) {
  for (int i = 0; i < n; ++i) {
    if (std::abs(v[i]) > kMaxCoordinate) {
      return BeyondBound(f, absl::StrCat(field, "[", i, "]"), v[i]);
    }
  }
  return absl::OkStatus();
}

// The largest |value| a scalar joint's limits admit, or +inf when a side is unbounded.
double ScalarRange(const FrameSpec& f) {
  if (f.lower.size() != 1 || f.upper.size() != 1) return HUGE_VAL;
  return std::max(std::abs(f.lower[0]), std::abs(f.upper[0]));
}

// What the phases of ValidateSkeleton learn about the frames and pass on.
struct FrameTable {
  absl::flat_hash_map<absl::string_view, int> by_name;   // frame name -> index
  absl::flat_hash_map<absl::string_view, int> by_joint;  // joint name -> index (not the root)
  std::vector<int> parent_of;                            // -1 for the root
  int root = -1;
};

absl::Status CheckFrameCount(const Skeleton& skeleton, const ValidationOptions& options) {
  const int n = static_cast<int>(skeleton.frames.size());
  if (n == 0)
    return absl::InvalidArgumentError("skeleton.frames is empty: a skeleton needs a root frame");
  if (n - 1 > options.max_joints) {
    return absl::InvalidArgumentError(absl::StrCat(
        "skeleton.frames: ", n - 1, " joints exceed the maximum of ", options.max_joints));
  }
  return absl::OkStatus();
}

absl::Status CheckNames(const Skeleton& skeleton) {
  if (absl::Status s = CheckName(skeleton.name, "skeleton.name"); !s.ok()) return s;
  for (int i = 0; i < static_cast<int>(skeleton.frames.size()); ++i) {
    const FrameSpec& f = skeleton.frames[i];
    if (absl::Status s = CheckName(f.name, FrameField(i, "name")); !s.ok()) return s;
    if (absl::Status s = CheckName(f.parent, FrameField(i, "parent")); !s.ok()) return s;
    if (absl::Status s = CheckName(f.joint_name, FrameField(i, "joint_name")); !s.ok()) return s;
    if (f.mimic) {
      if (absl::Status s = CheckName(f.mimic->leader, FrameField(i, "mimic.leader")); !s.ok()) {
        return s;
      }
    }
  }
  return absl::OkStatus();
}

// The root frame is the world frame: no joint, and a placement there would be silently
// meaningless.
absl::Status CheckRootFrame(const FrameSpec& f) {
  if (f.type != JointType::kFixed) {
    return Invalid(
        f, "type",
        absl::StrCat("= ", JointTypeName(f.type), ": the root frame has no joint (must be fixed)"));
  }
  if (f.mimic) return Invalid(f, "mimic", "is set on the root frame, which has no joint");
  if (auto s = CheckFinite(f, "position", f.position.data(), 3); !s.ok()) return s;
  if (auto s = CheckFinite(f, "orientation", f.orientation.coeffs().data(), 4); !s.ok()) return s;
  if (!f.position.isZero(0.0)) {
    return Invalid(
        f, "position",
        absl::StrCat("= (", Num(f.position.x()), ", ", Num(f.position.y()), ", ",
                     Num(f.position.z()),
                     ") is set on the root frame, which is the world frame: it must be zero "
                     "(attach a fixed child frame to place things)"));
  }
  if (std::abs(f.orientation.w()) != 1.0 || !f.orientation.vec().isZero(0.0)) {
    return Invalid(
        f, "orientation",
        absl::StrFormat(
            "= (%g, %g, %g, %g) is set on the root frame, which is the world frame: it must be the "
            "identity",
            f.orientation.w(), f.orientation.x(), f.orientation.y(), f.orientation.z()));
  }
  if (!f.lower.empty() || !f.upper.empty()) {
    return Invalid(f, "lower/upper", "are set on the root frame, which has no joint");
  }
  return absl::OkStatus();
}

// Frame names (non-empty, unique) and exactly one root, which must be a plain world frame.
absl::Status IndexFrames(const Skeleton& skeleton, FrameTable* table) {
  const int n = static_cast<int>(skeleton.frames.size());
  table->by_name.reserve(n);
  for (int i = 0; i < n; ++i) {
    const FrameSpec& f = skeleton.frames[i];
    if (f.name.empty()) {
      return absl::InvalidArgumentError(absl::StrCat("skeleton.frames[", i, "].name is empty"));
    }
    if (!table->by_name.emplace(f.name, i).second) {
      return absl::InvalidArgumentError(absl::StrCat("skeleton.frames[", i, "].name ", Echo(f.name),
                                                     " is a duplicate frame name"));
    }
    if (!f.parent.empty()) continue;
    if (table->root >= 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("frames ", Echo(skeleton.frames[table->root].name), " and ", Echo(f.name),
                       " both have no parent: a skeleton has exactly one root"));
    }
    table->root = i;
    if (absl::Status s = CheckRootFrame(f); !s.ok()) return s;
  }
  if (table->root < 0) {
    return absl::InvalidArgumentError(
        "skeleton has no root: every frame has a parent (exactly one frame must have an empty "
        "parent)");
  }
  return absl::OkStatus();
}

// A non-root frame's parent exists and is another frame; its joint name is unique.
absl::Status LinkToParent(const FrameSpec& f, int i, FrameTable* table) {
  const auto parent = table->by_name.find(f.parent);
  if (parent == table->by_name.end()) {
    return Invalid(f, "parent", absl::StrCat(Echo(f.parent), " is not a frame of the skeleton"));
  }
  if (f.parent == f.name) return Invalid(f, "parent", "is the frame itself (a cycle)");
  table->parent_of[i] = parent->second;
  const std::string& jn = f.joint_name.empty() ? f.name : f.joint_name;
  if (!table->by_joint.emplace(jn, i).second) {
    return Invalid(f, "joint_name", absl::StrCat(Echo(jn), " is a duplicate joint name"));
  }
  return absl::OkStatus();
}

// Rest placement: a finite, bounded position and a finite unit quaternion.
absl::Status CheckPlacement(const FrameSpec& f, const ValidationOptions& options) {
  if (auto s = CheckFinite(f, "position", f.position.data(), 3); !s.ok()) return s;
  if (auto s = CheckBounded(f, "position", f.position.data(), 3); !s.ok()) return s;
  if (auto s = CheckFinite(f, "orientation", f.orientation.coeffs().data(), 4); !s.ok()) return s;
  const double qn = f.orientation.norm();
  if (std::abs(qn - 1.0) > options.unit_quaternion_tolerance) {
    return Invalid(f, "orientation",
                   absl::StrCat("has norm ", Num(qn), ": must be a unit quaternion"));
  }
  return absl::OkStatus();
}

absl::Status CheckAxis(const FrameSpec& f) {
  if (!IsScalarJoint(f.type)) return absl::OkStatus();
  if (auto s = CheckFinite(f, "axis", f.axis.data(), 3); !s.ok()) return s;
  // Any finite non-zero length is normalized exactly (CompileSkeleton scales by the largest
  // component first, so 1e-200 or 1e-310 is as good as 1).
  if (f.axis.isZero(0.0)) {
    return Invalid(
        f, "axis",
        absl::StrCat("= (", Num(f.axis.x()), ", ", Num(f.axis.y()), ", ", Num(f.axis.z()),
                     ") is zero: an axis may have any finite non-zero "
                     "length, but not zero"));
  }
  return absl::OkStatus();
}

// Sizes, values and order of the limits.
absl::Status CheckLimits(const FrameSpec& f) {
  const size_t nv = JointNv(f.type);
  if (f.lower.size() != f.upper.size() || (!f.lower.empty() && f.lower.size() != nv)) {
    return Invalid(f, "lower/upper",
                   absl::StrCat("have sizes ", f.lower.size(), "/", f.upper.size(), ": a ",
                                JointTypeName(f.type), " joint takes 0 or ", nv, " limits each"));
  }
  // One-sided limits: lower may be -inf and upper +inf; NaN and the other infinities are
  // errors. Finite limits are within kMaxCoordinate.
  for (size_t k = 0; k < f.lower.size(); ++k) {
    if (std::isnan(f.lower[k]) || f.lower[k] == HUGE_VAL) {
      return Invalid(f, absl::StrCat("lower[", k, "]"),
                     absl::StrCat("= ", Num(f.lower[k]), " is not a number or -inf"));
    }
    if (std::isnan(f.upper[k]) || f.upper[k] == -HUGE_VAL) {
      return Invalid(f, absl::StrCat("upper[", k, "]"),
                     absl::StrCat("= ", Num(f.upper[k]), " is not a number or +inf"));
    }
    for (const auto& [side, v] : {std::pair<const char*, double>{"lower", f.lower[k]},
                                  std::pair<const char*, double>{"upper", f.upper[k]}}) {
      if (std::isfinite(v) && std::abs(v) > kMaxCoordinate) {
        return BeyondBound(f, absl::StrCat(side, "[", k, "]"), v,
                           " (use +-inf for an unbounded side)");
      }
    }
  }
  for (size_t k = 0; k < f.lower.size(); ++k) {
    if (f.lower[k] > f.upper[k]) {
      return Invalid(f, absl::StrCat("lower[", k, "]"),
                     absl::StrCat("= ", Num(f.lower[k]), " is greater than upper[", k,
                                  "] = ", Num(f.upper[k])));
    }
  }
  return absl::OkStatus();
}

// A ball (or a free joint's rotation) is limited by a box on its rotation vector, whose norm is
// at most pi for every rotation: a box with no such point admits no configuration.
absl::Status CheckRotationBox(const FrameSpec& f) {
  if ((f.type != JointType::kBall && f.type != JointType::kFree) || f.lower.empty()) {
    return absl::OkStatus();
  }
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
  return absl::OkStatus();
}

// The mimic's own fields (its leader is checked once every joint name is known).
absl::Status CheckMimicFields(const FrameSpec& f) {
  if (!f.mimic) return absl::OkStatus();
  if (!IsScalarJoint(f.type)) {
    return Invalid(f, "mimic",
                   absl::StrCat("is set on a ", JointTypeName(f.type),
                                " joint: only revolute and prismatic joints mimic"));
  }
  for (const auto& [field, v] :
       {std::pair<const char*, double>{"mimic.multiplier", f.mimic->multiplier},
        std::pair<const char*, double>{"mimic.offset", f.mimic->offset}}) {
    if (!std::isfinite(v)) return NotFinite(f, field, v);
    if (std::abs(v) > kMaxCoordinate) return BeyondBound(f, field, v);
  }
  return absl::OkStatus();
}

// Every rule about one non-root frame on its own, frame by frame (the first error wins).
absl::Status CheckJoints(const Skeleton& skeleton, const ValidationOptions& options,
                         FrameTable* table) {
  const int n = static_cast<int>(skeleton.frames.size());
  table->parent_of.assign(n, -1);
  table->by_joint.reserve(n);
  for (int i = 0; i < n; ++i) {
    const FrameSpec& f = skeleton.frames[i];
    if (f.parent.empty()) continue;
    if (absl::Status s = LinkToParent(f, i, table); !s.ok()) return s;
    if (absl::Status s = CheckPlacement(f, options); !s.ok()) return s;
    if (absl::Status s = CheckAxis(f); !s.ok()) return s;
    if (absl::Status s = CheckLimits(f); !s.ok()) return s;
    if (absl::Status s = CheckRotationBox(f); !s.ok()) return s;
    if (absl::Status s = CheckMimicFields(f); !s.ok()) return s;
  }
  return absl::OkStatus();
}

// Each mimic's leader is another, non-mimic, scalar joint, and the mimic's values stay within
// kMaxCoordinate over the leader's limits.
absl::Status CheckMimicLeaders(const Skeleton& skeleton, const FrameTable& table) {
  for (int i = 0; i < static_cast<int>(skeleton.frames.size()); ++i) {
    const FrameSpec& f = skeleton.frames[i];
    if (f.parent.empty() || !f.mimic) continue;
    auto it = table.by_joint.find(f.mimic->leader);
    if (it == table.by_joint.end()) {
      return Invalid(f, "mimic.leader",
                     absl::StrCat(Echo(f.mimic->leader), " is not a joint of the skeleton"));
    }
    const FrameSpec& leader = skeleton.frames[it->second];
    if (it->second == i) return Invalid(f, "mimic.leader", "is the joint itself");
    if (leader.mimic) {
      return Invalid(f, "mimic.leader",
                     absl::StrCat(Echo(f.mimic->leader), " is itself a mimic joint"));
    }
    if (!IsScalarJoint(leader.type)) {
      return Invalid(f, "mimic.leader",
                     absl::StrCat(Echo(f.mimic->leader), " is a ", JointTypeName(leader.type),
                                  " joint: a leader must be revolute or prismatic"));
    }
    const double range = ScalarRange(leader);
    if (std::isfinite(range)) {
      const double reach = std::abs(f.mimic->multiplier) * range + std::abs(f.mimic->offset);
      if (!(reach <= kMaxCoordinate)) {
        return Invalid(
            f, "mimic",
            absl::StrCat("takes values up to |multiplier| * max(|lower|, |upper|) of leader ",
                         Echo(f.mimic->leader),
                         " + |offset| = ", Num(std::abs(f.mimic->multiplier)), " * ", Num(range),
                         " + ", Num(std::abs(f.mimic->offset)), " = ", Num(reach),
                         ", beyond the bound of ", Num(kMaxCoordinate), kBoundText));
      }
    }
  }
  return absl::OkStatus();
}

// The limits of scalar joint `f` as an interval (the whole line when it has none).
ScalarInterval OwnLimits(const FrameSpec& f) {
  if (f.lower.size() != 1 || f.upper.size() != 1) return ScalarInterval{};
  return ScalarInterval{f.lower[0], f.upper[0]};
}

std::string Text(ScalarInterval r) {
  return absl::StrCat("[", Num(r.lower), ", ", Num(r.upper), "]");
}

// A mimic's own limits narrow its leader's range (MimicLeaderRange); each leader's range must
// keep some value after all its mimics have narrowed it, else no configuration keeps them all
// within their limits. Mimics narrow in frame order, so the one named is the first that leaves
// nothing. Runs after CheckMimicLeaders (leaders exist and are scalar, limits are valid).
absl::Status CheckMimicLimits(const Skeleton& skeleton, const FrameTable& table) {
  absl::flat_hash_map<int, ScalarInterval> narrowed;  // leader frame -> its range so far
  for (const FrameSpec& f : skeleton.frames) {
    if (f.parent.empty() || !f.mimic || f.lower.empty()) continue;
    const Mimic& mimic = *f.mimic;
    const int l = table.by_joint.at(mimic.leader);
    const auto [range, first] = narrowed.try_emplace(l, OwnLimits(skeleton.frames[l]));
    const ScalarInterval own = OwnLimits(f);
    const ScalarInterval mapped = MimicLeaderRange(mimic, own);
    const ScalarInterval meet = Meet(range->second, mapped);
    if (!meet.empty()) {
      range->second = meet;
      continue;
    }
    const std::string& joint = f.joint_name.empty() ? f.name : f.joint_name;
    std::string what;
    if (mimic.multiplier == 0.0) {
      what = absl::StrCat("do not contain ", Num(mimic.offset),
                          ", the value multiplier 0 holds it at");
    } else if (mapped.empty()) {
      what = absl::StrCat("map to leader values beyond +-", Num(kMaxCoordinate), kBoundText,
                          ", which no configuration reaches");
    } else {
      what = absl::StrCat(
          "map to leader range ", Text(mapped), ", which does not meet ",
          first ? "the leader's limits " : "the leader's range left by its other mimics ",
          Text(range->second));
    }
    return Invalid(f, "lower/upper",
                   absl::StrCat("= ", Text(own), ": joint ", Echo(joint), " mimics ",
                                Echo(mimic.leader), " (multiplier ", Num(mimic.multiplier),
                                ", offset ", Num(mimic.offset), ") and its own limits ", what,
                                ": no configuration keeps these joints within their limits"));
  }
  return absl::OkStatus();
}

// Cycles: walk up from every frame; a walk that meets its own path is a cycle. Memoized via
// state so the whole check is O(n), iterative (no recursion however deep the tree).
absl::Status CheckTree(const Skeleton& skeleton, const FrameTable& table) {
  const int n = static_cast<int>(skeleton.frames.size());
  std::vector<int> state(n, 0);  // 0 unvisited, 1 on the current path, 2 reaches the root
  std::vector<int> path;
  for (int i = 0; i < n; ++i) {
    int cur = i;
    path.clear();
    while (state[cur] == 0) {
      state[cur] = 1;
      path.push_back(cur);
      if (table.parent_of[cur] < 0) break;
      cur = table.parent_of[cur];
    }
    if (state[cur] == 1 && table.parent_of[cur] >= 0) {
      return Invalid(skeleton.frames[cur], "parent",
                     absl::StrCat(Echo(skeleton.frames[cur].parent),
                                  " closes a cycle: the frames do not form a tree"));
    }
    for (int p : path) state[p] = 2;
  }
  return absl::OkStatus();
}

// How far frame f's joint can carry it from its parent: |position| plus the bounded range of a
// prismatic joint (a mimic's from its leader) or of a free joint's position.
double OwnReach(const Skeleton& skeleton, const FrameTable& table, const FrameSpec& f) {
  double own = f.position.norm();  // components are within kMaxCoordinate: no overflow
  if (f.type == JointType::kPrismatic) {
    if (f.mimic) {
      const double range = ScalarRange(skeleton.frames[table.by_joint.at(f.mimic->leader)]);
      own += std::abs(f.mimic->offset) +
             (std::isfinite(range) ? std::abs(f.mimic->multiplier) * range : 0.0);
    } else if (std::isfinite(ScalarRange(f))) {
      own += ScalarRange(f);
    }
  } else if (f.type == JointType::kFree && !f.lower.empty()) {
    double r2 = 0;
    for (int d = 0; d < 3; ++d) {
      const double r = std::max(std::abs(f.lower[d]), std::abs(f.upper[d]));
      if (std::isfinite(r)) r2 += r * r;
    }
    own += std::sqrt(r2);
  }
  return own;
}

// Reach of every root -> frame path (see kMaxCoordinate), memoized like CheckTree's walk.
absl::Status CheckPathReach(const Skeleton& skeleton, const FrameTable& table) {
  const int n = static_cast<int>(skeleton.frames.size());
  std::vector<double> reach(n, -1.0);
  reach[table.root] = 0.0;
  std::vector<int> path;
  for (int i = 0; i < n; ++i) {
    path.clear();
    for (int cur = i; reach[cur] < 0; cur = table.parent_of[cur]) path.push_back(cur);
    for (auto it = path.rbegin(); it != path.rend(); ++it) {
      const int k = *it;
      const FrameSpec& f = skeleton.frames[k];
      reach[k] = reach[table.parent_of[k]] + OwnReach(skeleton, table, f);
      if (!(reach[k] <= kMaxCoordinate)) {
        return Invalid(
            f, "position",
            absl::StrCat(
                "makes the path from the root frame reach ", Num(reach[k]),
                " (the sum of |position| and of the prismatic ranges from the root), beyond the "
                "bound of ",
                Num(kMaxCoordinate), kBoundText));
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace

// The phases run in order and each relies on the ones before it (the tree check on the parent
// links, the reach on an acyclic tree and known mimic leaders).
absl::Status ValidateSkeleton(const Skeleton& skeleton, const ValidationOptions& options) {
  if (absl::Status s = CheckFrameCount(skeleton, options); !s.ok()) return s;
  if (absl::Status s = CheckNames(skeleton); !s.ok()) return s;
  FrameTable table;
  if (absl::Status s = IndexFrames(skeleton, &table); !s.ok()) return s;
  if (absl::Status s = CheckJoints(skeleton, options, &table); !s.ok()) return s;
  if (absl::Status s = CheckMimicLeaders(skeleton, table); !s.ok()) return s;
  if (absl::Status s = CheckMimicLimits(skeleton, table); !s.ok()) return s;
  if (absl::Status s = CheckTree(skeleton, table); !s.ok()) return s;
  return CheckPathReach(skeleton, table);
}

}  // namespace kin
