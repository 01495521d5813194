// SPDX-License-Identifier: Apache-2.0
// File: server/ik_convert.cc

#include "server/ik_convert.h"

#include <cmath>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/rotation.h"
#include "kinematics/text.h"

namespace kin::server {
namespace {

// Finite and within kMaxConfigurationValue (the bound under which every error, Jacobian and
// step of the solvers stays finite).
bool Finite3(const v1::Vector3& v) {
  const auto ok = [](double x) { return std::abs(x) <= kMaxConfigurationValue; };  // NaN: false
  return ok(v.x()) && ok(v.y()) && ok(v.z());
}

std::string Show(const v1::Vector3& v) {
  return absl::StrCat("(", FormatDouble(v.x()), ", ", FormatDouble(v.y()), ", ",
                      FormatDouble(v.z()), ")");
}

std::string Show(const v1::Quaternion& q) {
  return absl::StrCat("(", FormatDouble(q.w()), ", ", FormatDouble(q.x()), ", ",
                      FormatDouble(q.y()), ", ", FormatDouble(q.z()), ")");
}

Eigen::Vector3d ToEigen(const v1::Vector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }

// The helpers below name their field `where` + "." + `name` in messages, built only on error
// (a request that converts allocates no message).

absl::Status NonFinite(absl::string_view where, absl::string_view name, const v1::Vector3& v) {
  return absl::InvalidArgumentError(absl::StrCat(
      where, ".", name, ": non-finite or out-of-range value ", Show(v),
      " (each coordinate must be finite and within +-", FormatDouble(kMaxConfigurationValue), ")"));
}

// A finite vector; unset: zero.
absl::StatusOr<Eigen::Vector3d> PointFromProto(bool has, const v1::Vector3& v,
                                               absl::string_view where, absl::string_view name) {
  if (!has) return Eigen::Vector3d::Zero();
  if (!Finite3(v)) return NonFinite(where, name, v);
  return ToEigen(v);
}

// An axis of any non-zero finite length, normalized; unset: +z.
absl::StatusOr<Eigen::Vector3d> AxisFromProto(bool has, const v1::Vector3& v,
                                              absl::string_view where, absl::string_view name) {
  if (!has) return Eigen::Vector3d::UnitZ();
  if (!Finite3(v)) return NonFinite(where, name, v);
  const Eigen::Vector3d axis = ToEigen(v);
  if (!(axis.norm() > 0.0)) {
    return absl::InvalidArgumentError(absl::StrCat(
        where, ".", name, ": ", Show(v), " has zero length; give a direction (unset: +z)"));
  }
  return axis.normalized();
}

// Bounds: no NaN (+-Infinity allowed: a free component); their order is the library's check.
absl::StatusOr<AxisBounds> BoundsFromProto(const v1::AxisBounds& b, absl::string_view where,
                                           absl::string_view name) {
  for (const auto& [v, end] : {std::pair{&b.lower(), "lower"}, std::pair{&b.upper(), "upper"}}) {
    if (std::isnan(v->x()) || std::isnan(v->y()) || std::isnan(v->z())) {
      return absl::InvalidArgumentError(absl::StrCat(where, ".", name, ".", end, ": ", Show(*v),
                                                     " has a NaN (+-Infinity: a free axis)"));
    }
  }
  AxisBounds out;
  out.lower = ToEigen(b.lower());
  out.upper = ToEigen(b.upper());
  return out;
}

}  // namespace

absl::StatusOr<Eigen::Quaterniond> UnitQuaternionFromProto(const v1::Quaternion& q,
                                                           absl::string_view where,
                                                           absl::string_view name) {
  const Eigen::Quaterniond quat(q.w(), q.x(), q.y(), q.z());
  if (!IsUnitQuaternion(quat)) {
    return absl::InvalidArgumentError(absl::StrCat(where, ".", name, ": ", Show(q),
                                                   " is not a unit quaternion (norm ",
                                                   FormatDouble(quat.norm()), ")"));
  }
  return quat;
}

absl::StatusOr<IkLookAt> LookAtFromProto(const v1::IkLookAt& l, absl::string_view where) {
  absl::StatusOr<Eigen::Vector3d> axis =
      AxisFromProto(l.has_axis(), l.axis(), where, "look_at.axis");
  if (!axis.ok()) return axis.status();
  absl::StatusOr<Eigen::Vector3d> point =
      PointFromProto(l.has_point(), l.point(), where, "look_at.point");
  if (!point.ok()) return point.status();
  return IkLookAt{*axis, *point};
}

absl::Status WholeCallIkOptionsFromProto(const v1::IkOptions& o, const IkLimits& limits,
                                         absl::string_view what, IkRequest* ik,
                                         absl::Duration* budget) {
  if (!o.base().empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "ik_options.base: ", Echo(o.base()), " is not supported by ", what,
        " (its goals are world poses); choose the moving joints with tips, active_joints or "
        "locked_joints"));
  }
  if (absl::Status s = IkOptionsFromProto(o, /*session=*/false, limits, "ik_options", ik, budget);
      !s.ok())
    return s;
  if (o.timeout_ms() == 0.0) *budget = absl::Milliseconds(limits.max_timeout_ms);
  return absl::OkStatus();
}

