// SPDX-License-Identifier: Apache-2.0
// File: client/cli_flags.cc

#include "client/cli_flags.h"

#include <google/protobuf/descriptor.h>

#include <cstdlib>
#include <utility>

#include "absl/flags/flag.h"
#include "absl/status/statusor.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

// Connection and output (every command).
ABSL_FLAG(std::string, server, "127.0.0.1:50051", "Server address host:port.");
ABSL_FLAG(int, deadline_ms, 10000, "Deadline of each call, ms.");
ABSL_FLAG(std::string, tls_ca, "", "PEM CA bundle: use TLS and trust this CA.");
ABSL_FLAG(std::string, tls_cert, "", "PEM client certificate (mutual TLS).");
ABSL_FLAG(std::string, tls_key, "", "PEM client key (mutual TLS).");
ABSL_FLAG(bool, tls, false, "Use TLS with the system roots (implied by --tls_ca).");
ABSL_FLAG(std::string, service_config, "",
          "gRPC service config of the channel: JSON text, or @FILE to read it from a file.");
ABSL_FLAG(std::string, output, "json",
          "How answers are printed: json (protobuf's JSON mapping, for scripts) or table (for "
          "people; fk, motion, jacobian, ik, register and get).");
ABSL_FLAG(bool, compact, false, "Print JSON on one line (session always does).");
ABSL_FLAG(std::string, request, "",
          "The whole request message as JSON (fields given by flags win).");
// Per command (the command table in cli_commands.cc says which command reads which).
ABSL_FLAG(std::string, service, "", "The service asked about (\"\": the whole server).");
ABSL_FLAG(std::string, skeleton_id, "", "Registered skeleton id (from `register`).");
ABSL_FLAG(std::string, skeleton, "", "Skeleton file sent inline (.urdf, .bvh, .json).");
ABSL_FLAG(std::string, q, "",
          "Configuration(s) as JSON: [..] or [[..], ..] (describe-chain: the values of the joints "
          "off the chain; default zero).");
ABSL_FLAG(std::string, seed, "", "IK seed configuration as JSON [..].");
ABSL_FLAG(std::vector<std::string>, frames, {}, "Frames wanted, comma-separated (default all).");
ABSL_FLAG(std::string, reference, "",
          "fk, motion: frame the poses are expressed in (default world). ik: frame the targets' "
          "position, orientation, cone direction and look-at point are given in (default: "
          "--base when given, else world; \"world\" is always the root). Per target: one "
          "value, or one per --target separated by ';'.");
ABSL_FLAG(std::string, layout, "",
          "Pose layout of the JSON answer: quaternion (x y z qw qx qy qz; the default) or "
          "matrix (4x4 row-major).");
ABSL_FLAG(std::string, frame, "", "Frame carrying the point.");
ABSL_FLAG(std::string, point, "", "Point in --frame as JSON [x,y,z] (m; default its origin).");
ABSL_FLAG(std::string, expressed_in, "", "Frame whose axes express the result (default world).");
ABSL_FLAG(std::string, target, "", "IK target(s) as IkTarget JSON; several separated by ';'.");
ABSL_FLAG(std::string, method, "", "IK method (default: the server's choice).");
ABSL_FLAG(std::string, options, "", "IkOptions as JSON.");
// IK chains, weights, objectives and joint steps (IkOptions fields; ik and session).
ABSL_FLAG(std::string, base, "",
          "Chain base frame (describe-chain: default the root). ik, session: only the joints "
          "between it and the tips move; targets are then "
          "given in it unless --reference says otherwise.");
ABSL_FLAG(std::vector<std::string>, tips, {},
          "Chain tip frames, comma-separated (default: the targets' frames).");
ABSL_FLAG(std::vector<std::string>, active_joints, {},
          "Only these joints may move, comma-separated (with the chain, minus locked joints).");
ABSL_FLAG(std::string, joint_weights, "",
          "Step-metric weights NAME:W,NAME:W (W > 0; a joint of weight W is W times costlier to "
          "move; unlisted joints weigh 1).");
ABSL_FLAG(std::string, posture_weight, "",
          "Weight of the attraction to --posture (default: the seed) in the null space.");
ABSL_FLAG(std::string, posture, "", "Posture for --posture_weight as JSON [..] (nq values).");
ABSL_FLAG(std::string, limit_centering_weight, "",
          "Weight of joint-limit avoidance (centering) in the null space.");
