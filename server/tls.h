// SPDX-License-Identifier: Apache-2.0
// File: server/tls.h
//
// Checks of the server's TLS material before gRPC sees it. gRPC reports a certificate that does
// not parse, or a key that does not match its certificate, only as a failure to listen; these
// say which file is wrong and why.

#ifndef KINEMATICS_SERVER_TLS_H_
#define KINEMATICS_SERVER_TLS_H_

#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace kin::server {

// CheckTlsKeyPair
//
// kInvalidArgument unless `cert_pem` holds at least one certificate, `key_pem` a private key,
// and the key belongs to the first certificate. `cert_path` / `key_path` name the files.
absl::Status CheckTlsKeyPair(const std::string& cert_pem, const std::string& key_pem,
                             absl::string_view cert_path, absl::string_view key_path);

// CheckPemCertificates
//
// kInvalidArgument unless `pem` holds at least one certificate and nothing else that fails to
// parse as one. `flag` and `path` name where it came from.
absl::Status CheckPemCertificates(const std::string& pem, absl::string_view flag,
                                  absl::string_view path);

// IsLoopbackAddress
//
// True for listen addresses only this machine can reach: 127.0.0.0/8, ::1, localhost, Unix
// sockets (a listener anywhere else needs TLS or the --plaintext flag).
bool IsLoopbackAddress(absl::string_view listen);

}  // namespace kin::server

#endif  // KINEMATICS_SERVER_TLS_H_