v1::IkMethod IkMethodToProto(IkMethod method) {
  switch (method) {
    case IkMethod::kAnalytic2Link: return v1::IK_METHOD_ANALYTIC_2LINK;
    case IkMethod::kPseudoinverse: return v1::IK_METHOD_PSEUDOINVERSE;
    case IkMethod::kDampedLeastSquares: return v1::IK_METHOD_DAMPED_LEAST_SQUARES;
    case IkMethod::kJacobianTranspose: return v1::IK_METHOD_JACOBIAN_TRANSPOSE;
    case IkMethod::kCcd: return v1::IK_METHOD_CCD;
    case IkMethod::kFabrik: return v1::IK_METHOD_FABRIK;
    case IkMethod::kAnalytic: return v1::IK_METHOD_ANALYTIC;
  }
  return v1::IK_METHOD_UNSPECIFIED;
}

v1::ChainGeometry ChainGeometryToProto(ChainGeometry geometry) {
  switch (geometry) {
    case ChainGeometry::kNone: return v1::CHAIN_GEOMETRY_NONE;
    case ChainGeometry::kTwoLinkPlanar: return v1::CHAIN_GEOMETRY_TWO_LINK_PLANAR;
    case ChainGeometry::kSphericalWristParallel: return v1::CHAIN_GEOMETRY_SPHERICAL_WRIST_PARALLEL;
    case ChainGeometry::kSphericalWristIntersecting:
      return v1::CHAIN_GEOMETRY_SPHERICAL_WRIST_INTERSECTING;
    case ChainGeometry::kThreeParallel: return v1::CHAIN_GEOMETRY_THREE_PARALLEL;
  }
  return v1::CHAIN_GEOMETRY_UNSPECIFIED;
}

namespace {

// IkOptionsFromProto's phases, in the order their fields are checked and written.

absl::Status MethodFromProto(const v1::IkOptions& o, absl::string_view field, IkRequest* r) {
  switch (o.method()) {
    case v1::IK_METHOD_UNSPECIFIED:
    case v1::IK_METHOD_DAMPED_LEAST_SQUARES: r->method = IkMethod::kDampedLeastSquares; break;
    case v1::IK_METHOD_ANALYTIC_2LINK: r->method = IkMethod::kAnalytic2Link; break;
    case v1::IK_METHOD_PSEUDOINVERSE: r->method = IkMethod::kPseudoinverse; break;
    case v1::IK_METHOD_JACOBIAN_TRANSPOSE: r->method = IkMethod::kJacobianTranspose; break;
    case v1::IK_METHOD_CCD: r->method = IkMethod::kCcd; break;
    case v1::IK_METHOD_FABRIK: r->method = IkMethod::kFabrik; break;
    case v1::IK_METHOD_ANALYTIC: r->method = IkMethod::kAnalytic; break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat(field, ".method: unknown IkMethod value ", static_cast<int>(o.method())));
  }
  return absl::OkStatus();
}

