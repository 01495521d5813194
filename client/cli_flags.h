// SPDX-License-Identifier: Apache-2.0
// File: client/cli_flags.h
//
// The flags of kinematics-cli (defined in cli_flags.cc) and their strict readers. Every flag with a
// closed set of values (--output, --layout, --method, --scalar, --rotation) is checked against that
// set once, before any call (ValidateEnumFlags): a value outside it is an error naming the flag,
// the value and the accepted values, never silently the default.

#ifndef KINEMATICS_CLIENT_CLI_FLAGS_H_
#define KINEMATICS_CLIENT_CLI_FLAGS_H_

#include <optional>
#include <string>
#include <vector>

#include "absl/flags/declare.h"
#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "kinematics/v1/kinematics.pb.h"

ABSL_DECLARE_FLAG(std::string, server);
ABSL_DECLARE_FLAG(int, deadline_ms);
ABSL_DECLARE_FLAG(std::string, tls_ca);
ABSL_DECLARE_FLAG(std::string, tls_cert);
ABSL_DECLARE_FLAG(std::string, tls_key);
ABSL_DECLARE_FLAG(bool, tls);
ABSL_DECLARE_FLAG(std::string, service_config);
ABSL_DECLARE_FLAG(std::string, output);
ABSL_DECLARE_FLAG(bool, compact);
ABSL_DECLARE_FLAG(std::string, request);
ABSL_DECLARE_FLAG(std::string, service);
ABSL_DECLARE_FLAG(std::string, skeleton_id);
ABSL_DECLARE_FLAG(std::string, skeleton);
ABSL_DECLARE_FLAG(std::string, q);
ABSL_DECLARE_FLAG(std::string, seed);
ABSL_DECLARE_FLAG(std::vector<std::string>, frames);
ABSL_DECLARE_FLAG(std::string, reference);
ABSL_DECLARE_FLAG(std::string, layout);
ABSL_DECLARE_FLAG(std::string, frame);
ABSL_DECLARE_FLAG(std::string, point);
ABSL_DECLARE_FLAG(std::string, expressed_in);
ABSL_DECLARE_FLAG(std::string, target);
ABSL_DECLARE_FLAG(std::string, method);
ABSL_DECLARE_FLAG(std::string, options);
ABSL_DECLARE_FLAG(std::string, base);
ABSL_DECLARE_FLAG(std::vector<std::string>, tips);
ABSL_DECLARE_FLAG(std::vector<std::string>, active_joints);
ABSL_DECLARE_FLAG(std::string, joint_weights);
ABSL_DECLARE_FLAG(std::string, posture_weight);
ABSL_DECLARE_FLAG(std::string, posture);
ABSL_DECLARE_FLAG(std::string, limit_centering_weight);
ABSL_DECLARE_FLAG(std::string, manipulability_weight);
ABSL_DECLARE_FLAG(std::string, continuity_radius);
ABSL_DECLARE_FLAG(std::string, max_joint_step);
ABSL_DECLARE_FLAG(bool, numeric_only);
ABSL_DECLARE_FLAG(std::string, redundancy_samples);
ABSL_DECLARE_FLAG(std::string, redundancy_joint);
ABSL_DECLARE_FLAG(bool, all_solutions);
ABSL_DECLARE_FLAG(std::string, tip);
ABSL_DECLARE_FLAG(std::vector<std::string>, locked_joints);
ABSL_DECLARE_FLAG(std::string, tool_orientation);
ABSL_DECLARE_FLAG(std::string, position_bounds);
ABSL_DECLARE_FLAG(std::string, orientation_bounds);
ABSL_DECLARE_FLAG(std::string, free_axis);
ABSL_DECLARE_FLAG(std::string, cone);
ABSL_DECLARE_FLAG(std::string, look_at);
ABSL_DECLARE_FLAG(std::string, priority);
ABSL_DECLARE_FLAG(std::string, keys);
ABSL_DECLARE_FLAG(std::string, times);
ABSL_DECLARE_FLAG(double, rate);
ABSL_DECLARE_FLAG(std::string, scalar);
ABSL_DECLARE_FLAG(std::string, rotation);
ABSL_DECLARE_FLAG(bool, clamp);
ABSL_DECLARE_FLAG(std::string, bvh);
ABSL_DECLARE_FLAG(double, scale);
ABSL_DECLARE_FLAG(std::string, motion);
ABSL_DECLARE_FLAG(double, frame_time);
ABSL_DECLARE_FLAG(int, every);
ABSL_DECLARE_FLAG(int, first);
ABSL_DECLARE_FLAG(int, count);
ABSL_DECLARE_FLAG(std::string, start);
ABSL_DECLARE_FLAG(std::string, waypoints);
ABSL_DECLARE_FLAG(double, max_step_m);
ABSL_DECLARE_FLAG(double, max_step_rad);
ABSL_DECLARE_FLAG(double, jump_threshold);
ABSL_DECLARE_FLAG(bool, free_orientation);

