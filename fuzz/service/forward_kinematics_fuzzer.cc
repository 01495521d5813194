// SPDX-License-Identifier: Apache-2.0
// File: fuzz/service/forward_kinematics_fuzzer.cc
//
// fuzz_forward_kinematics: arbitrary bytes decoded as a ForwardKinematicsRequest (by id or with
// an inline skeleton) and run through KinematicsCore::ForwardKinematics. On success the answer
// holds num_configurations x frames x pose_size values.

#include <cstddef>
#include <cstdint>

#include "fuzz/service/service_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace kin::fuzz;
  FuzzServer& s = Server();
  v1::ForwardKinematicsRequest req;
  if (!Decode(data, size, &req)) return 0;
  if (!req.has_inline_skeleton()) s.MapId(req.mutable_skeleton_id());
  v1::ForwardKinematicsResponse resp;
  const absl::Status status = s.core.ForwardKinematics(req, &resp, kin::server::CallContext());
  CheckOutcome(status, resp);
  if (!status.ok()) return 0;
  Check(resp.pose_size() == 7 || resp.pose_size() == 16);
  Check(resp.num_configurations() >= 1 && resp.num_configurations() <= 8);
  Check(resp.poses_size() == resp.num_configurations() * resp.frames_size() * resp.pose_size());
  Check(req.frames().empty() || req.frames_size() == resp.frames_size());
  Check(req.has_inline_skeleton() == !resp.skeleton_id().empty());
  return 0;
}
