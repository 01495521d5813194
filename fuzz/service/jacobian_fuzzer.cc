// SPDX-License-Identifier: Apache-2.0
// File: fuzz/service/jacobian_fuzzer.cc
//
// fuzz_jacobian: arbitrary bytes decoded as a ComputeJacobianRequest and run through
// KinematicsCore::ComputeJacobian. On success the answer is 6 x nv.

#include <cstddef>
#include <cstdint>

#include "fuzz/service/service_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace kin::fuzz;
  FuzzServer& s = Server();
  v1::ComputeJacobianRequest req;
  if (!Decode(data, size, &req)) return 0;
  if (!req.has_inline_skeleton()) s.MapId(req.mutable_skeleton_id());
  // Nudge the configuration size towards nq of the mapped sample half of the time, so that
  // the kinematics runs (otherwise nearly every input stops at the size check).
  if (!req.has_inline_skeleton() && !req.skeleton_id().empty() && size % 2 == 0) {
    for (size_t i = 0; i < s.ids.size(); ++i) {
      if (s.ids[i] == req.skeleton_id()) {
        while (req.configuration_size() < s.nq[i])
          req.add_configuration(0.25 * req.configuration_size());
        while (req.configuration_size() > s.nq[i]) req.mutable_configuration()->RemoveLast();
      }
    }
  }
  v1::ComputeJacobianResponse resp;
  const absl::Status status = s.core.ComputeJacobian(req, &resp, kin::server::CallContext());
  CheckOutcome(status, resp);
  if (!status.ok()) return 0;
  Check(resp.rows() == 6);
  Check(resp.jacobian_size() == 6 * resp.cols());
  return 0;
}