ABSL_FLAG(std::string, manipulability_weight, "",
          "Weight of manipulability (away from singularities) in the null space.");
ABSL_FLAG(std::string, continuity_radius, "",
          "Restarts stop at the first solution within this largest joint change of the seed "
          "(rad or m; with continuity nearest-to-seed; session default 0.5).");
ABSL_FLAG(std::string, max_joint_step, "",
          "Refuse solutions that change a joint more than this from the seed (rad or m); the "
          "answer is then the best within it, joint_step_exceeded.");
// The closed form (IkOptions fields; ik and session) and its answers (ik).
ABSL_FLAG(bool, numeric_only, false,
          "Never answer in closed form: the default method iterates even where a closed form "
          "applies (IkOptions.numeric_only).");
ABSL_FLAG(std::string, redundancy_samples, "",
          "--method=analytic on 7 joints: values of the redundancy joint solved, in [1, 4096] "
          "(default 32).");
ABSL_FLAG(std::string, redundancy_joint, "",
          "--method=analytic on 7 joints: the joint whose value is sampled (default: the first "
          "whose locking leaves a closed-form chain of 6).");
ABSL_FLAG(bool, all_solutions, false,
          "ik --output=table: also list every closed-form solution (IkResult.solutions), one row "
          "each with its joint values and its pose error checked by ForwardKinematics (the "
          "JSON answer always holds them).");
// describe-chain.
ABSL_FLAG(std::string, tip, "", "describe-chain: the chain's tip frame (required).");
ABSL_FLAG(std::vector<std::string>, locked_joints, {},
          "describe-chain: joints of the chain held at their --q value, comma-separated.");
// Per-target goal shapes (ik; each applies to every --target, or one per target with ';').
ABSL_FLAG(std::string, tool_orientation, "",
          "Tool orientation in the target's frame as [w,x,y,z]. Per target: one value, or one "
          "per --target separated by ';'.");
ABSL_FLAG(std::string, position_bounds, "",
          "Allowed position offset per axis of the target frame, m: x=LO:HI,y=LO:HI,z=LO:HI "
          "(inf / -inf allowed; an axis not named is held exactly). Per target as --reference.");
ABSL_FLAG(std::string, orientation_bounds, "",
          "Allowed rotation-vector offset per axis of the target frame, rad, in the form of "
          "--position_bounds. Per target as --reference.");
ABSL_FLAG(std::string, free_axis, "",
          "Rotation free about these axes of the target frame (e.g. z: a 5-DOF target), the others "
          "exact: --orientation_bounds with -inf:inf on them. Per target as --reference.");
ABSL_FLAG(std::string, cone, "",
          "Orientation cone [dx,dy,dz,ANGLE] or [ax,ay,az,dx,dy,dz,ANGLE]: the tool axis a "
          "(default z) within ANGLE rad of direction d. Per target as --reference.");
ABSL_FLAG(std::string, look_at, "",
          "Aim [px,py,pz] or [ax,ay,az,px,py,pz]: the tool axis a (default z) points at p (m, in "
          "the target's reference frame). Per target as --reference.");
ABSL_FLAG(std::string, priority, "",
          "Priority level (0 highest; lower levels in the null space of higher ones). Per target "
          "as --reference.");
ABSL_FLAG(std::string, keys, "",
          "Keyframes as a JSON array of {\"time\": s, \"configuration\": [..]}.");
ABSL_FLAG(std::string, times, "", "Sample times as JSON [..] (s).");
ABSL_FLAG(double, rate, 0.0, "Samples per second (instead of --times).");
ABSL_FLAG(std::string, scalar, "", "Interpolation of scalar joints (default linear).");
ABSL_FLAG(std::string, rotation, "", "Interpolation of ball / free rotations (default slerp).");
ABSL_FLAG(bool, clamp, false, "Clamp samples into the joint limits.");
ABSL_FLAG(std::string, bvh, "", "BVH clip file (HIERARCHY + MOTION).");
ABSL_FLAG(double, scale, 0.0, "BVH scale (e.g. 0.01 for cm -> m); 0 means 1.");
ABSL_FLAG(std::string, motion, "", "Motion frames as JSON [[..], ..] (with --skeleton_id).");
ABSL_FLAG(double, frame_time, 0.0, "Seconds between --motion frames.");
ABSL_FLAG(int, every, 1, "Play every N-th clip frame.");
ABSL_FLAG(int, first, 0, "First clip frame played.");
ABSL_FLAG(int, count, 0, "Clip frames from --first (0: to the end).");
ABSL_FLAG(std::string, start, "", "Start configuration as JSON [..].");
ABSL_FLAG(std::string, waypoints, "",
          "World poses as a JSON array of {\"position\":{..}, \"orientation\":{..}}.");
