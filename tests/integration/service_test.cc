// SPDX-License-Identifier: Apache-2.0
// File: tests/integration/service_test.cc
//
// Integration tests of the kinematics service: the real kinematics-server binary on a loopback
// port, driven through the client library (kinematics/client.h). Answers are checked
// against the lecture's closed forms for the 2-link arm and against the in-process library.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <grpcpp/create_channel.h>
#include <grpcpp/security/credentials.h>
#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "absl/time/clock.h"
#include "kinematics/client.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/ik/ik.h"
#include "kinematics/jacobian.h"
#include "kinematics/model.h"
#include "kinematics/samples.h"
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

constexpr double kL1 = 1.0;
constexpr double kL2 = 1.0;

#define EXPECT_CODE(expr, expected_code)                                                     \
  do {                                                                                       \
    const auto& result_ = (expr);                                                            \
    EXPECT_EQ(result_.status().code(), absl::StatusCode::expected_code) << result_.status(); \
  } while (0)

// Two position targets for the same frame 10 cm apart: no configuration meets both, so a solve
// keeps restarting until its budget runs out.
void AddConflictingTargets(v1::IkProblem* problem) {
  for (double x : {0.3, 0.4}) {
    v1::IkTarget* t = problem->add_targets();
    t->set_frame("flange");
    t->mutable_position()->set_x(x);
    t->mutable_position()->set_z(0.7);
  }
}

class ServiceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = testing::StartSharedServer(
        {"--max_batch=5000", "--max_dof=100", "--max_ik_timeout_ms=5000", "--log_errors=false"});
  }
  static void TearDownTestSuite() { testing::StopSharedServer(server_); }
  void SetUp() override {
    ASSERT_NE(server_, nullptr);
    client_ = std::make_unique<KinematicsClient>(server_->address());
    auto r = client_->RegisterSkeleton(ToProto(samples::PlanarTwoLink(kL1, kL2)));
    ASSERT_TRUE(r.ok()) << r.status();
    two_link_ = r->info().skeleton_id();
    auto iiwa = client_->RegisterSkeleton(ToProto(samples::Iiwa14Dh()));
    ASSERT_TRUE(iiwa.ok()) << iiwa.status();
    iiwa_ = iiwa->info().skeleton_id();
  }

  static ServerProcess* server_;
  std::unique_ptr<KinematicsClient> client_;
  std::string two_link_;
  std::string iiwa_;
};
ServerProcess* ServiceTest::server_ = nullptr;

// ---------------------------------------------------------------------------------------------
// Every RPC
// ---------------------------------------------------------------------------------------------

TEST_F(ServiceTest, HealthIsServing) {
  auto status = client_->Health();
  ASSERT_TRUE(status.ok()) << status.status();
  EXPECT_EQ(*status, grpc::health::v1::HealthCheckResponse::SERVING);
  auto named = client_->Health("kinematics.v1.Kinematics");
  ASSERT_TRUE(named.ok()) << named.status();
}

TEST_F(ServiceTest, RegisterIsContentAddressed) {
  auto again = client_->RegisterSkeleton(ToProto(samples::PlanarTwoLink(kL1, kL2)));
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->info().skeleton_id(), two_link_);
  EXPECT_TRUE(again->already_registered());
  EXPECT_EQ(again->info().skeleton_id().size(), 64u);
  EXPECT_EQ(again->info().nq(), 2);
  EXPECT_EQ(again->info().nv(), 2);
  // Frames listed in another order: the same normalized skeleton, hence the same id.
  v1::Skeleton reversed = ToProto(samples::PlanarTwoLink(kL1, kL2));
  std::reverse(reversed.mutable_frames()->begin(), reversed.mutable_frames()->end());
  auto r = client_->RegisterSkeleton(reversed);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->info().skeleton_id(), two_link_);
  // A different arm gets a different id.
  auto other = client_->RegisterSkeleton(ToProto(samples::PlanarTwoLink(1.0, 0.5)));
  ASSERT_TRUE(other.ok()) << other.status();
  EXPECT_NE(other->info().skeleton_id(), two_link_);
}

TEST_F(ServiceTest, SameIdAcrossServers) {
  // A second server (another "replica", fresh process) gives the same id to the same skeleton,
  // including the server's preloaded copy of the sample.
  ServerProcess replica({"--preload_samples=false"});
  ASSERT_TRUE(replica.ok());
  KinematicsClient other(replica.address());
  auto r = other.RegisterSkeleton(ToProto(samples::PlanarTwoLink(kL1, kL2)));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->info().skeleton_id(), two_link_);
  EXPECT_EQ(replica.Stop(), 0);
}

TEST_F(ServiceTest, GetSkeletonReturnsTheNormalizedSkeleton) {
  auto r = client_->GetSkeleton(iiwa_);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->info().skeleton_id(), iiwa_);
  EXPECT_EQ(r->info().nq(), 7);
  EXPECT_EQ(r->skeleton().frames_size(), r->info().frame_names_size());
  // Registering the normalized skeleton gives the same id.
  auto again = client_->RegisterSkeleton(r->skeleton());
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->info().skeleton_id(), iiwa_);
}

TEST_F(ServiceTest, ForwardKinematicsMatchesTheClosedForm) {
  const double t1 = 0.3, t2 = -0.7;
  auto r = client_->ForwardKinematics(two_link_, {t1, t2}, {"tip"});
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->num_configurations(), 1);
  ASSERT_EQ(r->pose_size(), 7);
  ASSERT_EQ(r->poses_size(), 7);
  EXPECT_NEAR(r->poses(0), kL1 * std::cos(t1) + kL2 * std::cos(t1 + t2), 1e-12);
  EXPECT_NEAR(r->poses(1), kL1 * std::sin(t1) + kL2 * std::sin(t1 + t2), 1e-12);
  EXPECT_NEAR(r->poses(2), 0.0, 1e-12);
  // Orientation: rotation of t1 + t2 about z.
  EXPECT_NEAR(r->poses(3), std::cos((t1 + t2) / 2), 1e-12);
  EXPECT_NEAR(std::abs(r->poses(6)), std::abs(std::sin((t1 + t2) / 2)), 1e-12);
}

TEST_F(ServiceTest, ForwardKinematicsBatchAllFramesReferenceAndMatrix) {
  v1::ForwardKinematicsRequest req;
  req.set_skeleton_id(two_link_);
  const std::vector<double> q = {0.1, 0.2, 1.0, -1.0, -2.0, 0.5};
  req.mutable_configurations()->Assign(q.begin(), q.end());
  req.set_layout(v1::POSE_LAYOUT_MATRIX_4X4);
  auto r = client_->ForwardKinematics(req);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->num_configurations(), 3);
  const int frames = r->frames_size();
  ASSERT_EQ(r->poses_size(), 3 * frames * 16);
  int tip = -1;
  for (int i = 0; i < frames; ++i) {
    if (r->frames(i) == "tip") tip = i;
  }
  ASSERT_GE(tip, 0);
  for (int k = 0; k < 3; ++k) {
    const double* m = r->poses().data() + (k * frames + tip) * 16;
    const double t1 = q[2 * k], t2 = q[2 * k + 1];
    EXPECT_NEAR(m[3], kL1 * std::cos(t1) + kL2 * std::cos(t1 + t2), 1e-12);
    EXPECT_NEAR(m[7], kL1 * std::sin(t1) + kL2 * std::sin(t1 + t2), 1e-12);
    EXPECT_NEAR(m[0], std::cos(t1 + t2), 1e-12);
    EXPECT_NEAR(m[4], std::sin(t1 + t2), 1e-12);
    EXPECT_EQ(m[15], 1.0);
  }
  // The tip in the frame of the first link's child: only the second joint matters.
  auto model = CompileSkeleton(samples::PlanarTwoLink(kL1, kL2));
  ASSERT_TRUE(model.ok());
  const std::string ref = (*model)->frame_names[(*model)->dof_frame[1]];
  v1::ForwardKinematicsRequest rel;
  rel.set_skeleton_id(two_link_);
  rel.add_configurations(0.9);
  rel.add_configurations(0.4);
  rel.add_frames("tip");
  rel.set_reference_frame(ref);
  auto rr = client_->ForwardKinematics(rel);
  ASSERT_TRUE(rr.ok()) << rr.status();
  Workspace ws(**model);
  Eigen::Vector2d qq(0.9, 0.4);
  auto expected =
      ComputeFramePose(**model, ws, qq, *(*model)->FindFrame("tip"), *(*model)->FindFrame(ref));
  ASSERT_TRUE(expected.ok());
  EXPECT_NEAR(rr->poses(0), expected->translation.x(), 1e-12);
  EXPECT_NEAR(rr->poses(1), expected->translation.y(), 1e-12);
}

