// SPDX-License-Identifier: Apache-2.0
// consumer HOST:PORT — the installed library and client together: registers a 2-link planar
// arm (URDF text, links 1.0 and 0.7 m) with the server at HOST:PORT, asks its FK and compares it
// with the library's own FK and the closed form; checks the server reports the version of the
// installed headers (GetServerInfo). Exit 0 when everything agrees.

#include <cmath>
#include <cstdio>
#include <string>

#include "kinematics/client.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/model.h"
#include "kinematics/urdf.h"
#include "kinematics/version.h"

namespace {

constexpr char kUrdf[] = R"(<?xml version="1.0"?>
<robot name="consumer_2link">
  <link name="base"/><link name="upper"/><link name="fore"/><link name="tip"/>
  <joint name="shoulder" type="continuous"><parent link="base"/><child link="upper"/>
    <axis xyz="0 0 1"/></joint>
  <joint name="elbow" type="continuous"><parent link="upper"/><child link="fore"/>
    <origin xyz="1.0 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="tool" type="fixed"><parent link="fore"/><child link="tip"/>
    <origin xyz="0.7 0 0"/></joint>
</robot>
)";

int Check(bool ok, const char* what) {
  std::printf("%s %s\n", ok ? "ok  " : "FAIL", what);
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer HOST:PORT\n");
    return 2;
  }
  const double q1 = 0.5, q2 = 0.8;
  const double x = std::cos(q1) + 0.7 * std::cos(q1 + q2);
  const double y = std::sin(q1) + 0.7 * std::sin(q1 + q2);

  // The library: the same URDF, compiled here.
  absl::StatusOr<kin::Skeleton> skeleton = kin::SkeletonFromUrdf(kUrdf);
  if (!skeleton.ok()) return Check(false, skeleton.status().ToString().c_str());
  absl::StatusOr<std::shared_ptr<const kin::Model>> model = kin::CompileSkeleton(*skeleton);
  if (!model.ok()) return Check(false, model.status().ToString().c_str());
  kin::Workspace ws(**model);
  Eigen::VectorXd q(2);
  q << q1, q2;
  if (!kin::ForwardKinematics(**model, ws, q).ok()) return Check(false, "library FK");
  const Eigen::Vector3d local = ws.world_T_frame[(*model)->FindFrame("tip")->value].translation;

  // The client: the server's FK of the same arm.
  kin::client::KinematicsClient client(argv[1]);
  absl::StatusOr<kinematics::v1::GetServerInfoResponse> info = client.GetServerInfo();
  if (!info.ok()) return Check(false, info.status().ToString().c_str());
  int failures = Check(info->version() == kin::kVersion, "server version = installed headers");
  absl::StatusOr<kinematics::v1::RegisterSkeletonResponse> reg = client.RegisterUrdf(kUrdf);
  if (!reg.ok()) return Check(false, reg.status().ToString().c_str());
  const std::vector<double> config = {q1, q2};
  absl::StatusOr<kinematics::v1::ForwardKinematicsResponse> fk =
      client.ForwardKinematics(reg->info().skeleton_id(), config, {"tip"});
  if (!fk.ok()) return Check(false, fk.status().ToString().c_str());
  const double sx = fk->poses(0), sy = fk->poses(1);
  std::printf("tip: server (%.9f, %.9f), library (%.9f, %.9f), closed form (%.9f, %.9f)\n", sx, sy,
              local.x(), local.y(), x, y);
  failures += Check(std::hypot(sx - x, sy - y) < 1e-12, "server FK = closed form");
  failures += Check(std::hypot(local.x() - x, local.y() - y) < 1e-12, "library FK = closed form");
  std::printf("kinematics %s (server %s, gRPC %s)\n", kin::kVersion, info->version().c_str(),
              info->build().grpc_version().c_str());
  return failures == 0 ? 0 : 1;
}
