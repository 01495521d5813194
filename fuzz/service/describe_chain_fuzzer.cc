// SPDX-License-Identifier: Apache-2.0
// File: fuzz/service/describe_chain_fuzzer.cc
//
// fuzz_describe_chain: arbitrary bytes decoded as a DescribeChainRequest (base, tip,
// configuration, locked joints, inline skeletons) and run through KinematicsCore::DescribeChain.
// On success a chain with a closed form names its joints and at most 8 solutions; one without
// says why.

#include <cstddef>
#include <cstdint>

#include "fuzz/service/service_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace kin::fuzz;
  FuzzServer& s = Server();
  v1::DescribeChainRequest req;
  if (!Decode(data, size, &req)) return 0;
  if (!req.has_inline_skeleton()) s.MapId(req.mutable_skeleton_id());
  v1::DescribeChainResponse resp;
  const absl::Status status = s.core.DescribeChain(req, &resp, kin::server::CallContext());
  CheckOutcome(status, resp);
  if (!status.ok()) return 0;
  Check(resp.geometry() != v1::CHAIN_GEOMETRY_UNSPECIFIED);
  if (resp.geometry() == v1::CHAIN_GEOMETRY_NONE) {
    Check(!resp.reason().empty());
  } else {
    Check(resp.max_solutions() >= 1 && resp.max_solutions() <= 8);
  }
  return 0;
}
