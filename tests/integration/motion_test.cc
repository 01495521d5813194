// SPDX-License-Identifier: Apache-2.0
// File: tests/integration/motion_test.cc
//
// Integration tests of the motion tools (issue 18): BVH import options, EditMotion,
// DetectContacts, SolveMotion, RetargetMotion and ExportBvh on the real kinematics-server over
// loopback, through the client library and the CLI. Answers are checked against the in-process
// library on the same inputs and against forward kinematics computed here (goals met, feet
// planted, an exported clip replaying the same poses); bad requests for their exact codes.

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "kinematics/bvh.h"
#include "kinematics/client.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/model.h"
#include "kinematics/motion.h"
#include "kinematics/motion_ik.h"
#include "kinematics/urdf.h"
#include "kinematics/workspace.h"
#include "tests/support/files.h"
#include "tests/support/server_process.h"

namespace kin {
namespace {

namespace v1 = ::kinematics::v1;
using client::KinematicsClient;
using testing::ServerProcess;

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The repository's own synthetic walk (centimetres): always present.
std::string WalkText() { return Slurp(std::string(KIN_SAMPLES_DIR) + "/walk_cycle.bvh"); }
constexpr double kWalkScale = 0.01;

v1::Motion BvhMotion(const std::string& text, double scale, bool ball) {
  v1::Motion m;
  m.mutable_inline_skeleton()->set_bvh(text);
  m.mutable_inline_skeleton()->set_bvh_scale(scale);
  if (ball) m.mutable_inline_skeleton()->mutable_bvh_options()->set_joints(v1::BVH_JOINTS_BALL);
  return m;
}

// The library's clip of the same text and options.
struct LocalClip {
  std::shared_ptr<const Model> model;
  Motion motion;
};
LocalClip Local(const std::string& text, double scale, bool ball) {
  BvhOptions options;
  options.scale = scale;
  if (ball) options.joints = BvhJoints::kBall;
  absl::StatusOr<BvhClip> clip = ParseBvh(text, options);
  EXPECT_TRUE(clip.ok()) << clip.status();
  LocalClip out;
  if (!clip.ok()) return out;
  out.model = *CompileSkeleton(clip->skeleton);
  out.motion.frame_time = clip->frame_time;
  out.motion.frames = clip->frames;
  return out;
}

Eigen::MatrixXd Frames(const v1::MotionClip& clip) {
  return Eigen::Map<const Eigen::MatrixXd>(clip.frames().data(), clip.nq(), clip.frame_count());
}

Eigen::Vector3d WorldPosition(const Model& model, Workspace& ws, const Eigen::VectorXd& q,
                              const std::string& frame) {
  EXPECT_TRUE(ForwardKinematics(model, ws, q).ok());
  return ws.world_T_frame[model.FindFrame(frame)->value].translation;
}

class MotionTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = testing::StartSharedServer({"--max_batch=5000", "--log_errors=false"});
  }
  static void TearDownTestSuite() { testing::StopSharedServer(server_); }
  void SetUp() override {
    ASSERT_NE(server_, nullptr);
    client_ = std::make_unique<KinematicsClient>(server_->address());
  }
  static ServerProcess* server_;
  std::unique_ptr<KinematicsClient> client_;
};
ServerProcess* MotionTest::server_ = nullptr;

