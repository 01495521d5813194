// SPDX-License-Identifier: Apache-2.0
// File: tests/integration/animation_test.cc
//
// Integration tests of the animation RPCs (Interpolate, ComputeCartesianPath, PlayMotion): the
// real kinematics-server binary on a loopback port, driven through the client library and the
// CLI. Answers are checked against the in-process library (InterpolateKeyframes, ParseBvh +
// ForwardKinematics), against geometry (unit quaternions, the straight line of a Cartesian path)
// and for the exact status code of bad requests.

#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "kinematics/bvh.h"
#include "kinematics/client.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/interpolation.h"
#include "kinematics/model.h"
#include "kinematics/samples.h"
#include "kinematics/workspace.h"
#include "tests/integration/skeleton_proto.h"
#include "tests/support/files.h"
#include "tests/support/server_process.h"

namespace kin {
namespace {

namespace v1 = ::kinematics::v1;
using client::KinematicsClient;
using testing::RunStdout;
using testing::ServerProcess;
using testing::ToProto;

#define EXPECT_CODE(expr, expected_code)                                                     \
  do {                                                                                       \
    const auto& result_ = (expr);                                                            \
    EXPECT_EQ(result_.status().code(), absl::StatusCode::expected_code) << result_.status(); \
  } while (0)

constexpr char kClip[] = "/bvh/cmu_131_01.bvh";

// A ball joint then a revolute elbow: nq = 5 (w, x, y, z, angle), nv = 4.
Skeleton BallArm() {
  Skeleton s;
  s.name = "ball_arm";
  FrameSpec base;
  base.name = "base";
  FrameSpec ball;
  ball.name = "ball";
  ball.parent = "base";
  ball.type = JointType::kBall;
  FrameSpec arm;
  arm.name = "arm";
  arm.parent = "ball";
  arm.type = JointType::kRevolute;
  arm.position = Eigen::Vector3d(1, 0, 0);
  FrameSpec tip;
  tip.name = "tip";
  tip.parent = "arm";
  tip.position = Eigen::Vector3d(0.5, 0, 0);
  s.frames = {base, ball, arm, tip};
  return s;
}

std::shared_ptr<const Model> Compile(const Skeleton& s) {
  absl::StatusOr<std::shared_ptr<const Model>> m = CompileSkeleton(s);
  EXPECT_TRUE(m.ok()) << m.status();
  return m.ok() ? *m : nullptr;
}

Eigen::Quaterniond RandomUnitQuaternion(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return q;
}

class AnimationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = testing::StartSharedServer({"--max_batch=5000", "--log_errors=false"});
  }
  static void TearDownTestSuite() { testing::StopSharedServer(server_); }
  void SetUp() override {
    ASSERT_NE(server_, nullptr);
    client_ = std::make_unique<KinematicsClient>(server_->address());
  }
  std::string RegisterOrDie(const Skeleton& s) {
    auto r = client_->RegisterSkeleton(ToProto(s));
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() ? r->info().skeleton_id() : "";
  }

  static ServerProcess* server_;
  std::unique_ptr<KinematicsClient> client_;
};
ServerProcess* AnimationTest::server_ = nullptr;

// ---------------------------------------------------------------------------------------------
// Interpolate
// ---------------------------------------------------------------------------------------------

