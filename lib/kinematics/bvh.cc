#include "kinematics/bvh.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "kinematics/file.h"
#include "kinematics/text.h"

namespace kin {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
constexpr size_t kMaxDepth = 256;  // joints nested in one another below ROOT
// A joint name leaves room for the ":Xrotation" suffix within kMaxNameBytes.
constexpr size_t kMaxJointNameBytes = kMaxNameBytes - 10;

struct Token {
  absl::string_view text;
  int line = 0;
};

// Splits on spaces, tabs, CR and LF (files mix CRLF and LF), remembering line numbers.
class Tokenizer {
 public:
  explicit Tokenizer(absl::string_view text) : text_(text) {}

  bool Next(Token* token) {
    while (pos_ < text_.size() && IsSpace(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= text_.size()) {
      // At the end of the file, point at the last line that had content.
      token->text = {};
      token->line = last_line_;
      return false;
    }
    const size_t start = pos_;
    while (pos_ < text_.size() && !IsSpace(text_[pos_])) ++pos_;
    token->text = text_.substr(start, pos_ - start);
    token->line = line_;
    last_line_ = line_;
    return true;
  }
  int line() const { return line_; }
  // Bytes not yet read.
  size_t remaining() const { return text_.size() - pos_; }

 private:
  static bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }
  absl::string_view text_;
  size_t pos_ = 0;
  int line_ = 1;
  int last_line_ = 1;
};

absl::Status Error(int line, absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat("bvh line ", line, ": ", what));
}

class Parser {
 public:
  Parser(absl::string_view text, const BvhOptions& options) : tok_(text), options_(options) {}

  absl::StatusOr<BvhClip> Parse() {
    Token t;
    if (!tok_.Next(&t) || t.text != "HIERARCHY") {
      return Error(t.line, absl::StrCat("expected HIERARCHY, got ", Echo(t.text)));
    }
    if (!tok_.Next(&t) || t.text != "ROOT") {
      return Error(t.line, absl::StrCat("expected ROOT, got ", Echo(t.text)));
    }
    FrameSpec world;
    world.name = "world";
    clip_.skeleton.frames.push_back(world);
    clip_.skeleton.name = "bvh";
    if (absl::Status s = ParseHierarchy(); !s.ok()) return s;
    if (!tok_.Next(&t) || t.text != "MOTION") {
      return Error(t.line, absl::StrCat("expected MOTION after the hierarchy, got ", Echo(t.text)));
    }
    if (absl::Status s = ParseMotion(); !s.ok()) return s;
    return std::move(clip_);
  }

 private:
  absl::Status Expect(absl::string_view word) {
    Token t;
    if (!tok_.Next(&t) || t.text != word) {
      return Error(t.line, absl::StrCat("expected '", word, "', got ", Echo(t.text)));
    }
    return absl::OkStatus();
  }

  absl::Status Number(double* value, absl::string_view what) {
    Token t;
    if (!tok_.Next(&t)) {
      return Error(t.line, absl::StrCat("unexpected end of file, expected ", what));
    }
    if (!absl::SimpleAtod(t.text, value) || !std::isfinite(*value)) {
      return Error(t.line, absl::StrCat(what, " ", Echo(t.text), " is not a finite number"));
    }
    return absl::OkStatus();
  }

  absl::Status Offset(Eigen::Vector3d* offset) {
    if (absl::Status s = Expect("OFFSET"); !s.ok()) return s;
    for (int k = 0; k < 3; ++k) {
      if (absl::Status s = Number(&(*offset)[k], "OFFSET value"); !s.ok()) return s;
    }
    *offset *= options_.scale;
    return absl::OkStatus();
  }

  // One joint of the hierarchy whose '}' has not been read yet.
  struct OpenJoint {
    std::string joint;  // the BVH joint's name
    std::string last;   // its last frame (the bone): children hang from it
  };

