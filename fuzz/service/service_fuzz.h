// SPDX-License-Identifier: Apache-2.0
// File: fuzz/service/service_fuzz.h
//
// Shared by the request-handler fuzzers: an in-process KinematicsCore (server/core.h, the
// same handlers the gRPC service runs) over a small skeleton cache, with tight limits so that
// every input is handled in milliseconds (IK budget 1-2 ms, at most 8 problems / 64
// configurations, 64 frames / DOF). The built-in samples are preloaded; a fuzzed skeleton_id
// that is not 64 characters long is mapped to one of them by its first byte ('0' planar_2link,
// '1' planar_3link, '2' ur5, '3' iiwa14), so inputs reach the kinematics and not only the
// NOT_FOUND path; 64-character ids are kept (unknown-id path).
//
// Requests are decoded by the server's own ParseRaw (what the gRPC service runs on the bytes it
// receives), which must refuse undecodable bytes with INVALID_ARGUMENT and nothing else.
//
// The fuzzers check the handlers never crash (ASan / UBSan) and, on OK answers, the shape of
// the response (sizes agree with the request), trapping otherwise. Every fuzzer also checks,
// through CheckOutcome, what issue 11 promises for every input: an OK answer holds only finite
// numbers (but the documented infinite limits of unbounded joints) and valid UTF-8 strings without
// control characters; an error has a documented code and a bounded message (user text is echoed as
// a short prefix).

#ifndef KINEMATICS_FUZZ_SERVICE_SERVICE_FUZZ_H_
#define KINEMATICS_FUZZ_SERVICE_SERVICE_FUZZ_H_

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <grpcpp/support/byte_buffer.h>
#include <grpcpp/support/slice.h>

#include <cmath>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include "kinematics/samples.h"
#include "kinematics/text.h"
#include "server/core.h"
#include "server/raw_codec.h"
#include "server/skeleton_cache.h"

namespace kin::fuzz {

namespace v1 = ::kinematics::v1;

struct FuzzServer {
  FuzzServer() : cache(CacheOpts()), core(&cache, Opts()) {
    const Skeleton samples[] = {samples::PlanarTwoLink(), samples::PlanarThreeLink(),
                                samples::Ur5Dh(), samples::Iiwa14Dh()};
    for (const Skeleton& s : samples) {
      bool already = false;
      absl::StatusOr<server::EntryPtr> e = core.RegisterSkeleton(s, "sample", &already);
      if (!e.ok()) __builtin_trap();
      ids.push_back((*e)->id());
      nq.push_back((*e)->model().nq);
    }
  }
  static server::CacheOptions CacheOpts() {
    server::CacheOptions o;
    o.max_entries = 64;  // the samples stay: fuzzed registrations rarely reach 60
    o.max_bytes = size_t{64} << 20;
    o.max_idle_scratch = 2;
    return o;
  }
  static server::ServiceOptions Opts() {
    server::ServiceOptions o;
    o.max_dof = 64;
    o.max_frames = 64;
    o.max_batch = 8;
    o.max_message_bytes = size_t{1} << 20;
    o.max_sessions = 4;
    o.ik.max_timeout_ms = 2;
    o.ik.default_timeout_ms = 1;
    o.log_errors = false;
    return o;
  }
  // Maps a fuzzed id to a preloaded one (see the file comment).
  void MapId(std::string* id) const {
    if (id->empty() || id->size() == 64) return;
    *id = ids[static_cast<unsigned char>((*id)[0]) % ids.size()];
  }

  server::SkeletonCache cache;
  server::KinematicsCore core;
  std::vector<std::string> ids;
  std::vector<int> nq;
};

inline FuzzServer& Server() {
  static FuzzServer* server = new FuzzServer();
  return *server;
}

inline void Check(bool condition) {
  if (!condition) __builtin_trap();
}

// Whether every double / float in `m` (recursively) is finite and every string valid UTF-8
// without control characters. The one documented exception: joint limits (`lower` / `upper`)
// are -Infinity / +Infinity when unbounded; NaN is never allowed.
inline bool FiniteOrLimit(double v, const google::protobuf::FieldDescriptor* f) {
  if (std::isfinite(v)) return true;
  return !std::isnan(v) && (f->name() == "lower" || f->name() == "upper");
}
inline bool AnswerIsClean(const google::protobuf::Message& m) {
  using google::protobuf::FieldDescriptor;
  const google::protobuf::Reflection* r = m.GetReflection();
  std::vector<const FieldDescriptor*> fields;
  r->ListFields(m, &fields);
  for (const FieldDescriptor* f : fields) {
    const int n = f->is_repeated() ? r->FieldSize(m, f) : 1;
    for (int i = 0; i < n; ++i) {
      const bool rep = f->is_repeated();
      switch (f->cpp_type()) {
        case FieldDescriptor::CPPTYPE_DOUBLE: {
          const double v = rep ? r->GetRepeatedDouble(m, f, i) : r->GetDouble(m, f);
          if (!FiniteOrLimit(v, f)) return false;
          break;
        }
        case FieldDescriptor::CPPTYPE_FLOAT: {
          const float v = rep ? r->GetRepeatedFloat(m, f, i) : r->GetFloat(m, f);
          if (!FiniteOrLimit(v, f)) return false;
          break;
        }
        case FieldDescriptor::CPPTYPE_STRING: {
          if (f->type() == FieldDescriptor::TYPE_BYTES) break;
          const std::string v = rep ? r->GetRepeatedString(m, f, i) : r->GetString(m, f);
          if (!CheckName(v, "answer", v.size()).ok()) return false;
          break;
        }
        case FieldDescriptor::CPPTYPE_MESSAGE: {
          const google::protobuf::Message& sub =
              rep ? r->GetRepeatedMessage(m, f, i) : r->GetMessage(m, f);
          if (!AnswerIsClean(sub)) return false;
          break;
        }
        default: break;
      }
    }
  }
  return true;
}

// CheckOutcome: on OK, `answer` is clean (AnswerIsClean); otherwise the code is one the API
// documents and the message is non-empty and bounded (16 KiB: every echo of user text is cut
// at 64 bytes, so only the server's own words remain).
inline void CheckOutcome(const absl::Status& status, const google::protobuf::Message& answer) {
  if (status.ok()) {
    Check(AnswerIsClean(answer));
    return;
  }
  switch (status.code()) {
    case absl::StatusCode::kInvalidArgument:
    case absl::StatusCode::kNotFound:
    case absl::StatusCode::kResourceExhausted:
    case absl::StatusCode::kFailedPrecondition:
    case absl::StatusCode::kDeadlineExceeded:
    case absl::StatusCode::kCancelled: break;
    default: __builtin_trap();  // kInternal, kUnknown, ...: not a documented answer to any input
  }
  Check(!status.message().empty() && status.message().size() <= 16384);
}

// Decodes `data` as the service does; false (after checking the error's code) when it does not
// decode.
template <typename Request>
bool Decode(const uint8_t* data, size_t size, Request* request) {
  grpc::Slice slice(data, size);
  grpc::ByteBuffer raw(&slice, 1);
  const absl::Status status = server::ParseRaw(raw, "fuzzed request", request);
  Check(status.ok() || status.code() == absl::StatusCode::kInvalidArgument);
  return status.ok();
}

}  // namespace kin::fuzz

#endif  // KINEMATICS_FUZZ_SERVICE_SERVICE_FUZZ_H_
