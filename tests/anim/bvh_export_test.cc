// SPDX-License-Identifier: Apache-2.0
// BVH export round trips: WriteBvh -> ParseBvh -> CompileSkeleton gives the same world poses
// (positions and rotations, 1e-9) for every same-named frame at every frame, for the CMU clip,
// the Panda URDF with random configurations (fixed seed), and synthetic skeletons with ball and
// free joints, rotated fixed frames and a root with several children; a second export of the
// re-imported clip equals the first (hierarchy text-wise, values numerically). Also the Euler
// unwrapping's closed form and the refusals.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "kinematics/bvh.h"
#include "kinematics/bvh_export.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/model.h"
#include "kinematics/motion.h"
#include "kinematics/urdf.h"
#include "kinematics/workspace.h"

namespace kin {
namespace {

using ::testing::HasSubstr;

std::string ModelsDir() {
  const char* dir = std::getenv("KIN_MODELS_DIR");
  return std::string(dir ? dir : KIN_DEFAULT_MODELS_DIR);
}

bool HaveModels() { return std::ifstream(ModelsDir() + "/bvh/cmu_131_01.bvh").good(); }

#define SKIP_WITHOUT_MODELS()                                                   \
  if (!HaveModels()) {                                                          \
    GTEST_SKIP() << "shared models folder absent (" << ModelsDir()              \
                 << "): set KIN_MODELS_DIR to run the BVH / URDF export tests"; \
  }

std::shared_ptr<const Model> Compile(const Skeleton& skeleton) {
  auto model = CompileSkeleton(skeleton);
  EXPECT_TRUE(model.ok()) << model.status();
  return model.ok() ? *model : nullptr;
}

FrameSpec Frame(const std::string& name, const std::string& parent, JointType type,
                const Eigen::Vector3d& position,
                const Eigen::Vector3d& axis = Eigen::Vector3d::UnitZ(),
                const Eigen::Quaterniond& orientation = Eigen::Quaterniond::Identity()) {
  FrameSpec f;
  f.name = name;
  f.parent = parent;
  f.type = type;
  f.position = position;
  f.axis = axis;
  f.orientation = orientation;
  return f;
}

Motion RandomMotion(const Model& model, int frames, uint64_t seed) {
  Rng rng(seed);
  Motion m;
  m.frame_time = 1.0 / 30;
  m.frames.resize(model.nq, frames);
  for (int k = 0; k < frames; ++k) m.frames.col(k) = RandomConfiguration(model, rng);
  return m;
}

std::vector<Pose> Fk(const Model& model, Workspace& ws, const Eigen::VectorXd& q) {
  EXPECT_TRUE(ForwardKinematics(model, ws, q).ok());
  return ws.world_T_frame;
}

struct Reimported {
  std::string text;
  std::shared_ptr<const Model> model;
  Motion motion;
};

Reimported Export(const Model& model, const Motion& motion, double scale = 1.0) {
  Reimported r;
  BvhExportOptions options;
  options.scale = scale;
  auto text = WriteBvh(model, motion, options);
  EXPECT_TRUE(text.ok()) << text.status();
  if (!text.ok()) return r;
  r.text = *text;
  BvhOptions import;
  import.scale = scale;
  auto clip = ParseBvh(r.text, import);
  EXPECT_TRUE(clip.ok()) << clip.status() << "\n" << r.text.substr(0, 3000);
  if (!clip.ok()) return r;
  r.model = Compile(clip->skeleton);
  r.motion.frame_time = clip->frame_time;
  r.motion.frames = clip->frames;
  return r;
}

// Every frame of `model` but the root that `reimported` has by name: the same world poses.
// Returns the number of frames compared.
// With `bones_only`, a BVH import's intermediate channel frames ("<joint>:<channel>") are left
// out: their poses depend on which of the two equivalent Euler triples a file holds, and the
// export picks the one nearest (0, 0, 0) at frame 0 (the CMU file holds the other one for some
// joints, e.g. LeftShoulder).
bool IsChannelFrame(const std::string& name) {
  return name.size() > 10 && name[name.size() - 10] == ':';
}
int ExpectSameFk(const Model& model, const Motion& motion, const Reimported& r,
                 bool bones_only = false, double tolerance = 1e-9) {
  if (r.model == nullptr) {
    ADD_FAILURE() << "no re-imported model";
    return 0;
  }
  EXPECT_EQ(r.motion.frame_count(), motion.frame_count());
  EXPECT_NEAR(r.motion.frame_time, motion.frame_time, 1e-15);
  std::vector<std::pair<int, int>> same;
  for (int f = 1; f < model.num_frames(); ++f) {
    if (bones_only && IsChannelFrame(model.frame_names[f])) continue;
    const auto it = r.model->frame_by_name.find(model.frame_names[f]);
    if (it != r.model->frame_by_name.end()) same.push_back({f, it->second});
  }
  Workspace ws(model);
  Workspace ws2(*r.model);
  double worst_p = 0, worst_r = 0;
  for (int k = 0; k < std::min(motion.frame_count(), r.motion.frame_count()); ++k) {
    const std::vector<Pose> a = Fk(model, ws, motion.frames.col(k));
    const std::vector<Pose> b = Fk(*r.model, ws2, r.motion.frames.col(k));
    for (const auto& [f, g] : same) {
      const double dp = (a[f].translation - b[g].translation).norm();
      const double dr = (a[f].rotation - b[g].rotation).norm();
      worst_p = std::max(worst_p, dp);
      worst_r = std::max(worst_r, dr);
      if (dp > tolerance || dr > tolerance) {
        ADD_FAILURE() << "frame " << k << " " << model.frame_names[f] << ": position off by " << dp
                      << ", rotation by " << dr;
        return static_cast<int>(same.size());
      }
    }
  }
  return static_cast<int>(same.size());
}

// A second export of the re-imported clip: the same hierarchy text and the same values.
void ExpectStableSecondExport(const Reimported& first) {
  ASSERT_NE(first.model, nullptr);
  auto second = WriteBvh(*first.model, first.motion);
  ASSERT_TRUE(second.ok()) << second.status();
  const size_t a = first.text.find("MOTION");
  const size_t b = second->find("MOTION");
  EXPECT_EQ(first.text.substr(0, a), second->substr(0, b));
  auto clip1 = ParseBvh(first.text);
  auto clip2 = ParseBvh(*second);
  ASSERT_TRUE(clip1.ok() && clip2.ok());
  ASSERT_EQ(clip1->frames.rows(), clip2->frames.rows());
  ASSERT_EQ(clip1->frames.cols(), clip2->frames.cols());
  EXPECT_LT((clip1->frames - clip2->frames).cwiseAbs().maxCoeff(), 1e-9);
}

// Frames of a BVH import other than the root and the channel frames.
int BoneCount(const Model& model) {
  int n = 0;
  for (int f = 1; f < model.num_frames(); ++f) n += IsChannelFrame(model.frame_names[f]) ? 0 : 1;
  return n;
}

TEST(WriteBvhTest, CmuClipRoundTrip) {
  SKIP_WITHOUT_MODELS();
  auto clip = LoadBvhFile(ModelsDir() + "/bvh/cmu_131_01.bvh");
  ASSERT_TRUE(clip.ok()) << clip.status();
  auto model = Compile(clip->skeleton);
  const Motion m{clip->frame_time, clip->frames};
  const Reimported r = Export(*model, m);
  // Every bone and End Site comes back with its name and pose.
  EXPECT_EQ(ExpectSameFk(*model, m, r, /*bones_only=*/true), BoneCount(*model));
  // The same joints and channel layout as the file.
  EXPECT_EQ(r.model->num_frames(), model->num_frames());
  EXPECT_EQ(r.motion.frames.rows(), m.frames.rows());
  ExpectStableSecondExport(r);
}

TEST(WriteBvhTest, CmuClipScaled) {
  SKIP_WITHOUT_MODELS();
  BvhOptions cm;
  cm.scale = 0.0254;  // inches -> metres
  auto clip = LoadBvhFile(ModelsDir() + "/bvh/cmu_131_01.bvh", cm);
  ASSERT_TRUE(clip.ok()) << clip.status();
  auto model = Compile(clip->skeleton);
  const Motion m{clip->frame_time, clip->frames.leftCols(50)};
  const Reimported r = Export(*model, m, 0.0254);
  EXPECT_EQ(ExpectSameFk(*model, m, r, /*bones_only=*/true), BoneCount(*model));
  // The file is in the original units again: the first OFFSET of LeftHip.
  EXPECT_THAT(r.text, HasSubstr("JOINT LeftHip"));
  EXPECT_THAT(r.text, HasSubstr("OFFSET 1.24777"));
}

TEST(WriteBvhTest, PandaUrdfRoundTrip) {
  SKIP_WITHOUT_MODELS();
  auto skeleton = LoadUrdfFile(ModelsDir() + "/urdf/panda.urdf");
  ASSERT_TRUE(skeleton.ok()) << skeleton.status();
  auto model = Compile(*skeleton);
  const Motion m = RandomMotion(*model, 25, 42);
  const Reimported r = Export(*model, m);
  // Every frame but the root keeps its name (leaf links are childless JOINTs).
  EXPECT_EQ(ExpectSameFk(*model, m, r), model->num_frames() - 1);
  ExpectStableSecondExport(r);
  // In centimetres.
  const Reimported cm = Export(*model, m, 0.01);
  EXPECT_EQ(ExpectSameFk(*model, m, cm), model->num_frames() - 1);
}

TEST(WriteBvhTest, OtherUrdfRobotsRoundTrip) {
  SKIP_WITHOUT_MODELS();
  for (const char* file : {"ur5.urdf", "iiwa14.urdf", "anymal_c.urdf", "talos_full_v2.urdf"}) {
    SCOPED_TRACE(file);
    auto skeleton = LoadUrdfFile(ModelsDir() + "/urdf/" + file);
    ASSERT_TRUE(skeleton.ok()) << skeleton.status();
    auto model = Compile(*skeleton);
    const Motion m = RandomMotion(*model, 8, 43);
    const Reimported r = Export(*model, m);
    EXPECT_GE(ExpectSameFk(*model, m, r), model->num_frames() - 1);
  }
}

// Ball and free joints, a rotated fixed frame with children (constant rotation channels), a
// prismatic joint under a rotation, a fixed leaf named like an End Site, and a root with two
// children (a ROOT "world_root" with no channels).
Skeleton SyntheticSkeleton() {
  Skeleton s;
  s.name = "synthetic";
  s.frames.push_back(Frame("world", "", JointType::kFixed, Eigen::Vector3d::Zero()));
  s.frames.push_back(Frame("pelvis", "world", JointType::kFree, Eigen::Vector3d(0, 1, 0),
                           Eigen::Vector3d::UnitZ(),
                           Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()))));
  s.frames.push_back(Frame("spine", "pelvis", JointType::kBall, Eigen::Vector3d(0, 0.2, 0.01)));
  s.frames.push_back(Frame(
      "mount", "spine", JointType::kFixed, Eigen::Vector3d(0.1, 0.3, 0), Eigen::Vector3d::UnitZ(),
      Eigen::Quaterniond(Eigen::AngleAxisd(2.0, Eigen::Vector3d(1, -2, 0.5).normalized()))));
  s.frames.push_back(Frame("arm", "mount", JointType::kRevolute, Eigen::Vector3d(0.2, 0, 0),
                           Eigen::Vector3d(0.3, 0.4, -0.5).normalized()));
  s.frames.push_back(Frame("slider", "arm", JointType::kPrismatic, Eigen::Vector3d(0.1, 0, 0.05),
                           Eigen::Vector3d(1, 1, 1).normalized(),
                           Eigen::Quaterniond(Eigen::AngleAxisd(-1.0, Eigen::Vector3d::UnitZ()))));
  s.frames.push_back(Frame("slider_End", "slider", JointType::kFixed, Eigen::Vector3d(0, 0, 0.1)));
  s.frames.push_back(Frame("wrist", "slider", JointType::kBall, Eigen::Vector3d(0.1, 0.1, 0)));
  s.frames.push_back(Frame("tool", "wrist", JointType::kFixed, Eigen::Vector3d(0, 0, 0.2),
                           Eigen::Vector3d::UnitZ(),
                           Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()))));
  s.frames.push_back(Frame("leg", "pelvis", JointType::kBall, Eigen::Vector3d(0.1, -0.1, 0)));
  s.frames.push_back(Frame("marker", "world", JointType::kFixed, Eigen::Vector3d(2, 0, 1),
                           Eigen::Vector3d::UnitZ(),
                           Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()))));
  s.frames.push_back(Frame("marker_child", "marker", JointType::kRevolute,
                           Eigen::Vector3d(0, 0.5, 0), Eigen::Vector3d::UnitX()));
  return s;
}