TEST_F(AnimationTest, InterpolateSlerpKeepsUnitNormHitsKeysAndMatchesLibrary) {
  const Skeleton skeleton = BallArm();
  const std::string id = RegisterOrDie(skeleton);
  std::shared_ptr<const Model> model = Compile(skeleton);
  ASSERT_NE(model, nullptr);
  ASSERT_EQ(model->nq, 5);
  std::mt19937 rng(7);
  std::vector<Keyframe> keys;
  v1::InterpolateRequest req;
  req.set_skeleton_id(id);
  const double key_times[] = {0.0, 1.0, 2.5};
  for (int i = 0; i < 3; ++i) {
    Keyframe k;
    k.time = key_times[i];
    k.q.resize(5);
    const Eigen::Quaterniond q = RandomUnitQuaternion(rng);
    k.q << q.w(), q.x(), q.y(), q.z(), 0.4 * i - 0.3;
    keys.push_back(k);
    v1::Keyframe* pk = req.add_keyframes();
    pk->set_time(k.time);
    for (int j = 0; j < 5; ++j) pk->add_configuration(k.q[j]);
  }
  req.set_rate_hz(40.0);
  req.set_rotation(v1::ROTATION_INTERPOLATION_SLERP);
  auto r = client_->Interpolate(req);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->count(), 101);  // 2.5 s at 40 Hz, both ends included
  EXPECT_EQ(r->nq(), 5);
  EXPECT_EQ(r->nv(), 4);
  ASSERT_EQ(r->positions_size(), 101 * 5);
  ASSERT_EQ(r->velocities_size(), 101 * 4);
  ASSERT_EQ(r->accelerations_size(), 101 * 4);
  for (int k = 0; k < r->count(); ++k) {
    const double* q = r->positions().data() + 5 * k;
    EXPECT_NEAR(std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]), 1.0, 1e-12)
        << "sample " << k;
  }
  // Constant angular speed inside the first span (slerp): same |omega| at every sample.
  auto omega = [&](int k) {
    const double* v = r->velocities().data() + 4 * k;
    return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  };
  for (int k = 1; k < 40; ++k) EXPECT_NEAR(omega(k), omega(1), 1e-9) << "sample " << k;

  // The in-process library on the same times gives the same answer.
  std::vector<double> times(r->times().begin(), r->times().end());
  absl::StatusOr<Trajectory> lib = InterpolateKeyframes(*model, keys, times, {});
  ASSERT_TRUE(lib.ok()) << lib.status();
  for (int k = 0; k < r->count(); ++k) {
    for (int j = 0; j < 5; ++j) EXPECT_NEAR(r->positions(5 * k + j), lib->positions(j, k), 1e-12);
    for (int j = 0; j < 4; ++j) {
      EXPECT_NEAR(r->velocities(4 * k + j), lib->velocities(j, k), 1e-12);
    }
  }

  // Sampled exactly at the key times: the keys themselves (up to the quaternion's sign).
  req.clear_rate_hz();
  for (double t : key_times) req.add_sample_times(t);
  auto at_keys = client_->Interpolate(req);
  ASSERT_TRUE(at_keys.ok()) << at_keys.status();
  ASSERT_EQ(at_keys->count(), 3);
  for (int i = 0; i < 3; ++i) {
    const double* q = at_keys->positions().data() + 5 * i;
    const double dot =
        q[0] * keys[i].q[0] + q[1] * keys[i].q[1] + q[2] * keys[i].q[2] + q[3] * keys[i].q[3];
    EXPECT_NEAR(std::abs(dot), 1.0, 1e-12) << "key " << i;
    EXPECT_NEAR(q[4], keys[i].q[4], 1e-12) << "key " << i;
  }
}

