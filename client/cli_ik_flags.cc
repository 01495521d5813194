// SPDX-License-Identifier: Apache-2.0
// File: client/cli_ik_flags.cc

#include "client/cli_ik_flags.h"

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "absl/strings/strip.h"
#include "client/cli_flags.h"
#include "client/cli_input.h"

namespace kin::cli {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

absl::Status Bad(absl::string_view flag, absl::string_view value, absl::string_view why) {
  return absl::InvalidArgumentError(absl::StrCat("--", flag, "=", value, ": ", why));
}

// A finite number.
absl::Status ReadNumber(absl::string_view flag, absl::string_view text, double* out) {
  double v = 0;
  if (!absl::SimpleAtod(text, &v) || !std::isfinite(v)) {
    return Bad(flag, text, "not a finite number");
  }
  *out = v;
  return absl::OkStatus();
}

// A number flag into `set` when given.
absl::Status NumberFlag(const absl::Flag<std::string>& flag, absl::string_view name,
                        const std::function<void(double)>& set) {
  const std::string text = absl::GetFlag(flag);
  if (text.empty()) return absl::OkStatus();
  double v = 0;
  if (absl::Status s = ReadNumber(name, text, &v); !s.ok()) return s;
  set(v);
  return absl::OkStatus();
}

// --joint_weights=NAME:W,NAME:W
absl::Status JointWeightsFlag(v1::IkOptions* options) {
  const std::string text = absl::GetFlag(FLAGS_joint_weights);
  if (text.empty()) return absl::OkStatus();
  options->clear_joint_weights();
  for (absl::string_view item : absl::StrSplit(text, ',')) {
    const size_t colon = item.rfind(':');
    if (colon == absl::string_view::npos || colon == 0) {
      return Bad("joint_weights", text, absl::StrCat("'", item, "' is not NAME:WEIGHT"));
    }
    double w = 0;
    if (!absl::SimpleAtod(item.substr(colon + 1), &w) || !std::isfinite(w)) {
      return Bad("joint_weights", text,
                 absl::StrCat("the weight of '", item.substr(0, colon), "' is not a number"));
    }
    v1::JointWeight* jw = options->add_joint_weights();
    jw->set_joint(std::string(item.substr(0, colon)));
    jw->set_weight(w);
  }
  return absl::OkStatus();
}

// A JSON number list of one of the sizes `sizes`, for the per-target flag `flag`.
absl::Status ReadNumbers(absl::string_view flag, absl::string_view text,
                         std::initializer_list<int> sizes, std::vector<double>* out) {
  google::protobuf::RepeatedField<double> values;
  if (absl::Status s = ParseNumbers(std::string(text), absl::StrCat("--", flag), &values);
      !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("--", flag, "=", text,
                                                   ": not a JSON number "
                                                   "list"));
  }
  for (int size : sizes) {
    if (values.size() == size) {
      out->assign(values.begin(), values.end());
      return absl::OkStatus();
    }
  }
  std::string expected;
  for (int size : sizes) absl::StrAppend(&expected, expected.empty() ? "" : " or ", size);
  return Bad(flag, text, absl::StrCat(values.size(), " numbers, expected ", expected));
}

void SetVector(const double* v, v1::Vector3* out) {
  out->set_x(v[0]);
  out->set_y(v[1]);
  out->set_z(v[2]);
}

// One bound: a number, inf, +inf or -inf.
absl::Status ReadBound(absl::string_view flag, absl::string_view all, absl::string_view text,
                       double* out) {
  const absl::string_view t = absl::StripAsciiWhitespace(text);
  if (t == "inf" || t == "+inf") {
    *out = kInf;
  } else if (t == "-inf") {
    *out = -kInf;
  } else if (!absl::SimpleAtod(t, out) || !std::isfinite(*out)) {
    return Bad(flag, all, absl::StrCat("'", text, "' is not a number, inf or -inf"));
  }
  return absl::OkStatus();
}

// x=LO:HI,y=LO:HI,z=LO:HI (axes not named: 0:0).
absl::Status ReadBounds(absl::string_view flag, absl::string_view text, v1::AxisBounds* out) {
  double lower[3] = {0, 0, 0}, upper[3] = {0, 0, 0};
  bool named[3] = {false, false, false};
  for (absl::string_view item : absl::StrSplit(text, ',')) {
    const std::vector<absl::string_view> axis_range = absl::StrSplit(item, '=');
    const std::string axes = "xyz";
    if (axis_range.size() != 2 || axis_range[0].size() != 1 ||
        axes.find(axis_range[0][0]) == std::string::npos) {
      return Bad(flag, text, absl::StrCat("'", item, "' is not AXIS=LOWER:UPPER (AXIS x, y or z)"));
    }
    const int a = static_cast<int>(axes.find(axis_range[0][0]));
    if (named[a]) return Bad(flag, text, absl::StrCat("axis ", axis_range[0], " named twice"));
    named[a] = true;
    const std::vector<absl::string_view> range = absl::StrSplit(axis_range[1], ':');
    if (range.size() != 2) {
      return Bad(flag, text, absl::StrCat("'", axis_range[1], "' is not LOWER:UPPER"));
    }
    if (absl::Status s = ReadBound(flag, text, range[0], &lower[a]); !s.ok()) return s;
    if (absl::Status s = ReadBound(flag, text, range[1], &upper[a]); !s.ok()) return s;
  }
  SetVector(lower, out->mutable_lower());
  SetVector(upper, out->mutable_upper());
  return absl::OkStatus();
}