TEST(WriteBvhTest, SyntheticBallAndFreeJointsRoundTrip) {
  auto model = Compile(SyntheticSkeleton());
  Motion m = RandomMotion(*model, 30, 44);
  // Far free positions.
  for (int k = 0; k < 30; ++k) m.frames.col(k).segment<3>(0) *= 50.0;
  const Reimported r = Export(*model, m);
  EXPECT_THAT(r.text, HasSubstr("ROOT world_root"));
  EXPECT_THAT(r.text, HasSubstr("End Site"));
  EXPECT_EQ(ExpectSameFk(*model, m, r), model->num_frames() - 1);
  ExpectStableSecondExport(r);
}

TEST(WriteBvhTest, SingleRootChildAndChannelsOfEachKind) {
  Skeleton s = SyntheticSkeleton();
  s.frames.pop_back();
  s.frames.pop_back();  // no marker: pelvis is the ROOT
  auto model = Compile(s);
  const Motion m = RandomMotion(*model, 5, 45);
  const Reimported r = Export(*model, m);
  EXPECT_THAT(r.text, HasSubstr("ROOT pelvis"));
  EXPECT_THAT(r.text,
              HasSubstr("CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation"));
  // The rotated fixed frame "mount" has constant rotation channels; the slider (prismatic) 6.
  const size_t mount = r.text.find("JOINT mount");
  ASSERT_NE(mount, std::string::npos);
  EXPECT_NE(r.text.find("CHANNELS 3 Zrotation Yrotation Xrotation", mount), std::string::npos);
  const size_t slider = r.text.find("JOINT slider");
  ASSERT_NE(slider, std::string::npos);
  EXPECT_EQ(r.text.find("CHANNELS 6", slider), r.text.find("CHANNELS", slider));
  EXPECT_EQ(ExpectSameFk(*model, m, r), model->num_frames() - 1);
}