TEST_F(ServiceTest, LargeBatchForwardKinematicsMatchesTheLibrary) {
  // 5000 configurations: large enough for the server to split the batch over its workers.
  auto model = CompileSkeleton(samples::Iiwa14Dh());
  ASSERT_TRUE(model.ok());
  const Model& m = **model;
  Workspace ws(m);
  Rng rng(99);
  const int n = 5000;
  std::vector<double> q;
  for (int k = 0; k < n; ++k) {
    const Eigen::VectorXd c = RandomConfiguration(m, rng);
    q.insert(q.end(), c.data(), c.data() + c.size());
  }
  auto r = client_->ForwardKinematics(iiwa_, q, {"flange"});
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->poses_size(), n * 7);
  const FrameIndex flange = *m.FindFrame("flange");
  int mismatches = 0;
  for (int k = 0; k < n; ++k) {
    auto e = ComputeFramePose(m, ws, Eigen::Map<const Eigen::VectorXd>(&q[k * m.nq], m.nq), flange);
    ASSERT_TRUE(e.ok());
    for (int i = 0; i < 3; ++i) {
      if (std::abs(r->poses(k * 7 + i) - e->translation[i]) > 1e-12) ++mismatches;
    }
  }
  EXPECT_EQ(mismatches, 0);
  // A bad value deep in the batch is reported with its index.
  q[4500 * m.nq + 2] = std::nan("");
  auto bad = client_->ForwardKinematics(iiwa_, q, {"flange"});
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(bad.status().message(), "configurations[4500]")) << bad.status();
}

TEST_F(ServiceTest, JacobianMatchesTheClosedForm) {
  const double t1 = 0.4, t2 = 0.9;
  auto r = client_->ComputeJacobian(two_link_, {t1, t2}, "tip");
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->rows(), 6);
  ASSERT_EQ(r->cols(), 2);
  const double s1 = std::sin(t1), c1 = std::cos(t1);
  const double s12 = std::sin(t1 + t2), c12 = std::cos(t1 + t2);
  const double expected[6][2] = {{-kL1 * s1 - kL2 * s12, -kL2 * s12},
                                 {kL1 * c1 + kL2 * c12, kL2 * c12},
                                 {0, 0},
                                 {0, 0},
                                 {0, 0},
                                 {1, 1}};
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 2; ++j) EXPECT_NEAR(r->jacobian(i * 2 + j), expected[i][j], 1e-12);
  }
}

TEST_F(ServiceTest, SolveIkReachesTheTarget) {
  v1::SolveIkRequest req;
  req.set_skeleton_id(two_link_);
  v1::IkProblem* p = req.add_problems();
  p->add_seed(0.3);
  p->add_seed(0.3);
  v1::IkTarget* t = p->add_targets();
  t->set_frame("tip");
  t->mutable_position()->set_x(1.2);
  t->mutable_position()->set_y(0.6);
  // A second problem with the closed form: both elbow branches.
  v1::IkProblem* p2 = req.add_problems();
  *p2 = *p;
  auto r = client_->SolveIk(req);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->results_size(), 2);
  for (const v1::IkResult& res : r->results()) {
    EXPECT_TRUE(res.converged());
    EXPECT_EQ(res.stop_reason(), v1::STOP_REASON_CONVERGED);
    ASSERT_EQ(res.configuration_size(), 2);
    const double t1 = res.configuration(0), t2 = res.configuration(1);
    EXPECT_NEAR(kL1 * std::cos(t1) + kL2 * std::cos(t1 + t2), 1.2, 1e-5);
    EXPECT_NEAR(kL1 * std::sin(t1) + kL2 * std::sin(t1 + t2), 0.6, 1e-5);
    // Al-Kashi: cos(t2) = (x^2 + y^2 - l1^2 - l2^2) / (2 l1 l2).
    EXPECT_NEAR(std::cos(t2), (1.2 * 1.2 + 0.6 * 0.6 - 2.0) / 2.0, 1e-5);
  }
  req.mutable_options()->set_method(v1::IK_METHOD_ANALYTIC_2LINK);
  auto a = client_->SolveIk(req);
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_EQ(a->results(0).method(), v1::IK_METHOD_ANALYTIC_2LINK);
  EXPECT_EQ(a->results(0).branches_size(), 2);
}

TEST_F(ServiceTest, UnreachableIkIsOkNotConverged) {
  v1::SolveIkRequest req;
  req.set_skeleton_id(two_link_);
  v1::IkTarget* t = req.add_problems()->add_targets();
  t->set_frame("tip");
  t->mutable_position()->set_x(5.0);
  auto r = client_->SolveIk(req);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->results(0).converged());
  EXPECT_NEAR(r->results(0).position_error(), 3.0, 1e-3);
}

TEST_F(ServiceTest, IkSessionFollowsAMovingTargetWithoutJumps) {
  auto model = CompileSkeleton(samples::Iiwa14Dh());
  ASSERT_TRUE(model.ok());
  Workspace ws(**model);
  Eigen::VectorXd q0 = MidRangeConfiguration(**model);
  q0[1] = 0.5;
  q0[3] = -1.0;
  q0[5] = 0.7;
  const FrameIndex flange = *(*model)->FindFrame("flange");
  auto start = ComputeFramePose(**model, ws, q0, flange);
  ASSERT_TRUE(start.ok());

  v1::IkSessionOpen open;
  open.set_skeleton_id(iiwa_);
  open.mutable_seed()->Assign(q0.data(), q0.data() + q0.size());
  open.mutable_options()->set_timeout_ms(50);
  auto session = client_->OpenIkSession(open, absl::Seconds(60));
  ASSERT_TRUE(session.ok()) << session.status();
  EXPECT_EQ((*session)->info().nq(), 7);

  Eigen::VectorXd previous = q0;
  const Eigen::Quaterniond orientation(start->rotation);
  double max_step = 0;
  const int kSteps = 200;
  for (int i = 1; i <= kSteps; ++i) {
    const double a = 2 * M_PI * i / kSteps;
    const Eigen::Vector3d p =
        start->translation + 0.1 * Eigen::Vector3d(std::cos(a) - 1.0, std::sin(a), 0.0);
    v1::IkTarget target;
    target.set_frame("flange");
    target.mutable_position()->set_x(p.x());
    target.mutable_position()->set_y(p.y());
    target.mutable_position()->set_z(p.z());
    target.mutable_orientation()->set_w(orientation.w());
    target.mutable_orientation()->set_x(orientation.x());
    target.mutable_orientation()->set_y(orientation.y());
    target.mutable_orientation()->set_z(orientation.z());
    auto result = (*session)->Solve(target);
    ASSERT_TRUE(result.ok()) << "step " << i << ": " << result.status();
    ASSERT_TRUE(result->converged()) << "step " << i;
    Eigen::Map<const Eigen::VectorXd> q(result->configuration().data(), 7);
    max_step = std::max(max_step, (q - previous).cwiseAbs().maxCoeff());
    // The solution really reaches the target (checked in-process).
    auto pose = ComputeFramePose(**model, ws, q, flange);
    ASSERT_TRUE(pose.ok());
    EXPECT_LT((pose->translation - p).norm(), 1e-4) << "step " << i;
    previous = q;
  }
  // The target moves 2 pi 0.1 / 200 = 3.1 mm per step: joints move a few milliradians, never a
  // branch change.
  EXPECT_LT(max_step, 0.1);
  EXPECT_TRUE((*session)->Close().ok());
}