TEST_F(AnimationTest, InterpolateCubicPassesTheKeysAndMatchesLibrary) {
  const Skeleton skeleton = samples::Ur5Dh();
  const std::string id = RegisterOrDie(skeleton);
  std::shared_ptr<const Model> model = Compile(skeleton);
  ASSERT_NE(model, nullptr);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  std::vector<Keyframe> keys;
  v1::InterpolateRequest req;
  req.set_skeleton_id(id);
  req.set_scalar(v1::SCALAR_INTERPOLATION_CUBIC);
  for (int i = 0; i < 5; ++i) {
    Keyframe k;
    k.time = 0.7 * i + (i > 2 ? 0.3 : 0.0);
    k.q.resize(6);
    for (int j = 0; j < 6; ++j) k.q[j] = u(rng);
    keys.push_back(k);
    v1::Keyframe* pk = req.add_keyframes();
    pk->set_time(k.time);
    for (int j = 0; j < 6; ++j) pk->add_configuration(k.q[j]);
  }
  std::vector<double> times;
  for (const Keyframe& k : keys) times.push_back(k.time);
  for (double t = 0.05; t < keys.back().time; t += 0.13) times.push_back(t);
  for (double t : times) req.add_sample_times(t);
  auto r = client_->Interpolate(req);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->count(), static_cast<int>(times.size()));
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 6; ++j) EXPECT_NEAR(r->positions(6 * i + j), keys[i].q[j], 1e-12);
  }
  InterpolationOptions options;
  options.scalar = ScalarInterpolation::kCubic;
  absl::StatusOr<Trajectory> lib = InterpolateKeyframes(*model, keys, times, options);
  ASSERT_TRUE(lib.ok()) << lib.status();
  for (int k = 0; k < r->count(); ++k) {
    for (int j = 0; j < 6; ++j) {
      EXPECT_NEAR(r->positions(6 * k + j), lib->positions(j, k), 1e-12);
      EXPECT_NEAR(r->velocities(6 * k + j), lib->velocities(j, k), 1e-12);
      EXPECT_NEAR(r->accelerations(6 * k + j), lib->accelerations(j, k), 1e-12);
    }
  }
  EXPECT_EQ(r->limit_violations(), lib->limit_violations);
}

TEST_F(AnimationTest, InterpolateErrors) {
  const std::string id = RegisterOrDie(samples::PlanarTwoLink());
  v1::InterpolateRequest good;
  good.set_skeleton_id(id);
  for (int i = 0; i < 2; ++i) {
    v1::Keyframe* k = good.add_keyframes();
    k->set_time(i);
    k->add_configuration(0.1 * i);
    k->add_configuration(0.2 * i);
  }
  good.set_rate_hz(10);
  ASSERT_TRUE(client_->Interpolate(good).ok());

  v1::InterpolateRequest r = good;
  r.clear_keyframes();
  EXPECT_CODE(client_->Interpolate(r), kInvalidArgument);
  r = good;
  r.mutable_keyframes(1)->set_time(0.0);  // not increasing
  EXPECT_CODE(client_->Interpolate(r), kInvalidArgument);
  r = good;
  r.mutable_keyframes(1)->add_configuration(0.0);  // nq + 1 values
  EXPECT_CODE(client_->Interpolate(r), kInvalidArgument);
  r = good;
  r.add_sample_times(0.5);  // both times and a rate
  EXPECT_CODE(client_->Interpolate(r), kInvalidArgument);
  r = good;
  r.clear_rate_hz();
  r.add_sample_times(1.5);  // outside [0, 1]
  auto outside = client_->Interpolate(r);
  EXPECT_CODE(outside, kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(outside.status().message(), "sample_times[0]")) << outside.status();
  r = good;
  r.set_rate_hz(-1);
  EXPECT_CODE(client_->Interpolate(r), kInvalidArgument);
  r = good;
  r.set_scalar(static_cast<v1::ScalarInterpolation>(99));
  EXPECT_CODE(client_->Interpolate(r), kInvalidArgument);
  r = good;
  r.set_rate_hz(1e6);  // 10^6 samples > --max_batch = 5000
  EXPECT_CODE(client_->Interpolate(r), kResourceExhausted);
  r = good;
  r.set_skeleton_id(std::string(64, 'e'));
  EXPECT_CODE(client_->Interpolate(r), kNotFound);
}

// ---------------------------------------------------------------------------------------------
// ComputeCartesianPath
// ---------------------------------------------------------------------------------------------