  // The frames of a joint's `count` channels (read from the file), chained below `parent`;
  // the first carries `offset`. Without channels, one fixed frame. Returns the last frame.
  absl::StatusOr<std::string> ChannelFrames(const std::string& joint, const std::string& parent,
                                            const Eigen::Vector3d& offset, int count) {
    std::string last = parent;
    for (int c = 0; c < count; ++c) {
      Token ch;
      if (!tok_.Next(&ch)) return Error(ch.line, "unexpected end of file in CHANNELS");
      const absl::string_view channel = ch.text;
      const bool known = channel.size() == 9 &&
                         (channel[0] == 'X' || channel[0] == 'Y' || channel[0] == 'Z') &&
                         (channel.substr(1) == "position" || channel.substr(1) == "rotation");
      if (!known) {
        return Error(ch.line,
                     absl::StrCat("joint ", Echo(joint), ": unknown channel ", Echo(channel),
                                  " (expected [XYZ]position or [XYZ]rotation)"));
      }
      FrameSpec f;
      f.parent = last;
      f.name = c + 1 == count ? joint : absl::StrCat(joint, ":", channel);
      f.joint_name = absl::StrCat(joint, ":", channel);
      if (channel.substr(1) == "position") {
        f.type = JointType::kPrismatic;
        scales_.push_back(options_.scale);
      } else {
        f.type = JointType::kRevolute;
        scales_.push_back(kDegToRad);
      }
      f.axis = channel[0] == 'X'   ? Eigen::Vector3d::UnitX()
               : channel[0] == 'Y' ? Eigen::Vector3d::UnitY()
                                   : Eigen::Vector3d::UnitZ();
      if (c == 0) f.position = offset;
      clip_.channels.push_back(f.joint_name);
      last = f.name;
      clip_.skeleton.frames.push_back(std::move(f));
    }
    if (count == 0) {
      FrameSpec f;
      f.name = joint;
      f.parent = parent;
      f.position = offset;
      clip_.skeleton.frames.push_back(f);
      last = joint;
    }
    return last;
  }

  // After ROOT / JOINT: name { OFFSET CHANNELS ... ; reads up to the channels and opens the
  // joint (its children and '}' are read by ParseHierarchy).
  absl::Status JointHeader(const std::string& parent, std::vector<OpenJoint>* open) {
    Token name;
    if (!tok_.Next(&name)) return Error(name.line, "unexpected end of file, expected a joint name");
    if (name.text == "{" || name.text == "}") return Error(name.line, "missing joint name");
    // Room for the ":Xrotation" suffix of the frames' joint names (kMaxNameBytes in all).
    if (absl::Status s = CheckName(name.text, "joint name", kMaxJointNameBytes); !s.ok()) {
      return Error(name.line, s.message());
    }
    const std::string joint(name.text);
    if (++joints_ > options_.max_joints) {
      return Error(name.line, absl::StrCat("more than ", options_.max_joints, " joints"));
    }
    if (absl::Status s = Expect("{"); !s.ok()) return s;
    Eigen::Vector3d offset;
    if (absl::Status s = Offset(&offset); !s.ok()) return s;
    Token t;
    if (!tok_.Next(&t) || t.text != "CHANNELS") {
      return Error(t.line, absl::StrCat("expected CHANNELS for joint ", Echo(joint), ", got ",
                                        Echo(t.text)));
    }
    double count_value;
    if (absl::Status s = Number(&count_value, "channel count"); !s.ok()) return s;
    const int count = static_cast<int>(std::clamp(count_value, -1.0, 7.0));
    if (count != count_value || count < 0 || count > 6) {
      return Error(t.line, absl::StrCat("joint ", Echo(joint), " has ", FormatDouble(count_value),
                                        " channels: expected an integer in [0, 6]"));
    }
    absl::StatusOr<std::string> last = ChannelFrames(joint, parent, offset, count);
    if (!last.ok()) return last.status();
    open->push_back({joint, *std::move(last)});
    return absl::OkStatus();
  }

  // After ROOT: the whole hierarchy, with an explicit stack of open joints (no recursion, so
  // the nesting limit protects nothing but the output size; any thread stack is fine).
  absl::Status ParseHierarchy() {
    std::vector<OpenJoint> open;
    if (absl::Status s = JointHeader("world", &open); !s.ok()) return s;
    while (!open.empty()) {
      Token t;
      if (!tok_.Next(&t)) {
        return Error(t.line, absl::StrCat("unexpected end of file: joint ", Echo(open.back().joint),
                                          " is not closed with '}'"));
      }
      if (t.text == "}") {
        open.pop_back();
      } else if (t.text == "JOINT") {
        if (open.size() > kMaxDepth) {
          return Error(t.line, absl::StrCat("hierarchy nested deeper than ", kMaxDepth, " joints"));
        }
        const std::string parent = open.back().last;  // JointHeader appends to `open`
        if (absl::Status s = JointHeader(parent, &open); !s.ok()) return s;
      } else if (t.text == "End") {
        if (absl::Status s = Expect("Site"); !s.ok()) return s;
        if (absl::Status s = Expect("{"); !s.ok()) return s;
        FrameSpec f;
        f.name = absl::StrCat(open.back().joint, "_End");
        f.parent = open.back().last;
        if (absl::Status s = Offset(&f.position); !s.ok()) return s;
        if (absl::Status s = Expect("}"); !s.ok()) return s;
        clip_.skeleton.frames.push_back(std::move(f));
      } else {
        return Error(t.line, absl::StrCat("in joint ", Echo(open.back().joint),
                                          ": expected JOINT, End Site or '}', got ", Echo(t.text)));
      }
    }
    return absl::OkStatus();
  }

