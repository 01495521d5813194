// SPDX-License-Identifier: Apache-2.0
// File: server/ik_handlers.cc
//
// Inverse kinematics: the SolveIk handler, one IkSession step (KinematicsCore::Session::Handle;
// the stream itself is SessionReactor, session_reactor.cc), the DescribeChain handler (the closed
// form a chain admits) and the adaptive deadline margin (IkDeadline, IkMargin and the
// DecayingPeak of scheduling delay and overshoot they use).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/ik/analytic.h"
#include "server/convert.h"
#include "server/core.h"
#include "server/ik_convert.h"

namespace kin::server {

void KinematicsCore::DecayingPeak::Observe(absl::Duration sample) {
  const absl::Time now = absl::Now();
  std::lock_guard<std::mutex> lock(mu_);
  const absl::Duration decayed = at_ == absl::InfinitePast()
                                     ? absl::ZeroDuration()
                                     : peak_ * std::exp2(-absl::ToDoubleSeconds(now - at_));
  peak_ = std::max(sample, decayed);
  at_ = now;
}

absl::Duration KinematicsCore::DecayingPeak::Get() const {
  const absl::Time now = absl::Now();
  std::lock_guard<std::mutex> lock(mu_);
  if (at_ == absl::InfinitePast()) return absl::ZeroDuration();
  return peak_ * std::exp2(-absl::ToDoubleSeconds(now - at_));
}

void KinematicsCore::ObserveSchedulingDelay(absl::Duration delay) { delay_peak_.Observe(delay); }

void KinematicsCore::ObserveIkOvershoot(absl::Duration overshoot) {
  overshoot_peak_.Observe(overshoot);
}

absl::Duration KinematicsCore::IkMargin(absl::Duration remaining) const {
  const absl::Duration load = 2 * std::max(delay_peak_.Get(), overshoot_peak_.Get());
  const absl::Duration margin = std::max({options_.ik_deadline_margin, load, remaining / 10});
  return std::min(margin, remaining / 2);
}

absl::StatusOr<absl::Time> KinematicsCore::IkDeadline(absl::Duration budget,
                                                      const CallContext& cc) const {
  const absl::Time now = absl::Now();
  absl::Time deadline = now + budget;
  if (cc.deadline != absl::InfiniteFuture()) {
    const absl::Duration remaining = cc.deadline - now;
    if (remaining <= absl::ZeroDuration()) {
      return absl::DeadlineExceededError("the call's deadline passed before IK could start");
    }
    // Leave time to send the answer (and for the solver's coarse deadline checks).
    deadline = std::min(deadline, cc.deadline - IkMargin(remaining));
  }
  return deadline;
}

absl::Status KinematicsCore::SolveIk(const v1::SolveIkRequest& req, v1::SolveIkResponse* resp,
                                     const CallContext& cc) {
  EntryPtr entry;
  if (absl::Status s = Resolve(req, cc, &entry); !s.ok()) return s;
  const Model& model = entry->model();
  if (req.problems().empty()) {
    return absl::InvalidArgumentError("problems: empty, give at least one IK problem");
  }
  if (req.problems_size() > options_.max_batch) {
    return absl::ResourceExhaustedError(absl::StrCat("problems: ", req.problems_size(),
                                                     " problems, more than the server's limit "
                                                     "--max_batch = ",
                                                     options_.max_batch));
  }
  SkeletonEntry::Lease lease = entry->Acquire();
  IkRequest& ik = lease->ik.request;
  absl::Duration budget;
  if (absl::Status s = IkOptionsFromProto(req.options(), /*session=*/false, options_.ik, "options",
                                          &ik, &budget);
      !s.ok())
    return s;
  for (int i = 0; i < req.problems_size(); ++i) {
    const v1::IkProblem& problem = req.problems(i);
    const std::string field = absl::StrCat("problems[", i, "]");
    if (absl::Status s = SeedFromProto(model, problem.seed(), absl::StrCat(field, ".seed"), &ik);
        !s.ok())
      return s;
    if (absl::Status s =
            IkTargetsFromProto(problem.targets(), absl::StrCat(field, ".targets"), &ik);
        !s.ok())
      return s;
    absl::StatusOr<absl::Time> deadline = IkDeadline(budget, cc);
    if (!deadline.ok()) return Prefixed(deadline.status(), field);
    if (cc.Cancelled()) return absl::CancelledError(absl::StrCat(field, ": call cancelled"));
    ik.deadline = *deadline;
    // The solve polls the call's cancellation with its clock; the pooled request must not keep
    // a reference to this call afterwards.
    ik.cancelled = [&cc] { return cc.Cancelled(); };
    absl::StatusOr<IkResult> result = kin::SolveIk(model, lease->ik.ws, ik);
    ik.cancelled = nullptr;
    // Ran to its stop time (stopped for it, or cancelled past it): the transport measures how
    // late the answer leaves.
    if (absl::Now() > ik.deadline) cc.ik_stop = ik.deadline;
    if (cc.Cancelled()) return absl::CancelledError(absl::StrCat(field, ": call cancelled"));
    if (!result.ok()) return IkErrorToProto(result.status(), field, "options");
    v1::IkResult* proto = resp->add_results();
    IkResultToProto(*result, proto);
    ObserveIkStop(proto->stop_reason());
  }
  if (req.has_inline_skeleton()) resp->set_skeleton_id(entry->id());
  return absl::OkStatus();
}

namespace {

// A DescribeChain error of the library with the request's field names: the library solves the
// chain as an IkRequest whose `tips[0]` is the tip and `q` the configuration ("tips[0]: ..." ->
// "tip: ...", "q has size ..." -> "configuration has size ..."); base and locked_joints[i] keep
// their names.
absl::Status DescribeChainErrorToProto(const absl::Status& s) {
  const absl::string_view m = s.message();
  if (absl::StartsWith(m, "tips[0]")) {
    return absl::Status(s.code(), absl::StrCat("tip", m.substr(7)));
  }
  if (m.size() >= 2 && m[0] == 'q' && (m[1] == ':' || m[1] == '[' || m[1] == ' ')) {
    return absl::Status(s.code(), absl::StrCat("configuration", m.substr(1)));
  }
  return s;
}

}  // namespace

absl::Status KinematicsCore::DescribeChain(const v1::DescribeChainRequest& req,
                                           v1::DescribeChainResponse* resp, const CallContext& cc) {
  EntryPtr entry;
  if (absl::Status s = Resolve(req, cc, &entry); !s.ok()) return s;
  const Model& model = entry->model();
  if (req.tip().empty()) {
    return absl::InvalidArgumentError("tip: empty, name the chain's tip frame");
  }
  // Names checked here so that messages echo them bounded (kin::Echo) and name the field.
  if (absl::StatusOr<FrameIndex> tip = LookupFrame(model, req.tip(), "tip"); !tip.ok()) {
    return tip.status();
  }
  if (!req.base().empty()) {
    if (absl::StatusOr<FrameIndex> base = LookupFrame(model, req.base(), "base"); !base.ok()) {
      return base.status();
    }
  }
  Eigen::VectorXd q;
  if (!req.configuration().empty()) {
    if (absl::Status s = CheckConfigurationSize(model, req.configuration_size(), "configuration");
        !s.ok())
      return s;
    q = Eigen::Map<const Eigen::VectorXd>(req.configuration().data(), model.nq);
    if (absl::Status s = CheckConfiguration(model, q); !s.ok()) {
      return Prefixed(s, "configuration");
    }
  }
  const std::vector<std::string> locked(req.locked_joints().begin(), req.locked_joints().end());
  absl::StatusOr<ChainDescription> chain =
      kin::DescribeChain(model, req.base(), req.tip(), q, locked);
  if (!chain.ok()) return DescribeChainErrorToProto(chain.status());
  resp->set_geometry(ChainGeometryToProto(chain->geometry));
  resp->set_reversed(chain->reversed);
  resp->mutable_joints()->Assign(chain->joints.begin(), chain->joints.end());
  resp->set_redundancy_joint(chain->redundancy_joint);
  resp->set_max_solutions(chain->max_solutions);
  resp->set_reason(chain->reason);
  if (req.has_inline_skeleton()) resp->set_skeleton_id(entry->id());
  return absl::OkStatus();
}

absl::Status KinematicsCore::Session::Handle(const v1::IkSessionRequest& req,
                                             v1::IkSessionResponse* resp, const CallContext& cc) {
  const ServiceOptions& options = core_->options_;
  if (req.kind_case() == v1::IkSessionRequest::kOpen) {
    if (is_open()) {
      return absl::FailedPreconditionError("open: the session is already open; send targets");
    }
    const v1::IkSessionOpen& open = req.open();
    EntryPtr entry;
    if (absl::Status s = core_->Resolve(open, cc, &entry); !s.ok()) return Prefixed(s, "open");
    SkeletonEntry::Lease lease = entry->Acquire();
    IkRequest& ik = lease->ik.request;
    if (absl::Status s = IkOptionsFromProto(open.options(), /*session=*/true, options.ik,
                                            "open.options", &ik, &budget_);
        !s.ok())
      return s;
    const Model& model = entry->model();
    if (absl::Status s = SeedFromProto(model, open.seed(), "open.seed", &ik); !s.ok()) return s;
    q_ = ik.seed.size() == 0 ? MidRangeConfiguration(model) : ik.seed;
    if (ik.seed.size() != 0) {
      if (absl::Status s = CheckConfiguration(model, q_); !s.ok()) return Prefixed(s, "open.seed");
    }
    entry_ = std::move(entry);
    lease_.emplace(std::move(lease));
    FillSkeletonInfo(model, entry_->id(), resp->mutable_opened());
    return absl::OkStatus();
  }
  if (req.kind_case() != v1::IkSessionRequest::kTargets) {
    return absl::InvalidArgumentError("kind: neither open nor targets is set");
  }
  if (!is_open()) {
    return absl::FailedPreconditionError(
        "targets: the session is not open; the first message must be 'open'");
  }
  const v1::IkSessionTargets& step = req.targets();
  const Model& model = entry_->model();
  IkRequest& ik = (*lease_)->ik.request;
  if (!step.reseed().empty()) {
    if (absl::Status s = SeedFromProto(model, step.reseed(), "targets.reseed", &ik); !s.ok())
      return s;
    if (absl::Status s = CheckConfiguration(model, ik.seed); !s.ok())
      return Prefixed(s, "targets.reseed");
  } else {
    ik.seed = q_;  // warm start from the previous solution (no reallocation: same size)
  }
  if (absl::Status s = IkTargetsFromProto(step.targets(), "targets.targets", &ik); !s.ok())
    return s;
  absl::StatusOr<absl::Time> deadline = core_->IkDeadline(budget_, cc);
  if (!deadline.ok()) return deadline.status();
  ik.deadline = *deadline;
  ik.cancelled = [&cc] { return cc.Cancelled(); };
  absl::StatusOr<IkResult> result = kin::SolveIk(model, (*lease_)->ik.ws, ik);
  ik.cancelled = nullptr;
  if (!result.ok()) return IkErrorToProto(result.status(), "targets", "open.options");
  if (absl::Now() > ik.deadline) cc.ik_stop = ik.deadline;
  // Continuity across 2 pi: the solver compares unbounded revolute joints modulo 2 pi, so a
  // solution may come back wound by whole turns; bring each to the turn nearest the previous
  // value (same poses, no jump in the joint trajectory).
  for (const int32_t frame : model.actuated_frames) {
    if (model.joint_type[frame] != JointType::kRevolute) continue;
    const int v = model.idx_v[frame];
    if (std::isfinite(model.lower[v]) || std::isfinite(model.upper[v])) continue;
    const int qi = model.idx_q[frame];
    const double previous = ik.seed[qi];
    result->q[qi] = previous + std::remainder(result->q[qi] - previous, 2.0 * M_PI);
  }
  q_ = result->q;
  ++steps_;
  IkResultToProto(*result, resp->mutable_result());
  core_->ObserveIkStop(resp->result().stop_reason());
  resp->set_sequence(step.sequence());
  (void)options;
  return absl::OkStatus();
}

}  // namespace kin::server
