// SPDX-License-Identifier: Apache-2.0
// File: fuzz/service/register_fuzzer.cc
//
// fuzz_register: arbitrary bytes decoded as a RegisterSkeletonRequest and run through
// KinematicsCore::RegisterSkeleton (message, URDF or BVH skeletons). On success the id must be
// found again by GetSkeleton, and the normalized skeleton GetSkeleton returns must register
// again with the same sizes and frames. (That it also gets the same id is not checked here: it
// does not hold — re-normalizing a normalized axis can change its last bit — and is kept as a
// failing regression test instead, tests/reliability/handler_regression_test.cc, input
// fuzz/corpus/register/regression-normalized-roundtrip.)

#include <cstddef>
#include <cstdint>

#include "fuzz/service/service_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace kin::fuzz;
  FuzzServer& s = Server();
  v1::RegisterSkeletonRequest req;
  if (!Decode(data, size, &req)) return 0;
  v1::RegisterSkeletonResponse resp;
  const absl::Status status = s.core.RegisterSkeleton(req, &resp, kin::server::CallContext());
  CheckOutcome(status, resp);
  if (!status.ok()) {
    Check(status.code() != absl::StatusCode::kOk && !status.message().empty());
    return 0;
  }
  const v1::SkeletonInfo& info = resp.info();
  Check(info.skeleton_id().size() == 64);
  Check(info.nq() >= 0 && info.nv() >= 0 && info.nv() <= 64);
  Check(info.lower_size() == info.nv() && info.upper_size() == info.nv());
  Check(info.joint_names_size() == info.joint_q_index_size());
  v1::GetSkeletonRequest get;
  get.set_skeleton_id(info.skeleton_id());
  v1::GetSkeletonResponse got;
  Check(s.core.GetSkeleton(get, &got, kin::server::CallContext()).ok());
  Check(got.info().skeleton_id() == info.skeleton_id());
  v1::RegisterSkeletonRequest again;
  *again.mutable_source()->mutable_skeleton() = got.skeleton();
  v1::RegisterSkeletonResponse again_resp;
  Check(s.core.RegisterSkeleton(again, &again_resp, kin::server::CallContext()).ok());
  Check(again_resp.info().nq() == info.nq() && again_resp.info().nv() == info.nv());
  Check(again_resp.info().frame_names_size() == info.frame_names_size());
  for (int i = 0; i < info.frame_names_size(); ++i) {
    Check(again_resp.info().frame_names(i) == info.frame_names(i));
  }
  return 0;
}
