// SPDX-License-Identifier: Apache-2.0
// File: fuzz/service/get_skeleton_fuzzer.cc
//
// fuzz_get_skeleton: arbitrary bytes decoded as a GetSkeletonRequest and run through
// KinematicsCore::GetSkeleton.

#include <cstddef>
#include <cstdint>

#include "fuzz/service/service_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace kin::fuzz;
  FuzzServer& s = Server();
  v1::GetSkeletonRequest req;
  if (!Decode(data, size, &req)) return 0;
  s.MapId(req.mutable_skeleton_id());
  v1::GetSkeletonResponse resp;
  const absl::Status status = s.core.GetSkeleton(req, &resp, kin::server::CallContext());
  CheckOutcome(status, resp);
  if (!status.ok()) return 0;
  Check(resp.info().skeleton_id() == req.skeleton_id());
  Check(resp.skeleton().frames_size() == resp.info().frame_names_size());
  return 0;
}