// A tolerance: finite and >= 0; 0 means `def`.
absl::Status ToleranceFromProto(double v, double def, absl::string_view field, const char* name,
                                double* out) {
  if (!std::isfinite(v) || v < 0) {
    return absl::InvalidArgumentError(absl::StrCat(field, ".", name, ": ", FormatDouble(v),
                                                   " must be finite and >= 0 (0: default)"));
  }
  *out = v == 0 ? def : v;
  return absl::OkStatus();
}

// position_tolerance, orientation_tolerance, max_iterations, max_attempt_iterations.
absl::Status StopCriteriaFromProto(const v1::IkOptions& o, const IkRequest& defaults,
                                   absl::string_view field, IkRequest* r) {
  if (absl::Status s = ToleranceFromProto(o.position_tolerance(), defaults.position_tolerance,
                                          field, "position_tolerance", &r->position_tolerance);
      !s.ok())
    return s;
  if (absl::Status s =
          ToleranceFromProto(o.orientation_tolerance(), defaults.orientation_tolerance, field,
                             "orientation_tolerance", &r->orientation_tolerance);
      !s.ok())
    return s;
  if (o.max_iterations() < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ".max_iterations: ", o.max_iterations(), " is negative"));
  }
  r->max_iterations = o.max_iterations() == 0 ? defaults.max_iterations : o.max_iterations();
  if (o.max_attempt_iterations() < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ".max_attempt_iterations: ", o.max_attempt_iterations(), " is negative"));
  }
  r->max_attempt_iterations = o.max_attempt_iterations();
  return absl::OkStatus();
}

// timeout_ms: finite, >= 0 and within --max_ik_timeout_ms; 0 means the server's default.
absl::Status BudgetFromProto(const v1::IkOptions& o, const IkLimits& limits,
                             absl::string_view field, absl::Duration* budget) {
  if (!std::isfinite(o.timeout_ms()) || o.timeout_ms() < 0) {
    return absl::InvalidArgumentError(absl::StrCat(field,
                                                   ".timeout_ms: ", FormatDouble(o.timeout_ms()),
                                                   " must be finite and >= 0 (0: server default)"));
  }
  if (o.timeout_ms() > limits.max_timeout_ms) {
    return absl::InvalidArgumentError(absl::StrCat(field,
                                                   ".timeout_ms: ", FormatDouble(o.timeout_ms()),
                                                   " is above the server's limit "
                                                   "--max_ik_timeout_ms = ",
                                                   FormatDouble(limits.max_timeout_ms)));
  }
  const double timeout_ms = o.timeout_ms() == 0 ? limits.default_timeout_ms : o.timeout_ms();
  *budget = absl::Microseconds(static_cast<int64_t>(timeout_ms * 1000.0));
  return absl::OkStatus();
}

// restarts, max_restarts, random_seed, respect_joint_limits, locked_joints.
absl::Status RestartsAndJointsFromProto(const v1::IkOptions& o, bool session,
                                        const IkLimits& limits, const IkRequest& defaults,
                                        absl::string_view field, IkRequest* r) {
  r->restarts = o.has_restarts() ? o.restarts().value() : true;
  if (o.max_restarts() < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ".max_restarts: ", o.max_restarts(), " is negative"));
  }
  r->max_restarts = o.max_restarts() != 0 ? o.max_restarts()
                    : session             ? limits.session_default_max_restarts
                                          : defaults.max_restarts;
  r->random_seed = o.random_seed();
  r->respect_joint_limits = o.has_respect_joint_limits() ? o.respect_joint_limits().value() : true;
  r->locked_joints.assign(o.locked_joints().begin(), o.locked_joints().end());
  return absl::OkStatus();
}

