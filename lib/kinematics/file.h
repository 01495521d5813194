// SPDX-License-Identifier: Apache-2.0
// File: kinematics/file.h
//
// Reading a whole file into memory, once for every program of the project (server flags, TLS files,
// the client library's TLS files, the CLI's skeleton / clip / service-config files): one error
// wording that names the path and the system's reason, and a size cap so a wrong path (a device, a
// huge log) cannot exhaust memory.

#ifndef KINEMATICS_FILE_H_
#define KINEMATICS_FILE_H_

#include <cstddef>
#include <string>

#include "absl/status/statusor.h"

namespace kin {

// kDefaultMaxFileBytes
//
// Default cap of ReadFile: 256 MiB, above the server's largest message (--max_message_mb).
inline constexpr size_t kDefaultMaxFileBytes = size_t{256} << 20;

// ReadFile
//
// The whole contents of the regular file at `path`, read in binary (no newline translation). Errors
// name the path and, for a system error, errno's text:
//   kNotFound          "cannot read 'x.urdf': No such file or directory"
//   kPermissionDenied  "cannot read 'x.urdf': Permission denied"
//   kInvalidArgument   "cannot read 'dir': it is a directory, not a file" (or
//   another kind) kResourceExhausted "cannot read 'big.bvh': 300000000 bytes is
//   more than the limit of ..."
// and the code errno maps to (absl::ErrnoToStatusCode) for any other failure.
[[nodiscard]] absl::StatusOr<std::string> ReadFile(const std::string& path,
                                                   size_t max_bytes = kDefaultMaxFileBytes);

}  // namespace kin

#endif  // KINEMATICS_FILE_H_