TEST_F(ServiceTest, InlineSkeletonsAreCachedUnderTheirId) {
  // A skeleton the server has never seen, sent inline with an FK request.
  const Skeleton arm = samples::PlanarThreeLink(0.7, 0.6, 0.5);
  v1::ForwardKinematicsRequest req;
  *req.mutable_inline_skeleton()->mutable_skeleton() = ToProto(arm);
  req.add_configurations(0.0);
  req.add_configurations(0.0);
  req.add_configurations(0.0);
  req.add_frames("tip");
  auto r = client_->ForwardKinematics(req);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_NEAR(r->poses(0), 1.8, 1e-12);
  ASSERT_EQ(r->skeleton_id().size(), 64u);
  // It is now registered under that id.
  auto got = client_->GetSkeleton(r->skeleton_id());
  ASSERT_TRUE(got.ok()) << got.status();
  auto reg = client_->RegisterSkeleton(ToProto(arm));
  ASSERT_TRUE(reg.ok());
  EXPECT_TRUE(reg->already_registered());
  EXPECT_EQ(reg->info().skeleton_id(), r->skeleton_id());
  // Inline URDF for the Jacobian and IK, too.
  const std::string dir = testing::ModelsDir();
  if (dir.empty()) GTEST_SKIP() << "shared models absent: inline URDF part skipped";
  v1::ComputeJacobianRequest jreq;
  jreq.mutable_inline_skeleton()->set_urdf(testing::ReadFileOrEmpty(dir + "/urdf/ur5.urdf"));
  for (int i = 0; i < 6; ++i) jreq.add_configuration(0.1 * i);
  jreq.set_frame("tool0");
  auto j = client_->ComputeJacobian(jreq);
  ASSERT_TRUE(j.ok()) << j.status();
  EXPECT_EQ(j->cols(), 6);
}

TEST_F(ServiceTest, RegistersBvhText) {
  const std::string dir = testing::ModelsDir();
  if (dir.empty()) GTEST_SKIP() << "shared models absent: BVH registration skipped";
  v1::SkeletonSource source;
  source.set_bvh(testing::ReadFileOrEmpty(dir + "/bvh/cmu_131_01.bvh"));
  source.set_bvh_scale(0.01);
  auto r = client_->Register(source);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->info().nq(), 96);  // 6 root channels + 30 joints x 3 (SOURCES.md)
  std::vector<double> q(96, 0.0);
  auto fk = client_->ForwardKinematics(r->info().skeleton_id(), q, {"Hips"});
  EXPECT_TRUE(fk.ok()) << fk.status();
  v1::SkeletonSource bad;
  bad.set_bvh("HIERARCHY\nROOT Hips\n{\n");
  EXPECT_CODE(client_->Register(bad), kInvalidArgument);
  v1::SkeletonSource bad_scale = source;
  bad_scale.set_bvh_scale(-1);
  EXPECT_CODE(client_->Register(bad_scale), kInvalidArgument);
}

// SkeletonInfo.joint_continuous, one per joint: true for a continuous joint alone, not for a
// limited revolute or a prismatic joint, nor for a continuous leader that its mimic's own
// <limit> bounds. That leader's limits are the mimic's mapped back, by hand: -0.5 q in
// [-0.25, 0.5]  <=>  q in [-1, 0.5]. A message skeleton (the 2-link sample: unbounded revolute
// joints) is marked the same way.
TEST_F(ServiceTest, SkeletonInfoMarksContinuousJoints) {
  const std::string urdf = R"(<robot name="continuous_marks">
  <link name="base"/><link name="a"/><link name="b"/><link name="c"/><link name="d"/>
  <link name="e"/>
  <joint name="spin" type="continuous"><parent link="base"/><child link="a"/>
    <axis xyz="0 0 1"/></joint>
  <joint name="elbow" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="slide" type="prismatic"><parent link="b"/><child link="c"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.2" effort="1" velocity="1"/></joint>
  <joint name="wrist" type="continuous"><parent link="c"/><child link="d"/>
    <axis xyz="0 0 1"/></joint>
  <joint name="finger" type="revolute"><parent link="d"/><child link="e"/><axis xyz="0 0 1"/>
    <limit lower="-0.25" upper="0.5" effort="1" velocity="1"/>
    <mimic joint="wrist" multiplier="-0.5" offset="0"/></joint>
</robot>)";
  auto r = client_->RegisterUrdf(urdf);
  ASSERT_TRUE(r.ok()) << r.status();
  auto got = client_->GetSkeleton(r->info().skeleton_id());
  ASSERT_TRUE(got.ok()) << got.status();
  for (const v1::SkeletonInfo& info : {r->info(), got->info()}) {
    ASSERT_EQ(info.joint_names_size(), 4);  // the mimic owns no value
    ASSERT_EQ(info.joint_continuous_size(), info.joint_names_size());
    ASSERT_EQ(info.lower_size(), 4);
    for (int j = 0; j < info.joint_names_size(); ++j) {
      const std::string& name = info.joint_names(j);
      EXPECT_EQ(info.joint_continuous(j), name == "spin") << name;
      const int v = info.joint_q_index(j);  // = its DOF index: scalar joints only
      if (name == "spin") {
        EXPECT_EQ(info.lower(v), -INFINITY);
        EXPECT_EQ(info.upper(v), INFINITY);
      }
      if (name == "wrist") {
        EXPECT_EQ(info.lower(v), -1.0);
        EXPECT_EQ(info.upper(v), 0.5);
      }
    }
  }
  auto two_link = client_->GetSkeleton(two_link_);
  ASSERT_TRUE(two_link.ok()) << two_link.status();
  ASSERT_EQ(two_link->info().joint_continuous_size(), 2);
  EXPECT_TRUE(two_link->info().joint_continuous(0));
  EXPECT_TRUE(two_link->info().joint_continuous(1));
  // A mimic whose own limits leave its leader no value is refused, naming both joints: -0.5 q
  // in [0.75, 0.8] needs q in [-1.6, -1.5], which misses the leader's [-1, 1].
  const std::string refused = R"(<robot name="refused">
  <link name="base"/><link name="d"/><link name="e"/>
  <joint name="wrist" type="revolute"><parent link="base"/><child link="d"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="finger" type="revolute"><parent link="d"/><child link="e"/><axis xyz="0 0 1"/>
    <limit lower="0.75" upper="0.8" effort="1" velocity="1"/>
    <mimic joint="wrist" multiplier="-0.5" offset="0"/></joint>