absl::Status ContinuityFromProto(const v1::IkOptions& o, bool session, absl::string_view field,
                                 IkRequest* r) {
  switch (o.continuity()) {
    case v1::CONTINUITY_UNSPECIFIED:
      r->continuity = session ? Continuity::kNearestToSeed : Continuity::kFirstSolution;
      break;
    case v1::CONTINUITY_FIRST_FOUND: r->continuity = Continuity::kFirstSolution; break;
    case v1::CONTINUITY_NEAREST_TO_SEED: r->continuity = Continuity::kNearestToSeed; break;
    default:
      return absl::InvalidArgumentError(absl::StrCat(
          field, ".continuity: unknown Continuity value ", static_cast<int>(o.continuity())));
  }
  return absl::OkStatus();
}

// step_length in (0, 2] (0: the default) and initial_damping >= 0.
absl::Status StepFromProto(const v1::IkOptions& o, const IkRequest& defaults,
                           absl::string_view field, IkRequest* r) {
  if (!std::isfinite(o.step_length()) || o.step_length() < 0 || o.step_length() > 2) {
    return absl::InvalidArgumentError(absl::StrCat(field,
                                                   ".step_length: ", FormatDouble(o.step_length()),
                                                   " must be in (0, 2] (0: default 1)"));
  }
  r->step_length = o.step_length() == 0 ? defaults.step_length : o.step_length();
  if (!std::isfinite(o.initial_damping()) || o.initial_damping() < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ".initial_damping: ", FormatDouble(o.initial_damping()),
                     " must be finite and >= 0"));
  }
  r->initial_damping = o.initial_damping();
  return absl::OkStatus();
}

// base, tips, active_joints: names resolved by the library (kNotFound / kInvalidArgument naming
// the field there).
void ChainFromProto(const v1::IkOptions& o, IkRequest* r) {
  r->base = o.base();
  r->tips.assign(o.tips().begin(), o.tips().end());
  r->active_joints.assign(o.active_joints().begin(), o.active_joints().end());
}

// joint_weights: each weight finite and > 0; the proto default 0 is no weight, never "unset".
absl::Status JointWeightsFromProto(const v1::IkOptions& o, absl::string_view field, IkRequest* r) {
  r->joint_weights.resize(o.joint_weights_size());
  for (int i = 0; i < o.joint_weights_size(); ++i) {
    const v1::JointWeight& w = o.joint_weights(i);
    if (!std::isfinite(w.weight()) || !(w.weight() > 0)) {
      return absl::InvalidArgumentError(absl::StrCat(
          field, ".joint_weights[", i, "].weight: ", FormatDouble(w.weight()), " for joint ",
          Echo(w.joint()), " must be finite and > 0 (there is no default weight)"));
    }
    r->joint_weights[i].joint = w.joint();
    r->joint_weights[i].weight = w.weight();
  }
  return absl::OkStatus();
}

// objectives: weights as given (the library checks them); posture only with its weight;
// max_iterations 0 means the library's default.
absl::Status ObjectivesFromProto(const v1::IkOptions& o, absl::string_view field, IkRequest* r) {
  const v1::IkObjectives& p = o.objectives();
  const IkObjectives defaults;
  IkObjectives& out = r->objectives;
  if (!p.posture().empty() && p.posture_weight() == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ".objectives.posture: ", p.posture_size(),
                     " values given with posture_weight 0 (no effect); set a posture_weight > 0"));
  }
  if (p.max_iterations() < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ".objectives.max_iterations: ", p.max_iterations(), " is negative (0: default)"));
  }
  out.posture_weight = p.posture_weight();
  out.posture = Eigen::Map<const Eigen::VectorXd>(p.posture().data(), p.posture_size());
  out.limit_centering_weight = p.limit_centering_weight();
  out.manipulability_weight = p.manipulability_weight();
  out.max_iterations = p.max_iterations() == 0 ? defaults.max_iterations : p.max_iterations();
  return absl::OkStatus();
}