ABSL_FLAG(double, max_step_m, 0.0, "Longest step, m (0: 0.01).");
ABSL_FLAG(double, max_step_rad, 0.0, "Largest step rotation, rad (0: 0.05).");
ABSL_FLAG(double, jump_threshold, 0.0, "Largest joint step (0: 0.5).");
ABSL_FLAG(bool, free_orientation, false, "Only the position follows the path.");
ABSL_FLAG(std::string, bvh_joints, "",
          "BVH import: one joint per channel (default) or one ball joint per BVH joint.");
ABSL_FLAG(std::string, bvh_limits, "", "BVH import: a joint limits file (docs/animation.md).");
ABSL_FLAG(bool, keep_euler_flips, false, "BVH import: keep the file's Euler angles as given.");
ABSL_FLAG(bool, file_channel_order, false,
          "BVH import: chain channels in file order (positions listed late are rotated).");
ABSL_FLAG(std::string, edit, "", "edit-motion: the edit to make.");
ABSL_FLAG(int, blend, 0, "Frames blended (loop, crossfade).");
ABSL_FLAG(std::string, next_bvh, "",
          "crossfade: the second clip, a BVH file of the same skeleton.");
ABSL_FLAG(std::string, axis, "", "mirror: normal of the mirror plane (default x).");
ABSL_FLAG(std::string, up, "", "Up axis (default y, BVH's; z for URDF robots).");
ABSL_FLAG(double, height, 0.0, "Contacts: height threshold above the ground (0: 0.05).");
ABSL_FLAG(double, speed, 0.0, "Contacts: speed threshold, units/s (0: 0.5).");
ABSL_FLAG(std::vector<std::string>, plant, {},
          "Frames whose ground contacts are detected and planted, comma-separated.");
ABSL_FLAG(std::string, goals, "", "MotionGoal list as JSON [{..}, ..].");
ABSL_FLAG(int, threads, 0, "solve-motion: chunks solved in parallel (0: 1).");
ABSL_FLAG(std::string, target_skeleton, "", "retarget: the target skeleton file (sent inline).");
ABSL_FLAG(std::string, target_skeleton_id, "", "retarget: the target's registered id.");
ABSL_FLAG(std::string, map, "",
          "retarget: source->target frame map, comma-separated pairs a=b (default: by name).");
ABSL_FLAG(std::vector<std::string>, end_effectors, {},
          "retarget: source frames tracked on the target (default: the mapped leaves).");
ABSL_FLAG(std::string, source_to_target, "",
          "retarget: rotation from source to target world axes, JSON [w,x,y,z].");
ABSL_FLAG(std::string, out, "", "Write the resulting clip to this BVH file.");