</robot>)";
  auto bad = client_->RegisterUrdf(refused);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument) << bad.status();
  EXPECT_TRUE(absl::StrContains(bad.status().message(), "joint 'finger' mimics 'wrist'"))
      << bad.status();
}

// ---------------------------------------------------------------------------------------------
// Error paths, each with its exact code
// ---------------------------------------------------------------------------------------------

TEST_F(ServiceTest, RegisterErrors) {
  v1::SkeletonSource empty;
  EXPECT_CODE(client_->Register(empty), kInvalidArgument);
  EXPECT_CODE(client_->RegisterUrdf("<robot name='x'><link name="), kInvalidArgument);
  EXPECT_CODE(client_->RegisterUrdf(""), kInvalidArgument);

  v1::Skeleton dup = ToProto(samples::PlanarTwoLink());
  dup.mutable_frames(2)->set_name(dup.frames(1).name());
  EXPECT_CODE(client_->RegisterSkeleton(dup), kInvalidArgument);

  v1::Skeleton cycle = ToProto(samples::PlanarTwoLink());
  cycle.mutable_frames(0)->set_parent(cycle.frames(cycle.frames_size() - 1).name());
  cycle.mutable_frames(0)->set_type(v1::JOINT_TYPE_FIXED);
  EXPECT_CODE(client_->RegisterSkeleton(cycle), kInvalidArgument);

  v1::Skeleton zero_axis = ToProto(samples::PlanarTwoLink());
  for (v1::Frame& f : *zero_axis.mutable_frames()) {
    if (f.type() == v1::JOINT_TYPE_REVOLUTE) f.mutable_axis()->Clear();
  }
  // An explicitly zero axis (set but all zero).
  for (v1::Frame& f : *zero_axis.mutable_frames()) {
    if (f.type() == v1::JOINT_TYPE_REVOLUTE) f.mutable_axis()->set_x(0.0);
  }
  EXPECT_CODE(client_->RegisterSkeleton(zero_axis), kInvalidArgument);

  v1::Skeleton bad_enum = ToProto(samples::PlanarTwoLink());
  bad_enum.mutable_frames(1)->set_type(static_cast<v1::JointType>(99));
  auto r = client_->RegisterSkeleton(bad_enum);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(r.status().message(), "99")) << r.status();

  v1::Skeleton nan = ToProto(samples::PlanarTwoLink());
  nan.mutable_frames(1)->mutable_position()->set_x(std::nan(""));
  EXPECT_CODE(client_->RegisterSkeleton(nan), kInvalidArgument);

  v1::Skeleton quat = ToProto(samples::PlanarTwoLink());
  quat.mutable_frames(1)->mutable_orientation()->set_w(2.0);
  EXPECT_CODE(client_->RegisterSkeleton(quat), kInvalidArgument);

  // 120 revolute joints: more than --max_dof=100.
  Skeleton chain;
  chain.name = "chain120";
  FrameSpec base;
  base.name = "base";
  chain.frames.push_back(base);
  for (int i = 0; i < 120; ++i) {
    FrameSpec f;
    f.name = "l" + std::to_string(i);
    f.parent = i == 0 ? "base" : "l" + std::to_string(i - 1);
    f.type = JointType::kRevolute;
    f.position = Eigen::Vector3d(0.1, 0, 0);
    chain.frames.push_back(f);
  }
  EXPECT_CODE(client_->RegisterSkeleton(ToProto(chain)), kResourceExhausted);
}

