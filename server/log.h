// SPDX-License-Identifier: Apache-2.0
// File: server/log.h
//
// One-line logging to stderr, written with a single write so lines from several threads never
// interleave. (This Abseil has no absl/log.) Two formats (--log_format):
//   text: "2026-12-12T20:30:01.123Z kinematics-server: <message>"
//   json: one JSON object per line, {"time": ..., "level": ..., "msg": ...} for the server's own
//         lines and the access-log lines of call_interceptor.cc (rpc, code, latency, peer,
//         request id, trace id).

#ifndef KINEMATICS_SERVER_LOG_H_
#define KINEMATICS_SERVER_LOG_H_

#include <string>

#include "absl/strings/string_view.h"

namespace kin::server {

enum class LogFormat { kText, kJson };
// SetLogFormat: before the first line (main() does it from the flag).
void SetLogFormat(LogFormat format);
LogFormat GetLogFormat();

// LogLine: one line with `message` (level "info" in JSON).
void LogLine(absl::string_view message);

// JsonLine: a JSON object built field by field ("time" first), written by Write().
class JsonLine {
 public:
  explicit JsonLine(absl::string_view level);
  JsonLine& Str(absl::string_view key, absl::string_view value);
  JsonLine& Num(absl::string_view key, double value);
  void Write();
  // The text so far, closed (for tests).
  std::string Text() const;

 private:
  std::string text_;
};

// JsonEscape: `s` as the inside of a JSON string (quotes, backslashes and control characters
// escaped; bytes of invalid UTF-8 as \u00XX, so the line is always valid JSON).
std::string JsonEscape(absl::string_view s);

}  // namespace kin::server

#endif  // KINEMATICS_SERVER_LOG_H_