// --free_axis=AXES: -inf:inf about each of AXES (letters x, y, z), 0:0 about the others.
absl::Status ReadFreeAxes(absl::string_view text, v1::AxisBounds* out) {
  double lower[3] = {0, 0, 0}, upper[3] = {0, 0, 0};
  const std::string axes = "xyz";
  for (char c : text) {
    const size_t a = axes.find(c);
    if (a == std::string::npos) return Bad("free_axis", text, "axes are letters x, y and z");
    if (lower[a] != 0)
      return Bad("free_axis", text, absl::StrCat("axis ", std::string(1, c), " named twice"));
    lower[a] = -kInf;
    upper[a] = kInf;
  }
  SetVector(lower, out->mutable_lower());
  SetVector(upper, out->mutable_upper());
  return absl::OkStatus();
}

// A per-target flag: how to apply one value to a target.
struct TargetFlag {
  const absl::Flag<std::string>* flag;
  const char* name;
  std::function<absl::Status(absl::string_view value, v1::IkTarget* target)> apply;
};

absl::Status ApplyPriority(absl::string_view value, v1::IkTarget* t) {
  int32_t p = 0;
  if (!absl::SimpleAtoi(value, &p)) return Bad("priority", value, "not an integer");
  t->set_priority(p);
  return absl::OkStatus();
}

absl::Status ApplyToolOrientation(absl::string_view value, v1::IkTarget* t) {
  std::vector<double> q;
  if (absl::Status s = ReadNumbers("tool_orientation", value, {4}, &q); !s.ok()) return s;
  v1::Quaternion* out = t->mutable_tool_orientation();
  out->set_w(q[0]);
  out->set_x(q[1]);
  out->set_y(q[2]);
  out->set_z(q[3]);
  return absl::OkStatus();
}

absl::Status ApplyCone(absl::string_view value, v1::IkTarget* t) {
  std::vector<double> v;
  if (absl::Status s = ReadNumbers("cone", value, {4, 7}, &v); !s.ok()) return s;
  v1::IkCone* cone = t->mutable_cone();
  cone->Clear();
  if (v.size() == 7) SetVector(v.data(), cone->mutable_axis());
  SetVector(v.data() + v.size() - 4, cone->mutable_direction());
  cone->set_max_angle(v.back());
  return absl::OkStatus();
}

absl::Status ApplyLookAt(absl::string_view value, v1::IkTarget* t) {
  std::vector<double> v;
  if (absl::Status s = ReadNumbers("look_at", value, {3, 6}, &v); !s.ok()) return s;
  v1::IkLookAt* look = t->mutable_look_at();
  look->Clear();
  if (v.size() == 6) SetVector(v.data(), look->mutable_axis());
  SetVector(v.data() + v.size() - 3, look->mutable_point());
  return absl::OkStatus();
}

absl::Status ApplyPositionBounds(absl::string_view value, v1::IkTarget* t) {
  if (!t->has_position()) {
    return Bad("position_bounds", value, "the target has no position to bound");
  }
  return ReadBounds("position_bounds", value, t->mutable_position_bounds());
}

absl::Status ApplyOrientationBounds(absl::string_view value, v1::IkTarget* t) {
  if (!t->has_orientation()) {
    return Bad("orientation_bounds", value, "the target has no orientation to bound");
  }
  return ReadBounds("orientation_bounds", value, t->mutable_orientation_bounds());
}

absl::Status ApplyFreeAxis(absl::string_view value, v1::IkTarget* t) {
  if (!t->has_orientation()) {
    return Bad("free_axis", value, "the target has no orientation to free an axis of");
  }
  return ReadFreeAxes(value, t->mutable_orientation_bounds());
}

const std::vector<TargetFlag>& TargetFlags() {
  static const auto* flags = new std::vector<TargetFlag>{
      {&FLAGS_reference, "reference",
       [](absl::string_view v, v1::IkTarget* t) {
         t->set_reference_frame(std::string(v));
         return absl::OkStatus();
       }},
      {&FLAGS_tool_orientation, "tool_orientation", ApplyToolOrientation},
      {&FLAGS_position_bounds, "position_bounds", ApplyPositionBounds},
      {&FLAGS_orientation_bounds, "orientation_bounds", ApplyOrientationBounds},
      {&FLAGS_free_axis, "free_axis", ApplyFreeAxis},
      {&FLAGS_cone, "cone", ApplyCone},
      {&FLAGS_look_at, "look_at", ApplyLookAt},
      {&FLAGS_priority, "priority", ApplyPriority},
  };
  return *flags;
}