class CartesianPathTest : public AnimationTest {
 protected:
  void SetUp() override {
    AnimationTest::SetUp();
    skeleton_ = samples::Ur5Dh();
    id_ = RegisterOrDie(skeleton_);
    model_ = Compile(skeleton_);
    ASSERT_NE(model_, nullptr);
    start_.resize(6);
    start_ << 0.1, -1.2, 1.4, -1.5, -1.57, 0.2;
    tool_ = model_->frame_by_name.at("tool0");
    start_pose_ = FkTool(start_);
  }
  Pose FkTool(const Eigen::VectorXd& q) {
    Workspace ws(*model_);
    EXPECT_TRUE(ForwardKinematics(*model_, ws, q).ok());
    return ws.world_T_frame[tool_];
  }
  v1::ComputeCartesianPathRequest Request(const Eigen::Vector3d& target) {
    v1::ComputeCartesianPathRequest req;
    req.set_skeleton_id(id_);
    for (int i = 0; i < 6; ++i) req.add_start(start_[i]);
    req.set_frame("tool0");
    v1::Pose* w = req.add_waypoints();
    w->mutable_position()->set_x(target.x());
    w->mutable_position()->set_y(target.y());
    w->mutable_position()->set_z(target.z());
    const Eigen::Quaterniond q(start_pose_.rotation);
    w->mutable_orientation()->set_w(q.w());
    w->mutable_orientation()->set_x(q.x());
    w->mutable_orientation()->set_y(q.y());
    w->mutable_orientation()->set_z(q.z());
    req.set_max_step_m(0.005);
    return req;
  }

  Skeleton skeleton_;
  std::string id_;
  std::shared_ptr<const Model> model_;
  Eigen::VectorXd start_;
  int tool_ = 0;
  Pose start_pose_;
};

TEST_F(CartesianPathTest, Ur5StaysOnTheStraightLine) {
  const Eigen::Vector3d a = start_pose_.translation;
  const Eigen::Vector3d b = a + Eigen::Vector3d(0.05, 0.08, -0.12);
  auto r = client_->ComputeCartesianPath(Request(b));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->stop(), v1::CARTESIAN_PATH_STOP_COMPLETED) << r->detail();
  EXPECT_DOUBLE_EQ(r->fraction(), 1.0);
  EXPECT_EQ(r->nq(), 6);
  ASSERT_EQ(r->count(), r->total_steps() + 1);
  EXPECT_GE(r->total_steps(), 30);  // 0.152 m in steps of at most 5 mm
  ASSERT_EQ(r->configurations_size(), r->count() * 6);
  ASSERT_EQ(r->path_parameter_size(), r->count());
  for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(r->configurations(i), start_[i]);
  const Eigen::Vector3d dir = (b - a).normalized();
  for (int k = 0; k < r->count(); ++k) {
    const Eigen::VectorXd q =
        Eigen::Map<const Eigen::VectorXd>(r->configurations().data() + 6 * k, 6);
    const Pose p = FkTool(q);
    const Eigen::Vector3d d = p.translation - a;
    const double along = d.dot(dir);
    EXPECT_LT((d - along * dir).norm(), 1e-4) << "configuration " << k;  // off the line
    // At the point of the line its path parameter says (each step's IK within 1e-5 m).
    EXPECT_NEAR(along / (b - a).norm(), r->path_parameter(k), 1e-3) << "configuration " << k;
    const Eigen::AngleAxisd err(start_pose_.rotation.transpose() * p.rotation);
    EXPECT_LT(std::abs(err.angle()), 1e-3) << "configuration " << k;
    if (k > 0) {
      const Eigen::VectorXd prev =
          Eigen::Map<const Eigen::VectorXd>(r->configurations().data() + 6 * (k - 1), 6);
      EXPECT_LT((q - prev).cwiseAbs().maxCoeff(), 0.5) << "jump at " << k;
    }
  }
  EXPECT_LT((FkTool(Eigen::Map<const Eigen::VectorXd>(
                        r->configurations().data() + 6 * (r->count() - 1), 6))
                 .translation -
             b)
                .norm(),
            1e-4);
}

