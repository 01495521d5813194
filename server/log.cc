// SPDX-License-Identifier: Apache-2.0
// File: server/log.cc

#include "server/log.h"

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "kinematics/text.h"

namespace kin::server {
namespace {

std::atomic<LogFormat> g_format{LogFormat::kText};

std::string Now() {
  return absl::FormatTime("%Y-%m-%dT%H:%M:%E3SZ", absl::Now(), absl::UTCTimeZone());
}

void WriteAll(const std::string& line) {
  ssize_t ignored = ::write(STDERR_FILENO, line.data(), line.size());
  (void)ignored;
}

}  // namespace

void SetLogFormat(LogFormat format) { g_format.store(format); }
LogFormat GetLogFormat() { return g_format.load(); }

void LogLine(absl::string_view message) {
  if (GetLogFormat() == LogFormat::kJson) {
    JsonLine("info").Str("msg", message).Write();
    return;
  }
  WriteAll(absl::StrCat(Now(), " kinematics-server: ", message, "\n"));
}

std::string JsonEscape(absl::string_view s) {
  const bool utf8 = IsValidUtf8(s);
  std::string out;
  out.reserve(s.size() + 8);
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out.push_back('\\');
      out.push_back(ch);
    } else if (c == '\n') {
      out += "\\n";
    } else if (c < 0x20 || c == 0x7f || (c >= 0x80 && !utf8)) {
      out += absl::StrFormat("\\u%04x", c);
    } else {
      out.push_back(ch);
    }
  }
  return out;
}

JsonLine::JsonLine(absl::string_view level) {
  text_ = absl::StrCat("{\"time\":\"", Now(), "\",\"level\":\"", JsonEscape(level), "\"");
}

JsonLine& JsonLine::Str(absl::string_view key, absl::string_view value) {
  absl::StrAppend(&text_, ",\"", JsonEscape(key), "\":\"", JsonEscape(value), "\"");
  return *this;
}

JsonLine& JsonLine::Num(absl::string_view key, double value) {
  // JSON has no NaN or infinity: those become null.
  absl::StrAppend(&text_, ",\"", JsonEscape(key), "\":",
                  std::isfinite(value) ? absl::StrFormat("%.6g", value) : std::string("null"));
  return *this;
}

std::string JsonLine::Text() const { return text_ + "}"; }

void JsonLine::Write() { WriteAll(text_ + "}\n"); }

}  // namespace kin::server
