// SPDX-License-Identifier: Apache-2.0
#include "kinematics/bvh.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "kinematics/file.h"
#include "kinematics/rotation.h"
#include "kinematics/text.h"

namespace kin {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
constexpr size_t kMaxDepth = 256;  // joints nested in one another below ROOT
// A joint name leaves room for the ":Xrotation" suffix within kMaxNameBytes.
constexpr size_t kMaxJointNameBytes = kMaxNameBytes - 10;

// One channel of a joint: axis 0 / 1 / 2 (X / Y / Z), position or rotation, its column in a
// MOTION line.
struct Channel {
  int axis = 0;
  bool position = false;
  int column = 0;
  std::string name;  // "Zrotation"
};

// How a joint's configuration rows are filled from its channels' columns: one row per channel
// (kChannels, in the order of its frames), a quaternion (kBall), position + quaternion (kFree).
struct JointRecord {
  enum Kind { kChannels, kBall, kFree } kind = kChannels;
  int first_row = 0;
  std::vector<Channel> channels;  // in frame order for kChannels, file order otherwise
};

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

  // Reads a joint's `count` channel names.
  absl::StatusOr<std::vector<Channel>> ReadChannels(const std::string& joint, int count) {
    std::vector<Channel> channels;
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
      channels.push_back({channel[0] - 'X', channel.substr(1) == "position",
                          static_cast<int>(columns_.size()), std::string(channel)});
      columns_.push_back(channels.back().position ? options_.scale : kDegToRad);
      column_names_.push_back(absl::StrCat(joint, ":", channel));
    }
    return channels;
  }

  // The frames of a joint's channels, chained below `parent`; the first carries `offset`.
  // Without channels, one fixed frame. Returns the last frame (the bone).
  std::string ChannelFrames(const std::string& joint, const std::string& parent,
                            const Eigen::Vector3d& offset, std::vector<Channel> channels) {
    if (options_.channel_order == BvhChannelOrder::kPositionsFirst) {
      std::stable_partition(channels.begin(), channels.end(),
                            [](const Channel& c) { return c.position; });
    }
    std::string last = parent;
    const size_t count = channels.size();
    JointRecord record{JointRecord::kChannels, static_cast<int>(clip_.channels.size()), {}};
    for (size_t c = 0; c < count; ++c) {
      const Channel& channel = channels[c];
      FrameSpec f;
      f.parent = last;
      f.name = c + 1 == count ? joint : absl::StrCat(joint, ":", channel.name);
      f.joint_name = absl::StrCat(joint, ":", channel.name);
      f.type = channel.position ? JointType::kPrismatic : JointType::kRevolute;
      f.axis = Eigen::Vector3d::Unit(channel.axis);
      if (c == 0) f.position = offset;
      clip_.channels.push_back(f.joint_name);
      last = f.name;
      clip_.skeleton.frames.push_back(std::move(f));
    }
    record.channels = std::move(channels);
    records_.push_back(std::move(record));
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

  // The joint as one frame: free when it has position channels, ball when it has rotation
  // channels only, fixed without channels.
  std::string BallFrame(const std::string& joint, const std::string& parent,
                        const Eigen::Vector3d& offset, std::vector<Channel> channels) {
    FrameSpec f;
    f.name = joint;
    f.parent = parent;
    f.position = offset;
    const bool any_position =
        std::any_of(channels.begin(), channels.end(), [](const Channel& c) { return c.position; });
    JointRecord record{JointRecord::kBall, static_cast<int>(clip_.channels.size()), {}};
    if (any_position) {
      f.type = JointType::kFree;
      for (const char* c : {"x", "y", "z"}) clip_.channels.push_back(absl::StrCat(joint, ":", c));
      record.kind = JointRecord::kFree;
    } else if (!channels.empty()) {
      f.type = JointType::kBall;
    }
    if (f.type != JointType::kFixed) {
      for (const char* c : {"qw", "qx", "qy", "qz"}) {
        clip_.channels.push_back(absl::StrCat(joint, ":", c));
      }
    }
    record.channels = std::move(channels);
    if (f.type != JointType::kFixed) records_.push_back(std::move(record));
    clip_.skeleton.frames.push_back(std::move(f));
    return joint;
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
    absl::StatusOr<std::vector<Channel>> channels = ReadChannels(joint, count);
    if (!channels.ok()) return channels.status();
    std::string last = options_.joints == BvhJoints::kBall
                           ? BallFrame(joint, parent, offset, *std::move(channels))
                           : ChannelFrames(joint, parent, offset, *std::move(channels));
    open->push_back({joint, std::move(last)});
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

  // The n x nq values of the MOTION section into raw_ (one row per column of a MOTION line),
  // scaled (positions) or in radians (rotations), each within kMaxCoordinate.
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
          return Error(v.line, absl::StrCat("frame ", k, " channel ", Echo(column_names_[c]), ": ",
                                            Echo(v.text), " is not a finite number"));
        }
        const double scaled = value * columns_[c];
        if (!(std::abs(scaled) <= kMaxCoordinate)) {  // FK stays finite (skeleton.h)
          return Error(v.line, absl::StrCat("frame ", k, " channel ", Echo(column_names_[c]), ": ",
                                            Echo(v.text), " (", FormatDouble(scaled),
                                            " after scaling) is beyond the bound of ",
                                            FormatDouble(kMaxCoordinate), " (kMaxCoordinate)"));
        }
        raw_(c, k) = scaled;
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
    const int nq = static_cast<int>(columns_.size());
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
    raw_.resize(nq, n);
    if (absl::Status s = ReadFrameValues(n, nq); !s.ok()) return s;
    Token extra;
    if (tok_.Next(&extra)) {
      return Error(extra.line, absl::StrCat("unexpected ", Echo(extra.text), " after the last of ",
                                            n, " frames (frame count and data disagree)"));
    }
    BuildConfigurations();
    return absl::OkStatus();
  }

  // raw_ (MOTION columns) into clip_.frames (configuration rows), per joint record.
  void BuildConfigurations() {
    const int n = static_cast<int>(raw_.cols());
    clip_.frames.resize(static_cast<Eigen::Index>(clip_.channels.size()), n);
    for (const JointRecord& record : records_) {
      if (record.kind == JointRecord::kChannels) {
        for (size_t c = 0; c < record.channels.size(); ++c) {
          clip_.frames.row(record.first_row + static_cast<int>(c)) =
              raw_.row(record.channels[c].column);
        }
        if (options_.unwrap_euler) UnwrapEuler(record);
        continue;
      }
      int row = record.first_row;
      for (int k = 0; k < n; ++k) {
        Eigen::Vector3d position = Eigen::Vector3d::Zero();
        Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
        for (const Channel& c : record.channels) {
          const double value = raw_(c.column, k);
          if (c.position) {
            position[c.axis] += value;
          } else {
            rotation = rotation *
                       Eigen::Quaterniond(Eigen::AngleAxisd(value, Eigen::Vector3d::Unit(c.axis)));
          }
        }
        rotation.normalize();
        // Sign-continuous across frames (q and -q are one rotation; interpolation and
        // velocities read the chain as given).
        if (k > 0) {
          const int iq = row + (record.kind == JointRecord::kFree ? 3 : 0);
          const Eigen::Quaterniond previous = LoadQuaternion(&clip_.frames(iq, k - 1));
          if (previous.dot(rotation) < 0) rotation.coeffs() = -rotation.coeffs();
        } else if (rotation.w() < 0) {
          rotation.coeffs() = -rotation.coeffs();
        }
        int iq = row;
        if (record.kind == JointRecord::kFree) {
          clip_.frames.col(k).segment<3>(row) = position;
          iq += 3;
        }
        StoreQuaternion(rotation, &clip_.frames(iq, k));
      }
    }
  }

  // A joint's rotation channels (consecutive rows from its first rotation), frame by frame:
  // each angle moved by a multiple of 2 pi, and for three distinct axes (a Tait-Bryan order)
  // possibly replaced by the other triple of the same rotation (a + pi, pi - b, c + pi), to be
  // nearest to the previous frame's triple. The rotation of every frame is unchanged.
  void UnwrapEuler(const JointRecord& record) {
    std::vector<int> rows;
    std::vector<int> axes;
    for (size_t c = 0; c < record.channels.size(); ++c) {
      if (!record.channels[c].position) {
        rows.push_back(record.first_row + static_cast<int>(c));
        axes.push_back(record.channels[c].axis);
      }
    }
    if (rows.empty()) return;
    // The equivalent triple needs the three rotations adjacent in the chain (no translation
    // between them: kFileOrder may interleave one).
    const bool tait_bryan = rows.size() == 3 && axes[0] != axes[1] && axes[1] != axes[2] &&
                            axes[0] != axes[2] && rows[1] == rows[0] + 1 && rows[2] == rows[1] + 1;
    const int n = static_cast<int>(clip_.frames.cols());
    const size_t m = rows.size();
    std::vector<double> previous(m), value(m), best(m), other(m);
    // Each candidate's angles moved by multiples of 2 pi next to `previous`; its distance.
    auto nearest = [&](std::vector<double>& candidate) {
      double distance = 0;
      for (size_t i = 0; i < m; ++i) {
        candidate[i] = previous[i] + WrapAngle(candidate[i] - previous[i]);
        distance += (candidate[i] - previous[i]) * (candidate[i] - previous[i]);
      }
      return distance;
    };
    for (int k = 0; k < n; ++k) {
      for (size_t i = 0; i < m; ++i) value[i] = clip_.frames(rows[i], k);
      if (k == 0) {
        previous = value;
        continue;
      }
      best = value;
      const double best_distance = nearest(best);
      if (tait_bryan) {
        other = {value[0] + kPi, kPi - value[1], value[2] + kPi};
        if (nearest(other) < best_distance) best = other;
      }
      for (size_t i = 0; i < m; ++i) {
        if (best[i] != value[i]) ++clip_.unwrapped_values;
        clip_.frames(rows[i], k) = best[i];
      }
      previous = best;
    }
  }

  Tokenizer tok_;
  BvhOptions options_;
  BvhClip clip_;
  std::vector<double> columns_;            // per MOTION column: its scale factor
  std::vector<std::string> column_names_;  // per MOTION column: "<joint>:<channel>"
  std::vector<JointRecord> records_;       // per joint with configuration values, in order
  Eigen::MatrixXd raw_;                    // MOTION values, one row per column
  int joints_ = 0;
};

}  // namespace