TEST_F(CartesianPathTest, OutOfReachStopsWithFractionBelowOne) {
  // 2.5 m from the base: UR5 reaches about 0.85 m.
  const Eigen::Vector3d b(-2.5, start_pose_.translation.y(), start_pose_.translation.z());
  auto r = client_->ComputeCartesianPath(Request(b));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_LT(r->fraction(), 1.0);
  EXPECT_GT(r->fraction(), 0.0);
  EXPECT_NE(r->stop(), v1::CARTESIAN_PATH_STOP_COMPLETED);
  EXPECT_FALSE(r->detail().empty());
  EXPECT_LT(r->count(), r->total_steps() + 1);
}

TEST_F(CartesianPathTest, Errors) {
  const Eigen::Vector3d b = start_pose_.translation + Eigen::Vector3d(0, 0, -0.05);
  v1::ComputeCartesianPathRequest r = Request(b);
  r.add_start(0.0);  // nq + 1 values
  EXPECT_CODE(client_->ComputeCartesianPath(r), kInvalidArgument);
  r = Request(b);
  r.set_frame("no_such_frame");
  EXPECT_CODE(client_->ComputeCartesianPath(r), kNotFound);
  r = Request(b);
  r.clear_frame();
  EXPECT_CODE(client_->ComputeCartesianPath(r), kInvalidArgument);
  r = Request(b);
  r.clear_waypoints();
  EXPECT_CODE(client_->ComputeCartesianPath(r), kInvalidArgument);
  r = Request(b);
  r.mutable_waypoints(0)->mutable_orientation()->set_w(2.0);
  auto bad_q = client_->ComputeCartesianPath(r);
  EXPECT_CODE(bad_q, kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(bad_q.status().message(), "waypoints[0].orientation"))
      << bad_q.status();
  r = Request(b);
  r.set_max_step_m(-0.01);
  EXPECT_CODE(client_->ComputeCartesianPath(r), kInvalidArgument);
  r = Request(b);
  r.set_jump_threshold(std::nan(""));
  EXPECT_CODE(client_->ComputeCartesianPath(r), kInvalidArgument);
  r = Request(b);
  r.mutable_waypoints(0)->mutable_position()->set_x(INFINITY);
  EXPECT_CODE(client_->ComputeCartesianPath(r), kInvalidArgument);
}

// ---------------------------------------------------------------------------------------------
// PlayMotion
// ---------------------------------------------------------------------------------------------