// Ball-joint import through the service: the same bone poses as the channel import (PlayMotion
// on both), and the registered skeleton has one ball joint per BVH joint.
TEST_F(MotionTest, BallImportPlaysTheSamePosesAsTheChannelImport) {
  const std::string text = WalkText();
  v1::PlayMotionRequest channels;
  channels.set_bvh(text);
  channels.set_bvh_scale(kWalkScale);
  channels.add_frames("LeftToeBase_End");
  channels.add_frames("RightHand_End");
  channels.add_frames("Head");
  v1::PlayMotionRequest ball = channels;
  ball.mutable_bvh_options()->set_joints(v1::BVH_JOINTS_BALL);
  auto a = client_->PlayMotion(channels);
  auto b = client_->PlayMotion(ball);
  ASSERT_TRUE(a.ok() && b.ok()) << a.status() << " " << b.status();
  EXPECT_NE(a->skeleton_id(), b->skeleton_id());
  EXPECT_EQ(b->nq(), 17 * 4 + 7);  // 17 ball joints and the free root
  ASSERT_EQ(a->poses_size(), b->poses_size());
  for (int i = 0; i < a->poses_size(); ++i) {
    // Positions equal; quaternions equal up to sign (7 values per pose: 3 + 4).
    if (i % 7 < 3) EXPECT_NEAR(a->poses(i), b->poses(i), 1e-9) << i;
  }
  // A limits file is applied (and its errors name the line).
  v1::RegisterSkeletonRequest reg;
  *reg.mutable_source() = BvhMotion(text, kWalkScale, true).inline_skeleton();
  reg.mutable_source()->mutable_bvh_options()->set_limits("LeftLeg -1 1 0 150 -1 1\n");
  auto registered = client_->Register(reg.source());
  ASSERT_TRUE(registered.ok()) << registered.status();
  reg.mutable_source()->mutable_bvh_options()->set_limits("\nNoSuchJoint 0 1\n");
  auto refused = client_->Register(reg.source());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(refused.status().message(), "limits line 2")) << refused.status();
  // bvh_options on a URDF source is refused, naming the field.
  v1::SkeletonSource urdf;
  urdf.set_urdf(Slurp(std::string(KIN_SAMPLES_DIR) + "/planar_2link.urdf"));
  urdf.mutable_bvh_options()->set_joints(v1::BVH_JOINTS_BALL);
  auto wrong = client_->Register(urdf);
  EXPECT_EQ(wrong.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(wrong.status().message(), "bvh_options")) << wrong.status();
}

// EditMotion answers what the library computes in-process on the same clip.
TEST_F(MotionTest, EditsMatchTheLibrary) {
  const std::string text = WalkText();
  const LocalClip local = Local(text, kWalkScale, true);
  ASSERT_NE(local.model, nullptr);
  v1::EditMotionRequest req;
  *req.mutable_motion() = BvhMotion(text, kWalkScale, true);

  req.mutable_cut()->set_first_frame(10);
  req.mutable_cut()->set_frame_count(20);
  auto cut = client_->EditMotion(req);
  ASSERT_TRUE(cut.ok()) << cut.status();
  EXPECT_EQ(cut->motion().frame_count(), 20);
  EXPECT_LT((Frames(cut->motion()) - local.motion.frames.middleCols(10, 20)).norm(), 1e-12);

  req.mutable_resample()->set_rate_hz(45);
  req.mutable_resample()->set_rotation(v1::ROTATION_INTERPOLATION_SQUAD);
  auto resampled = client_->EditMotion(req);
  ASSERT_TRUE(resampled.ok()) << resampled.status();
  InterpolationOptions squad;
  squad.rotation = RotationInterpolation::kSquad;
  auto lib = ResampleMotion(*local.model, local.motion, 45, squad);
  ASSERT_TRUE(lib.ok()) << lib.status();
  EXPECT_EQ(resampled->motion().frame_count(), lib->frame_count());
  EXPECT_NEAR(resampled->motion().frame_time(), 1.0 / 45, 1e-15);
  EXPECT_LT((Frames(resampled->motion()) - lib->frames).norm(), 1e-12);

  req.mutable_mirror();
  auto mirrored = client_->EditMotion(req);
  ASSERT_TRUE(mirrored.ok()) << mirrored.status();
  auto lib_mirror = MirrorMotion(*local.model, local.motion, {});
  ASSERT_TRUE(lib_mirror.ok()) << lib_mirror.status();
  EXPECT_LT((Frames(mirrored->motion()) - lib_mirror->frames).norm(), 1e-12);
  // The closed form: the left toe of the mirrored clip is the right toe reflected in x.
  Workspace ws(*local.model);
  for (int k : {0, 17, 40}) {
    const Eigen::Vector3d right =
        WorldPosition(*local.model, ws, local.motion.frames.col(k), "RightToeBase_End");
    const Eigen::Vector3d left =
        WorldPosition(*local.model, ws, lib_mirror->frames.col(k), "LeftToeBase_End");
    EXPECT_LT((left - Eigen::Vector3d(-right.x(), right.y(), right.z())).norm(), 1e-9) << k;
  }

  req.mutable_root_motion()->set_up_axis(v1::AXIS_Y);
  auto root = client_->EditMotion(req);
  ASSERT_TRUE(root.ok()) << root.status();
  EXPECT_EQ(root->root_trajectory().root_frame(), "Hips");
  ASSERT_EQ(root->root_trajectory().positions_size(), 3 * local.motion.frame_count());
  // The walk advances 1.2 m/s along z: the trajectory's last z is 2.4 m.
  EXPECT_NEAR(root->root_trajectory().positions(3 * (local.motion.frame_count() - 1) + 2), 2.4,
              1e-9);

  req.clear_edit();
  auto none = client_->EditMotion(req);
  EXPECT_EQ(none.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(none.status().message(), "edit")) << none.status();
}

