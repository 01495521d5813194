// SPDX-License-Identifier: Apache-2.0
// BVH import: the CMU clip loads with the right counts; FK of its bone frames equals an
// independent per-channel computation written here (its own line parser and 4x4 matrices);
// malformed files give their line numbers.

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "kinematics/bvh.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/model.h"

namespace kin {
namespace {

using ::testing::HasSubstr;

std::string ClipPath() {
  const char* dir = std::getenv("KIN_MODELS_DIR");
  return std::string(dir ? dir : KIN_DEFAULT_MODELS_DIR) + "/bvh/cmu_131_01.bvh";
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The reference: a deliberately different reading of the file (whitespace-separated words,
// a stack of joints) and plain homogeneous matrices per channel.
struct RefJoint {
  std::string name;
  int parent = -1;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  std::vector<std::string> channels;
  int first_value = 0;
};

struct RefClip {
  std::vector<RefJoint> joints;
  std::vector<std::vector<double>> frames;
};

RefClip ReadReference(const std::string& text) {
  std::istringstream in(text);
  RefClip clip;
  std::vector<int> stack;
  std::string word;
  int values = 0;
  while (in >> word) {
    if (word == "ROOT" || word == "JOINT") {
      RefJoint j;
      in >> j.name;
      j.parent = stack.empty() ? -1 : stack.back();
      clip.joints.push_back(j);
      stack.push_back(static_cast<int>(clip.joints.size()) - 1);
      in >> word;  // {
      in >> word;  // OFFSET
      in >> clip.joints.back().offset.x() >> clip.joints.back().offset.y() >>
          clip.joints.back().offset.z();
      in >> word;  // CHANNELS
      int n;
      in >> n;
      clip.joints.back().first_value = values;
      for (int i = 0; i < n; ++i) {
        in >> word;
        clip.joints.back().channels.push_back(word);
      }
      values += n;
    } else if (word == "End") {
      for (int i = 0; i < 6; ++i) in >> word;  // Site { OFFSET x y z
      in >> word;                              // }
    } else if (word == "}") {
      stack.pop_back();
    } else if (word == "MOTION") {
      int frames;
      in >> word >> frames >> word >> word >> word;  // Frames: N Frame Time: t
      for (int f = 0; f < frames; ++f) {
        std::vector<double> row(values);
        for (int c = 0; c < values; ++c) in >> row[c];
        clip.frames.push_back(row);
      }
    }
  }
  return clip;
}

Eigen::Matrix4d ChannelMatrix(const std::string& channel, double value) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  const int axis = channel[0] - 'X';
  if (channel.substr(1) == "position") {
    m(axis, 3) = value;
    return m;
  }
  const double a = value * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
  const int i = (axis + 1) % 3, j = (axis + 2) % 3;
  m(i, i) = c;
  m(i, j) = -s;
  m(j, i) = s;
  m(j, j) = c;
  return m;
}

class BvhClipTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::ifstream(ClipPath()).good()) {
      GTEST_SKIP() << "shared models folder absent (" << ClipPath()
                   << "): set KIN_MODELS_DIR to run the BVH clip tests";
    }
    text_ = ReadFile(ClipPath());
  }
  std::string text_;
};

TEST_F(BvhClipTest, LoadsWithTheRightCounts) {
  auto clip = ParseBvh(text_);
  ASSERT_TRUE(clip.ok()) << clip.status();
  EXPECT_EQ(clip->frame_count, 994);
  EXPECT_NEAR(clip->frame_time, 1.0 / 120.0, 1e-6);
  EXPECT_EQ(clip->frames.cols(), 994);
  EXPECT_EQ(clip->channels.size(), 96u);
  auto model = CompileSkeleton(clip->skeleton);
  ASSERT_TRUE(model.ok()) << model.status();
  EXPECT_EQ((*model)->nq, 96);
  // 31 joints with channels: count distinct "<joint>:" prefixes.
  std::map<std::string, int> joints;
  for (const std::string& c : clip->channels) joints[c.substr(0, c.find(':'))]++;
  EXPECT_EQ(joints.size(), 31u);
  EXPECT_EQ(joints["Hips"], 6);
  // 7 End Sites.
  int ends = 0;
  for (const auto& f : clip->skeleton.frames)
    ends += f.name.size() > 4 && f.name.substr(f.name.size() - 4) == "_End";
  EXPECT_EQ(ends, 7);
}