TEST_F(AnimationTest, PlayMotionOfTheCmuClipEqualsLibraryFk) {
  const std::string dir = testing::ModelsDir();
  const std::string path = dir + kClip;
  const std::string text = dir.empty() ? "" : testing::ReadFileOrEmpty(path);
  if (text.empty()) GTEST_SKIP() << "BVH clip absent (" << path << "): PlayMotion test skipped";
  const std::vector<std::string> frames = {"Hips", "LeftAnkle", "Head", "RThumb"};
  auto r = client_->PlayBvh(text, frames, /*stride=*/1, /*bvh_scale=*/0.01);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->clip_frames(), 994);
  ASSERT_EQ(r->motion_frames_size(), 994);
  EXPECT_NEAR(r->frame_time(), 1.0 / 120.0, 1e-6);
  EXPECT_EQ(r->pose_size(), 7);
  EXPECT_EQ(r->nq(), 96);
  ASSERT_EQ(r->frames_size(), 4);
  ASSERT_EQ(r->poses_size(), 994 * 4 * 7);
  // The skeleton id is the one RegisterSkeleton gives for the same BVH text and scale.
  v1::SkeletonSource source;
  source.set_bvh(text);
  source.set_bvh_scale(0.01);
  auto reg = client_->Register(source);
  ASSERT_TRUE(reg.ok()) << reg.status();
  EXPECT_EQ(reg->info().skeleton_id(), r->skeleton_id());

  BvhOptions options;
  options.scale = 0.01;
  absl::StatusOr<BvhClip> clip = LoadBvhFile(path, options);
  ASSERT_TRUE(clip.ok()) << clip.status();
  std::shared_ptr<const Model> model = Compile(clip->skeleton);
  ASSERT_NE(model, nullptr);
  Workspace ws(*model);
  double worst = 0.0;
  for (int k = 0; k < 994; ++k) {
    EXPECT_EQ(r->motion_frames(k), k);
    ASSERT_TRUE(ForwardKinematics(*model, ws, clip->frames.col(k)).ok());
    for (int f = 0; f < 4; ++f) {
      const Pose& p = ws.world_T_frame[model->frame_by_name.at(frames[f])];
      const double* o = r->poses().data() + (k * 4 + f) * 7;
      worst = std::max(worst, (p.translation - Eigen::Vector3d(o[0], o[1], o[2])).norm());
      const Eigen::Quaterniond q(o[3], o[4], o[5], o[6]);
      worst = std::max(worst, (q.toRotationMatrix() - p.rotation).cwiseAbs().maxCoeff());
    }
  }
  EXPECT_LT(worst, 1e-12);

  // By id with frames sent as `motion`, and a range with a stride: the same poses.
  v1::PlayMotionRequest by_id;
  by_id.set_skeleton_id(r->skeleton_id());
  for (int k = 0; k < 994; ++k) {
    for (int i = 0; i < 96; ++i) by_id.add_motion(clip->frames(i, k));
  }
  by_id.set_frame_time(clip->frame_time);
  for (const std::string& f : frames) by_id.add_frames(f);
  by_id.set_first_frame(10);
  by_id.set_frame_count(100);
  by_id.set_stride(7);
  auto sub = client_->PlayMotion(by_id);
  ASSERT_TRUE(sub.ok()) << sub.status();
  ASSERT_EQ(sub->motion_frames_size(), 15);  // 10, 17, ..., 108
  for (int i = 0; i < 15; ++i) {
    const int k = sub->motion_frames(i);
    EXPECT_EQ(k, 10 + 7 * i);
    for (int v = 0; v < 4 * 7; ++v) {
      EXPECT_NEAR(sub->poses(i * 28 + v), r->poses(k * 28 + v), 1e-12);
    }
  }
}

TEST_F(AnimationTest, PlayMotionErrors) {
  const std::string id = RegisterOrDie(samples::PlanarTwoLink());
  v1::PlayMotionRequest good;
  good.set_skeleton_id(id);
  for (int k = 0; k < 10; ++k) {
    good.add_motion(0.1 * k);
    good.add_motion(-0.1 * k);
  }
  ASSERT_TRUE(client_->PlayMotion(good).ok());
  v1::PlayMotionRequest r = good;
  r.add_motion(0.0);  // not a multiple of nq = 2
  EXPECT_CODE(client_->PlayMotion(r), kInvalidArgument);
  r = good;
  r.clear_motion();
  EXPECT_CODE(client_->PlayMotion(r), kInvalidArgument);
  r = good;
  r.set_first_frame(10);
  EXPECT_CODE(client_->PlayMotion(r), kInvalidArgument);
  r = good;
  r.set_frame_count(11);
  EXPECT_CODE(client_->PlayMotion(r), kInvalidArgument);
  r = good;
  r.set_stride(-2);
  EXPECT_CODE(client_->PlayMotion(r), kInvalidArgument);
  r = good;
  r.add_frames("nowhere");
  EXPECT_CODE(client_->PlayMotion(r), kNotFound);
  r = good;
  r.set_bvh("HIERARCHY\nROOT Hips\n{\n");  // with a skeleton id: ambiguous
  EXPECT_CODE(client_->PlayMotion(r), kInvalidArgument);
  v1::PlayMotionRequest bad_bvh;
  bad_bvh.set_bvh("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n");
  auto bad = client_->PlayMotion(bad_bvh);
  EXPECT_CODE(bad, kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(bad.status().message(), "line")) << bad.status();
  v1::PlayMotionRequest none;
  EXPECT_CODE(client_->PlayMotion(none), kInvalidArgument);
  r = good;
  r.set_skeleton_id(std::string(64, 'e'));
  EXPECT_CODE(client_->PlayMotion(r), kNotFound);
  r = good;
  r.clear_motion();
  for (int k = 0; k < 5001; ++k) {  // > --max_batch = 5000 motion frames
    r.add_motion(0.0);
    r.add_motion(0.0);
  }
  EXPECT_CODE(client_->PlayMotion(r), kResourceExhausted);
}