// Contacts through the service are the library's; every contact run is on the ground and slow.
TEST_F(MotionTest, ContactsMatchTheLibrary) {
  const std::string text = WalkText();
  const LocalClip local = Local(text, kWalkScale, false);
  v1::DetectContactsRequest req;
  *req.mutable_motion() = BvhMotion(text, kWalkScale, false);
  req.add_frames("LeftToeBase_End");
  req.add_frames("RightToeBase_End");
  req.mutable_options()->set_height_threshold(0.03);
  req.mutable_options()->set_speed_threshold(0.6);
  auto r = client_->DetectContacts(req);
  ASSERT_TRUE(r.ok()) << r.status();
  ContactOptions options;
  options.height_threshold = 0.03;
  options.speed_threshold = 0.6;
  const std::vector<std::string> frames = {"LeftToeBase_End", "RightToeBase_End"};
  auto lib = DetectContacts(*local.model, local.motion, frames, options);
  ASSERT_TRUE(lib.ok()) << lib.status();
  ASSERT_EQ(r->contacts_size(), static_cast<int>(lib->size()));
  ASSERT_GT(r->contacts_size(), 1);
  for (int i = 0; i < r->contacts_size(); ++i) {
    EXPECT_EQ(r->contacts(i).frame(), (*lib)[i].frame);
    EXPECT_EQ(r->contacts(i).first_frame(), (*lib)[i].first_frame);
    EXPECT_EQ(r->contacts(i).frame_count(), (*lib)[i].frame_count);
    EXPECT_NEAR(r->contacts(i).position().y(), (*lib)[i].position.y(), 1e-12);
  }
}

// SolveMotion: planted toes and a hand moved 10 cm forward; every converged frame's FK,
// computed here, meets its goals, and no joint jumps.
TEST_F(MotionTest, SolveMotionPlantsFeetAndMovesTheHand) {
  const std::string text = WalkText();
  const LocalClip local = Local(text, kWalkScale, true);
  v1::SolveMotionRequest req;
  *req.mutable_motion() = BvhMotion(text, kWalkScale, true);
  req.add_contact_frames("LeftToeBase_End");
  req.add_contact_frames("RightToeBase_End");
  req.mutable_contacts()->set_height_threshold(0.03);
  req.mutable_contacts()->set_speed_threshold(0.6);
  v1::MotionGoal* hand = req.add_goals();
  hand->set_kind(v1::MOTION_GOAL_KIND_OFFSET);
  hand->set_frame("LeftHand_End");
  hand->mutable_offset()->set_z(0.10);
  req.mutable_ik_options()->set_position_tolerance(1e-4);
  auto r = client_->SolveMotion(req, {absl::Seconds(60)});
  ASSERT_TRUE(r.ok()) << r.status();
  const int n = local.motion.frame_count();
  ASSERT_EQ(r->motion().frame_count(), n);
  ASSERT_EQ(r->frames_size(), n);
  EXPECT_EQ(r->frames_converged(), n);
  ASSERT_GT(r->contacts_size(), 0);
  const Eigen::MatrixXd solved = Frames(r->motion());
  Workspace ws(*local.model);
  for (int k = 0; k < n; ++k) {
    if (!r->frames(k).converged()) continue;
    const Eigen::Vector3d clip_hand =
        WorldPosition(*local.model, ws, local.motion.frames.col(k), "LeftHand_End");
    const Eigen::Vector3d got = WorldPosition(*local.model, ws, solved.col(k), "LeftHand_End");
    EXPECT_LT((got - clip_hand - Eigen::Vector3d(0, 0, 0.10)).norm(), 1.1e-4) << "frame " << k;
    for (const v1::Contact& c : r->contacts()) {
      if (k < c.first_frame() || k >= c.first_frame() + c.frame_count()) continue;
      const Eigen::Vector3d toe = WorldPosition(*local.model, ws, solved.col(k), c.frame());
      const Eigen::Vector3d planted(c.position().x(), c.position().y(), c.position().z());
      EXPECT_LT((toe - planted).norm(), 1.1e-4) << c.frame() << " frame " << k;
    }
  }
  // Continuity: no frame moves a joint more than a few times the clip's own largest step.
  EXPECT_LE(r->max_joint_step(), 4 * r->clip_max_joint_step() + 0.05);
}

