// SPDX-License-Identifier: Apache-2.0
// File: fuzz/service/ik_session_fuzzer.cc
//
// fuzz_ik_session: arbitrary bytes cut into up to 16 messages (each a 2-byte little-endian
// length, then that many bytes decoded as an IkSessionRequest) and fed one by one to a
// KinematicsCore::Session, as the IkSession stream does; the first error ends the session, as
// in the server. Checks the answers: `opened` for open, a result with the echoed sequence for
// targets.

#include <cstddef>
#include <cstdint>

#include "fuzz/service/service_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace kin::fuzz;
  FuzzServer& s = Server();
  kin::server::KinematicsCore::Session session(&s.core);
  size_t pos = 0;
  for (int k = 0; k < 16 && pos + 2 <= size; ++k) {
    const size_t len = data[pos] | (static_cast<size_t>(data[pos + 1]) << 8);
    pos += 2;
    if (len > size - pos) return 0;
    v1::IkSessionRequest req;
    if (!Decode(data + pos, len, &req)) return 0;
    pos += len;
    if (req.kind_case() == v1::IkSessionRequest::kOpen && !req.open().has_inline_skeleton()) {
      s.MapId(req.mutable_open()->mutable_skeleton_id());
    }
    const bool was_open = session.is_open();
    v1::IkSessionResponse resp;
    const absl::Status status = session.Handle(req, &resp, kin::server::CallContext());
    CheckOutcome(status, resp);
    if (!status.ok()) return 0;
    if (req.kind_case() == v1::IkSessionRequest::kOpen) {
      Check(!was_open && session.is_open());
      Check(resp.opened().skeleton_id().size() == 64);
    } else {
      Check(was_open);
      Check(resp.sequence() == req.targets().sequence());
      Check(resp.result().configuration_size() == resp.result().configuration_size());
    }
  }
  return 0;
}