// The new client methods re-register an evicted skeleton transparently, like the others.
TEST(AnimationClientTest, ReRegistersAnEvictedSkeleton) {
  ServerProcess server({"--max_skeletons=1", "--preload_samples=false", "--log_errors=false"});
  ASSERT_TRUE(server.ok());
  KinematicsClient client(server.address());
  auto a = client.RegisterSkeleton(ToProto(samples::PlanarTwoLink()));
  ASSERT_TRUE(a.ok()) << a.status();
  const std::string id = a->info().skeleton_id();
  auto evict = [&] {
    auto b = client.RegisterSkeleton(ToProto(samples::PlanarThreeLink()));
    ASSERT_TRUE(b.ok()) << b.status();
  };
  evict();
  v1::InterpolateRequest ireq;
  ireq.set_skeleton_id(id);
  v1::Keyframe* k = ireq.add_keyframes();
  k->add_configuration(0.1);
  k->add_configuration(0.2);
  ireq.add_sample_times(0.0);
  auto i = client.Interpolate(ireq);
  ASSERT_TRUE(i.ok()) << i.status();
  EXPECT_EQ(i->count(), 1);
  evict();
  v1::PlayMotionRequest preq;
  preq.set_skeleton_id(id);
  preq.add_motion(0.0);
  preq.add_motion(0.0);
  preq.add_frames("tip");
  auto p = client.PlayMotion(preq);
  ASSERT_TRUE(p.ok()) << p.status();
  ASSERT_EQ(p->poses_size(), 7);
  EXPECT_NEAR(p->poses(0), 2.0, 1e-12);
  evict();
  v1::ComputeCartesianPathRequest creq;
  creq.set_skeleton_id(id);
  creq.add_start(0.3);
  creq.add_start(0.8);
  creq.set_frame("tip");
  creq.mutable_constrain_orientation()->set_value(false);
  v1::Pose* w = creq.add_waypoints();
  w->mutable_position()->set_x(1.2);
  w->mutable_position()->set_y(1.0);
  auto c = client.ComputeCartesianPath(creq);
  ASSERT_TRUE(c.ok()) << c.status();
  // The first miss counts; the next calls for the id are sent with the skeleton inline (the
  // client's kInlineWindow), so they never miss.
  EXPECT_GE(client.reregistrations(), 1);
  EXPECT_EQ(server.Stop(), 0);
}

// ---------------------------------------------------------------------------------------------
// CLI
// ---------------------------------------------------------------------------------------------

class AnimationCliTest : public AnimationTest {
 protected:
  std::string Cli() const {
    return testing::CliBinary() + " --server=" + server_->address() + " --compact ";
  }
};

TEST_F(AnimationCliTest, Interpolate) {
  const std::string id = RegisterOrDie(samples::PlanarTwoLink());
  auto [rc, out] = RunStdout(
      Cli() + "interpolate --skeleton_id=" + id +
      " --keys='[{\"time\":0,\"configuration\":[0,0]},{\"time\":1,\"configuration\":[1,-1]}]'"
      " --rate=4");
  EXPECT_EQ(rc, 0) << out;
  EXPECT_TRUE(absl::StrContains(out, "\"count\":5")) << out;
  EXPECT_TRUE(absl::StrContains(out, "\"positions\":[0,0,0.25,-0.25,0.5,-0.5,0.75,-0.75,1,-1]"))
      << out;
  auto [bad_rc, bad_out] = RunStdout(Cli() + "interpolate --skeleton_id=" + id +
                                     " --keys='[{\"time\":0,\"configuration\":[0,0]}]'"
                                     " --scalar=quintic 2>&1");
  EXPECT_EQ(bad_rc, 2) << bad_out;  // a value outside the flag's set: a usage error
  EXPECT_TRUE(absl::StrContains(bad_out, "--scalar")) << bad_out;
}