// Retargeting onto the same skeleton scaled 1.5 (the BVH imported at 1.5 x the scale): the
// scale is found and the end effectors track to the IK tolerance.
TEST_F(MotionTest, RetargetOntoAScaledCopyTracksItsEndEffectors) {
  const std::string text = WalkText();
  v1::RetargetMotionRequest req;
  *req.mutable_source() = BvhMotion(text, kWalkScale, true);
  v1::SkeletonSource* target = req.mutable_target_inline_skeleton();
  *target = BvhMotion(text, 1.5 * kWalkScale, true).inline_skeleton();
  for (const char* f : {"LeftToeBase_End", "RightToeBase_End", "LeftHand_End", "RightHand_End"}) {
    req.add_end_effectors(f);
  }
  req.mutable_ik_options()->set_position_tolerance(1e-4);
  auto r = client_->RetargetMotion(req, {absl::Seconds(60)});
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_NEAR(r->scale(), 1.5, 1e-9);
  EXPECT_EQ(r->motion().frame_count(), 61);
  EXPECT_EQ(r->frames_converged(), 61);
  ASSERT_EQ(r->tracking_error_size(), 61);
  for (int k = 0; k < 61; ++k) EXPECT_LT(r->tracking_error(k), 1.1e-4) << "frame " << k;
  EXPECT_EQ(r->end_effectors_used_size(), 4);
}