// A joint spinning through two whole turns: the exported angle is unwrapped, each value within
// 180 degrees of the previous, and equals the joint's angle itself.
TEST(WriteBvhTest, EulerAnglesAreUnwrapped) {
  Skeleton s;
  s.frames.push_back(Frame("world", "", JointType::kFixed, Eigen::Vector3d::Zero()));
  s.frames.push_back(Frame("base", "world", JointType::kFixed, Eigen::Vector3d(0, 0, 1)));
  s.frames.push_back(Frame("spin", "base", JointType::kRevolute, Eigen::Vector3d(1, 0, 0)));
  s.frames.push_back(Frame("spin_End", "spin", JointType::kFixed, Eigen::Vector3d(1, 0, 0)));
  auto model = Compile(s);
  Motion m;
  m.frame_time = 0.01;
  m.frames.resize(1, 60);
  for (int k = 0; k < 60; ++k) m.frames(0, k) = k * 4 * kPi / 59;  // 0 .. 720 degrees
  const Reimported r = Export(*model, m);
  EXPECT_EQ(ExpectSameFk(*model, m, r), model->num_frames() - 1);
  auto clip = ParseBvh(r.text);
  ASSERT_TRUE(clip.ok());
  const auto it = std::find(clip->channels.begin(), clip->channels.end(), "spin:Zrotation");
  ASSERT_NE(it, clip->channels.end());
  const int row = static_cast<int>(it - clip->channels.begin());
  for (int k = 0; k < 60; ++k) {
    EXPECT_NEAR(clip->frames(row, k), m.frames(0, k), 1e-12) << k;
    EXPECT_NEAR(clip->frames(row + 1, k), 0.0, 1e-12);
    EXPECT_NEAR(clip->frames(row + 2, k), 0.0, 1e-12);
  }
  // "base" is a fixed, unrotated frame with a child: CHANNELS 0.
  EXPECT_THAT(r.text, HasSubstr("ROOT base\n{\n\tOFFSET 0 0 1\n\tCHANNELS 0\n"));
}

