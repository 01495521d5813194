// SPDX-License-Identifier: Apache-2.0
// File: kinematics/urdf_scan.cc

#include "kinematics/urdf_scan.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "kinematics/text.h"

namespace kin::internal {
namespace {

// ---------------------------------------------------------------------------------------------
// The pre-scan: one linear pass over the bytes, before TinyXML builds anything. It is not an
// XML parser; it checks the few properties the parsers after it cannot be trusted with (see
// UrdfOptions and SkeletonFromUrdf) and is strict where XML is, so that what it accepts has the
// same element structure for TinyXML (a well-formed document has only one reading).

bool IsXmlChar(char32_t c) {
  return c == 0x9 || c == 0xA || c == 0xD || (c >= 0x20 && c <= 0xD7FF) ||
         (c >= 0xE000 && c <= 0xFFFD) || (c >= 0x10000 && c <= 0x10FFFF);
}

bool IsXmlSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

bool IsNameStart(char c) {
  const unsigned char u = static_cast<unsigned char>(c);
  return (u >= 'a' && u <= 'z') || (u >= 'A' && u <= 'Z') || u == '_' || u == ':' || u >= 0x80;
}

bool IsNameChar(char c) { return IsNameStart(c) || (c >= '0' && c <= '9') || c == '-' || c == '.'; }

// An element name for a message: "<robot>" as is, anything long or non-ASCII through Echo.
std::string Tag(absl::string_view name) {
  const bool plain = name.size() <= 32 && std::all_of(name.begin(), name.end(), [](char c) {
                       return static_cast<unsigned char>(c) < 0x80;
                     });
  return plain ? std::string(name) : Echo(name, 32);
}

class PreScanner {
 public:
  PreScanner(absl::string_view xml, const UrdfOptions& options) : s_(xml), options_(options) {}

  absl::Status Run() {
    if (absl::Status st = CheckCharacters(); !st.ok()) return st;
    if (absl::StartsWith(s_, "\xEF\xBB\xBF")) pos_ = 3;  // UTF-8 byte order mark
    while (pos_ < s_.size()) {
      const char c = s_[pos_];
      absl::Status st;
      if (c == '<') {
        in_text_ = false;
        st = Markup();
      } else if (c == '&') {
        if (open_.empty()) return Error(pos_, "a reference ('&') outside the <robot> element");
        st = CountText();
        if (st.ok()) st = Reference(s_.size());
      } else if (IsXmlSpace(c)) {
        ++pos_;
      } else if (open_.empty()) {
        return Error(pos_, absl::StrCat("text outside the <robot> element (",
                                        Echo(s_.substr(pos_, 16)), ")"));
      } else {
        st = CountText();
        const size_t next = s_.find_first_of("<&", pos_);
        pos_ = next == absl::string_view::npos ? s_.size() : next;
      }
      if (!st.ok()) return st;
    }
    if (!open_.empty()) {
      return Error(open_.back().pos,
                   absl::StrCat("element <", Tag(open_.back().name), "> is not closed"));
    }
    if (!seen_root_) return absl::InvalidArgumentError("urdf: the document has no <robot> element");
    return absl::OkStatus();
  }

 private:
  struct Open {
    absl::string_view name;
    size_t pos;
  };

  int LineOf(size_t pos) const {
    const auto end = s_.begin() + std::min(pos, s_.size());
    return 1 + static_cast<int>(std::count(s_.begin(), end, '\n'));
  }

  absl::Status Error(size_t pos, absl::string_view what) const {
    return absl::InvalidArgumentError(absl::StrCat("urdf line ", LineOf(pos), ": ", what));
  }

  // Valid UTF-8, and only characters XML allows, everywhere (comments included).
  absl::Status CheckCharacters() const {
    for (size_t i = 0; i < s_.size();) {
      const unsigned char b = static_cast<unsigned char>(s_[i]);
      if (b >= 0x20 && b < 0x80) {  // the common case
        ++i;
        continue;
      }
      char32_t cp;
      const size_t len = DecodeUtf8(s_, i, &cp);
      if (len == 0) {
        return Error(i, absl::StrFormat("byte 0x%02X at offset %d is not valid UTF-8 (a URDF "
                                        "document must be UTF-8)",
                                        b, i));
      }
      if (!IsXmlChar(cp)) {
        return Error(i, absl::StrFormat("the character U+%04X at offset %d is not allowed in XML",
                                        static_cast<uint32_t>(cp), i));
      }
      i += len;
    }
    return absl::OkStatus();
  }