// continuity_radius (0 in a session: the session default) and max_joint_step, as given (the
// library checks them).
void JointStepsFromProto(const v1::IkOptions& o, bool session, const IkLimits& limits,
                         IkRequest* r) {
  r->continuity_radius = o.continuity_radius() == 0 && session
                             ? limits.session_default_continuity_radius
                             : o.continuity_radius();
  r->max_joint_step = o.max_joint_step();
}

// numeric_only (closed_form = !numeric_only), redundancy_samples in [1, kMaxRedundancySamples]
// (0: the library's default) and redundancy_joint (a name the library resolves).
absl::Status ClosedFormFromProto(const v1::IkOptions& o, const IkRequest& defaults,
                                 absl::string_view field, IkRequest* r) {
  r->closed_form = !o.numeric_only();
  const int samples = o.redundancy_samples();
  if (samples < 0 || samples > kMaxRedundancySamples) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ".redundancy_samples: ", samples, " is outside [1, ",
                     kMaxRedundancySamples, "] (0: default ", defaults.redundancy_samples, ")"));
  }
  r->redundancy_samples = samples == 0 ? defaults.redundancy_samples : samples;
  r->redundancy_joint = o.redundancy_joint();
  return absl::OkStatus();
}

}  // namespace

absl::Status IkOptionsFromProto(const v1::IkOptions& o, bool session, const IkLimits& limits,
                                absl::string_view field, IkRequest* r, absl::Duration* budget) {
  const IkRequest defaults;
  if (absl::Status s = MethodFromProto(o, field, r); !s.ok()) return s;
  if (absl::Status s = StopCriteriaFromProto(o, defaults, field, r); !s.ok()) return s;
  if (absl::Status s = BudgetFromProto(o, limits, field, budget); !s.ok()) return s;
  if (absl::Status s = RestartsAndJointsFromProto(o, session, limits, defaults, field, r); !s.ok())
    return s;
  if (absl::Status s = ContinuityFromProto(o, session, field, r); !s.ok()) return s;
  if (absl::Status s = StepFromProto(o, defaults, field, r); !s.ok()) return s;
  ChainFromProto(o, r);
  if (absl::Status s = JointWeightsFromProto(o, field, r); !s.ok()) return s;
  if (absl::Status s = ObjectivesFromProto(o, field, r); !s.ok()) return s;
  JointStepsFromProto(o, session, limits, r);
  return ClosedFormFromProto(o, defaults, field, r);
}

namespace {

// A target's weights: finite and >= 0, 0 means 1.
absl::Status WeightFromProto(double w, const std::string& where, const char* name, double* out) {
  if (!std::isfinite(w) || w < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ".", name, ": ", FormatDouble(w), " must be finite and >= 0 (0: 1)"));
  }
  *out = w == 0 ? 1.0 : w;
  return absl::OkStatus();
}

// frame, point, tool_orientation, reference_frame, position, orientation and their weights.
absl::Status PoseGoalFromProto(const v1::IkTarget& t, const std::string& where, IkTarget* out) {
  out->frame = t.frame();
  absl::StatusOr<Eigen::Vector3d> point = PointFromProto(t.has_point(), t.point(), where, "point");
  if (!point.ok()) return point.status();
  out->point_in_frame = *point;
  out->tool_orientation = Eigen::Quaterniond::Identity();
  if (t.has_tool_orientation()) {
    absl::StatusOr<Eigen::Quaterniond> tool =
        UnitQuaternionFromProto(t.tool_orientation(), where, "tool_orientation");
    if (!tool.ok()) return tool.status();
    out->tool_orientation = *tool;
  }
  out->reference_frame = t.reference_frame();
  out->position.reset();
  if (t.has_position()) {
    if (!Finite3(t.position())) return NonFinite(where, "position", t.position());
    out->position = ToEigen(t.position());
  }
  out->orientation.reset();
  if (t.has_orientation()) {
    absl::StatusOr<Eigen::Quaterniond> q =
        UnitQuaternionFromProto(t.orientation(), where, "orientation");
    if (!q.ok()) return q.status();
    out->orientation = *q;
  }
  if (absl::Status s =
          WeightFromProto(t.position_weight(), where, "position_weight", &out->position_weight);
      !s.ok())
    return s;
  return WeightFromProto(t.orientation_weight(), where, "orientation_weight",
                         &out->orientation_weight);
}