  // The n x nq values of the MOTION section into clip_.frames, scaled, each within
  // kMaxCoordinate.
  absl::Status ReadFrameValues(int n, int nq) {
    for (int k = 0; k < n; ++k) {
      for (int c = 0; c < nq; ++c) {
        Token v;
        if (!tok_.Next(&v)) {
          return Error(v.line, absl::StrCat("file ends in frame ", k, " of ", n, ": expected ", nq,
                                            " values per frame"));
        }
        double value;
        if (!absl::SimpleAtod(v.text, &value) || !std::isfinite(value)) {
          return Error(v.line, absl::StrCat("frame ", k, " channel ", Echo(clip_.channels[c]), ": ",
                                            Echo(v.text), " is not a finite number"));
        }
        const double scaled = value * scales_[c];
        if (!(std::abs(scaled) <= kMaxCoordinate)) {  // FK stays finite (skeleton.h)
          return Error(v.line, absl::StrCat("frame ", k, " channel ", Echo(clip_.channels[c]), ": ",
                                            Echo(v.text), " (", FormatDouble(scaled),
                                            " after scaling) is beyond the bound of ",
                                            FormatDouble(kMaxCoordinate), " (kMaxCoordinate)"));
        }
        clip_.frames(c, k) = scaled;
      }
    }
    return absl::OkStatus();
  }

  absl::Status ParseMotion() {
    Token t;
    if (!tok_.Next(&t) || t.text != "Frames:") {
      return Error(t.line, absl::StrCat("expected 'Frames:', got ", Echo(t.text)));
    }
    double frames;
    if (absl::Status s = Number(&frames, "frame count"); !s.ok()) return s;
    if (frames != std::floor(frames) || frames < 0 || frames > options_.max_frames) {
      return Error(t.line, absl::StrCat("frame count ", FormatDouble(frames),
                                        " must be an integer in [0, ", options_.max_frames, "]"));
    }
    if (absl::Status s = Expect("Frame"); !s.ok()) return s;
    if (absl::Status s = Expect("Time:"); !s.ok()) return s;
    double frame_time;
    if (absl::Status s = Number(&frame_time, "frame time"); !s.ok()) return s;
    if (!(frame_time > 0)) {
      return Error(tok_.line(),
                   absl::StrCat("frame time ", FormatDouble(frame_time), " must be > 0"));
    }
    const int n = static_cast<int>(frames);
    const int nq = static_cast<int>(scales_.size());
    // Nothing is sized from the declared count before checking that the rest of the text can
    // hold that many values: each takes at least 2 bytes (a digit and a separator), so k values
    // need 2k - 1 bytes. The matrix is then at most 4 bytes per byte of input.
    const uint64_t declared = static_cast<uint64_t>(n) * static_cast<uint64_t>(nq);
    const uint64_t room = (static_cast<uint64_t>(tok_.remaining()) + 1) / 2;
    if (declared > room) {
      return Error(t.line, absl::StrCat("the header declares ", n, " frames x ", nq,
                                        " channels = ", declared, " values, but only ",
                                        tok_.remaining(), " bytes follow (at most ", room,
                                        " values: each needs a digit and a separator)"));
    }
    clip_.frame_count = n;
    clip_.frame_time = frame_time;
    clip_.frames.resize(nq, n);
    if (absl::Status s = ReadFrameValues(n, nq); !s.ok()) return s;
    Token extra;
    if (tok_.Next(&extra)) {
      return Error(extra.line, absl::StrCat("unexpected ", Echo(extra.text), " after the last of ",
                                            n, " frames (frame count and data disagree)"));
    }
    return absl::OkStatus();
  }

  Tokenizer tok_;
  BvhOptions options_;
  BvhClip clip_;
  std::vector<double> scales_;
  int joints_ = 0;
};

}  // namespace

absl::StatusOr<BvhClip> ParseBvh(absl::string_view text, const BvhOptions& options) {
  if (!(options.scale > 0) || !std::isfinite(options.scale)) {
    return absl::InvalidArgumentError(
        absl::StrCat("bvh scale ", FormatDouble(options.scale), " must be > 0"));
  }
  return Parser(text, options).Parse();
}

absl::StatusOr<BvhClip> LoadBvhFile(const std::string& path, const BvhOptions& options) {
  absl::StatusOr<std::string> text = ReadFile(path);
  if (!text.ok()) return text.status();
  return ParseBvh(*text, options);
}

}  // namespace kin
