#include "kinematics/bvh.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"

namespace kin {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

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
      return Error(t.line, absl::StrCat("expected HIERARCHY, got '", t.text, "'"));
    }
    if (!tok_.Next(&t) || t.text != "ROOT") {
      return Error(t.line, absl::StrCat("expected ROOT, got '", t.text, "'"));
    }
    FrameSpec world;
    world.name = "world";
    clip_.skeleton.frames.push_back(world);
    clip_.skeleton.name = "bvh";
    if (absl::Status s = ParseJoint("world", /*depth=*/0); !s.ok()) return s;
    if (!tok_.Next(&t) || t.text != "MOTION") {
      return Error(t.line, absl::StrCat("expected MOTION after the hierarchy, got '", t.text, "'"));
    }
    if (absl::Status s = ParseMotion(); !s.ok()) return s;
    return std::move(clip_);
  }

 private:
  absl::Status Expect(absl::string_view word) {
    Token t;
    if (!tok_.Next(&t) || t.text != word) {
      return Error(t.line, absl::StrCat("expected '", word, "', got '", t.text, "'"));
    }
    return absl::OkStatus();
  }

  absl::Status Number(double* value, absl::string_view what) {
    Token t;
    if (!tok_.Next(&t)) return Error(t.line, absl::StrCat("unexpected end of file, expected ", what));
    if (!absl::SimpleAtod(t.text, value) || !std::isfinite(*value)) {
      return Error(t.line, absl::StrCat(what, " '", t.text, "' is not a finite number"));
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

  // After ROOT / JOINT: name { OFFSET CHANNELS (JOINT | End Site)* }
  absl::Status ParseJoint(const std::string& parent, int depth) {
    if (depth > 256) return Error(tok_.line(), "hierarchy nested deeper than 256 joints");
    Token name;
    if (!tok_.Next(&name)) return Error(name.line, "unexpected end of file, expected a joint name");
    const std::string joint(name.text);
    if (joint == "{" || joint == "}") return Error(name.line, "missing joint name");
    if (++joints_ > options_.max_joints) {
      return Error(name.line, absl::StrCat("more than ", options_.max_joints, " joints"));
    }
    if (absl::Status s = Expect("{"); !s.ok()) return s;
    Eigen::Vector3d offset;
    if (absl::Status s = Offset(&offset); !s.ok()) return s;
    Token t;
    if (!tok_.Next(&t) || t.text != "CHANNELS") {
      return Error(t.line, absl::StrCat("expected CHANNELS for joint '", joint, "', got '", t.text, "'"));
    }
    double count_value;
    if (absl::Status s = Number(&count_value, "channel count"); !s.ok()) return s;
    const int count = static_cast<int>(count_value);
    if (count != count_value || count < 0 || count > 6) {
      return Error(t.line, absl::StrCat("joint '", joint, "' has ", count_value,
                                        " channels: expected an integer in [0, 6]"));
    }
    std::string last = parent;
    for (int c = 0; c < count; ++c) {
      Token ch;
      if (!tok_.Next(&ch)) return Error(ch.line, "unexpected end of file in CHANNELS");
      FrameSpec f;
      const std::string channel(ch.text);
      f.parent = last;
      f.name = c + 1 == count ? joint : absl::StrCat(joint, ":", channel);
      f.joint_name = absl::StrCat(joint, ":", channel);
      if (channel.size() != 9 || (channel[0] != 'X' && channel[0] != 'Y' && channel[0] != 'Z')) {
        return Error(ch.line, absl::StrCat("joint '", joint, "': unknown channel '", channel,
                                           "' (expected [XYZ]position or [XYZ]rotation)"));
      }
      const absl::string_view kind = absl::string_view(channel).substr(1);
      if (kind == "position") {
        f.type = JointType::kPrismatic;
        scales_.push_back(options_.scale);
      } else if (kind == "rotation") {
        f.type = JointType::kRevolute;
        scales_.push_back(kDegToRad);
      } else {
        return Error(ch.line, absl::StrCat("joint '", joint, "': unknown channel '", channel,
                                           "' (expected [XYZ]position or [XYZ]rotation)"));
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
    while (true) {
      if (!tok_.Next(&t)) return Error(t.line, absl::StrCat("unexpected end of file: joint '", joint, "' is not closed with '}'"));
      if (t.text == "}") return absl::OkStatus();
      if (t.text == "JOINT") {
        if (absl::Status s = ParseJoint(last, depth + 1); !s.ok()) return s;
      } else if (t.text == "End") {
        if (absl::Status s = Expect("Site"); !s.ok()) return s;
        if (absl::Status s = Expect("{"); !s.ok()) return s;
        FrameSpec f;
        f.name = absl::StrCat(joint, "_End");
        f.parent = last;
        if (absl::Status s = Offset(&f.position); !s.ok()) return s;
        if (absl::Status s = Expect("}"); !s.ok()) return s;
        clip_.skeleton.frames.push_back(std::move(f));
      } else {
        return Error(t.line, absl::StrCat("in joint '", joint, "': expected JOINT, End Site or '}', got '", t.text, "'"));
      }
    }
  }

  absl::Status ParseMotion() {
    Token t;
    if (!tok_.Next(&t) || t.text != "Frames:") {
      return Error(t.line, absl::StrCat("expected 'Frames:', got '", t.text, "'"));
    }
    double frames;
    if (absl::Status s = Number(&frames, "frame count"); !s.ok()) return s;
    if (frames != std::floor(frames) || frames < 0 || frames > options_.max_frames) {
      return Error(t.line, absl::StrCat("frame count ", frames, " must be an integer in [0, ",
                                        options_.max_frames, "]"));
    }
    if (absl::Status s = Expect("Frame"); !s.ok()) return s;
    if (absl::Status s = Expect("Time:"); !s.ok()) return s;
    double frame_time;
    if (absl::Status s = Number(&frame_time, "frame time"); !s.ok()) return s;
    if (!(frame_time > 0)) return Error(tok_.line(), absl::StrCat("frame time ", frame_time, " must be > 0"));
    const int n = static_cast<int>(frames);
    const int nq = static_cast<int>(scales_.size());
    clip_.frame_count = n;
    clip_.frame_time = frame_time;
    clip_.frames.resize(nq, n);
    for (int k = 0; k < n; ++k) {
      for (int c = 0; c < nq; ++c) {
        Token v;
        if (!tok_.Next(&v)) {
          return Error(v.line, absl::StrCat("file ends in frame ", k, " of ", n, ": expected ",
                                            nq, " values per frame"));
        }
        double value;
        if (!absl::SimpleAtod(v.text, &value) || !std::isfinite(value)) {
          return Error(v.line, absl::StrCat("frame ", k, " channel ", clip_.channels[c], ": '",
                                            v.text, "' is not a finite number"));
        }
        clip_.frames(c, k) = value * scales_[c];
      }
    }
    Token extra;
    if (tok_.Next(&extra)) {
      return Error(extra.line, absl::StrCat("unexpected '", extra.text, "' after the last of ", n,
                                            " frames (frame count and data disagree)"));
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
    return absl::InvalidArgumentError(absl::StrCat("bvh scale ", options.scale, " must be > 0"));
  }
  return Parser(text, options).Parse();
}

absl::StatusOr<BvhClip> LoadBvhFile(const std::string& path, const BvhOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot read BVH file '", path, "'"));
  std::stringstream buffer;
  buffer << in.rdbuf();
  return ParseBvh(buffer.str(), options);
}

}  // namespace kin