// position_bounds, orientation_bounds (each needs its goal), cone, look_at, priority.
absl::Status ShapedGoalsFromProto(const v1::IkTarget& t, const std::string& where, IkTarget* out) {
  out->position_bounds.reset();
  if (t.has_position_bounds()) {
    if (!t.has_position()) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ".position_bounds: set without a position to bound"));
    }
    absl::StatusOr<AxisBounds> b = BoundsFromProto(t.position_bounds(), where, "position_bounds");
    if (!b.ok()) return b.status();
    out->position_bounds = *b;
  }
  out->orientation_bounds.reset();
  if (t.has_orientation_bounds()) {
    if (!t.has_orientation()) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ".orientation_bounds: set without an orientation to bound"));
    }
    absl::StatusOr<AxisBounds> b =
        BoundsFromProto(t.orientation_bounds(), where, "orientation_bounds");
    if (!b.ok()) return b.status();
    out->orientation_bounds = *b;
  }
  out->cone.reset();
  if (t.has_cone()) {
    const v1::IkCone& c = t.cone();
    absl::StatusOr<Eigen::Vector3d> axis =
        AxisFromProto(c.has_axis(), c.axis(), where, "cone.axis");
    if (!axis.ok()) return axis.status();
    absl::StatusOr<Eigen::Vector3d> direction =
        AxisFromProto(c.has_direction(), c.direction(), where, "cone.direction");
    if (!direction.ok()) return direction.status();
    out->cone = IkCone{*axis, *direction, c.max_angle()};
  }
  out->look_at.reset();
  if (t.has_look_at()) {
    absl::StatusOr<IkLookAt> look_at = LookAtFromProto(t.look_at(), where);
    if (!look_at.ok()) return look_at.status();
    out->look_at = *look_at;
  }
  out->priority = t.priority();
  return absl::OkStatus();
}

}  // namespace

absl::Status IkTargetsFromProto(const google::protobuf::RepeatedPtrField<v1::IkTarget>& targets,
                                absl::string_view field, IkRequest* r) {
  if (targets.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(field, ": no target, at least one is needed"));
  }
  r->targets.resize(targets.size());
  for (int i = 0; i < targets.size(); ++i) {
    const v1::IkTarget& t = targets[i];
    const std::string where = absl::StrCat(field, "[", i, "]");
    if (t.frame().empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ".frame: empty, name the frame to move"));
    }
    if (!t.has_position() && !t.has_orientation() && !t.has_cone() && !t.has_look_at()) {
      return absl::InvalidArgumentError(
          absl::StrCat(where,
                       ": neither position nor orientation (nor cone, nor look_at) is set "
                       "(frame ",
                       Echo(t.frame()), ")"));
    }
    if (absl::Status s = PoseGoalFromProto(t, where, &r->targets[i]); !s.ok()) return s;
    if (absl::Status s = ShapedGoalsFromProto(t, where, &r->targets[i]); !s.ok()) return s;
  }
  return absl::OkStatus();
}

absl::Status SeedFromProto(const Model& model, const google::protobuf::RepeatedField<double>& seed,
                           absl::string_view field, IkRequest* r) {
  if (seed.empty()) {
    r->seed.resize(0);
    return absl::OkStatus();
  }
  if (seed.size() != model.nq) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": ", seed.size(), " values, expected nq = ", model.nq));
  }
  r->seed = Eigen::Map<const Eigen::VectorXd>(seed.data(), seed.size());
  return absl::OkStatus();
}