TEST_F(BvhClipTest, ForwardKinematicsMatchesPerChannelMatrices) {
  auto clip = ParseBvh(text_);
  ASSERT_TRUE(clip.ok()) << clip.status();
  auto model = CompileSkeleton(clip->skeleton);
  ASSERT_TRUE(model.ok()) << model.status();
  Workspace ws(**model);
  const RefClip ref = ReadReference(text_);
  ASSERT_EQ(ref.joints.size(), 31u);
  ASSERT_EQ(ref.frames.size(), 994u);
  for (int frame : {0, 1, 137, 500, 993}) {
    ASSERT_TRUE(ForwardKinematics(**model, ws, clip->frames.col(frame)).ok());
    std::vector<Eigen::Matrix4d> world(ref.joints.size());
    for (size_t j = 0; j < ref.joints.size(); ++j) {
      const RefJoint& joint = ref.joints[j];
      Eigen::Matrix4d local = Eigen::Matrix4d::Identity();
      local.block<3, 1>(0, 3) = joint.offset;
      for (size_t c = 0; c < joint.channels.size(); ++c) {
        local = local * ChannelMatrix(joint.channels[c], ref.frames[frame][joint.first_value + c]);
      }
      world[j] = joint.parent < 0 ? local : Eigen::Matrix4d(world[joint.parent] * local);
      const FrameIndex f = *(*model)->FindFrame(joint.name);
      const Pose& ours = ws.world_T_frame[f.value];
      EXPECT_LT((ours.translation - world[j].block<3, 1>(0, 3)).norm(), 1e-9)
          << joint.name << " frame " << frame;
      EXPECT_LT((ours.rotation - world[j].block<3, 3>(0, 0)).norm(), 1e-12)
          << joint.name << " frame " << frame;
    }
  }
}

struct Malformed {
  const char* what;
  const char* text;
  int line;
  const char* message;
};

class BvhMalformedTest : public ::testing::TestWithParam<Malformed> {};

TEST_P(BvhMalformedTest, GivesItsLineNumber) {
  const Malformed& m = GetParam();
  auto clip = ParseBvh(m.text);
  ASSERT_FALSE(clip.ok()) << m.what;
  EXPECT_EQ(clip.status().code(), absl::StatusCode::kInvalidArgument) << m.what;
  EXPECT_THAT(std::string(clip.status().message()),
              HasSubstr("bvh line " + std::to_string(m.line) + ":"))
      << m.what << ": " << clip.status();
  EXPECT_THAT(std::string(clip.status().message()), HasSubstr(m.message)) << m.what;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BvhMalformedTest,
    ::testing::Values(
        Malformed{"no header", "ROOT A\n", 1, "expected HIERARCHY"},
        Malformed{"bad channel", "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Wrotation\n}\n", 5,
                  "Wrotation"},
        Malformed{"too many channels", "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 7\n", 5,
                  "[0, 6]"},
        Malformed{"bad offset", "HIERARCHY\nROOT A\n{\r\nOFFSET 0 x 0\r\n", 4, "OFFSET value 'x'"},
        Malformed{"unclosed joint", "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 0\n", 5,
                  "not closed"},
        Malformed{"unknown keyword", "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 0\nBONE B\n}\n",
                  6, "got 'BONE'"},
        Malformed{"missing motion", "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 0\n}\n\nFRAMES\n",
                  8, "expected MOTION"},
        Malformed{"bad value",
                  "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Yrotation "
                  "Xrotation\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n1 2 3\n4 nan 6\n",
                  11, "frame 1"},
        Malformed{"too few values",
                  "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Yrotation "
                  "Xrotation\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n1 2 3\n4 5\n",
                  11, "file ends in frame 1"},
        Malformed{"too many values",
                  "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Yrotation "
                  "Xrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n1 2 3\n4\n",
                  11, "frame count and data disagree"},
        Malformed{"declared frames beyond the data",
                  "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 2 Xrotation "
                  "Yrotation\n}\nMOTION\nFrames: 1000000\nFrame Time: 0.1\n1 2 3 4 5 6 7 8 9 10\n",
                  8, "declares 1000000 frames x 2 channels = 2000000 values"},
        Malformed{"joint name not UTF-8", "HIERARCHY\nROOT A\xFF\n{\n", 2,
                  "joint name: byte 1 is not valid UTF-8"},
        Malformed{"joint name with a control",
                  "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 0\n JOINT B\x7F\n", 6, "U+007F"},
        Malformed{"value beyond the coordinate bound",
                  "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 1 Xposition\n}\nMOTION\nFrames: "
                  "1\nFrame Time: 0.1\n1e300\n",
                  10, "beyond the bound"},
        Malformed{"zero frame time",
                  "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 0\n}\nMOTION\nFrames: 1\nFrame "
                  "Time: 0\n",
                  9, "must be > 0"}));

