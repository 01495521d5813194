// SPDX-License-Identifier: Apache-2.0
#include "kinematics/text.h"

#include <charconv>
#include <cstdint>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace kin {

size_t DecodeUtf8(absl::string_view s, size_t pos, char32_t* code_point) {
  const auto byte = [&](size_t i) { return static_cast<uint8_t>(s[i]); };
  const uint8_t b0 = byte(pos);
  if (b0 < 0x80) {
    *code_point = b0;
    return 1;
  }
  size_t len;
  char32_t cp;
  uint8_t lo = 0x80, hi = 0xBF;  // allowed range of the second byte
  if (b0 >= 0xC2 && b0 <= 0xDF) {
    len = 2;
    cp = b0 & 0x1F;
  } else if (b0 >= 0xE0 && b0 <= 0xEF) {
    len = 3;
    cp = b0 & 0x0F;
    if (b0 == 0xE0) lo = 0xA0;  // overlong
    if (b0 == 0xED) hi = 0x9F;  // surrogates
  } else if (b0 >= 0xF0 && b0 <= 0xF4) {
    len = 4;
    cp = b0 & 0x07;
    if (b0 == 0xF0) lo = 0x90;  // overlong
    if (b0 == 0xF4) hi = 0x8F;  // above U+10FFFF
  } else {
    return 0;  // continuation byte, overlong lead C0 / C1, or F5..FF
  }
  if (s.size() - pos < len) return 0;
  for (size_t k = 1; k < len; ++k) {
    const uint8_t b = byte(pos + k);
    if (b < (k == 1 ? lo : 0x80) || b > (k == 1 ? hi : 0xBF)) return 0;
    cp = (cp << 6) | (b & 0x3F);
  }
  *code_point = cp;
  return len;
}

bool IsValidUtf8(absl::string_view s) {
  for (size_t i = 0; i < s.size();) {
    char32_t cp;
    const size_t len = DecodeUtf8(s, i, &cp);
    if (len == 0) return false;
    i += len;
  }
  return true;
}

absl::Status CheckName(absl::string_view name, absl::string_view field, size_t max_bytes) {
  if (name.size() > max_bytes) {
    return absl::InvalidArgumentError(absl::StrCat(field, ": ", name.size(),
                                                   " bytes is longer than the maximum of ",
                                                   max_bytes, " (", Echo(name), ")"));
  }
  for (size_t i = 0; i < name.size();) {
    char32_t cp;
    const size_t len = DecodeUtf8(name, i, &cp);
    if (len == 0) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ": byte ", i, " is not valid UTF-8 (", Echo(name), ")"));
    }
    if (IsControl(cp)) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ": byte ", i, absl::StrFormat(" is the control character U+%04X", cp),
                       " (", Echo(name), ")"));
    }
    i += len;
  }
  return absl::OkStatus();
}

std::string Echo(absl::string_view s, size_t max) {
  std::string out = "'";
  size_t i = 0;
  while (i < s.size()) {
    char32_t cp;
    const size_t len = DecodeUtf8(s, i, &cp);
    const size_t take = len == 0 ? 1 : len;
    if (i + take > max) break;
    if (len == 0 || IsControl(cp)) {
      for (size_t k = 0; k < take; ++k) {
        absl::StrAppendFormat(&out, "\\x%02X", static_cast<uint8_t>(s[i + k]));
      }
    } else {
      out.append(s.data() + i, len);
    }
    i += take;
  }
  if (i < s.size()) {
    absl::StrAppend(&out, "\xE2\x80\xA6' (", s.size(), " bytes)");  // U+2026 HORIZONTAL ELLIPSIS
  } else {
    out.push_back('\'');
  }
  return out;
}

std::string FormatDouble(double v) {
  char buffer[64];
  const std::to_chars_result r = std::to_chars(buffer, buffer + sizeof(buffer), v);
  if (r.ec != std::errc()) return absl::StrFormat("%.17g", v);
  return std::string(buffer, r.ptr);
}

}  // namespace kin