  absl::Status CountNode(size_t at) {
    if (++nodes_ > options_.max_nodes()) {
      return Error(at, absl::StrCat("more than ", options_.max_nodes(),
                                    " XML nodes (elements, text, comments; the limit is 32 per "
                                    "frame of UrdfOptions::max_frames = ",
                                    options_.max_frames, ", plus 1024)"));
    }
    return absl::OkStatus();
  }

  absl::Status CountText() {
    if (in_text_) return absl::OkStatus();
    in_text_ = true;
    return CountNode(pos_);
  }

  // Skips to just after `terminator`, searching from `from`.
  absl::Status SkipPast(size_t from, absl::string_view terminator, absl::string_view what) {
    const size_t end = s_.find(terminator, from);
    if (end == absl::string_view::npos) {
      return Error(pos_, absl::StrCat(what, " is not closed with '", terminator, "'"));
    }
    pos_ = end + terminator.size();
    return absl::OkStatus();
  }

  absl::string_view Name(size_t at) const {
    if (at >= s_.size() || !IsNameStart(s_[at])) return {};
    size_t end = at + 1;
    while (end < s_.size() && IsNameChar(s_[end])) ++end;
    return s_.substr(at, end - at);
  }

  void SkipSpace() {
    while (pos_ < s_.size() && IsXmlSpace(s_[pos_])) ++pos_;
  }

  absl::Status Markup() {
    const absl::string_view rest = s_.substr(pos_);
    if (absl::StartsWith(rest, "<!--")) {
      if (absl::Status st = CountNode(pos_); !st.ok()) return st;
      return SkipPast(pos_ + 4, "-->", "a comment");
    }
    if (absl::StartsWith(rest, "<![CDATA[")) {
      if (open_.empty()) return Error(pos_, "a CDATA section outside the <robot> element");
      if (absl::Status st = CountNode(pos_); !st.ok()) return st;
      return SkipPast(pos_ + 9, "]]>", "a CDATA section");
    }
    if (absl::StartsWith(rest, "<!DOCTYPE")) return Doctype();
    if (absl::StartsWith(rest, "<!")) {
      return Error(pos_, absl::StrCat("unsupported markup ", Echo(rest.substr(0, 12)),
                                      " (only comments, CDATA sections and a DOCTYPE without an "
                                      "internal subset are allowed)"));
    }
    if (absl::StartsWith(rest, "<?")) {
      if (absl::Status st = CountNode(pos_); !st.ok()) return st;
      return SkipPast(pos_ + 2, "?>", "a processing instruction");
    }
    if (absl::StartsWith(rest, "</")) return EndTag();
    return StartTag();
  }

  // <!DOCTYPE name [SYSTEM "literal" | PUBLIC "literal" "literal"] >
  absl::Status Doctype() {
    const size_t start = pos_;
    if (seen_root_ || seen_doctype_) {
      return Error(start, "a DOCTYPE must come once, before the <robot> element");
    }
    seen_doctype_ = true;
    pos_ += 9;
    SkipSpace();
    const absl::string_view name = Name(pos_);
    if (name.empty()) return Error(start, "a DOCTYPE without a name");
    pos_ += name.size();
    SkipSpace();
    const absl::string_view rest = s_.substr(pos_);
    int literals = 0;
    if (absl::StartsWith(rest, "SYSTEM")) literals = 1;
    if (absl::StartsWith(rest, "PUBLIC")) literals = 2;
    if (literals > 0) pos_ += 6;
    for (int k = 0; k < literals; ++k) {
      SkipSpace();
      if (pos_ >= s_.size() || (s_[pos_] != '"' && s_[pos_] != '\'')) {
        return Error(start, "a DOCTYPE external id must be a quoted literal");
      }
      const size_t end = s_.find(s_[pos_], pos_ + 1);
      if (end == absl::string_view::npos) return Error(start, "a DOCTYPE literal is not closed");
      if (s_.substr(pos_, end - pos_).find_first_of("<>[]") != absl::string_view::npos) {
        return Error(start, "a DOCTYPE literal holds '<', '>', '[' or ']'");
      }
      pos_ = end + 1;
    }
    SkipSpace();
    if (pos_ < s_.size() && s_[pos_] == '[') {
      return Error(start, "DOCTYPE with an internal subset (entities) is not supported");
    }
    if (pos_ >= s_.size() || s_[pos_] != '>') {
      return Error(start,
                   "a DOCTYPE is not closed with '>' (expected <!DOCTYPE robot>, "
                   "optionally with a SYSTEM or PUBLIC id)");
    }
    ++pos_;
    return CountNode(start);
  }