absl::StatusOr<BvhClip> ParseBvh(absl::string_view text, const BvhOptions& options) {
  if (!(options.scale > 0) || !std::isfinite(options.scale)) {
    return absl::InvalidArgumentError(
        absl::StrCat("bvh scale ", FormatDouble(options.scale), " must be > 0"));
  }
  absl::StatusOr<BvhClip> clip = Parser(text, options).Parse();
  if (!clip.ok() || options.limits.empty()) return clip;
  if (absl::Status s = ApplyJointLimits(options.limits, options.scale, &clip->skeleton); !s.ok()) {
    return s;
  }
  return clip;
}

absl::Status ApplyJointLimits(absl::string_view text, double length_scale, Skeleton* skeleton) {
  absl::flat_hash_map<std::string, size_t> joints;  // joint name -> frame index
  for (size_t i = 0; i < skeleton->frames.size(); ++i) {
    const FrameSpec& f = skeleton->frames[i];
    if (!f.parent.empty()) joints.emplace(f.joint_name.empty() ? f.name : f.joint_name, i);
  }
  absl::flat_hash_map<std::string, int> seen;  // joint name -> line
  int line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    const size_t hash = line.find('#');
    if (hash != absl::string_view::npos) line = line.substr(0, hash);
    std::vector<absl::string_view> words =
        absl::StrSplit(line, absl::ByAnyChar(" \t\r"), absl::SkipEmpty());
    if (words.empty()) continue;
    auto error = [&](absl::string_view what) {
      return absl::InvalidArgumentError(absl::StrCat("limits line ", line_number, ": ", what));
    };
    const std::string name(words[0]);
    const auto it = joints.find(name);
    if (it == joints.end()) {
      return error(absl::StrCat("joint ", Echo(name), " is not in the skeleton"));
    }
    FrameSpec& frame = skeleton->frames[it->second];
    const int nv = JointNv(frame.type);
    if (nv == 0) return error(absl::StrCat("joint ", Echo(name), " is fixed: it has no limits"));
    if (const auto [prev, inserted] = seen.emplace(name, line_number); !inserted) {
      return error(absl::StrCat("joint ", Echo(name), " was already given on line ", prev->second));
    }
    if (static_cast<int>(words.size()) != 1 + 2 * nv) {
      return error(absl::StrCat("joint ", Echo(name), " (", JointTypeName(frame.type), ") needs ",
                                2 * nv, " bounds (lower upper per degree of freedom), got ",
                                words.size() - 1));
    }
    std::vector<double> lower(nv), upper(nv);
    for (int d = 0; d < nv; ++d) {
      double bound[2];
      for (int side = 0; side < 2; ++side) {
        const absl::string_view word = words[1 + 2 * d + side];
        if (!absl::SimpleAtod(word, &bound[side]) || std::isnan(bound[side])) {
          return error(absl::StrCat("joint ", Echo(name), " bound ", 2 * d + side + 1, ": ",
                                    Echo(word), " is not a number"));
        }
      }
      if (bound[0] > bound[1]) {
        return error(absl::StrCat("joint ", Echo(name), " degree of freedom ", d + 1, ": lower ",
                                  FormatDouble(bound[0]), " > upper ", FormatDouble(bound[1])));
      }
      const bool length =
          frame.type == JointType::kPrismatic || (frame.type == JointType::kFree && d < 3);
      const double factor = length ? length_scale : kDegToRad;
      lower[d] = bound[0] * factor;
      upper[d] = bound[1] * factor;
    }
    frame.lower = std::move(lower);
    frame.upper = std::move(upper);
  }
  return absl::OkStatus();
}

absl::StatusOr<BvhClip> LoadBvhFile(const std::string& path, const BvhOptions& options) {
  absl::StatusOr<std::string> text = ReadFile(path);
  if (!text.ok()) return text.status();
  return ParseBvh(*text, options);
}

}  // namespace kin
