// SPDX-License-Identifier: Apache-2.0
// File: server/server_info.cc
//
// GetServerInfo: the server's version (kinematics/version.h), how it was built
// (kin_build_info.h, kin_git_revision.h) and the limits it enforces (ServiceOptions).

#include <google/protobuf/stubs/common.h>
#include <grpcpp/grpcpp.h>
#include <Eigen/Core>

#include "absl/strings/str_cat.h"
#include "kin_build_info.h"
#include "kin_git_revision.h"
#include "kinematics/version.h"
#include "server/core.h"

namespace kin::server {

absl::Status KinematicsCore::GetServerInfo(const v1::GetServerInfoRequest& /*req*/,
                                           v1::GetServerInfoResponse* resp,
                                           const CallContext& /*cc*/) {
  resp->set_version(kVersion);
  resp->add_api_versions("kinematics.v1");
  v1::BuildInfo* build = resp->mutable_build();
  build->set_build_type(KIN_BUILD_TYPE);
  build->set_compiler(KIN_BUILD_COMPILER);
  build->set_sanitizer(KIN_BUILD_SANITIZER);
  build->set_grpc_version(grpc::Version());
  // GOOGLE_PROTOBUF_VERSION is MAJOR * 1e6 + MINOR * 1e3 + PATCH (3021012 is 3.21.12).
  constexpr int kProtobuf = GOOGLE_PROTOBUF_VERSION;
  build->set_protobuf_version(
      absl::StrCat(kProtobuf / 1000000, ".", kProtobuf / 1000 % 1000, ".", kProtobuf % 1000));
  build->set_eigen_version(
      absl::StrCat(EIGEN_WORLD_VERSION, ".", EIGEN_MAJOR_VERSION, ".", EIGEN_MINOR_VERSION));
  build->set_git_revision(KIN_GIT_REVISION);

  const ServiceOptions& o = options_;
  v1::ServerLimits* limits = resp->mutable_limits();
  limits->set_max_dof(o.max_dof);
  limits->set_max_frames(o.max_frames);
  limits->set_max_batch(o.max_batch);
  limits->set_max_message_bytes(static_cast<int64_t>(o.max_message_bytes));
  limits->set_max_sessions(o.max_sessions);
  limits->set_default_ik_timeout_ms(o.ik.default_timeout_ms);
  limits->set_max_ik_timeout_ms(o.ik.max_timeout_ms);
  limits->set_max_skeletons(o.reported.max_skeletons);
  limits->set_max_cache_bytes(o.reported.max_cache_bytes);
  limits->set_cpu_threads(o.reported.cpu_threads);
  limits->set_max_queue(o.reported.max_queue);
  resp->set_tls(o.reported.tls);
  return absl::OkStatus();
}

}  // namespace kin::server
