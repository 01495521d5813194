// SPDX-License-Identifier: Apache-2.0
// File: kinematics/text.h
//
// Text hygiene for everything a user sends: names must be valid UTF-8 without control
// characters and of bounded length (protobuf strings must be UTF-8, and every answer carries
// names back), and messages that echo user text echo a bounded, printable prefix of it.
// Every importer (URDF, BVH) and ValidateSkeleton check names here; every message that quotes
// a user string quotes it through Echo.

#ifndef KINEMATICS_TEXT_H_
#define KINEMATICS_TEXT_H_

#include <cstddef>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace kin {

// kMaxNameBytes
//
// Default maximum length of a name (skeleton, frame, joint, mimic leader), in bytes of UTF-8.
inline constexpr size_t kMaxNameBytes = 256;

// kEchoBytes
//
// Default number of input bytes Echo quotes before cutting.
inline constexpr size_t kEchoBytes = 64;

// DecodeUtf8
//
// Decodes the UTF-8 sequence starting at s[pos] (pos < s.size()) as RFC 3629 defines it:
// shortest form only (no overlongs), no surrogates (U+D800..U+DFFF), nothing above U+10FFFF,
// no truncated sequence. Returns its length in bytes (1..4) and stores the code point in
// `*code_point`, or returns 0 when the bytes at `pos` are not valid UTF-8.
size_t DecodeUtf8(absl::string_view s, size_t pos, char32_t* code_point);

// IsValidUtf8
//
// True when the whole of `s` is valid UTF-8 (DecodeUtf8's rules).
bool IsValidUtf8(absl::string_view s);

// IsControl
//
// True for the control characters names may not contain: C0 (U+0000..U+001F), DEL (U+007F) and
// C1 (U+0080..U+009F).
inline bool IsControl(char32_t c) { return c < 0x20 || (c >= 0x7F && c <= 0x9F); }

// CheckName
//
// OK when `name` is at most `max_bytes` bytes, valid UTF-8 and free of control characters.
// An empty name passes (whether a name may be empty is the caller's rule). Otherwise
// kInvalidArgument naming `field`, the offending byte offset and a bounded echo of the name:
//   frames[3].name: byte 5 is not valid UTF-8 ('ab\xC3…' (12 bytes))
//   frames[3].name: byte 2 is the control character U+0000 ('a\x00b')
//   frames[3].name: 10485760 bytes is longer than the maximum of 256 ('aaaa…' (10485760 bytes))
[[nodiscard]] absl::Status CheckName(absl::string_view name, absl::string_view field,
                                     size_t max_bytes = kMaxNameBytes);

// Echo
//
// A printable, valid-UTF-8, bounded rendering of user text for messages and logs: `s` in single
// quotes, every byte that is not part of valid UTF-8 and every control character's bytes
// written as \xNN; when `s` is longer than `max` bytes it is cut at the last whole character
// within the first `max` bytes and followed by "…" and the total length:
//   Echo("abc") == "'abc'"    Echo(10 MiB of 'a') == "'aaa…a…' (10485760 bytes)"
// The result is at most 4 * max + 32 bytes.
std::string Echo(absl::string_view s, size_t max = kEchoBytes);

// FormatDouble
//
// The shortest decimal form that reads back as exactly `v` (std::to_chars), so a message never
// rounds 10000.0001 to 10000: "10000.0001", "1e+300", "inf", "-inf", "nan".
std::string FormatDouble(double v);

}  // namespace kin

#endif  // KINEMATICS_TEXT_H_