// A CMU walk retargeted onto the shared TALOS model through the service: the same clip as the
// library computes in-process, every frame within TALOS' joint limits (SkeletonInfo), the
// tracking error reported per frame. Skipped without the shared models.
TEST_F(MotionTest, RetargetCmuWalkOntoTalosMatchesTheLibraryWithinLimits) {
  const std::string clip_path = testing::ModelsDir() + "/bvh/cmu_131_01.bvh";
  const std::string talos_path = testing::ModelsDir() + "/urdf/talos_full_v2.urdf";
  if (!std::ifstream(clip_path).good() || !std::ifstream(talos_path).good()) {
    GTEST_SKIP() << "shared models absent (" << clip_path << ", " << talos_path << ")";
  }
  constexpr double kCmuScale = 0.0254 / 0.45;  // CMU's unit: 0.45 inch
  const std::string text = Slurp(clip_path);
  v1::RetargetMotionRequest req;
  *req.mutable_source() = BvhMotion(text, kCmuScale, false);
  // 100 frames of the clip, sent as frames (the cut the library gets too).
  const LocalClip local = Local(text, kCmuScale, false);
  const int n = 100;
  const Eigen::MatrixXd cut = local.motion.frames.leftCols(n);
  req.mutable_source()->mutable_frames()->Assign(cut.data(), cut.data() + cut.size());
  req.mutable_source()->set_frame_time(local.motion.frame_time);
  req.mutable_target_inline_skeleton()->set_urdf(Slurp(talos_path));
  for (const auto& [s, t] : {std::pair<const char*, const char*>{"Hips", "base_link"},
                             {"LeftAnkle", "leg_left_6_link"},
                             {"RightAnkle", "leg_right_6_link"}}) {
    v1::FramePair* p = req.add_frame_map();
    p->set_first(s);
    p->set_second(t);
  }
  // CMU is Y-up facing +z; TALOS Z-up facing +x: Rz(90) Rx(90).
  const Eigen::Quaterniond c(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()));
  req.mutable_source_to_target()->set_w(c.w());
  req.mutable_source_to_target()->set_x(c.x());
  req.mutable_source_to_target()->set_y(c.y());
  req.mutable_source_to_target()->set_z(c.z());
  req.mutable_ik_options()->set_position_tolerance(1e-4);
  auto r = client_->RetargetMotion(req, {absl::Seconds(60)});
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->motion().frame_count(), n);
  EXPECT_FALSE(r->root_moving());
  ASSERT_EQ(r->tracking_error_size(), n);

  // The library on the same inputs.
  absl::StatusOr<Skeleton> talos_skeleton = kin::SkeletonFromUrdf(Slurp(talos_path));
  ASSERT_TRUE(talos_skeleton.ok()) << talos_skeleton.status();
  std::shared_ptr<const Model> talos = *CompileSkeleton(*talos_skeleton);
  RetargetOptions o;
  o.frame_map = {
      {"Hips", "base_link"}, {"LeftAnkle", "leg_left_6_link"}, {"RightAnkle", "leg_right_6_link"}};
  o.source_to_target = Eigen::Quaterniond(req.source_to_target().w(), req.source_to_target().x(),
                                          req.source_to_target().y(), req.source_to_target().z())
                           .normalized();
  o.ik.position_tolerance = 1e-4;
  Motion source;
  source.frame_time = local.motion.frame_time;
  source.frames = cut;
  absl::StatusOr<RetargetResult> lib = RetargetMotion(*local.model, source, *talos, o);
  ASSERT_TRUE(lib.ok()) << lib.status();
  EXPECT_EQ(r->frames_converged(), lib->frames_converged);
  EXPECT_LT((Frames(r->motion()) - lib->motion.frames).cwiseAbs().maxCoeff(), 1e-9);

  // Within TALOS' limits as the service describes them.
  auto info = client_->GetSkeleton(r->motion().skeleton_id());
  ASSERT_TRUE(info.ok()) << info.status();
  const v1::SkeletonInfo& si = info->info();
  ASSERT_EQ(si.lower_size(), talos->nv);
  const Eigen::MatrixXd solved = Frames(r->motion());
  int checked = 0;
  for (int j = 0; j < si.joint_names_size(); ++j) {
    if (si.joint_types(j) != v1::JOINT_TYPE_REVOLUTE) continue;
    const int iq = si.joint_q_index(j), iv = si.joint_v_index(j);
    for (int k = 0; k < n; ++k) {
      EXPECT_GE(solved(iq, k), si.lower(iv) - 1e-9) << si.joint_names(j) << " frame " << k;
      EXPECT_LE(solved(iq, k), si.upper(iv) + 1e-9) << si.joint_names(j) << " frame " << k;
      ++checked;
    }
  }
  EXPECT_GT(checked, 10 * n);
  int converged = 0;
  for (int k = 0; k < n; ++k) {
    if (r->frames(k).converged()) {
      ++converged;
      EXPECT_LT(r->tracking_error(k), 1.1e-4) << "frame " << k;
    }
  }
  EXPECT_EQ(converged, r->frames_converged());
  std::printf("CMU walk onto TALOS through the service: %d of %d frames converged\n", converged, n);

  // Feet planted: the ankles' contacts detected on the source and held on TALOS. TALOS' URDF
  // has a fixed base, so a plant is a fixed point of the world the robot is placed in by
  // root_positions / root_orientations: there, each converged frame's ankle stays at its
  // contact's position over the run.
  req.add_contact_frames("LeftAnkle");
  req.add_contact_frames("RightAnkle");
  req.mutable_contacts()->set_height_threshold(0.05);
  req.mutable_contacts()->set_speed_threshold(0.5);
  auto planted = client_->RetargetMotion(req, {absl::Seconds(60)});
  ASSERT_TRUE(planted.ok()) << planted.status();
  ASSERT_GT(planted->contacts_size(), 0) << "the walk's first 100 frames hold no ankle contact";
  ASSERT_EQ(planted->root_positions_size(), 3 * n);
  ASSERT_EQ(planted->root_orientations_size(), n);
  const Eigen::MatrixXd feet = Frames(planted->motion());
  Workspace tws(*talos);
  int held = 0;
  for (const v1::Contact& c : planted->contacts()) {
    const std::string target_frame =
        c.frame() == "LeftAnkle" ? "leg_left_6_link" : "leg_right_6_link";
    const Eigen::Vector3d contact(c.position().x(), c.position().y(), c.position().z());
    for (int k = c.first_frame(); k < c.first_frame() + c.frame_count(); ++k) {
      if (!planted->frames(k).converged()) continue;
      const v1::Quaternion& q = planted->root_orientations(k);
      const Eigen::Quaterniond root_rotation(q.w(), q.x(), q.y(), q.z());
      const Eigen::Vector3d root_position(planted->root_positions(3 * k),
                                          planted->root_positions(3 * k + 1),
                                          planted->root_positions(3 * k + 2));
      const Eigen::Vector3d in_world =
          root_rotation * WorldPosition(*talos, tws, feet.col(k), target_frame) + root_position;
      EXPECT_LT((in_world - contact).norm(), 1.1e-4) << c.frame() << " frame " << k;
      ++held;
    }
  }
  EXPECT_GT(held, 0);
  std::printf("  with planted ankles: %d contacts, %d planted frames checked, %d of %d converged\n",
              planted->contacts_size(), held, planted->frames_converged(), n);
}

