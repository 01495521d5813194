// SPDX-License-Identifier: Apache-2.0
// File: fuzz/service/solve_ik_fuzzer.cc
//
// fuzz_solve_ik: arbitrary bytes decoded as a SolveIkRequest (every IkOptions field, targets,
// seeds, batches) and run through KinematicsCore::SolveIk with a 1-2 ms budget per problem. On
// success there is one result per problem, each a configuration of size nq.

#include <cstddef>
#include <cstdint>

#include "fuzz/service/service_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace kin::fuzz;
  FuzzServer& s = Server();
  v1::SolveIkRequest req;
  if (!Decode(data, size, &req)) return 0;
  if (!req.has_inline_skeleton()) s.MapId(req.mutable_skeleton_id());
  v1::SolveIkResponse resp;
  const absl::Status status = s.core.SolveIk(req, &resp, kin::server::CallContext());
  CheckOutcome(status, resp);
  if (!status.ok()) return 0;
  Check(resp.results_size() == req.problems_size());
  if (resp.results_size() == 0) return 0;
  const int nq = resp.results(0).configuration_size();
  for (const v1::IkResult& r : resp.results()) {
    Check(r.configuration_size() == nq);
    Check(r.stop_reason() != v1::STOP_REASON_UNSPECIFIED);
  }
  return 0;
}