TEST_F(AnimationCliTest, Motion) {
  const std::string dir = testing::ModelsDir();
  const std::string path = dir + kClip;
  if (dir.empty() || testing::ReadFileOrEmpty(path).empty()) {
    GTEST_SKIP() << "BVH clip absent (" << path << "): CLI motion test skipped";
  }
  auto [rc, out] =
      RunStdout(Cli() + "motion --bvh=" + path + " --frames=Hips,LeftAnkle --every=10");
  EXPECT_EQ(rc, 0) << out.substr(0, 500);
  EXPECT_TRUE(absl::StrContains(out, "\"clip_frames\":994")) << out.substr(0, 500);
  EXPECT_TRUE(absl::StrContains(out, "\"frames\":[\"Hips\",\"LeftAnkle\"]")) << out.substr(0, 500);
  EXPECT_TRUE(absl::StrContains(out, ",980,990]")) << out.substr(0, 500);  // 100 frames played
  auto [bad_rc, bad_out] = RunStdout(Cli() + "motion --bvh=" + path + " --frames=NoSuchBone 2>&1");
  EXPECT_EQ(bad_rc, 5) << bad_out;  // NOT_FOUND
}

TEST_F(AnimationCliTest, CartesianPath) {
  const Skeleton skeleton = samples::Ur5Dh();
  const std::string id = RegisterOrDie(skeleton);
  std::shared_ptr<const Model> model = Compile(skeleton);
  ASSERT_NE(model, nullptr);
  Eigen::VectorXd q(6);
  q << 0.1, -1.2, 1.4, -1.5, -1.57, 0.2;
  Workspace ws(*model);
  ASSERT_TRUE(ForwardKinematics(*model, ws, q).ok());
  const Pose& p = ws.world_T_frame[model->frame_by_name.at("tool0")];
  const Eigen::Quaterniond o(p.rotation);
  const std::string waypoint =
      absl::StrCat("[{\"position\":{\"x\":", p.translation.x(), ",\"y\":", p.translation.y(),
                   ",\"z\":", p.translation.z() - 0.1, "},\"orientation\":{\"w\":", o.w(),
                   ",\"x\":", o.x(), ",\"y\":", o.y(), ",\"z\":", o.z(), "}}]");
  auto [rc, out] = RunStdout(Cli() + "cartesian-path --skeleton_id=" + id +
                             " --start='[0.1,-1.2,1.4,-1.5,-1.57,0.2]' --frame=tool0"
                             " --waypoints='" +
                             waypoint + "'");
  EXPECT_EQ(rc, 0) << out;
  EXPECT_TRUE(absl::StrContains(out, "CARTESIAN_PATH_STOP_COMPLETED")) << out;
  EXPECT_TRUE(absl::StrContains(out, "\"fraction\":1")) << out;
  auto [bad_rc, bad_out] = RunStdout(Cli() + "cartesian-path --skeleton_id=" + id +
                                     " --start='[0.1,-1.2,1.4,-1.5,-1.57,0.2]' --frame=tool0"
                                     " --waypoints='[]' 2>&1");
  EXPECT_EQ(bad_rc, 3) << bad_out;  // INVALID_ARGUMENT: no waypoints
  EXPECT_TRUE(absl::StrContains(bad_out, "waypoints")) << bad_out;
}

}  // namespace
}  // namespace kin