// ExportBvh: a URDF robot's clip and a BVH clip written as BVH replay the same poses
// (PlayMotion of the exported text against PlayMotion of the original).
TEST_F(MotionTest, ExportedBvhReplaysTheSamePoses) {
  const std::string text = WalkText();
  v1::ExportBvhRequest req;
  *req.mutable_motion() = BvhMotion(text, kWalkScale, true);
  req.set_scale(kWalkScale);
  auto exported = client_->ExportBvh(req);
  ASSERT_TRUE(exported.ok()) << exported.status();
  v1::PlayMotionRequest original;
  original.set_bvh(text);
  original.set_bvh_scale(kWalkScale);
  for (const char* f : {"LeftToeBase_End", "RightHand_End", "Head_End", "Hips"}) {
    original.add_frames(f);
  }
  v1::PlayMotionRequest replay = original;
  replay.set_bvh(exported->bvh());
  auto a = client_->PlayMotion(original);
  auto b = client_->PlayMotion(replay);
  ASSERT_TRUE(a.ok() && b.ok()) << a.status() << " " << b.status();
  ASSERT_EQ(a->poses_size(), b->poses_size());
  for (int i = 0; i < a->poses_size(); ++i) {
    if (i % 7 < 3) EXPECT_NEAR(a->poses(i), b->poses(i), 1e-9) << i;
  }

  // A URDF robot's clip: the tip's poses survive the round trip.
  v1::SkeletonSource urdf;
  urdf.set_urdf(Slurp(std::string(KIN_SAMPLES_DIR) + "/planar_2link.urdf"));
  auto reg = client_->Register(urdf);
  ASSERT_TRUE(reg.ok()) << reg.status();
  ASSERT_EQ(reg->info().nq(), 2);
  v1::ExportBvhRequest robot;
  robot.mutable_motion()->set_skeleton_id(reg->info().skeleton_id());
  for (double v : {0.0, 0.0, 0.5, -0.5, 1.0, -1.2}) robot.mutable_motion()->add_frames(v);
  robot.mutable_motion()->set_frame_time(0.5);
  auto robot_bvh = client_->ExportBvh(robot);
  ASSERT_TRUE(robot_bvh.ok()) << robot_bvh.status();
  v1::PlayMotionRequest on_robot;
  on_robot.set_skeleton_id(reg->info().skeleton_id());
  *on_robot.mutable_motion() = robot.motion().frames();
  on_robot.set_frame_time(0.5);
  auto robot_poses = client_->PlayMotion(on_robot);
  v1::PlayMotionRequest on_bvh;
  on_bvh.set_bvh(robot_bvh->bvh());
  auto bvh_poses = client_->PlayMotion(on_bvh);
  ASSERT_TRUE(robot_poses.ok() && bvh_poses.ok()) << robot_poses.status() << bvh_poses.status();
  int compared = 0;
  for (int fi = 0; fi < robot_poses->frames_size(); ++fi) {
    for (int fj = 0; fj < bvh_poses->frames_size(); ++fj) {
      if (robot_poses->frames(fi) != bvh_poses->frames(fj)) continue;
      for (int k = 0; k < 3; ++k) {
        for (int c = 0; c < 3; ++c) {
          const int ia = (k * robot_poses->frames_size() + fi) * 7 + c;
          const int ib = (k * bvh_poses->frames_size() + fj) * 7 + c;
          EXPECT_NEAR(robot_poses->poses(ia), bvh_poses->poses(ib), 1e-9)
              << robot_poses->frames(fi) << " frame " << k;
        }
      }
      ++compared;
    }
  }
  EXPECT_GE(compared, 2);
}

