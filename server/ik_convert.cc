// File: server/ik_convert.cc

#include "server/ik_convert.h"

#include <cmath>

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

}  // namespace

v1::IkMethod IkMethodToProto(IkMethod method) {
  switch (method) {
    case IkMethod::kAnalytic2Link: return v1::IK_METHOD_ANALYTIC_2LINK;
    case IkMethod::kPseudoinverse: return v1::IK_METHOD_PSEUDOINVERSE;
    case IkMethod::kDampedLeastSquares: return v1::IK_METHOD_DAMPED_LEAST_SQUARES;
    case IkMethod::kJacobianTranspose: return v1::IK_METHOD_JACOBIAN_TRANSPOSE;
    case IkMethod::kCcd: return v1::IK_METHOD_CCD;
    case IkMethod::kFabrik: return v1::IK_METHOD_FABRIK;
  }
  return v1::IK_METHOD_UNSPECIFIED;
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
  return StepFromProto(o, defaults, field, r);
}

absl::Status IkTargetsFromProto(const google::protobuf::RepeatedPtrField<v1::IkTarget>& targets,
                                absl::string_view field, IkRequest* r) {
  if (targets.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(field, ": no target, at least one is needed"));
  }
  r->targets.resize(targets.size());
  for (int i = 0; i < targets.size(); ++i) {
    const v1::IkTarget& t = targets[i];
    IkTarget& out = r->targets[i];
    const std::string where = absl::StrCat(field, "[", i, "]");
    if (t.frame().empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ".frame: empty, name the frame to move"));
    }
    if (!t.has_position() && !t.has_orientation()) {
      return absl::InvalidArgumentError(absl::StrCat(
          where, ": neither position nor orientation is set (frame ", Echo(t.frame()), ")"));
    }
    out.frame = t.frame();
    if (t.has_point() && !Finite3(t.point())) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ".point: non-finite or out-of-range value ", Show(t.point()),
                       " (each coordinate must be finite and within +-",
                       FormatDouble(kMaxConfigurationValue), ")"));
    }
    out.point_in_frame = t.has_point()
                             ? Eigen::Vector3d(t.point().x(), t.point().y(), t.point().z())
                             : Eigen::Vector3d::Zero();
    if (t.has_position()) {
      if (!Finite3(t.position())) {
        return absl::InvalidArgumentError(
            absl::StrCat(where, ".position: non-finite or out-of-range value ", Show(t.position()),
                         " (each coordinate must be finite and within +-",
                         FormatDouble(kMaxConfigurationValue), ")"));
      }
      out.position = Eigen::Vector3d(t.position().x(), t.position().y(), t.position().z());
    } else {
      out.position.reset();
    }
    if (t.has_orientation()) {
      const v1::Quaternion& q = t.orientation();
      const Eigen::Quaterniond quat(q.w(), q.x(), q.y(), q.z());
      if (!IsUnitQuaternion(quat)) {
        return absl::InvalidArgumentError(
            absl::StrCat(where, ".orientation: (", FormatDouble(q.w()), ", ", FormatDouble(q.x()),
                         ", ", FormatDouble(q.y()), ", ", FormatDouble(q.z()),
                         ") is not a unit quaternion (norm ", FormatDouble(quat.norm()), ")"));
      }
      out.orientation = quat;
    } else {
      out.orientation.reset();
    }
    auto weight = [&](double w, const char* name, double* dst) -> absl::Status {
      if (!std::isfinite(w) || w < 0) {
        return absl::InvalidArgumentError(absl::StrCat(where, ".", name, ": ", FormatDouble(w),
                                                       " must be finite and >= 0 (0: 1)"));
      }
      *dst = w == 0 ? 1.0 : w;
      return absl::OkStatus();
    };
    if (absl::Status s = weight(t.position_weight(), "position_weight", &out.position_weight);
        !s.ok())
      return s;
    if (absl::Status s =
            weight(t.orientation_weight(), "orientation_weight", &out.orientation_weight);
        !s.ok())
      return s;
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
}

}  // namespace kin::server
