// SPDX-License-Identifier: Apache-2.0
// File: server/core.cc
//
// What every handler file shares: the call context and the small helpers of core.h.

#include "server/core.h"

#include <chrono>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "kinematics/text.h"

namespace kin::server {

absl::Status CallContext::Check(absl::string_view what) const {
  if (Cancelled()) return absl::CancelledError(absl::StrCat(what, ": the call was cancelled"));
  if (deadline != absl::InfiniteFuture() && absl::Now() >= deadline) {
    return absl::DeadlineExceededError(
        absl::StrCat(what, ": the call's deadline passed before the work was done"));
  }
  return absl::OkStatus();
}

CallContext MakeCallContext(const grpc::ServerContextBase* ctx) {
  CallContext cc;
  cc.grpc_context = ctx;
  const auto deadline = ctx->deadline();
  const auto now = std::chrono::system_clock::now();
  // gRPC reports "no deadline" as a far-future time point.
  if (deadline < now + std::chrono::hours(24 * 365)) {
    cc.deadline = absl::FromChrono(deadline);
  }
  return cc;
}

absl::Status Prefixed(const absl::Status& s, absl::string_view field) {
  if (s.ok()) return s;
  return absl::Status(s.code(), absl::StrCat(field, ": ", s.message()));
}

absl::Status CheckConfigurationSize(const Model& model, int size, absl::string_view field) {
  if (size == model.nq) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(field, ": ", size,
                                                 " values, expected nq = ", model.nq,
                                                 " (skeleton '", model.skeleton.name, "')"));
}

absl::StatusOr<FrameIndex> LookupFrame(const Model& model, const std::string& name,
                                       absl::string_view field) {
  // Model::FindFrame: "world" names the root whatever the root link is called.
  absl::StatusOr<FrameIndex> frame = model.FindFrame(name);
  if (!frame.ok()) {
    return absl::NotFoundError(absl::StrCat(field, ": ", Echo(name), " is not a frame of skeleton ",
                                            Echo(model.skeleton.name)));
  }
  return *frame;
}

}  // namespace kin::server