TEST(WriteBvhTest, Refusals) {
  Skeleton s = SyntheticSkeleton();
  s.frames[4].name = "my arm";
  s.frames[5].parent = "my arm";
  auto model = Compile(s);
  const Motion m = RandomMotion(*model, 2, 46);
  const absl::Status st = WriteBvh(*model, m).status();
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(st.message(), HasSubstr("'my arm'"));

  Skeleton braces = SyntheticSkeleton();
  braces.frames[3].name = "mo{unt";
  braces.frames[4].parent = "mo{unt";
  auto braces_model = Compile(braces);
  EXPECT_THAT(WriteBvh(*braces_model, RandomMotion(*braces_model, 2, 47)).status().message(),
              HasSubstr("brace"));

  Skeleton world = SyntheticSkeleton();
  world.frames[0].name = "base";
  for (FrameSpec& f : world.frames) {
    if (f.parent == "world") f.parent = "base";
  }
  world.frames[2].name = "world";  // clashes with ParseBvh's root
  world.frames[3].parent = "world";
  auto world_model = Compile(world);
  const absl::Status clash = WriteBvh(*world_model, RandomMotion(*world_model, 2, 48)).status();
  EXPECT_EQ(clash.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(clash.message(), HasSubstr("twice"));

  auto good = Compile(SyntheticSkeleton());
  BvhExportOptions bad_scale;
  bad_scale.scale = 0;
  EXPECT_EQ(WriteBvh(*good, RandomMotion(*good, 2, 49), bad_scale).status().code(),
            absl::StatusCode::kInvalidArgument);
  BvhExportOptions bad_precision;
  bad_precision.precision = 18;
  EXPECT_EQ(WriteBvh(*good, RandomMotion(*good, 2, 49), bad_precision).status().code(),
            absl::StatusCode::kInvalidArgument);
  Motion bad_motion = RandomMotion(*good, 2, 50);
  bad_motion.frame_time = -1;
  EXPECT_THAT(WriteBvh(*good, bad_motion).status().message(), HasSubstr("frame_time = -1"));
}

}  // namespace
}  // namespace kin