// Applies the values of `f` (one, or one per target) to `targets`.
absl::Status ApplyTargetFlag(const TargetFlag& f,
                             google::protobuf::RepeatedPtrField<v1::IkTarget>* targets) {
  const std::string text = absl::GetFlag(*f.flag);
  const std::vector<absl::string_view> values = absl::StrSplit(text, ';');
  const int n = targets->size();
  if (n == 0) return Bad(f.name, text, "there is no target to apply it to (give --target)");
  if (values.size() != 1 && static_cast<int>(values.size()) != n) {
    return Bad(f.name, text,
               absl::StrCat(values.size(), " values separated by ';' for ", n,
                            " targets; give one value, or one per target"));
  }
  for (int i = 0; i < n; ++i) {
    const absl::string_view v = values.size() == 1 ? values[0] : values[i];
    if (v.empty()) continue;
    if (absl::Status s = f.apply(v, targets->Mutable(i)); !s.ok()) {
      return n == 1 ? s : absl::Status(s.code(), absl::StrCat(s.message(), " (target ", i, ")"));
    }
  }
  return absl::OkStatus();
}

// --numeric_only, --redundancy_samples (an integer; its range is the server's check),
// --redundancy_joint.
absl::Status ClosedFormFlags(v1::IkOptions* options) {
  if (absl::GetFlag(FLAGS_numeric_only)) options->set_numeric_only(true);
  if (const std::string text = absl::GetFlag(FLAGS_redundancy_samples); !text.empty()) {
    int32_t n = 0;
    if (!absl::SimpleAtoi(text, &n)) return Bad("redundancy_samples", text, "not an integer");
    options->set_redundancy_samples(n);
  }
  if (const std::string joint = absl::GetFlag(FLAGS_redundancy_joint); !joint.empty()) {
    options->set_redundancy_joint(joint);
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status IkOptionFlags(v1::IkOptions* options) {
  if (!absl::GetFlag(FLAGS_base).empty()) options->set_base(absl::GetFlag(FLAGS_base));
  if (const std::vector<std::string> tips = absl::GetFlag(FLAGS_tips); !tips.empty()) {
    options->mutable_tips()->Assign(tips.begin(), tips.end());
  }
  if (const std::vector<std::string> active = absl::GetFlag(FLAGS_active_joints); !active.empty()) {
    options->mutable_active_joints()->Assign(active.begin(), active.end());
  }
  if (absl::Status s = JointWeightsFlag(options); !s.ok()) return s;
  v1::IkObjectives* objectives = options->mutable_objectives();
  if (absl::Status s = NumberFlag(FLAGS_posture_weight, "posture_weight",
                                  [&](double v) { objectives->set_posture_weight(v); });
      !s.ok())
    return s;
  if (const std::string posture = absl::GetFlag(FLAGS_posture); !posture.empty()) {
    objectives->clear_posture();
    if (absl::Status s = ParseNumbers(posture, "--posture", objectives->mutable_posture());
        !s.ok()) {
      return Bad("posture", posture, "not a JSON number list");
    }
  }
  if (absl::Status s = NumberFlag(FLAGS_limit_centering_weight, "limit_centering_weight",
                                  [&](double v) { objectives->set_limit_centering_weight(v); });
      !s.ok())
    return s;
  if (absl::Status s = NumberFlag(FLAGS_manipulability_weight, "manipulability_weight",
                                  [&](double v) { objectives->set_manipulability_weight(v); });
      !s.ok())
    return s;
  // Unset objectives stay unset (an empty IkObjectives message would say nothing else).
  if (objectives->ByteSizeLong() == 0) options->clear_objectives();
  if (absl::Status s = NumberFlag(FLAGS_continuity_radius, "continuity_radius",
                                  [&](double v) { options->set_continuity_radius(v); });
      !s.ok())
    return s;
  if (absl::Status s = NumberFlag(FLAGS_max_joint_step, "max_joint_step",
                                  [&](double v) { options->set_max_joint_step(v); });
      !s.ok())
    return s;
  return ClosedFormFlags(options);
}

bool IkTargetFlagsGiven() {
  for (const TargetFlag& f : TargetFlags()) {
    if (!absl::GetFlag(*f.flag).empty()) return true;
  }
  return false;
}

absl::Status IkTargetFlags(google::protobuf::RepeatedPtrField<v1::IkTarget>* targets) {
  if (!absl::GetFlag(FLAGS_free_axis).empty() && !absl::GetFlag(FLAGS_orientation_bounds).empty()) {
    return absl::InvalidArgumentError(
        "--free_axis and --orientation_bounds: give one of them (--free_axis=z is "
        "--orientation_bounds=z=-inf:inf)");
  }
  for (const TargetFlag& f : TargetFlags()) {
    if (absl::GetFlag(*f.flag).empty()) continue;
    if (absl::Status s = ApplyTargetFlag(f, targets); !s.ok()) return s;
  }
  return absl::OkStatus();
}

}  // namespace kin::cli