TEST_F(ServiceTest, GetSkeletonErrors) {
  EXPECT_CODE(client_->GetSkeleton(""), kInvalidArgument);
  auto r = client_->GetSkeleton(std::string(64, 'a'));
  EXPECT_EQ(r.status().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(absl::StrContains(r.status().message(), "register")) << r.status();
}

TEST_F(ServiceTest, ForwardKinematicsErrors) {
  EXPECT_CODE(client_->ForwardKinematics(std::string(64, 'b'), {0.0, 0.0}), kNotFound);
  v1::ForwardKinematicsRequest no_ref;
  no_ref.add_configurations(0);
  EXPECT_CODE(client_->ForwardKinematics(no_ref), kInvalidArgument);
  EXPECT_CODE(client_->ForwardKinematics(two_link_, {0.0, 0.0, 1.0}), kInvalidArgument);
  EXPECT_CODE(client_->ForwardKinematics(two_link_, {}), kInvalidArgument);
  EXPECT_CODE(client_->ForwardKinematics(two_link_, {0.0, std::nan("")}), kInvalidArgument);
  EXPECT_CODE(client_->ForwardKinematics(two_link_, {0.0, INFINITY}), kInvalidArgument);
  EXPECT_CODE(client_->ForwardKinematics(two_link_, {0.0, 0.0}, {"no_such_frame"}), kNotFound);
  v1::ForwardKinematicsRequest bad_ref;
  bad_ref.set_skeleton_id(two_link_);
  bad_ref.add_configurations(0);
  bad_ref.add_configurations(0);
  bad_ref.set_reference_frame("nowhere");
  EXPECT_CODE(client_->ForwardKinematics(bad_ref), kNotFound);
  v1::ForwardKinematicsRequest bad_layout = bad_ref;
  bad_layout.clear_reference_frame();
  bad_layout.set_layout(static_cast<v1::PoseLayout>(7));
  EXPECT_CODE(client_->ForwardKinematics(bad_layout), kInvalidArgument);
  // 5001 configurations: past --max_batch=5000.
  std::vector<double> big(2 * 5001, 0.1);
  EXPECT_CODE(client_->ForwardKinematics(two_link_, big), kResourceExhausted);
  // The message names the field and value.
  auto r = client_->ForwardKinematics(two_link_, {0.0, 0.0, 1.0});
  EXPECT_TRUE(absl::StrContains(r.status().message(), "configurations")) << r.status();
  EXPECT_TRUE(absl::StrContains(r.status().message(), "3")) << r.status();
}

TEST_F(ServiceTest, JacobianErrors) {
  EXPECT_CODE(client_->ComputeJacobian(two_link_, {0.0}, "tip"), kInvalidArgument);
  EXPECT_CODE(client_->ComputeJacobian(two_link_, {0.0, 0.0}, ""), kInvalidArgument);
  EXPECT_CODE(client_->ComputeJacobian(two_link_, {0.0, 0.0}, "elbow?"), kNotFound);
  EXPECT_CODE(client_->ComputeJacobian(std::string(64, 'c'), {0.0, 0.0}, "tip"), kNotFound);
  v1::ComputeJacobianRequest req;
  req.set_skeleton_id(two_link_);
  req.add_configuration(0);
  req.add_configuration(0);
  req.set_frame("tip");
  req.mutable_point()->set_y(std::nan(""));
  EXPECT_CODE(client_->ComputeJacobian(req), kInvalidArgument);
  req.clear_point();
  req.set_expressed_in("nope");
  EXPECT_CODE(client_->ComputeJacobian(req), kNotFound);
}

TEST_F(ServiceTest, SolveIkErrors) {
  v1::SolveIkRequest base;
  base.set_skeleton_id(two_link_);
  v1::IkTarget* t = base.add_problems()->add_targets();
  t->set_frame("tip");
  t->mutable_position()->set_x(1.0);

  v1::SolveIkRequest none = base;
  none.clear_problems();
  EXPECT_CODE(client_->SolveIk(none), kInvalidArgument);

  v1::SolveIkRequest no_goal = base;
  no_goal.mutable_problems(0)->mutable_targets(0)->clear_position();
  EXPECT_CODE(client_->SolveIk(no_goal), kInvalidArgument);

  v1::SolveIkRequest no_target = base;
  no_target.mutable_problems(0)->clear_targets();
  EXPECT_CODE(client_->SolveIk(no_target), kInvalidArgument);

  v1::SolveIkRequest bad_quat = base;
  bad_quat.mutable_problems(0)->mutable_targets(0)->mutable_orientation()->set_w(0.5);
  EXPECT_CODE(client_->SolveIk(bad_quat), kInvalidArgument);

  v1::SolveIkRequest nan = base;
  nan.mutable_problems(0)->mutable_targets(0)->mutable_position()->set_y(NAN);
  EXPECT_CODE(client_->SolveIk(nan), kInvalidArgument);

  v1::SolveIkRequest frame = base;
  frame.mutable_problems(0)->mutable_targets(0)->set_frame("hand");
  EXPECT_CODE(client_->SolveIk(frame), kNotFound);

  v1::SolveIkRequest seed = base;
  seed.mutable_problems(0)->add_seed(0.0);
  EXPECT_CODE(client_->SolveIk(seed), kInvalidArgument);

  v1::SolveIkRequest negative = base;
  negative.mutable_options()->set_timeout_ms(-1);
  EXPECT_CODE(client_->SolveIk(negative), kInvalidArgument);

  v1::SolveIkRequest too_long = base;
  too_long.mutable_options()->set_timeout_ms(6000);  // --max_ik_timeout_ms=5000
  EXPECT_CODE(client_->SolveIk(too_long), kInvalidArgument);

  v1::SolveIkRequest method = base;
  method.mutable_options()->set_method(static_cast<v1::IkMethod>(42));
  EXPECT_CODE(client_->SolveIk(method), kInvalidArgument);

  v1::SolveIkRequest tolerance = base;
  tolerance.mutable_options()->set_position_tolerance(-1e-3);
  EXPECT_CODE(client_->SolveIk(tolerance), kInvalidArgument);

  v1::SolveIkRequest locked = base;
  locked.mutable_options()->add_locked_joints("no_such_joint");
  EXPECT_CODE(client_->SolveIk(locked), kNotFound);

  // The closed form on a 7-DOF arm.
  v1::SolveIkRequest analytic;
  analytic.set_skeleton_id(iiwa_);
  analytic.mutable_options()->set_method(v1::IK_METHOD_ANALYTIC_2LINK);
  v1::IkTarget* at = analytic.add_problems()->add_targets();
  at->set_frame("flange");
  at->mutable_position()->set_z(0.8);
  EXPECT_CODE(client_->SolveIk(analytic), kInvalidArgument);
}

TEST_F(ServiceTest, IkSessionErrors) {
  // Opening on an unknown id.
  v1::IkSessionOpen open;
  open.set_skeleton_id(std::string(64, 'd'));
  EXPECT_CODE(client_->OpenIkSession(open), kNotFound);
  // Targets before open: raw stream.
  {
    grpc::ClientContext ctx;
    auto stream = client_->stub().IkSession(&ctx);
    v1::IkSessionRequest req;
    req.mutable_targets()->add_targets()->set_frame("tip");
    stream->Write(req);
    v1::IkSessionResponse resp;
    EXPECT_FALSE(stream->Read(&resp));
    EXPECT_EQ(stream->Finish().error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  }
  // A bad target ends the session with INVALID_ARGUMENT.
  open.set_skeleton_id(two_link_);
  auto session = client_->OpenIkSession(open);
  ASSERT_TRUE(session.ok()) << session.status();
  v1::IkTarget target;
  target.set_frame("tip");
  EXPECT_CODE((*session)->Solve(target), kInvalidArgument);
}

TEST_F(ServiceTest, IkAnswersWithinTheCallDeadline) {
  // Two targets no configuration satisfies together and a 5 s budget, under a 1 s call
  // deadline: the answer is the best so far, before the deadline.
  v1::SolveIkRequest req;
  req.set_skeleton_id(iiwa_);
  req.mutable_options()->set_timeout_ms(5000);
  req.mutable_options()->set_max_iterations(2000000000);
  req.mutable_options()->set_max_restarts(1000000000);
  AddConflictingTargets(req.add_problems());
  auto r = client_->SolveIk(req, {absl::Seconds(1)});
  // OK (not DEADLINE_EXCEEDED, which the client's own deadline would give) means the answer
  // arrived before the 1 s deadline, far below the 5 s budget; STOP_REASON_DEADLINE that the
  // solver stopped for the call's deadline. No wall-clock bound: a loaded machine may take
  // long to run this test, and the semantics hold all the same (lateness under load is
  // measured by kin-loadgen's ik_deadline scenario instead).
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->results(0).stop_reason(), v1::STOP_REASON_DEADLINE);
}

// ---------------------------------------------------------------------------------------------
// Concurrency: 16 client threads, answers equal to the in-process library's
// ---------------------------------------------------------------------------------------------

TEST_F(ServiceTest, SixteenThreadsOfMixedCallsMatchTheLibrary) {
  auto model = CompileSkeleton(samples::Iiwa14Dh());
  ASSERT_TRUE(model.ok());
  const Model& m = **model;
  std::atomic<int> failures{0};
  std::atomic<int> calls{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 16; ++t) {
    threads.emplace_back([&, t] {
      KinematicsClient client(server_->address());
      Workspace ws(m);
      IkWorkspace iws(m);
      Rng rng(1000 + t);
      Eigen::MatrixXd jacobian(6, m.nv);
      const FrameIndex flange = *m.FindFrame("flange");
      for (int i = 0; i < 40; ++i) {
        const Eigen::VectorXd q = RandomConfiguration(m, rng);
        switch ((t + i) % 3) {
          case 0: {
            auto r = client.ForwardKinematics(iiwa_, {q.data(), static_cast<size_t>(q.size())},
                                              {"flange"});
            auto e = ComputeFramePose(m, ws, q, flange);
            if (!r.ok() || !e.ok() || std::abs(r->poses(0) - e->translation.x()) > 1e-12 ||
                std::abs(r->poses(1) - e->translation.y()) > 1e-12 ||
                std::abs(r->poses(2) - e->translation.z()) > 1e-12) {
              ++failures;
            }
            break;
          }
          case 1: {
            auto r =
                client.ComputeJacobian(iiwa_, {q.data(), static_cast<size_t>(q.size())}, "flange");
            absl::Status s =
                ComputeJacobian(m, ws, q, flange, Eigen::Vector3d::Zero(), kRootFrame, jacobian);
            if (!r.ok() || !s.ok()) {
              ++failures;
              break;
            }
            for (int row = 0; row < 6; ++row) {
              for (int c = 0; c < m.nv; ++c) {
                if (std::abs(r->jacobian(row * m.nv + c) - jacobian(row, c)) > 1e-12) ++failures;
              }
            }
            break;
          }
          case 2: {
            // Target = FK of a random configuration; deterministic solver, generous budget.
            auto target = ComputeFramePose(m, ws, q, flange);
            v1::SolveIkRequest req;
            req.set_skeleton_id(iiwa_);
            req.mutable_options()->set_timeout_ms(2000);
            req.mutable_options()->set_random_seed(7);
            v1::IkTarget* pt = req.add_problems()->add_targets();
            pt->set_frame("flange");
            pt->mutable_position()->set_x(target->translation.x());
            pt->mutable_position()->set_y(target->translation.y());
            pt->mutable_position()->set_z(target->translation.z());
            auto r = client.SolveIk(req);
            IkRequest lreq;
            lreq.targets.resize(1);
            lreq.targets[0].frame = "flange";
            lreq.targets[0].position = target->translation;
            lreq.random_seed = 7;
            lreq.deadline = absl::Now() + absl::Seconds(2);
            auto e = SolveIk(m, iws, lreq);
            if (!r.ok() || !e.ok() || r->results(0).converged() != e->converged) {
              ++failures;
              break;
            }
            for (int k = 0; k < m.nq; ++k) {
              if (std::abs(r->results(0).configuration(k) - e->q[k]) > 1e-9) {
                ++failures;
                break;
              }
            }
            break;
          }
        }
        ++calls;
      }
    });
  }
  for (std::thread& th : threads) th.join();
  EXPECT_EQ(calls.load(), 16 * 40);
  EXPECT_EQ(failures.load(), 0);
}

// ---------------------------------------------------------------------------------------------
// Servers with their own flags
// ---------------------------------------------------------------------------------------------

TEST(ServiceCacheTest, EvictionThenTransparentReregistration) {
  ServerProcess server({"--max_skeletons=1", "--preload_samples=false", "--log_errors=false"});
  ASSERT_TRUE(server.ok());
  KinematicsClient client(server.address());
  auto a = client.RegisterSkeleton(ToProto(samples::PlanarTwoLink()));
  ASSERT_TRUE(a.ok()) << a.status();
  auto b = client.RegisterSkeleton(ToProto(samples::PlanarThreeLink()));
  ASSERT_TRUE(b.ok()) << b.status();
  // A client that never registered `a` sees the eviction as NOT_FOUND, saying to register.
  client::ClientOptions no_retry;
  no_retry.reregister = false;
  KinematicsClient plain(server.address(), no_retry);
  auto lost = plain.ForwardKinematics(a->info().skeleton_id(), {0.1, 0.2});
  EXPECT_EQ(lost.status().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(absl::StrContains(lost.status().message(), "register")) << lost.status();
  // The registering client re-registers transparently.
  EXPECT_EQ(client.reregistrations(), 0);
  auto fk = client.ForwardKinematics(a->info().skeleton_id(), {0.1, 0.2}, {"tip"});
  ASSERT_TRUE(fk.ok()) << fk.status();
  EXPECT_EQ(client.reregistrations(), 1);
  EXPECT_NEAR(fk->poses(0), std::cos(0.1) + std::cos(0.3), 1e-12);
  // And `b` was evicted in turn; its Jacobian and an IK session come back the same way.
  auto j = client.ComputeJacobian(b->info().skeleton_id(), {0.0, 0.0, 0.0}, "tip");
  ASSERT_TRUE(j.ok()) << j.status();
  EXPECT_EQ(client.reregistrations(), 2);
  v1::IkSessionOpen open;
  open.set_skeleton_id(a->info().skeleton_id());
  auto session = client.OpenIkSession(open);
  ASSERT_TRUE(session.ok()) << session.status();
  EXPECT_EQ(client.reregistrations(), 3);
  EXPECT_TRUE((*session)->Close().ok());
  EXPECT_EQ(server.Stop(), 0);
}

TEST(ServiceLimitsTest, MessageSizeAndSessionLimits) {
  ServerProcess server({"--max_message_mb=1", "--max_sessions=1", "--log_errors=false"});
  ASSERT_TRUE(server.ok());
  KinematicsClient client(server.address());
  auto reg = client.RegisterSkeleton(ToProto(samples::PlanarTwoLink()));
  ASSERT_TRUE(reg.ok());
  const std::string id = reg->info().skeleton_id();
  // 2 MiB of configurations: past --max_message_mb=1.
  std::vector<double> big(2 * 131072, 0.1);
  EXPECT_CODE(client.ForwardKinematics(id, big), kResourceExhausted);
  // An answer too large: 40000 configurations x all 4 frames x 7 doubles > 1 MiB.
  std::vector<double> many(2 * 40000, 0.1);
  EXPECT_CODE(client.ForwardKinematics(id, many), kResourceExhausted);
  // One session at a time.
  v1::IkSessionOpen open;
  open.set_skeleton_id(id);
  auto first = client.OpenIkSession(open);
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_CODE(client.OpenIkSession(open), kResourceExhausted);
  EXPECT_TRUE((*first)->Close().ok());
  EXPECT_EQ(server.Stop(), 0);
}

// Fairness (issue 11): on a 1-thread pool busy with two 5 s solves, a small solve under a 3 s
// deadline is answered OK and converged — it does not wait behind them (each long call gives
// up its slot after --long_task_ms). Without demotion it would wait ~10 s and miss its deadline.
TEST(ServiceLimitsTest, ShortCallsDoNotWaitBehindLongOnes) {
  ServerProcess server({"--threads=1", "--max_ik_timeout_ms=5000", "--log_errors=false"});
  ASSERT_TRUE(server.ok());
  KinematicsClient client(server.address());
  auto reg = client.RegisterSkeleton(ToProto(samples::Iiwa14Dh()));
  ASSERT_TRUE(reg.ok());
  v1::SolveIkRequest hopeless;
  hopeless.set_skeleton_id(reg->info().skeleton_id());
  hopeless.mutable_options()->set_timeout_ms(5000);
  hopeless.mutable_options()->set_max_iterations(2000000000);
  hopeless.mutable_options()->set_max_restarts(1000000000);
  AddConflictingTargets(hopeless.add_problems());
  std::vector<std::thread> long_calls;
  for (int i = 0; i < 2; ++i) {
    long_calls.emplace_back([&] { (void)client.SolveIk(hopeless, {absl::Seconds(30)}); });
  }
  absl::SleepFor(absl::Milliseconds(300));  // both long solves running (or queued)
  auto model = CompileSkeleton(samples::Iiwa14Dh());
  ASSERT_TRUE(model.ok());
  Workspace ws(**model);
  Eigen::VectorXd q = MidRangeConfiguration(**model);
  q[1] += 0.3;
  auto pose = ComputeFramePose(**model, ws, q, *(*model)->FindFrame("flange"));
  ASSERT_TRUE(pose.ok());
  v1::SolveIkRequest small;
  small.set_skeleton_id(reg->info().skeleton_id());
  v1::IkTarget* t = small.add_problems()->add_targets();
  t->set_frame("flange");
  t->mutable_position()->set_x(pose->translation.x());
  t->mutable_position()->set_y(pose->translation.y());
  t->mutable_position()->set_z(pose->translation.z());
  auto r = client.SolveIk(small, {absl::Seconds(3)});
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->results(0).converged());
  for (std::thread& c : long_calls) c.join();
  EXPECT_EQ(server.Stop(), 0);
}

TEST(ServiceLimitsTest, FullCpuQueueAnswersResourceExhausted) {
  // One CPU thread, one waiting slot: of 6 simultaneous 300 ms solves, at most 2 are accepted.
  // (Without demotion of long calls, which frees their slot: ShortCallsDoNotWaitBehindLongOnes.)
  ServerProcess server({"--threads=1", "--max_queue=1", "--long_task_ms=0", "--log_errors=false"});
  ASSERT_TRUE(server.ok());
  KinematicsClient client(server.address());
  auto reg = client.RegisterSkeleton(ToProto(samples::Iiwa14Dh()));
  ASSERT_TRUE(reg.ok());
  v1::SolveIkRequest req;
  req.set_skeleton_id(reg->info().skeleton_id());
  req.mutable_options()->set_timeout_ms(300);
  req.mutable_options()->set_max_iterations(2000000000);
  req.mutable_options()->set_max_restarts(1000000000);
  AddConflictingTargets(req.add_problems());
  std::atomic<int> ok{0}, exhausted{0}, other{0};
  std::vector<std::thread> calls;
  for (int i = 0; i < 6; ++i) {
    calls.emplace_back([&] {
      auto r = client.SolveIk(req);
      if (r.ok()) {
        ++ok;
      } else if (r.status().code() == absl::StatusCode::kResourceExhausted) {
        ++exhausted;
      } else {
        ++other;
      }
    });
  }
  for (std::thread& c : calls) c.join();
  EXPECT_GE(ok.load(), 1);
  EXPECT_LE(ok.load(), 3);  // 2, plus slack for a thread started 300 ms late
  EXPECT_EQ(exhausted.load(), 6 - ok.load());
  EXPECT_EQ(other.load(), 0);
  // Cheap calls run inline and are not refused.
  auto health = client.Health();
  ASSERT_TRUE(health.ok());
  EXPECT_EQ(server.Stop(), 0);
}

TEST(ServiceShutdownTest, CallsInFlightCompleteOnSigterm) {
  testing::ServerOptions options =
      testing::WithFlags({"--grace_period_ms=10000", "--max_ik_timeout_ms=5000"});
  options.http = true;  // /metrics tells when all four calls have reached the server
  ServerProcess server(options);
  ASSERT_TRUE(server.ok());
  KinematicsClient client(server.address());
  auto reg = client.RegisterSkeleton(ToProto(samples::Iiwa14Dh()));
  ASSERT_TRUE(reg.ok());
  // Four IK calls that each run for their whole 1 s budget.
  v1::SolveIkRequest req;
  req.set_skeleton_id(reg->info().skeleton_id());
  req.mutable_options()->set_timeout_ms(1000);
  req.mutable_options()->set_max_iterations(2000000000);
  req.mutable_options()->set_max_restarts(1000000000);
  AddConflictingTargets(req.add_problems());
  std::atomic<int> ok{0};
  std::vector<std::thread> calls;
  for (int i = 0; i < 4; ++i) {
    calls.emplace_back([&] {
      auto r = client.SolveIk(req);
      if (r.ok() && r->results(0).stop_reason() == v1::STOP_REASON_DEADLINE) ++ok;
    });
  }
  // SIGTERM once the server has started all four (a call still on its way when the server
  // stops accepting is refused, rightly: it was not in flight). Bounded: 30 s.
  const std::string started =
      "grpc_server_started_total{grpc_method=\"SolveIk\",grpc_service=\"kinematics.v1."
      "Kinematics\",grpc_type=\"unary\"}";
  double calls_started = 0;
  for (int i = 0; i < 300 && calls_started < 4; ++i) {
    absl::SleepFor(absl::Milliseconds(100));
    calls_started =
        testing::PrometheusSample(testing::HttpGetOrEmpty(server.http_port(), "/metrics"), started);
  }
  EXPECT_EQ(calls_started, 4);  // (not ASSERT: the threads are joined below)
  const absl::Time stop = absl::Now();
  server.Signal(SIGTERM);
  for (std::thread& c : calls) c.join();
  EXPECT_EQ(ok.load(), 4);
  EXPECT_EQ(server.Wait(), 0);
  // Four 1 s solves on 2 CPU threads: done within about 2 s, well inside the grace period.
  EXPECT_LT(absl::Now() - stop, absl::Seconds(8));
  // The server is gone: new calls fail with UNAVAILABLE.
  EXPECT_CODE(client.Health("", {absl::Milliseconds(500)}), kUnavailable);
}

}  // namespace
}  // namespace kin

