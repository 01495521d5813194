// SPDX-License-Identifier: Apache-2.0
// File: server/ik_convert.h
//
// The server's side of inverse kinematics: the per-request IK scratch kept in the skeleton
// cache's pools, and the proto <-> library conversion of IK options, targets and results.
// Errors are kInvalidArgument naming the proto field and value ("problems[2].targets[0].frame").

#ifndef KINEMATICS_SERVER_IK_CONVERT_H_
#define KINEMATICS_SERVER_IK_CONVERT_H_

#include "absl/strings/string_view.h"

#include "absl/status/status.h"
#include "absl/time/time.h"
#include "google/protobuf/repeated_field.h"
#include "kinematics/ik/ik.h"
#include "kinematics/ik/ik_workspace.h"
#include "kinematics/model.h"
#include "kinematics/v1/kinematics.pb.h"

namespace kin::server {

namespace v1 = ::kinematics::v1;

// IkScratch
//
// Solver memory for one IK request on one Model: the library's IkWorkspace and a request
// object whose vectors and strings are reused from call to call (held in Scratch, see
// skeleton_cache.h; FK and Jacobian requests use Scratch's Workspace instead).
struct IkScratch {
  explicit IkScratch(const Model& model) : ws(model) {}
  IkWorkspace ws;
  IkRequest request;
};

// IkLimits: the server's bounds on IK work.
struct IkLimits {
  double default_timeout_ms = 50.0;
  double max_timeout_ms = 10000.0;
  // Restarts of a session step when the caller leaves max_restarts at 0 (the session's
  // nearest-to-seed continuity keeps restarting until this or the budget).
  int session_default_max_restarts = 4;
  // Continuity radius of a session step when the caller leaves continuity_radius at 0
  // (radians / metres): a step stops at the first solution this near the previous one.
  double session_default_continuity_radius = 0.5;
};

// IkOptionsFromProto
//
// Fills every option of `request` (not seed, targets or deadline) from `options`; `session`
// selects the session defaults (continuity NEAREST_TO_SEED, IkLimits' max_restarts and
// continuity radius). `*budget` receives the time budget per solve. `field` prefixes messages.
// Names (base, tips, joints, redundancy_joint) and value ranges the library checks are left to
// SolveIk (see IkErrorToProto); redundancy_samples outside [1, kMaxRedundancySamples] (0: the
// default) is kInvalidArgument here.
[[nodiscard]] absl::Status IkOptionsFromProto(const v1::IkOptions& options, bool session,
                                              const IkLimits& limits, absl::string_view field,
                                              IkRequest* request, absl::Duration* budget);

// WholeCallIkOptionsFromProto
//
// IkOptionsFromProto for a tool that runs IK many times in one call (a Cartesian path, a
// motion): `*budget` bounds the whole call (timeout_ms 0: IkLimits::max_timeout_ms). `base` is
// kInvalidArgument ("... is not supported by <what> (its goals are world poses)"): it would make
// the per-step targets relative to it.
[[nodiscard]] absl::Status WholeCallIkOptionsFromProto(const v1::IkOptions& options,
                                                       const IkLimits& limits,
                                                       absl::string_view what, IkRequest* request,
                                                       absl::Duration* budget);

// LookAtFromProto
//
// An aiming goal: axis of any non-zero finite length (normalized; unset: +z), finite point
// (unset: the origin). kInvalidArgument "<where>.look_at.axis ..." otherwise.
[[nodiscard]] absl::StatusOr<IkLookAt> LookAtFromProto(const v1::IkLookAt& look_at,
                                                       absl::string_view where);

// UnitQuaternionFromProto
//
// A quaternion within kUnitQuaternionTolerance of unit norm (returned as given: callers
// normalize). kInvalidArgument
// "<where>.<name>: (w, x, y, z) is not a unit quaternion (norm n)" otherwise.
[[nodiscard]] absl::StatusOr<Eigen::Quaterniond> UnitQuaternionFromProto(const v1::Quaternion& q,
                                                                         absl::string_view where,
                                                                         absl::string_view name);

// IkTargetsFromProto
//
// Replaces request->targets with `targets`. kInvalidArgument when empty, when a target has no
// goal (position, orientation, cone or look_at), for bounds without the goal they bound, a
// non-finite value, a non-unit quaternion or a zero axis. Frame names, bound order, cone angle
// and priority are left to SolveIk.
[[nodiscard]] absl::Status IkTargetsFromProto(
    const google::protobuf::RepeatedPtrField<v1::IkTarget>& targets, absl::string_view field,
    IkRequest* request);

// SeedFromProto
//
// request->seed from `seed` (empty: mid-range, left to the library). kInvalidArgument for a
// wrong size.
[[nodiscard]] absl::Status SeedFromProto(const Model& model,
                                         const google::protobuf::RepeatedField<double>& seed,
                                         absl::string_view field, IkRequest* request);

// IkResultToProto
void IkResultToProto(const IkResult& result, v1::IkResult* proto);

// IkMethodToProto
v1::IkMethod IkMethodToProto(IkMethod method);

// ChainGeometryToProto
v1::ChainGeometry ChainGeometryToProto(ChainGeometry geometry);

// Largest IkOptions.redundancy_samples accepted (the library's range is [1, 4096]).
inline constexpr int kMaxRedundancySamples = 4096;

// IkErrorToProto
//
// A SolveIk error, whose message starts with the IkRequest field it is about, with the proto
// path of that field: target and seed fields get `problem` ("targets[0].cone.max_angle ..." ->
// "problems[2].targets[0].cone.max_angle ..."), IkOptions fields get `options`
// ("joint_weights[1]: ..." -> "options.joint_weights[1]: ..."), anything else "<problem>: ".
// The code is kept; OK stays OK.
absl::Status IkErrorToProto(const absl::Status& s, absl::string_view problem,
                            absl::string_view options);

}  // namespace kin::server

#endif  // KINEMATICS_SERVER_IK_CONVERT_H_