void IkResultToProto(const IkResult& result, v1::IkResult* proto) {
  proto->mutable_configuration()->Assign(result.q.data(), result.q.data() + result.q.size());
  proto->set_converged(result.converged);
  proto->set_position_error(result.position_error);
  proto->set_orientation_error(result.orientation_error);
  proto->clear_target_errors();
  for (const IkTargetError& e : result.target_errors) {
    v1::TargetError* te = proto->add_target_errors();
    te->set_position_error(e.position_error);
    te->set_orientation_error(e.orientation_error);
  }
  proto->set_iterations(result.iterations);
  proto->set_restarts(result.restarts);
  proto->set_elapsed_ms(absl::ToDoubleMilliseconds(result.elapsed));
  proto->set_method(IkMethodToProto(result.method));
  v1::StopReason reason = v1::STOP_REASON_UNSPECIFIED;
  switch (result.stop_reason) {
    case StopReason::kConverged: reason = v1::STOP_REASON_CONVERGED; break;
    case StopReason::kIterationLimit: reason = v1::STOP_REASON_ITERATION_LIMIT; break;
    case StopReason::kDeadline: reason = v1::STOP_REASON_DEADLINE; break;
    case StopReason::kStalled: reason = v1::STOP_REASON_STALLED; break;
    case StopReason::kUnreachable: reason = v1::STOP_REASON_UNREACHABLE; break;
  }
  proto->set_stop_reason(reason);
  proto->clear_branches();
  for (const Eigen::VectorXd& b : result.branches) {
    proto->add_branches()->mutable_values()->Assign(b.data(), b.data() + b.size());
  }
  proto->clear_levels();
  for (const IkLevelResidual& level : result.levels) {
    v1::IkLevelResidual* l = proto->add_levels();
    l->set_priority(level.priority);
    l->set_position_error(level.position_error);
    l->set_orientation_error(level.orientation_error);
    l->set_converged(level.converged);
  }
  proto->set_max_joint_step(result.max_joint_step);
  proto->set_joint_step_exceeded(result.joint_step_exceeded);
  proto->set_objective(result.objective);
  proto->set_objective_iterations(result.objective_iterations);
  proto->clear_solutions();
  for (const Eigen::VectorXd& q : result.solutions) {
    proto->add_solutions()->mutable_values()->Assign(q.data(), q.data() + q.size());
  }
  proto->set_solutions_outside_limits(result.solutions_outside_limits);
  proto->set_solution_continuum(result.solution_continuum);
  proto->set_geometry(ChainGeometryToProto(result.geometry));
  proto->set_geometry_reversed(result.geometry_reversed);
  // Set only when there is one: an empty string field stays unallocated.
  if (result.redundancy_joint.empty()) {
    proto->clear_redundancy_joint();
  } else {
    proto->set_redundancy_joint(result.redundancy_joint);
  }
}

absl::Status IkErrorToProto(const absl::Status& s, absl::string_view problem,
                            absl::string_view options) {
  if (s.ok()) return s;
  const absl::string_view m = s.message();
  const size_t end = m.find_first_not_of("abcdefghijklmnopqrstuvwxyz_");
  const std::string head(m.substr(0, end));
  const bool more = end == absl::string_view::npos || m[end] == '[' || m[end] == '.' ||
                    m[end] == ':' || m[end] == ' ';
  if (more && (head == "targets" || head == "seed")) {
    return absl::Status(s.code(), absl::StrCat(problem, ".", m));
  }
  if (more && !head.empty() && v1::IkOptions::descriptor()->FindFieldByName(head) != nullptr) {
    return absl::Status(s.code(), absl::StrCat(options, ".", m));
  }
  return absl::Status(s.code(), absl::StrCat(problem, ": ", m));
}

}  // namespace kin::server