TEST(BvhTest, ChannelOrderIsReproduced) {
  // X then Z rotation on the root (unusual order): local = Rx(90) Rz(90).
  const std::string text =
      std::string("HIERARCHY\nROOT A\n{\n OFFSET 1 2 3\n CHANNELS 2 Xrotation Zrotation\n") +
      " End Site\n {\n  OFFSET 1 0 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.5\n90 90\n";
  auto clip = ParseBvh(text);
  ASSERT_TRUE(clip.ok()) << clip.status();
  auto model = CompileSkeleton(clip->skeleton);
  ASSERT_TRUE(model.ok()) << model.status();
  Workspace ws(**model);
  ASSERT_TRUE(ForwardKinematics(**model, ws, clip->frames.col(0)).ok());
  // Rx(90) Rz(90) maps x to Rx(90) y = z.
  const Pose& end = ws.world_T_frame[(*model)->FindFrame("A_End")->value];
  EXPECT_LT((end.translation - Eigen::Vector3d(1, 2, 4)).norm(), 1e-12);
}

// Issue 11: a huge token is echoed bounded, with its length.
TEST(BvhTest, MessagesEchoBoundedPrefixes) {
  const std::string huge(1 << 20, 'z');
  auto clip = ParseBvh("HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 1 " + huge + "\n");
  ASSERT_FALSE(clip.ok());
  EXPECT_EQ(clip.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_LT(clip.status().message().size(), 300u) << clip.status();
  EXPECT_THAT(std::string(clip.status().message()), HasSubstr("(1048576 bytes)"));
}

// The reference's world transform of every joint at `frame` (per-channel matrices, file
// order, the translation channels first as BVH readers apply them).
std::vector<Eigen::Matrix4d> ReferenceWorld(const RefClip& ref, int frame, bool positions_first) {
  std::vector<Eigen::Matrix4d> world(ref.joints.size());
  for (size_t j = 0; j < ref.joints.size(); ++j) {
    const RefJoint& joint = ref.joints[j];
    Eigen::Matrix4d local = Eigen::Matrix4d::Identity();
    local.block<3, 1>(0, 3) = joint.offset;
    for (int pass = 0; pass < 2; ++pass) {
      for (size_t c = 0; c < joint.channels.size(); ++c) {
        const bool position = joint.channels[c].substr(1) == "position";
        if (positions_first && position != (pass == 0)) continue;
        if (!positions_first && pass == 1) continue;
        local = local * ChannelMatrix(joint.channels[c], ref.frames[frame][joint.first_value + c]);
      }
    }
    world[j] = joint.parent < 0 ? local : Eigen::Matrix4d(world[joint.parent] * local);
  }
  return world;
}

// Issue 18: each BVH joint one ball joint (the root free): the same bone poses as the
// reference's per-channel matrices, on every 7th frame of the clip.
TEST_F(BvhClipTest, BallJointImportMatchesPerChannelMatrices) {
  BvhOptions options;
  options.joints = BvhJoints::kBall;
  auto clip = ParseBvh(text_, options);
  ASSERT_TRUE(clip.ok()) << clip.status();
  auto model = CompileSkeleton(clip->skeleton);
  ASSERT_TRUE(model.ok()) << model.status();
  // 30 ball joints (4 values) and the free root (7).
  EXPECT_EQ((*model)->nq, 30 * 4 + 7);
  EXPECT_EQ((*model)->nv, 30 * 3 + 6);
  EXPECT_EQ(clip->channels.size(), 127u);
  EXPECT_EQ(clip->channels[0], "Hips:x");
  EXPECT_EQ(clip->channels[3], "Hips:qw");
  Workspace ws(**model);
  const RefClip ref = ReadReference(text_);
  double worst_t = 0, worst_r = 0;
  for (int frame = 0; frame < clip->frame_count; frame += 7) {
    ASSERT_TRUE(ForwardKinematics(**model, ws, clip->frames.col(frame)).ok());
    const std::vector<Eigen::Matrix4d> world = ReferenceWorld(ref, frame, true);
    for (size_t j = 0; j < ref.joints.size(); ++j) {
      const Pose& ours = ws.world_T_frame[(*model)->FindFrame(ref.joints[j].name)->value];
      worst_t = std::max(worst_t, (ours.translation - world[j].block<3, 1>(0, 3)).norm());
      worst_r = std::max(worst_r, (ours.rotation - world[j].block<3, 3>(0, 0)).norm());
    }
    // Sign-continuous quaternions: consecutive frames of a joint have a positive dot product.
    if (frame > 0) {
      for (int iq = 3; iq < (*model)->nq; iq += 4) {
        EXPECT_GE(
            clip->frames.col(frame).segment<4>(iq).dot(clip->frames.col(frame - 1).segment<4>(iq)),
            0.0)
            << clip->channels[iq] << " frame " << frame;
      }
    }
  }
  EXPECT_LT(worst_t, 1e-9);
  EXPECT_LT(worst_r, 1e-12);
}

// Issue 18: the clip holds single-frame flips between equivalent Euler triples (339 degrees);
// unwrapping removes them: no angle moves more than 180 degrees between frames, fewer move more
// than 90 (what is left is the data's own fast motion near gimbal lock: the thumbs), and every
// bone's and end site's pose is unchanged (the frames between a joint's channels may differ:
// they carry one angle of a triple).
TEST_F(BvhClipTest, EulerUnwrappingRemovesFlipsAndKeepsEveryPose) {
  BvhOptions raw_options;
  raw_options.unwrap_euler = false;
  auto raw = ParseBvh(text_, raw_options);
  auto unwrapped = ParseBvh(text_);
  ASSERT_TRUE(raw.ok() && unwrapped.ok());
  EXPECT_EQ(raw->unwrapped_values, 0);
  EXPECT_GT(unwrapped->unwrapped_values, 0);
  // The largest step between consecutive frames over every rotation channel (degrees), and
  // how many steps exceed 90 degrees.
  auto steps = [](const BvhClip& clip) {
    std::pair<double, int> out{0.0, 0};
    for (size_t r = 0; r < clip.channels.size(); ++r) {
      if (clip.channels[r].find("rotation") == std::string::npos) continue;
      for (int k = 1; k < clip.frame_count; ++k) {
        const double step = std::abs(clip.frames(r, k) - clip.frames(r, k - 1)) * 180 / M_PI;
        out.first = std::max(out.first, step);
        out.second += step > 90;
      }
    }
    return out;
  };
  const auto [raw_largest, raw_fast] = steps(*raw);
  const auto [largest, fast] = steps(*unwrapped);
  EXPECT_GT(raw_largest, 300.0) << "the clip was expected to hold flips";
  EXPECT_LE(largest, 180.0 + 1e-9);
  EXPECT_LT(fast, raw_fast);
  auto model = CompileSkeleton(unwrapped->skeleton);
  ASSERT_TRUE(model.ok());
  Workspace a(**model), b(**model);
  double worst = 0;
  for (int k = 0; k < unwrapped->frame_count; ++k) {
    ASSERT_TRUE(ForwardKinematics(**model, a, raw->frames.col(k)).ok());
    ASSERT_TRUE(ForwardKinematics(**model, b, unwrapped->frames.col(k)).ok());
    for (int f = 0; f < (*model)->num_frames(); ++f) {
      if ((*model)->frame_names[f].find(':') != std::string::npos) continue;
      worst =
          std::max(worst, (a.world_T_frame[f].translation - b.world_T_frame[f].translation).norm());
      worst = std::max(worst, (a.world_T_frame[f].rotation - b.world_T_frame[f].rotation).norm());
    }
  }
  EXPECT_LT(worst, 1e-9);
}

// Issue 18: position channels listed after rotations are the joint's translation (common BVH
// readers), unless kFileOrder asks for the chain in file order.
TEST(BvhTest, PositionChannelsAreTheTranslationWhereverListed) {
  const std::string text =
      "HIERARCHY\nROOT A\n{\n OFFSET 1 0 0\n CHANNELS 4 Zrotation Xposition Yposition "
      "Zposition\n End Site\n {\n  OFFSET 1 0 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.5\n"
      "90 2 3 4\n";
  for (BvhChannelOrder order : {BvhChannelOrder::kPositionsFirst, BvhChannelOrder::kFileOrder}) {
    BvhOptions options;
    options.channel_order = order;
    auto clip = ParseBvh(text, options);
    ASSERT_TRUE(clip.ok()) << clip.status();
    auto model = CompileSkeleton(clip->skeleton);
    ASSERT_TRUE(model.ok()) << model.status();
    Workspace ws(**model);
    ASSERT_TRUE(ForwardKinematics(**model, ws, clip->frames.col(0)).ok());
    const Pose& bone = ws.world_T_frame[(*model)->FindFrame("A")->value];
    if (order == BvhChannelOrder::kPositionsFirst) {
      EXPECT_EQ(clip->channels[0], "A:Xposition");
      EXPECT_LT((bone.translation - Eigen::Vector3d(3, 3, 4)).norm(), 1e-12);
    } else {
      EXPECT_EQ(clip->channels[0], "A:Zrotation");
      // Rz(90) turns the (2, 3, 4) translation into (-3, 2, 4).
      EXPECT_LT((bone.translation - Eigen::Vector3d(-2, 2, 4)).norm(), 1e-12);
    }
    // The same rotation either way: the end site 1 along the rotated x.
    const Pose& end = ws.world_T_frame[(*model)->FindFrame("A_End")->value];
    EXPECT_LT((end.translation - bone.translation - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);
  }
}

// Issue 18: a limits file sets ball boxes (degrees) and scalar limits; its errors name the line.
TEST(BvhTest, LimitsFileAppliesAndNamesItsErrors) {
  const std::string text =
      "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation "
      "Yrotation Xrotation\n JOINT B\n {\n  OFFSET 0 10 0\n  CHANNELS 3 Zrotation Yrotation "
      "Xrotation\n  End Site\n  {\n   OFFSET 0 10 0\n  }\n }\n}\nMOTION\nFrames: 1\nFrame Time: "
      "0.5\n0 0 0 0 0 0 0 0 0\n";
  BvhOptions options;
  options.joints = BvhJoints::kBall;
  options.scale = 0.01;
  options.limits =
      "# elbow\nB  -5 5  -150 0  -5 5   # bends about y\n\nA -100 100 -inf inf 0 200 "
      "-180 180 -180 180 -180 180\n";
  auto clip = ParseBvh(text, options);
  ASSERT_TRUE(clip.ok()) << clip.status();
  const FrameSpec& b = clip->skeleton.frames.back().name == "B_End"
                           ? clip->skeleton.frames[clip->skeleton.frames.size() - 2]
                           : clip->skeleton.frames.back();
  ASSERT_EQ(b.name, "B");
  ASSERT_EQ(b.lower.size(), 3u);
  EXPECT_NEAR(b.lower[1], -150 * M_PI / 180, 1e-15);
  EXPECT_NEAR(b.upper[0], 5 * M_PI / 180, 1e-15);
  const FrameSpec& a = clip->skeleton.frames[1];
  ASSERT_EQ(a.name, "A");
  ASSERT_EQ(a.lower.size(), 6u);
  EXPECT_NEAR(a.lower[0], -1.0, 1e-15);  // -100 file units * 0.01
  EXPECT_TRUE(std::isinf(a.upper[1]));
  EXPECT_NEAR(a.upper[2], 2.0, 1e-15);
  EXPECT_TRUE(CompileSkeleton(clip->skeleton).ok());

  const std::pair<const char*, const char*> bad[] = {
      {"C 0 1 0 1 0 1\n", "limits line 1: joint 'C' is not in the skeleton"},
      {"\nB 0 1\n", "limits line 2: joint 'B' (ball) needs 6 bounds"},
      {"B 0 1 0 x 0 1\n", "bound 4: 'x' is not a number"},
      {"B 0 1 2 1 0 1\n", "degree of freedom 2: lower 2 > upper 1"},
      {"B 0 1 0 1 0 1\nB 0 1 0 1 0 1\n", "limits line 2: joint 'B' was already given on line 1"},
      {"B_End 0 1\n", "joint 'B_End' is fixed: it has no limits"},
  };
  for (const auto& [limits, message] : bad) {
    options.limits = limits;
    auto refused = ParseBvh(text, options);
    ASSERT_FALSE(refused.ok()) << limits;
    EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(refused.status().message()), HasSubstr(message)) << limits;
  }
}

}  // namespace
}  // namespace kin