// An export whose text cannot fit in the answer is refused before the text is built.
TEST(MotionLimitsTest, ExportTooLargeForTheAnswerIsResourceExhausted) {
  ServerProcess* server = testing::StartSharedServer({"--max_message_mb=1", "--log_errors=false"});
  ASSERT_NE(server, nullptr);
  KinematicsClient client(server->address());
  const LocalClip local = Local(WalkText(), kWalkScale, true);
  v1::ExportBvhRequest req;
  *req.mutable_motion() = BvhMotion(WalkText(), kWalkScale, true);
  // 1000 frames x 75 values (600 kB sent) need at least 1.4 MB of text at 17 digits.
  for (int k = 0; k < 1000; ++k) {
    const Eigen::VectorXd q = local.motion.frames.col(k % local.motion.frame_count());
    req.mutable_motion()->mutable_frames()->Add(q.data(), q.data() + q.size());
  }
  req.mutable_motion()->set_frame_time(1.0 / 30);
  auto r = client.ExportBvh(req);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kResourceExhausted) << r.status();
  EXPECT_TRUE(absl::StrContains(r.status().message(), "--max_message_mb")) << r.status();
  // At 3 digits the same clip fits.
  req.set_precision(3);
  auto small = client.ExportBvh(req);
  EXPECT_TRUE(small.ok()) << small.status();
  testing::StopSharedServer(server);
}

// Bad requests: the canonical code and a message naming the field.
TEST_F(MotionTest, BadRequestsNameTheField) {
  v1::SolveMotionRequest req;
  req.mutable_motion()->set_skeleton_id(std::string(64, 'a'));
  req.mutable_motion()->add_frames(0);
  req.mutable_motion()->set_frame_time(0.1);
  auto unknown = client_->SolveMotion(req);
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kNotFound) << unknown.status();

  v1::SkeletonSource urdf;
  urdf.set_urdf(Slurp(std::string(KIN_SAMPLES_DIR) + "/planar_2link.urdf"));
  auto reg = client_->Register(urdf);
  ASSERT_TRUE(reg.ok());
  req.mutable_motion()->set_skeleton_id(reg->info().skeleton_id());
  req.mutable_motion()->clear_frames();
  for (double v : {0.0, 0.0, 0.1}) req.mutable_motion()->add_frames(v);
  auto odd = client_->SolveMotion(req);
  EXPECT_EQ(odd.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(odd.status().message(), "motion.frames: 3 values")) << odd.status();

  req.mutable_motion()->add_frames(0.2);
  req.mutable_motion()->set_frame_time(-1);
  auto time = client_->SolveMotion(req);
  EXPECT_EQ(time.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(time.status().message(), "motion.frame_time")) << time.status();

  req.mutable_motion()->set_frame_time(0.1);
  req.set_threads(100000);
  auto threads = client_->SolveMotion(req);
  EXPECT_EQ(threads.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(threads.status().message(), "threads: 100000")) << threads.status();

  req.set_threads(0);
  v1::MotionGoal* goal = req.add_goals();
  goal->set_kind(v1::MOTION_GOAL_KIND_FIXED_POSITION);
  goal->set_frame("link2");
  auto no_position = client_->SolveMotion(req);
  EXPECT_EQ(no_position.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(no_position.status().message(), "goals[0].position"))
      << no_position.status();
  goal->mutable_position()->set_x(std::nan(""));
  auto nan = client_->SolveMotion(req);
  EXPECT_EQ(nan.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(nan.status().message(), "goals[0].position")) << nan.status();
  goal->mutable_position()->set_x(0.1);
  goal->set_frame("no_such_frame");
  auto frame = client_->SolveMotion(req);
  EXPECT_EQ(frame.status().code(), absl::StatusCode::kNotFound) << frame.status();
  EXPECT_TRUE(absl::StrContains(frame.status().message(), "no_such_frame")) << frame.status();

  // A crossfade of clips of two different skeletons.
  v1::EditMotionRequest edit;
  *edit.mutable_motion() = req.motion();
  *edit.mutable_crossfade()->mutable_next() = BvhMotion(WalkText(), kWalkScale, false);
  auto cross = client_->EditMotion(edit);
  EXPECT_EQ(cross.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(cross.status().message(), "crossfade.next")) << cross.status();

  v1::RetargetMotionRequest retarget;
  *retarget.mutable_source() = req.motion();
  auto no_target = client_->RetargetMotion(retarget);
  EXPECT_EQ(no_target.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(no_target.status().message(), "target_skeleton_id"))
      << no_target.status();
}