  absl::Status StartTag() {
    const size_t start = pos_;
    const absl::string_view name = Name(pos_ + 1);
    if (name.empty()) {
      return Error(start, "'<' is not followed by an element name (write &lt; for a literal '<')");
    }
    pos_ += 1 + name.size();
    if (absl::Status st = CountNode(start); !st.ok()) return st;
    while (true) {
      SkipSpace();
      if (pos_ >= s_.size()) {
        return Error(start, absl::StrCat("the tag <", Tag(name), " is not closed"));
      }
      if (s_[pos_] == '>' || absl::StartsWith(s_.substr(pos_), "/>")) break;
      if (absl::Status st = Attribute(name); !st.ok()) return st;
    }
    const bool empty = s_[pos_] == '/';
    pos_ += empty ? 2 : 1;
    if (absl::Status st = PlaceElement(name, start); !st.ok()) return st;
    if (!empty) open_.push_back({name, start});
    return absl::OkStatus();
  }

  // At an attribute of the tag <`element`: name = "value", up to after the closing quote.
  absl::Status Attribute(absl::string_view element) {
    const absl::string_view attribute = Name(pos_);
    if (attribute.empty()) {
      return Error(pos_, absl::StrCat("unexpected ", Echo(s_.substr(pos_, 1)), " in the tag <",
                                      Tag(element), ">"));
    }
    if (++attributes_ > options_.max_attributes()) {
      return Error(pos_, absl::StrCat("more than ", options_.max_attributes(),
                                      " attributes (the limit is 2 per XML node, see "
                                      "UrdfOptions::max_attributes)"));
    }
    pos_ += attribute.size();
    SkipSpace();
    if (pos_ >= s_.size() || s_[pos_] != '=') {
      return Error(pos_, absl::StrCat("attribute ", Echo(attribute), " of <", Tag(element),
                                      "> has no value"));
    }
    ++pos_;
    SkipSpace();
    if (pos_ >= s_.size() || (s_[pos_] != '"' && s_[pos_] != '\'')) {
      return Error(pos_, absl::StrCat("the value of attribute ", Echo(attribute), " of <",
                                      Tag(element), "> must be quoted"));
    }
    const size_t end = s_.find(s_[pos_], pos_ + 1);
    if (end == absl::string_view::npos) {
      return Error(pos_, absl::StrCat("the value of attribute ", Echo(attribute), " of <",
                                      Tag(element), "> is not closed"));
    }
    // Names (name / link / joint attributes) reach the model and are refused beyond
    // kMaxNameBytes anyway; refusing them here, before TinyXML and urdfdom copy them, keeps a
    // 10 MB name from costing ten copies. (16 raw bytes per name byte covers any character
    // reference spelling.) Other values are capped at 64 KiB: mesh paths, numbers.
    const size_t value_bytes = end - pos_ - 1;
    const bool is_name = attribute == "name" || attribute == "link" || attribute == "joint";
    const size_t max_value = is_name ? 16 * kMaxNameBytes : size_t{64} << 10;
    if (value_bytes > max_value) {
      return Error(pos_, absl::StrCat("the value of attribute ", Echo(attribute), " of <",
                                      Tag(element), "> is ", value_bytes, " bytes, more than ",
                                      max_value, is_name ? " (a name is at most " : "",
                                      is_name ? absl::StrCat(kMaxNameBytes, " bytes)") : "", ": ",
                                      Echo(s_.substr(pos_ + 1, value_bytes))));
    }
    ++pos_;
    while (pos_ < end) {
      if (s_[pos_] == '<') {
        return Error(pos_, absl::StrCat("'<' in the value of attribute ", Echo(attribute), " of <",
                                        Tag(element), "> (write &lt;)"));
      }
      if (s_[pos_] == '&') {
        if (absl::Status st = Reference(end); !st.ok()) return st;
      } else {
        ++pos_;
      }
    }
    ++pos_;  // the closing quote
    return absl::OkStatus();
  }

