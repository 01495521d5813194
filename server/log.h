// SPDX-License-Identifier: Apache-2.0
// File: server/log.h
//
// One-line logging to stderr ("2026-12-12T20:30:01.123Z kinematics-server: <message>"), written
// with a single write so lines from several threads never interleave. (This Abseil has no
// absl/log.)

#ifndef KINEMATICS_SERVER_LOG_H_
#define KINEMATICS_SERVER_LOG_H_

#include "absl/strings/string_view.h"

namespace kin::server {

// LogLine
void LogLine(absl::string_view message);

}  // namespace kin::server

#endif  // KINEMATICS_SERVER_LOG_H_