ABSL_DECLARE_FLAG(std::string, bvh_joints);
ABSL_DECLARE_FLAG(std::string, bvh_limits);
ABSL_DECLARE_FLAG(bool, keep_euler_flips);
ABSL_DECLARE_FLAG(bool, file_channel_order);
ABSL_DECLARE_FLAG(std::string, edit);
ABSL_DECLARE_FLAG(int, blend);
ABSL_DECLARE_FLAG(std::string, next_bvh);
ABSL_DECLARE_FLAG(std::string, axis);
ABSL_DECLARE_FLAG(std::string, up);
ABSL_DECLARE_FLAG(double, height);
ABSL_DECLARE_FLAG(double, speed);
ABSL_DECLARE_FLAG(std::vector<std::string>, plant);
ABSL_DECLARE_FLAG(std::string, goals);
ABSL_DECLARE_FLAG(int, threads);
ABSL_DECLARE_FLAG(std::string, target_skeleton);
ABSL_DECLARE_FLAG(std::string, target_skeleton_id);
ABSL_DECLARE_FLAG(std::string, map);
ABSL_DECLARE_FLAG(std::vector<std::string>, end_effectors);
ABSL_DECLARE_FLAG(std::string, source_to_target);
ABSL_DECLARE_FLAG(std::string, out);

namespace kin::cli {

namespace v1 = ::kinematics::v1;

// OutputFormat: --output.
enum class OutputFormat { kJson, kTable };

// AcceptedValues
//
// The values an enum flag accepts (lower case, as the help lists them), or an empty list when
// `flag` (without "--") is not an enum flag. Each value may also be given in any case and, for a
// proto enum, under its full proto name (e.g. IK_METHOD_CCD).
std::vector<std::string> AcceptedValues(absl::string_view flag);

// ValidateEnumFlags
//
// kInvalidArgument for the first enum flag whose value is not accepted, e.g.
//   --layout=matrx: unknown value 'matrx'; accepted: quaternion, matrix
[[nodiscard]] absl::Status ValidateEnumFlags();

// Readers of the enum flags (call ValidateEnumFlags first; a flag not given: nullopt).
OutputFormat Output();
std::optional<v1::PoseLayout> Layout();
std::optional<v1::IkMethod> Method();
std::optional<v1::ScalarInterpolation> Scalar();
std::optional<v1::RotationInterpolation> Rotation();
// --bvh_joints, --edit (1 resample .. 6 root-motion), --axis, --up; nullopt when not given.
std::optional<v1::BvhJoints> BvhJointsFlag();
std::optional<int> EditFlag();
std::optional<v1::Axis> AxisFlag();
std::optional<v1::Axis> UpFlag();

}  // namespace kin::cli

#endif  // KINEMATICS_CLIENT_CLI_FLAGS_H_
