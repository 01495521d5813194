// SPDX-License-Identifier: Apache-2.0
// File: tests/reliability/rel_support.cc

#include "tests/reliability/rel_support.h"

#include <string>

#include "absl/strings/str_cat.h"
#include "grpcpp/grpcpp.h"

namespace kin::reliability {

v1::Skeleton ChainSkeleton(int n, double length, const std::string& name) {
  v1::Skeleton s;
  s.set_name(name);
  v1::Frame* root = s.add_frames();
  root->set_name("base");
  root->set_type(v1::JOINT_TYPE_FIXED);
  std::string parent = "base";
  for (int i = 0; i < n; ++i) {
    v1::Frame* f = s.add_frames();
    f->set_name(absl::StrCat("link", i + 1));
    f->set_parent(parent);
    f->set_joint_name(absl::StrCat("joint", i + 1));
    f->set_type(v1::JOINT_TYPE_REVOLUTE);
    if (i > 0) f->mutable_position()->set_x(length);
    f->mutable_axis()->set_z(1.0);
    parent = f->name();
  }
  v1::Frame* tip = s.add_frames();
  tip->set_name("tip");
  tip->set_parent(parent);
  tip->set_type(v1::JOINT_TYPE_FIXED);
  tip->mutable_position()->set_x(length);
  return s;
}

v1::Skeleton PlanarTwoLink() {
  v1::Skeleton s = ChainSkeleton(2, 1.0, "planar_2link_rel");
  return s;
}

std::string RegisterOrEmpty(v1::Kinematics::Stub& stub, const v1::Skeleton& skeleton) {
  grpc::ClientContext ctx;
  ctx.set_deadline(DeadlineIn(absl::Seconds(10)));
  v1::RegisterSkeletonRequest req;
  *req.mutable_source()->mutable_skeleton() = skeleton;
  v1::RegisterSkeletonResponse resp;
  if (!stub.RegisterSkeleton(&ctx, req, &resp).ok()) return "";
  return resp.info().skeleton_id();
}

}  // namespace kin::reliability
