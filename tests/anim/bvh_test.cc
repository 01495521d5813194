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

}  // namespace
}  // namespace kin
