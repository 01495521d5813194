#include "kinematics/urdf.h"

#include <algorithm>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include "absl/container/flat_hash_map.h"
#include "absl/container/flat_hash_set.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "kinematics/text.h"

namespace kin {
namespace {

// urdfdom reports why a document is rejected only through console_bridge. While parsing, we
// capture its messages (instead of printing them) to put them in the returned status.
class CapturingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) messages.push_back(text);
  }
  std::vector<std::string> messages;
};

std::mutex& ParseMutex() {
  static std::mutex* mu = new std::mutex;
  return *mu;
}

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

bool IsNameChar(char c) {
  return IsNameStart(c) || (c >= '0' && c <= '9') || c == '-' || c == '.';
}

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
      return Error(open_.back().pos, absl::StrCat("element <", Tag(open_.back().name),
                                                  "> is not closed"));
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
                                        "document must be UTF-8)", b, i));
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
                                    "frame of UrdfOptions::max_frames = ", options_.max_frames,
                                    ", plus 1024)"));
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
      return Error(start, "a DOCTYPE is not closed with '>' (expected <!DOCTYPE robot>, "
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
      const absl::string_view attribute = Name(pos_);
      if (attribute.empty()) {
        return Error(pos_, absl::StrCat("unexpected ", Echo(s_.substr(pos_, 1)), " in the tag <",
                                        Tag(name), ">"));
      }
      if (++attributes_ > options_.max_attributes()) {
        return Error(pos_, absl::StrCat("more than ", options_.max_attributes(),
                                        " attributes (the limit is 2 per XML node, see "
                                        "UrdfOptions::max_attributes)"));
      }
      pos_ += attribute.size();
      SkipSpace();
      if (pos_ >= s_.size() || s_[pos_] != '=') {
        return Error(pos_, absl::StrCat("attribute ", Echo(attribute), " of <", Tag(name),
                                        "> has no value"));
      }
      ++pos_;
      SkipSpace();
      if (pos_ >= s_.size() || (s_[pos_] != '"' && s_[pos_] != '\'')) {
        return Error(pos_, absl::StrCat("the value of attribute ", Echo(attribute), " of <",
                                        Tag(name), "> must be quoted"));
      }
      const size_t end = s_.find(s_[pos_], pos_ + 1);
      if (end == absl::string_view::npos) {
        return Error(pos_, absl::StrCat("the value of attribute ", Echo(attribute), " of <",
                                        Tag(name), "> is not closed"));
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
                                        Tag(name), "> is ", value_bytes, " bytes, more than ",
                                        max_value, is_name ? " (a name is at most " : "",
                                        is_name ? absl::StrCat(kMaxNameBytes, " bytes)") : "",
                                        ": ", Echo(s_.substr(pos_ + 1, value_bytes))));
      }
      ++pos_;
      while (pos_ < end) {
        if (s_[pos_] == '<') {
          return Error(pos_, absl::StrCat("'<' in the value of attribute ", Echo(attribute),
                                          " of <", Tag(name), "> (write &lt;)"));
        }
        if (s_[pos_] == '&') {
          if (absl::Status st = Reference(end); !st.ok()) return st;
        } else {
          ++pos_;
        }
      }
      ++pos_;  // the closing quote
    }
    const bool empty = s_[pos_] == '/';
    pos_ += empty ? 2 : 1;
    const int depth = static_cast<int>(open_.size());  // of this element's parent
    if (depth == 0) {
      if (seen_root_) {
        return Error(start, absl::StrCat(
            "a second top-level element <", Tag(name), "> (the <robot> element is on line ",
            LineOf(root_pos_), "): a URDF document has exactly one <robot> element"));
      }
      if (name != "robot") {
        return Error(start, absl::StrCat("the top-level element is <", Tag(name),
                                         ">, expected <robot>"));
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
    if (!empty) open_.push_back({name, start});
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
      return Error(start, absl::StrCat("the closing tag </", Tag(name),
                                       "> has no open element"));
    }
    if (open_.back().name != name) {
      return Error(start, absl::StrCat("the closing tag </", Tag(name), "> does not match <",
                                       Tag(open_.back().name), "> on line ",
                                       LineOf(open_.back().pos)));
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
      return Error(start, absl::StrCat("'&' does not start a reference (",
                                       Echo(s_.substr(start, 12)),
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

Eigen::Vector3d ToEigen(const urdf::Vector3& v) { return Eigen::Vector3d(v.x, v.y, v.z); }

// CheckLinkTree
//
// urdfdom (3.0) accepts a link that is the child of two joints (the second parent silently
// wins), and links joined in a cycle make it keep its link objects alive through shared_ptrs
// after it rejects the document (a leak per request, found by fuzzing). So the joint graph is
// checked first, on the same TinyXML parse urdfdom itself uses: every link is the child of at
// most one joint and following parents from any link never comes back to it. Joints without a
// name, parent or child are left to urdfdom, which rejects them with its own message.
absl::Status CheckLinkTree(const std::string& xml) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error()) return absl::OkStatus();  // urdfdom reports the XML error
  const TiXmlElement* robot = doc.FirstChildElement("robot");
  if (robot == nullptr) return absl::OkStatus();
  struct Parent {
    std::string link;
    std::string joint;
  };
  absl::flat_hash_map<std::string, Parent> parent_of;  // child link -> its parent
  std::vector<std::string> children;                   // in document order
  for (const TiXmlElement* joint = robot->FirstChildElement("joint"); joint != nullptr;
       joint = joint->NextSiblingElement("joint")) {
    const char* name = joint->Attribute("name");
    const TiXmlElement* parent = joint->FirstChildElement("parent");
    const TiXmlElement* child = joint->FirstChildElement("child");
    const char* parent_link = parent != nullptr ? parent->Attribute("link") : nullptr;
    const char* child_link = child != nullptr ? child->Attribute("link") : nullptr;
    if (name == nullptr || parent_link == nullptr || child_link == nullptr) continue;
    const auto [it, inserted] = parent_of.try_emplace(child_link, Parent{parent_link, name});
    if (inserted) children.push_back(child_link);
    if (!inserted) {
      return absl::InvalidArgumentError(absl::StrCat(
          "urdf: link ", Echo(child_link), " is the child of two joints, ",
          Echo(it->second.joint), " and ", Echo(name),
          "; a URDF skeleton is a tree (one parent joint per link)"));
    }
  }
  absl::flat_hash_set<std::string> acyclic;  // links whose ancestry reaches a root
  for (const std::string& start : children) {
    std::vector<std::string> path = {start};
    absl::flat_hash_set<std::string> on_path = {start};
    while (true) {
      const auto up = parent_of.find(path.back());
      if (up == parent_of.end() || acyclic.contains(up->second.link)) break;
      if (!on_path.insert(up->second.link).second) {
        // The cycle parent -> child, starting from its first link in name order.
        std::vector<std::string> cycle(std::find(path.begin(), path.end(), up->second.link),
                                       path.end());
        std::reverse(cycle.begin(), cycle.end());
        std::rotate(cycle.begin(), std::min_element(cycle.begin(), cycle.end()), cycle.end());
        cycle.push_back(cycle.front());
        // At most 8 links of it, each echoed bounded.
        const size_t shown = std::min<size_t>(cycle.size(), 8);
        std::string text = absl::StrJoin(cycle.begin(), cycle.begin() + shown, " -> ",
                                         [](std::string* out, const std::string& link) {
                                           out->append(Echo(link, 32));
                                         });
        if (shown < cycle.size()) absl::StrAppend(&text, " -> ... (", cycle.size() - 1, " links)");
        return absl::InvalidArgumentError(absl::StrCat(
            "urdf: the links form a cycle (", text, "); a URDF skeleton is a tree"));
      }
      path.push_back(up->second.link);
    }
    acyclic.insert(path.begin(), path.end());
  }
  return absl::OkStatus();
}

// Bounded rendering of urdfdom's messages (they quote the document): the first one, cut.
std::string UrdfdomReasons(const std::vector<std::string>& messages) {
  if (messages.empty()) return "";
  std::string text = Echo(messages.front(), 160);
  if (messages.size() > 1) absl::StrAppend(&text, "; ", messages.size() - 1, " more");
  return absl::StrCat(" (", text, ")");
}

}  // namespace

absl::StatusOr<Skeleton> SkeletonFromUrdf(absl::string_view urdf_xml, const UrdfOptions& options) {
  if (absl::Status scan = PreScanner(urdf_xml, options).Run(); !scan.ok()) return scan;
  // TinyXML reads a document without a byte order mark or an encoding="UTF-8" declaration as
  // "legacy" text and then writes a character reference above U+00FF as one truncated byte
  // ("j&#x141;k" became "jAk", "&#x100;" a NUL that cut the name): names silently changed. The
  // scan has checked that the text is UTF-8, so say so with a byte order mark, which makes
  // TinyXML decode references as UTF-8 whatever the declaration says.
  constexpr absl::string_view kBom = "\xEF\xBB\xBF";
  const std::string xml =
      absl::StartsWith(urdf_xml, kBom) ? std::string(urdf_xml) : absl::StrCat(kBom, urdf_xml);
  if (absl::Status tree = CheckLinkTree(xml); !tree.ok()) return tree;
  urdf::ModelInterfaceSharedPtr urdf_model;
  CapturingHandler handler;
  {
    std::lock_guard<std::mutex> lock(ParseMutex());
    console_bridge::useOutputHandler(&handler);
    urdf_model = urdf::parseURDF(xml);
    console_bridge::restorePreviousOutputHandler();
  }
  if (!urdf_model) {
    return absl::InvalidArgumentError(
        absl::StrCat("urdf: not a valid URDF document", UrdfdomReasons(handler.messages)));
  }
  const urdf::LinkConstSharedPtr root = urdf_model->getRoot();
  if (!root) return absl::InvalidArgumentError("urdf: the document has no root link");
  if (absl::Status s = CheckName(urdf_model->getName(), "urdf: <robot> name"); !s.ok()) return s;

  Skeleton skeleton;
  skeleton.name = urdf_model->getName();
  FrameSpec root_frame;
  root_frame.name = root->name;
  if (absl::Status s = CheckName(root->name, "urdf: <link> name"); !s.ok()) return s;
  skeleton.frames.push_back(root_frame);

  // Breadth-first over the link tree, children in urdfdom's (joint-name) order.
  std::vector<urdf::LinkConstSharedPtr> queue = {root};
  for (size_t head = 0; head < queue.size(); ++head) {
    const urdf::LinkConstSharedPtr link = queue[head];
    for (const urdf::JointSharedPtr& joint : link->child_joints) {
      if (absl::Status s = CheckName(joint->name, "urdf: <joint> name"); !s.ok()) return s;
      if (absl::Status s = CheckName(joint->child_link_name, "urdf: <link> name"); !s.ok()) {
        return s;
      }
      FrameSpec f;
      f.name = joint->child_link_name;
      f.parent = link->name;
      f.joint_name = joint->name;
      const urdf::Pose& origin = joint->parent_to_joint_origin_transform;
      f.position = ToEigen(origin.position);
      f.orientation = Eigen::Quaterniond(origin.rotation.w, origin.rotation.x, origin.rotation.y,
                                         origin.rotation.z);
      f.axis = ToEigen(joint->axis);
      switch (joint->type) {
        case urdf::Joint::REVOLUTE:
          f.type = JointType::kRevolute;
          if (joint->limits) {
            f.lower = {joint->limits->lower};
            f.upper = {joint->limits->upper};
          }
          break;
        case urdf::Joint::CONTINUOUS:
          f.type = JointType::kRevolute;
          break;
        case urdf::Joint::PRISMATIC:
          f.type = JointType::kPrismatic;
          if (joint->limits) {
            f.lower = {joint->limits->lower};
            f.upper = {joint->limits->upper};
          }
          break;
        case urdf::Joint::FIXED:
          f.type = JointType::kFixed;
          break;
        case urdf::Joint::FLOATING:
          f.type = JointType::kFree;
          break;
        case urdf::Joint::PLANAR:
          return absl::InvalidArgumentError(absl::StrCat(
              "urdf: joint ", Echo(joint->name),
              " is planar, which this service cannot represent exactly (use two prismatic and "
              "one revolute joint instead)"));
        default:
          return absl::InvalidArgumentError(
              absl::StrCat("urdf: joint ", Echo(joint->name), " has an unknown type"));
      }
      if (f.type == JointType::kFixed || f.type == JointType::kFree) {
        f.axis = Eigen::Vector3d::UnitZ();  // URDF's axis is meaningless for these joints
      }
      if (joint->mimic && (f.type == JointType::kRevolute || f.type == JointType::kPrismatic)) {
        if (absl::Status s = CheckName(joint->mimic->joint_name,
                                       absl::StrCat("urdf: <joint> ", Echo(joint->name),
                                                    " <mimic> joint"));
            !s.ok()) {
          return s;
        }
        f.mimic = Mimic{joint->mimic->joint_name, joint->mimic->multiplier, joint->mimic->offset};
        // A mimic joint's own limits do not constrain anything: it has no DOF.
      }
      skeleton.frames.push_back(std::move(f));
      urdf::LinkConstSharedPtr child = urdf_model->getLink(joint->child_link_name);
      if (child) queue.push_back(child);
    }
  }
  // Every link must have been reached from the root (CheckLinkTree rules out the cycles that
  // could hide links from it): nothing the user sent is dropped.
  if (skeleton.frames.size() != urdf_model->links_.size()) {
    absl::flat_hash_set<absl::string_view> reached;
    for (const FrameSpec& f : skeleton.frames) reached.insert(f.name);
    std::vector<std::string> unreached;
    for (const auto& [name, link] : urdf_model->links_) {
      if (!reached.contains(name)) unreached.push_back(name);
    }
    std::sort(unreached.begin(), unreached.end());
    const size_t shown = std::min<size_t>(unreached.size(), 8);
    std::string text = absl::StrJoin(unreached.begin(), unreached.begin() + shown, ", ",
                                     [](std::string* out, const std::string& link) {
                                       out->append(Echo(link, 32));
                                     });
    if (shown < unreached.size()) {
      absl::StrAppend(&text, " and ", unreached.size() - shown, " more");
    }
    return absl::InvalidArgumentError(absl::StrCat(
        "urdf: links not connected to the root link ", Echo(root->name), ": ", text));
  }
  return skeleton;
}

absl::StatusOr<Skeleton> LoadUrdfFile(const std::string& path, const UrdfOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot read URDF file ", Echo(path, 200)));
  std::stringstream buffer;
  buffer << in.rdbuf();
  return SkeletonFromUrdf(buffer.str(), options);
}

}  // namespace kin