// The CLI: export-bvh writes a file that reads back; solve-motion --out writes the edited clip.
TEST_F(MotionTest, CliExportsAndSolves) {
  const std::string dir = ::testing::TempDir();
  const std::string out = dir + "/kin_cli_solved.bvh";
  std::remove(out.c_str());
  const std::string cli = absl::StrCat(testing::CliBinary(), " --server=", server_->address());
  const testing::CommandResult solved = testing::RunAll(absl::StrCat(
      cli, " solve-motion --bvh=", KIN_SAMPLES_DIR, "/walk_cycle.bvh --scale=0.01 ",
      "--bvh_joints=ball --plant=LeftToeBase_End,RightToeBase_End --height=0.03 --speed=0.6 ",
      "--goals='[{\"kind\":\"MOTION_GOAL_KIND_OFFSET\",\"frame\":\"LeftHand_End\",\"offset\":{"
      "\"z\":",
      "0.1}}]' --deadline_ms=60000 --out=", out));
  ASSERT_EQ(solved.status, 0) << solved.output;
  EXPECT_TRUE(absl::StrContains(solved.output, "\"frames_converged\": 61")) << solved.output;
  // Written in the units it was read in (centimetres): read back at 0.01, the hand is 10 cm
  // ahead of the original clip's on every frame.
  const LocalClip original = Local(WalkText(), kWalkScale, true);
  BvhOptions options;
  options.scale = kWalkScale;
  absl::StatusOr<BvhClip> clip = LoadBvhFile(out, options);
  ASSERT_TRUE(clip.ok()) << clip.status();
  ASSERT_EQ(clip->frame_count, 61);
  auto written = CompileSkeleton(clip->skeleton);
  ASSERT_TRUE(written.ok()) << written.status();
  Workspace a(*original.model), b(**written);
  for (int k = 0; k < 61; k += 10) {
    const Eigen::Vector3d before =
        WorldPosition(*original.model, a, original.motion.frames.col(k), "LeftHand_End");
    const Eigen::Vector3d after = WorldPosition(**written, b, clip->frames.col(k), "LeftHand_End");
    EXPECT_LT((after - before - Eigen::Vector3d(0, 0, 0.1)).norm(), 2e-4) << "frame " << k;
  }

  const testing::CommandResult bad = testing::RunAll(
      absl::StrCat(cli, " edit-motion --bvh=", KIN_SAMPLES_DIR, "/walk_cycle.bvh --edit=spin"));
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_TRUE(absl::StrContains(bad.output, "--edit=spin")) << bad.output;
}

}  // namespace
}  // namespace kin