namespace kin {
namespace {

// Mutual TLS: certificates generated at test time with the openssl command.
TEST(ServiceTlsTest, MutualTlsAcceptsOnlyClientsWithACertificate) {
  if (std::system("command -v openssl > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "openssl command absent: TLS test skipped";
  }
  const std::string dir = "/tmp/kin-itest-tls-" + std::to_string(getpid());
  const std::string script =
      "set -e; mkdir -p " + dir + "; cd " + dir +
      "; openssl req -x509 -newkey rsa:2048 -nodes -keyout ca.key -out ca.pem -days 1"
      " -subj /CN=kin-test-ca"
      "; openssl req -x509 -newkey rsa:2048 -nodes -keyout other.key -out other.pem -days 1"
      " -subj /CN=other-ca"
      "; openssl req -newkey rsa:2048 -nodes -keyout server.key -out server.csr -subj /CN=localhost"
      "; printf 'subjectAltName=IP:127.0.0.1,DNS:localhost\\n' > san.ext"
      "; openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial"
      " -out server.pem -days 1 -extfile san.ext"
      "; openssl req -newkey rsa:2048 -nodes -keyout client.key -out client.csr -subj /CN=client"
      "; openssl x509 -req -in client.csr -CA ca.pem -CAkey ca.key -CAcreateserial"
      " -out client.pem -days 1";
  ASSERT_EQ(std::system(("(" + script + ") > /dev/null 2>&1").c_str()), 0);
  testing::ServerOptions options =
      testing::WithFlags({"--tls_cert=" + dir + "/server.pem", "--tls_key=" + dir + "/server.key",
                          "--tls_client_ca=" + dir + "/ca.pem", "--log_errors=false"});
  options.probe_health = false;  // the port file alone: this test probes with its own clients
  ServerProcess server(options);
  auto connect = [&](const client::TlsOptions& tls) {
    client::ClientOptions options;
    options.default_deadline = absl::Seconds(3);
    auto creds = client::MakeTlsCredentials(tls);
    EXPECT_TRUE(creds.ok()) << creds.status();
    options.credentials = *creds;
    return std::make_unique<KinematicsClient>(server.address(), options);
  };
  ASSERT_TRUE(server.ok());
  // With a certificate signed by the CA: served.
  bool served = false;
  for (int i = 0; i < 100 && !served; ++i) {
    auto ok = connect({dir + "/ca.pem", dir + "/client.pem", dir + "/client.key"})->Health();
    served = ok.ok() && *ok == grpc::health::v1::HealthCheckResponse::SERVING;
    if (!served) absl::SleepFor(absl::Milliseconds(50));
  }
  EXPECT_TRUE(served);
  // Without a client certificate: refused.
  EXPECT_CODE(connect({dir + "/ca.pem", "", ""})->Health(), kUnavailable);
  // Trusting another CA: refused.
  EXPECT_CODE(connect({dir + "/other.pem", dir + "/client.pem", dir + "/client.key"})->Health(),
              kUnavailable);
  // Plaintext: refused.
  client::ClientOptions plain_options;
  plain_options.default_deadline = absl::Seconds(3);
  KinematicsClient plain(server.address(), plain_options);
  EXPECT_CODE(plain.Health(), kUnavailable);
  EXPECT_EQ(server.Stop(), 0);
  EXPECT_EQ(std::system(("rm -rf " + dir).c_str()), 0);
}

}  // namespace
}  // namespace kin

namespace kin {
namespace {

// kinematics-cli against a server of its own: `cli` is the command prefix.
class ServiceCliTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(server.ok()); }
  ServerProcess server{{"--log_errors=false"}};
  const std::string cli = testing::CliBinary() + " --server=" + server.address() + " ";
};

TEST_F(ServiceCliTest, CommandsPrintJsonAndFailWithTheCode) {
  auto [health_rc, health_out] = RunStdout(cli + "health");
  EXPECT_EQ(health_rc, 0);
  EXPECT_TRUE(absl::StrContains(health_out, "SERVING")) << health_out;

  KinematicsClient client(server.address());
  auto reg = client.RegisterSkeleton(ToProto(samples::PlanarTwoLink()));
  ASSERT_TRUE(reg.ok());
  const std::string id = reg->info().skeleton_id();
  auto [fk_rc, fk_out] =
      RunStdout(cli + "--compact fk --skeleton_id=" + id + " --q='[0,0]' --frames=tip");
  EXPECT_EQ(fk_rc, 0);
  EXPECT_TRUE(absl::StrContains(fk_out, "\"poses\":[2,0,0,1,0,0,0]")) << fk_out;

  // NOT_FOUND is gRPC code 5: the exit status; the message goes to stderr.
  auto [bad_rc, bad_out] =
      RunStdout(cli + "fk --skeleton_id=" + std::string(64, 'e') + " --q='[0,0]' 2>&1");
  EXPECT_EQ(bad_rc, 5);
  EXPECT_TRUE(absl::StrContains(bad_out, "NOT_FOUND")) << bad_out;
  auto [arg_rc, arg_out] = RunStdout(cli + "fk --skeleton_id=" + id + " --q='[0,0,0]' 2>&1");
  EXPECT_EQ(arg_rc, 3);  // INVALID_ARGUMENT
  EXPECT_TRUE(absl::StrContains(arg_out, "configurations")) << arg_out;

  // session: one JSON target per stdin line, one JSON response per stdout line.
  auto [session_rc, session_out] = RunStdout(
      "printf '%s\\n' '{\"frame\":\"tip\",\"position\":{\"x\":1.2,\"y\":0.5}}' "
      "'{\"targets\":[{\"frame\":\"tip\",\"position\":{\"x\":1.21,\"y\":0.52}}]}' | " +
      cli + "session --skeleton_id=" + id + " --seed='[0.3,0.8]'");
  EXPECT_EQ(session_rc, 0);
  EXPECT_EQ(std::count(session_out.begin(), session_out.end(), '\n'), 2) << session_out;
  EXPECT_TRUE(absl::StrContains(session_out, "\"converged\":true")) << session_out;
  EXPECT_EQ(server.Stop(), 0);
}

TEST_F(ServiceCliTest, HealthOfOneServiceAndAServiceConfig) {
  auto [ok_rc, ok_out] = RunStdout(cli + "health --service=kinematics.v1.Kinematics");
  EXPECT_EQ(ok_rc, 0);
  EXPECT_TRUE(absl::StrContains(ok_out, "SERVING")) << ok_out;
  auto [unknown_rc, unknown_out] = RunStdout(cli + "health --service=no.such.Service 2>&1");
  EXPECT_EQ(unknown_rc, 5) << unknown_out;  // NOT_FOUND, from the health service
  EXPECT_TRUE(absl::StrContains(unknown_out, "NOT_FOUND")) << unknown_out;

  // The service config is applied: a 1 ms per-method timeout fails the call (it has to connect
  // first; gRPC rounds timeouts to whole ms, so 1 us would mean none), a retry policy and
  // round_robin (from a file) let it through.
  const std::string fk =
      " fk --skeleton=" + std::string(KIN_SAMPLES_DIR) + "/planar_2link.urdf --q='[0.5,0.3]' 2>&1";
  auto [timeout_rc, timeout_out] =
      RunStdout(cli +
                "--service_config='{\"methodConfig\":[{\"name\":[{\"service\":"
                "\"kinematics.v1.Kinematics\"}],\"timeout\":\"0.001s\"}]}'" +
                fk);
  EXPECT_EQ(timeout_rc, 4) << timeout_out;  // DEADLINE_EXCEEDED
  const std::string config_file = ::testing::TempDir() + "/service_config.json";
  {
    std::FILE* f = std::fopen(config_file.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs(
        "{\"loadBalancingConfig\":[{\"round_robin\":{}}],\"methodConfig\":[{\"name\":[{"
        "\"service\":\"kinematics.v1.Kinematics\"}],\"retryPolicy\":{\"maxAttempts\":3,"
        "\"initialBackoff\":\"0.05s\",\"maxBackoff\":\"1s\",\"backoffMultiplier\":2,"
        "\"retryableStatusCodes\":[\"UNAVAILABLE\"]}}]}",
        f);
    std::fclose(f);
  }
  auto [file_rc, file_out] = RunStdout(cli + "--service_config=@" + config_file + fk);
  EXPECT_EQ(file_rc, 0) << file_out;
  EXPECT_TRUE(absl::StrContains(file_out, "poses")) << file_out;
  // Bad configs are refused before any call, naming the flag.
  auto [bad_rc, bad_out] = RunStdout(cli + "--service_config='{\"methodConfig\": 7}'" + fk);
  EXPECT_EQ(bad_rc, 3) << bad_out;  // INVALID_ARGUMENT
  EXPECT_TRUE(absl::StrContains(bad_out, "--service_config=")) << bad_out;
  EXPECT_TRUE(absl::StrContains(bad_out, "methodConfig")) << bad_out;
  auto [json_rc, json_out] = RunStdout(cli + "--service_config='{not json'" + fk);
  EXPECT_EQ(json_rc, 3) << json_out;
  auto [missing_rc, missing_out] = RunStdout(cli + "--service_config=@/nonexistent/sc.json" + fk);
  EXPECT_EQ(missing_rc, 5) << missing_out;  // NOT_FOUND
  EXPECT_EQ(server.Stop(), 0);
}

// --max_connection_age_ms: the server closes each connection (GOAWAY) once it is that old; the
// client's channel goes idle and reconnects on its next call, which succeeds. Without the flag
// the connection stays up.
TEST(ServiceConnectionAgeTest, OldConnectionsAreClosedAndClientsCarryOn) {
  for (const bool aged : {true, false}) {
    SCOPED_TRACE(aged ? "--max_connection_age_ms=300" : "no connection age");
    std::vector<std::string> flags = {"--log_errors=false"};
    if (aged) {
      flags.push_back("--max_connection_age_ms=300");
      flags.push_back("--max_connection_age_grace_ms=200");
    }
    ServerProcess server(flags);
    ASSERT_TRUE(server.ok());
    grpc::ChannelArguments args;
    args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);  // not the health probe's connection
    std::shared_ptr<grpc::Channel> channel =
        grpc::CreateCustomChannel(server.address(), grpc::InsecureChannelCredentials(), args);
    KinematicsClient client(channel);
    ASSERT_TRUE(client.Health().ok());
    ASSERT_EQ(channel->GetState(false), GRPC_CHANNEL_READY);
    // gRPC adds up to +-10 % jitter to the age; 1.5 s covers it and the grace. (A synchronous
    // client reads the socket only while something polls: WaitForStateChange does, GetState
    // does not.)
    EXPECT_EQ(channel->WaitForStateChange(GRPC_CHANNEL_READY, std::chrono::system_clock::now() +
                                                                  std::chrono::milliseconds(1500)),
              aged);
    auto reg = client.RegisterSkeleton(ToProto(samples::PlanarTwoLink()));
    EXPECT_TRUE(reg.ok()) << reg.status();
    EXPECT_EQ(server.Stop(), 0);
  }
  // Negative values are refused at start.
  auto [rc, out] =
      RunStdout(testing::ServerBinary() + " --listen=127.0.0.1:0 --max_connection_age_ms=-5 2>&1");
  EXPECT_EQ(rc, 2) << out;
  EXPECT_TRUE(absl::StrContains(out, "--max_connection_age_ms=-5")) << out;
}

}  // namespace
}  // namespace kin