namespace kin::cli {
namespace {

// One accepted value of an enum flag.
struct Choice {
  std::string name;  // lower case
  int value;
};

// EnumSpec: an enum flag and its values.
struct EnumSpec {
  const char* name;  // without "--"
  const absl::Flag<std::string>* flag;
  std::string proto_prefix;  // e.g. "IK_METHOD_"; empty when not a proto enum
  std::vector<Choice> choices;
};

// The values of a proto enum but UNSPECIFIED, lower case, without `prefix`.
std::vector<Choice> FromProto(const google::protobuf::EnumDescriptor* e,
                              const std::string& prefix) {
  std::vector<Choice> out;
  for (int i = 0; i < e->value_count(); ++i) {
    if (e->value(i)->number() == 0) continue;
    std::string name = e->value(i)->name().substr(prefix.size());
    out.push_back({absl::AsciiStrToLower(name), e->value(i)->number()});
  }
  return out;
}

const std::vector<EnumSpec>& Specs() {
  static const std::vector<EnumSpec>* specs = new std::vector<EnumSpec>{
      {"output", &FLAGS_output, "", {{"json", 0}, {"table", 1}}},
      {"layout",
       &FLAGS_layout,
       "",
       {{"quaternion", v1::POSE_LAYOUT_POSITION_QUATERNION},
        {"matrix", v1::POSE_LAYOUT_MATRIX_4X4}}},
      {"method", &FLAGS_method, "IK_METHOD_", FromProto(v1::IkMethod_descriptor(), "IK_METHOD_")},
      {"scalar", &FLAGS_scalar, "SCALAR_INTERPOLATION_",
       FromProto(v1::ScalarInterpolation_descriptor(), "SCALAR_INTERPOLATION_")},
      {"rotation", &FLAGS_rotation, "ROTATION_INTERPOLATION_",
       FromProto(v1::RotationInterpolation_descriptor(), "ROTATION_INTERPOLATION_")},
      {"bvh_joints", &FLAGS_bvh_joints, "BVH_JOINTS_",
       FromProto(v1::BvhJoints_descriptor(), "BVH_JOINTS_")},
      {"edit",
       &FLAGS_edit,
       "",
       {{"resample", 1},
        {"cut", 2},
        {"loop", 3},
        {"crossfade", 4},
        {"mirror", 5},
        {"root-motion", 6}}},
      {"axis", &FLAGS_axis, "AXIS_", FromProto(v1::Axis_descriptor(), "AXIS_")},
      {"up", &FLAGS_up, "AXIS_", FromProto(v1::Axis_descriptor(), "AXIS_")},
  };
  return *specs;
}

const EnumSpec& Spec(absl::string_view name) {
  for (const EnumSpec& s : Specs()) {
    if (s.name == name) return s;
  }
  std::abort();  // a reader below names a flag missing from Specs()
}

// The value of `spec`'s flag: nullopt when not given, kInvalidArgument when not accepted.
absl::StatusOr<std::optional<int>> Parse(const EnumSpec& spec) {
  const std::string given = absl::GetFlag(*spec.flag);
  if (given.empty()) return std::optional<int>();
  const std::string lower = absl::AsciiStrToLower(given);
  const std::string prefix = absl::AsciiStrToLower(spec.proto_prefix);
  for (const Choice& c : spec.choices) {
    if (lower == c.name || (!prefix.empty() && lower == prefix + c.name)) {
      return std::optional<int>(c.value);
    }
  }
  std::vector<std::string> names;
  for (const Choice& c : spec.choices) names.push_back(c.name);
  return absl::InvalidArgumentError(absl::StrCat("--", spec.name, "=", given, ": unknown value '",
                                                 given,
                                                 "'; accepted: ", absl::StrJoin(names, ", ")));
}

std::optional<int> Read(absl::string_view name) {
  absl::StatusOr<std::optional<int>> v = Parse(Spec(name));
  return v.ok() ? *v : std::nullopt;
}

template <typename Enum>
std::optional<Enum> ReadAs(absl::string_view name) {
  std::optional<int> v = Read(name);
  if (!v.has_value()) return std::nullopt;
  return static_cast<Enum>(*v);
}

}  // namespace

std::vector<std::string> AcceptedValues(absl::string_view flag) {
  std::vector<std::string> out;
  for (const EnumSpec& s : Specs()) {
    if (s.name != flag) continue;
    for (const Choice& c : s.choices) out.push_back(c.name);
  }
  return out;
}

absl::Status ValidateEnumFlags() {
  for (const EnumSpec& s : Specs()) {
    if (absl::StatusOr<std::optional<int>> v = Parse(s); !v.ok()) return v.status();
  }
  return absl::OkStatus();
}

OutputFormat Output() {
  return Read("output").value_or(0) == 1 ? OutputFormat::kTable : OutputFormat::kJson;
}
std::optional<v1::PoseLayout> Layout() { return ReadAs<v1::PoseLayout>("layout"); }
std::optional<v1::IkMethod> Method() { return ReadAs<v1::IkMethod>("method"); }
std::optional<v1::ScalarInterpolation> Scalar() {
  return ReadAs<v1::ScalarInterpolation>("scalar");
}
std::optional<v1::RotationInterpolation> Rotation() {
  return ReadAs<v1::RotationInterpolation>("rotation");
}
std::optional<v1::BvhJoints> BvhJointsFlag() { return ReadAs<v1::BvhJoints>("bvh_joints"); }
std::optional<int> EditFlag() { return Read("edit"); }
std::optional<v1::Axis> AxisFlag() { return ReadAs<v1::Axis>("axis"); }
std::optional<v1::Axis> UpFlag() { return ReadAs<v1::Axis>("up"); }

}  // namespace kin::cli