  // Where element <`name`> (its tag at `start`) stands: one <robot> at the top, the <link> and
  // <joint> counts directly in it, the nesting depth.
  absl::Status PlaceElement(absl::string_view name, size_t start) {
    const int depth = static_cast<int>(open_.size());  // of this element's parent
    if (depth == 0) {
      if (seen_root_) {
        return Error(start, absl::StrCat("a second top-level element <", Tag(name),
                                         "> (the <robot> element is on line ", LineOf(root_pos_),
                                         "): a URDF document has exactly one <robot> element"));
      }
      if (name != "robot") {
        return Error(start,
                     absl::StrCat("the top-level element is <", Tag(name), ">, expected <robot>"));
      }
      seen_root_ = true;
      root_pos_ = start;
    } else if (depth == 1) {
      int* count = name == "link" ? &links_ : name == "joint" ? &joints_ : nullptr;
      if (count != nullptr && ++*count > options_.max_frames) {
        return Error(start, absl::StrCat("more than ", options_.max_frames, " <", name,
                                         "> elements (UrdfOptions::max_frames)"));
      }
    }
    if (depth + 1 > options_.max_depth) {
      return Error(start, absl::StrCat("elements nested deeper than ", options_.max_depth,
                                       " levels (UrdfOptions::max_depth)"));
    }
    return absl::OkStatus();
  }

  absl::Status EndTag() {
    const size_t start = pos_;
    const absl::string_view name = Name(pos_ + 2);
    pos_ += 2 + name.size();
    SkipSpace();
    if (name.empty() || pos_ >= s_.size() || s_[pos_] != '>') {
      return Error(start, "a closing tag must be </name>");
    }
    ++pos_;
    if (open_.empty()) {
      return Error(start, absl::StrCat("the closing tag </", Tag(name), "> has no open element"));
    }
    if (open_.back().name != name) {
      return Error(start,
                   absl::StrCat("the closing tag </", Tag(name), "> does not match <",
                                Tag(open_.back().name), "> on line ", LineOf(open_.back().pos)));
    }
    open_.pop_back();
    return absl::OkStatus();
  }

  // At '&', within [pos_, end): &name; with a predefined name, &#digits; or &#xhex; naming an
  // XML character.
  absl::Status Reference(size_t end) {
    const size_t start = pos_;
    const size_t semi = s_.find(';', pos_);
    // A reference is short: look no further than 16 bytes (keeps the scan linear).
    if (semi == absl::string_view::npos || semi >= end || semi - pos_ > 16) {
      return Error(start,
                   absl::StrCat("'&' does not start a reference (", Echo(s_.substr(start, 12)),
                                "; write &amp; for a literal '&')"));
    }
    const absl::string_view ref = s_.substr(pos_ + 1, semi - pos_ - 1);
    pos_ = semi + 1;
    if (!ref.empty() && ref[0] == '#') {
      const bool hex = ref.size() > 1 && ref[1] == 'x';
      const absl::string_view digits = ref.substr(hex ? 2 : 1);
      uint32_t value = 0;
      bool ok = !digits.empty();
      for (char c : digits) {
        int d = -1;
        if (c >= '0' && c <= '9') d = c - '0';
        if (hex && c >= 'a' && c <= 'f') d = c - 'a' + 10;
        if (hex && c >= 'A' && c <= 'F') d = c - 'A' + 10;
        if (d < 0) ok = false;
        if (!ok) break;
        value = value * (hex ? 16 : 10) + d;
        if (value > 0x10FFFF) value = 0x110000;  // saturate: out of range anyway
      }
      if (!ok) {
        return Error(start, absl::StrCat("malformed character reference ",
                                         Echo(s_.substr(start, semi + 1 - start))));
      }
      if (!IsXmlChar(value)) {
        return Error(start, absl::StrCat("the character reference ",
                                         Echo(s_.substr(start, semi + 1 - start)),
                                         " is not an XML character (NUL, controls, surrogates, "
                                         "U+FFFE / U+FFFF and values above U+10FFFF are not)"));
      }
      return absl::OkStatus();
    }
    if (ref == "amp" || ref == "lt" || ref == "gt" || ref == "quot" || ref == "apos") {
      return absl::OkStatus();
    }
    return Error(start, absl::StrCat("undefined entity ", Echo(s_.substr(start, semi + 1 - start)),
                                     " (only &amp; &lt; &gt; &quot; &apos; and character "
                                     "references are supported)"));
  }

  absl::string_view s_;
  const UrdfOptions& options_;
  size_t pos_ = 0;
  std::vector<Open> open_;
  bool in_text_ = false;
  bool seen_root_ = false;
  bool seen_doctype_ = false;
  size_t root_pos_ = 0;
  int nodes_ = 0;
  int attributes_ = 0;
  int links_ = 0;
  int joints_ = 0;
};

}  // namespace

absl::Status ScanUrdf(absl::string_view xml, const UrdfOptions& options) {
  return PreScanner(xml, options).Run();
}

}  // namespace kin::internal
