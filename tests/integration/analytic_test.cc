// SPDX-License-Identifier: Apache-2.0
// File: tests/integration/analytic_test.cc
//
// Closed-form IK through the service: IK_METHOD_ANALYTIC and its result fields (solutions,
// solutions_outside_limits, geometry, redundancy_joint), the default method answering in closed
// form unless numeric_only, the DescribeChain RPC, IkSession answers, and bad input with its exact
// code and the field in the message. The real server (preloaded samples ur5, puma560, iiwa14,
// planar_3link) on a loopback port, driven through the client library. Targets are made by the
// server's ForwardKinematics of fixed-seed random configurations, and every returned solution is
// checked by a ForwardKinematics call of its own, never by the solver's reported residuals.

#include <grpcpp/generic/generic_stub.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <future>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "kinematics/client.h"
#include "kinematics/configuration.h"
#include "kinematics/samples.h"
#include "tests/integration/skeleton_proto.h"
#include "tests/support/server_process.h"

namespace kin {
namespace {

namespace v1 = ::kinematics::v1;
using client::KinematicsClient;

// Every closed-form solution must place the tool within this of the target (m / rad).
constexpr double kPoseTol = 1e-9;
// Two solutions are the same joint position when every joint agrees within this (mod 2 pi).
constexpr double kSameTol = 1e-6;

// The largest per-joint difference of a and b, each joint compared modulo 2 pi.
double JointDistance(const std::vector<double>& a, const std::vector<double>& b) {
  double worst = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
    worst = std::max(worst, std::abs(std::remainder(a[i] - b[i], 2 * M_PI)));
  }
  return a.size() == b.size() ? worst : INFINITY;
}

std::vector<double> Values(const v1::Configuration& c) {
  return {c.values().begin(), c.values().end()};
}

class AnalyticTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = testing::StartSharedServer({"--max_ik_timeout_ms=5000", "--log_errors=false"});
  }
  static void TearDownTestSuite() { testing::StopSharedServer(server_); }
  void SetUp() override {
    ASSERT_NE(server_, nullptr);
    client_ = std::make_unique<KinematicsClient>(server_->address());
    // Ids are content hashes: registering a sample again gives the preloaded sample's id.
    for (auto [skeleton, info] :
         {std::pair{samples::Ur5Dh(), &ur5_}, std::pair{samples::Puma560Dh(), &puma_},
          std::pair{samples::Iiwa14Dh(), &iiwa_},
          std::pair{samples::PlanarThreeLink(), &planar3_}}) {
      auto r = client_->RegisterSkeleton(testing::ToProto(skeleton));
      ASSERT_TRUE(r.ok()) << r.status();
      *info = r->info();
    }
  }

  // A configuration drawn uniformly within the limits of `info` (fixed seed).
  static std::vector<double> Random(const v1::SkeletonInfo& info, Rng& rng) {
    std::vector<double> q(info.nq());
    for (int i = 0; i < info.nq(); ++i) {
      const double lo = std::max(info.lower(i), -M_PI), hi = std::min(info.upper(i), M_PI);
      q[i] = rng.Uniform(lo, hi);
    }
    return q;
  }

  // world_T_frame at q, by a ForwardKinematics call.
  Eigen::Isometry3d Fk(const std::string& id, const std::vector<double>& q,
                       const std::string& frame) {
    auto r = client_->ForwardKinematics(id, q, {frame});
    EXPECT_TRUE(r.ok()) << r.status();
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    if (!r.ok() || r->poses_size() != 7) return pose;
    pose.translation() = Eigen::Vector3d(r->poses(0), r->poses(1), r->poses(2));
    pose.linear() =
        Eigen::Quaterniond(r->poses(3), r->poses(4), r->poses(5), r->poses(6)).toRotationMatrix();
    return pose;
  }

  // A full-pose target for `frame` at `pose`.
  static v1::IkTarget PoseTarget(const std::string& frame, const Eigen::Isometry3d& pose) {
    v1::IkTarget t;
    t.set_frame(frame);
    t.mutable_position()->set_x(pose.translation().x());
    t.mutable_position()->set_y(pose.translation().y());
    t.mutable_position()->set_z(pose.translation().z());
    const Eigen::Quaterniond q(pose.linear());
    t.mutable_orientation()->set_w(q.w());
    t.mutable_orientation()->set_x(q.x());
    t.mutable_orientation()->set_y(q.y());
    t.mutable_orientation()->set_z(q.z());
    return t;
  }

  // One problem: `target` on skeleton `id` with `method` (seed empty: mid-range).
  static v1::SolveIkRequest Request(const std::string& id, const v1::IkTarget& target,
                                    v1::IkMethod method, const std::vector<double>& seed = {}) {
    v1::SolveIkRequest req;
    req.set_skeleton_id(id);
    req.mutable_options()->set_method(method);
    v1::IkProblem* problem = req.add_problems();
    problem->mutable_seed()->Assign(seed.begin(), seed.end());
    *problem->add_targets() = target;
    return req;
  }

  // Every solution of `r` checked by FK against `want`, pairwise distinct; true when `q` (the
  // configuration that made the target) is among them.
  bool CheckSolutions(const std::string& id, const std::string& frame,
                      const Eigen::Isometry3d& want, const v1::IkResult& r,
                      const std::vector<double>& q) {
    bool found = false;
    for (int s = 0; s < r.solutions_size(); ++s) {
      SCOPED_TRACE(
          absl::StrCat("solution ", s, ": [", absl::StrJoin(r.solutions(s).values(), ", "), "]"));
      const std::vector<double> solution = Values(r.solutions(s));
      const Eigen::Isometry3d got = Fk(id, solution, frame);
      EXPECT_LT((got.translation() - want.translation()).norm(), kPoseTol);
      EXPECT_LT(Eigen::Quaterniond(got.linear()).angularDistance(Eigen::Quaterniond(want.linear())),
                kPoseTol);
      for (int other = 0; other < s; ++other) {
        EXPECT_GT(JointDistance(solution, Values(r.solutions(other))), kSameTol) << other;
      }
      found = found || JointDistance(solution, q) < kSameTol;
    }
    return found;
  }

  static testing::ServerProcess* server_;
  std::unique_ptr<KinematicsClient> client_;
  v1::SkeletonInfo ur5_, puma_, iiwa_, planar3_;
};
testing::ServerProcess* AnalyticTest::server_ = nullptr;

TEST_F(AnalyticTest, Ur5GivesEightSolutionsEachCheckedByFk) {
  Rng rng(20261215);
  for (int sample = 0; sample < 5; ++sample) {
    const std::vector<double> q = Random(ur5_, rng);
    SCOPED_TRACE(absl::StrCat("q = [", absl::StrJoin(q, ", "), "]"));
    const Eigen::Isometry3d want = Fk(ur5_.skeleton_id(), q, "tool0");
    auto r = client_->SolveIk(
        Request(ur5_.skeleton_id(), PoseTarget("tool0", want), v1::IK_METHOD_ANALYTIC));
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_EQ(r->results_size(), 1);
    const v1::IkResult& result = r->results(0);
    EXPECT_TRUE(result.converged()) << result.DebugString();
    EXPECT_EQ(result.method(), v1::IK_METHOD_ANALYTIC);
    EXPECT_EQ(result.geometry(), v1::CHAIN_GEOMETRY_THREE_PARALLEL);
    // Limits of +-2 pi hold every solution: none dropped. (Not every pose has 8: where the
    // elbow of a wrist branch is out of reach there are 4, see the session test; these seeds'
    // poses have 8.)
    EXPECT_EQ(result.solutions_size(), 8) << result.DebugString();
    EXPECT_EQ(result.solutions_outside_limits(), 0);
    EXPECT_TRUE(result.redundancy_joint().empty());
    EXPECT_TRUE(CheckSolutions(ur5_.skeleton_id(), "tool0", want, result, q))
        << "the generating configuration is not among the solutions";
    ASSERT_GT(result.solutions_size(), 0);
    EXPECT_EQ(Values(result.solutions(0)),
              std::vector<double>(result.configuration().begin(), result.configuration().end()));
  }
}

TEST_F(AnalyticTest, Puma560GivesEightSolutionsCountingThoseOutsideItsLimits) {
  Rng rng(560);
  for (int sample = 0; sample < 5; ++sample) {
    const std::vector<double> q = Random(puma_, rng);
    SCOPED_TRACE(absl::StrCat("q = [", absl::StrJoin(q, ", "), "]"));
    const Eigen::Isometry3d want = Fk(puma_.skeleton_id(), q, "flange");
    auto r = client_->SolveIk(
        Request(puma_.skeleton_id(), PoseTarget("flange", want), v1::IK_METHOD_ANALYTIC));
    ASSERT_TRUE(r.ok()) << r.status();
    const v1::IkResult& result = r->results(0);
    EXPECT_TRUE(result.converged()) << result.DebugString();
    EXPECT_EQ(result.geometry(), v1::CHAIN_GEOMETRY_SPHERICAL_WRIST_PARALLEL);
    EXPECT_EQ(result.solutions_size() + result.solutions_outside_limits(), 8)
        << result.DebugString();
    // q is within the limits, so it survives them.
    EXPECT_TRUE(CheckSolutions(puma_.skeleton_id(), "flange", want, result, q))
        << "the generating configuration is not among the solutions";
    for (const v1::Configuration& s : result.solutions()) {
      for (int i = 0; i < s.values_size(); ++i) {
        EXPECT_GE(s.values(i), puma_.lower(i));
        EXPECT_LE(s.values(i), puma_.upper(i));
      }
    }
  }
}

TEST_F(AnalyticTest, DefaultMethodAnswersInClosedFormUnlessNumericOnly) {
  Rng rng(7);
  const std::vector<double> q = Random(ur5_, rng);
  const Eigen::Isometry3d want = Fk(ur5_.skeleton_id(), q, "tool0");
  v1::SolveIkRequest req =
      Request(ur5_.skeleton_id(), PoseTarget("tool0", want), v1::IK_METHOD_UNSPECIFIED);
  auto closed = client_->SolveIk(req);
  ASSERT_TRUE(closed.ok()) << closed.status();
  EXPECT_TRUE(closed->results(0).converged());
  EXPECT_EQ(closed->results(0).method(), v1::IK_METHOD_ANALYTIC);
  EXPECT_EQ(closed->results(0).geometry(), v1::CHAIN_GEOMETRY_THREE_PARALLEL);
  EXPECT_TRUE(CheckSolutions(ur5_.skeleton_id(), "tool0", want, closed->results(0), q));

  req.mutable_options()->set_numeric_only(true);
  auto numeric = client_->SolveIk(req);
  ASSERT_TRUE(numeric.ok()) << numeric.status();
  const v1::IkResult& result = numeric->results(0);
  EXPECT_EQ(result.method(), v1::IK_METHOD_DAMPED_LEAST_SQUARES);
  EXPECT_TRUE(result.converged()) << result.DebugString();
  EXPECT_EQ(result.solutions_size(), 0);
  const std::vector<double> got_q(result.configuration().begin(), result.configuration().end());
  const Eigen::Isometry3d got = Fk(ur5_.skeleton_id(), got_q, "tool0");
  EXPECT_LT((got.translation() - want.translation()).norm(), 1e-4);
}

TEST_F(AnalyticTest, Iiwa14SamplesItsRedundancyJoint) {
  Rng rng(14);
  const std::vector<double> q = Random(iiwa_, rng);
  const Eigen::Isometry3d want = Fk(iiwa_.skeleton_id(), q, "flange");
  // Seeded at q: the redundancy joint's seed value is sampled first, so q itself is a solution.
  v1::SolveIkRequest req =
      Request(iiwa_.skeleton_id(), PoseTarget("flange", want), v1::IK_METHOD_ANALYTIC, q);
  req.mutable_options()->set_redundancy_samples(8);
  auto r = client_->SolveIk(req);
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::IkResult& result = r->results(0);
  EXPECT_TRUE(result.converged()) << result.DebugString();
  EXPECT_FALSE(result.redundancy_joint().empty());
  EXPECT_NE(result.geometry(), v1::CHAIN_GEOMETRY_NONE);
  EXPECT_GT(result.solutions_size(), 0);
  EXPECT_TRUE(CheckSolutions(iiwa_.skeleton_id(), "flange", want, result, q))
      << "the generating configuration is not among the solutions";
}

TEST_F(AnalyticTest, SessionAnswersCarryTheSolutions) {
  // This pose has 4 solutions, not 8: the elbow of one wrist branch is out of reach (300 damped
  // least-squares solves from random seeds find the same 4). The session must answer as SolveIk.
  Rng rng(99);
  const std::vector<double> q = Random(ur5_, rng);
  const Eigen::Isometry3d want = Fk(ur5_.skeleton_id(), q, "tool0");
  auto unary = client_->SolveIk(
      Request(ur5_.skeleton_id(), PoseTarget("tool0", want), v1::IK_METHOD_ANALYTIC));
  ASSERT_TRUE(unary.ok()) << unary.status();
  const v1::IkResult& expected = unary->results(0);
  v1::IkSessionOpen open;
  open.set_skeleton_id(ur5_.skeleton_id());
  open.mutable_options()->set_method(v1::IK_METHOD_ANALYTIC);
  auto session = client_->OpenIkSession(open, absl::Seconds(20));
  ASSERT_TRUE(session.ok()) << session.status();
  auto result = (*session)->Solve(PoseTarget("tool0", want));
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->method(), v1::IK_METHOD_ANALYTIC);
  EXPECT_EQ(result->geometry(), v1::CHAIN_GEOMETRY_THREE_PARALLEL);
  ASSERT_GE(result->solutions_size(), 4) << result->DebugString();
  ASSERT_EQ(result->solutions_size(), expected.solutions_size()) << result->DebugString();
  for (int s = 0; s < result->solutions_size(); ++s) {
    EXPECT_LT(JointDistance(Values(result->solutions(s)), Values(expected.solutions(s))), kSameTol)
        << s;
  }
  EXPECT_TRUE(CheckSolutions(ur5_.skeleton_id(), "tool0", want, *result, q));
  EXPECT_TRUE((*session)->Close().ok());
}

TEST_F(AnalyticTest, DescribeChainClassifiesTheSamples) {
  auto ur5 = client_->DescribeChain(ur5_.skeleton_id(), "", "tool0");
  ASSERT_TRUE(ur5.ok()) << ur5.status();
  EXPECT_EQ(ur5->geometry(), v1::CHAIN_GEOMETRY_THREE_PARALLEL);
  EXPECT_EQ(ur5->joints_size(), 6);
  EXPECT_EQ(ur5->max_solutions(), 8);
  EXPECT_TRUE(ur5->reason().empty()) << ur5->reason();
  EXPECT_TRUE(ur5->skeleton_id().empty());  // by id: not echoed

  auto puma = client_->DescribeChain(puma_.skeleton_id(), "", "flange");
  ASSERT_TRUE(puma.ok()) << puma.status();
  EXPECT_EQ(puma->geometry(), v1::CHAIN_GEOMETRY_SPHERICAL_WRIST_PARALLEL);
  EXPECT_EQ(puma->max_solutions(), 8);

  auto iiwa = client_->DescribeChain(iiwa_.skeleton_id(), "world", "flange");
  ASSERT_TRUE(iiwa.ok()) << iiwa.status();
  EXPECT_EQ(iiwa->joints_size(), 7);
  EXPECT_FALSE(iiwa->redundancy_joint().empty());
  EXPECT_NE(std::find(iiwa->joints().begin(), iiwa->joints().end(), iiwa->redundancy_joint()),
            iiwa->joints().end());
  EXPECT_NE(iiwa->geometry(), v1::CHAIN_GEOMETRY_NONE);

  auto planar = client_->DescribeChain(planar3_.skeleton_id(), "", "tip");
  ASSERT_TRUE(planar.ok()) << planar.status();
  EXPECT_EQ(planar->geometry(), v1::CHAIN_GEOMETRY_NONE);
  EXPECT_FALSE(planar->reason().empty());
  EXPECT_EQ(planar->max_solutions(), 0);

  // Inline: the answer names the id the skeleton is cached under.
  v1::DescribeChainRequest inline_req;
  *inline_req.mutable_inline_skeleton()->mutable_skeleton() = testing::ToProto(samples::Ur5Dh());
  inline_req.set_tip("tool0");
  auto inlined = client_->DescribeChain(inline_req);
  ASSERT_TRUE(inlined.ok()) << inlined.status();
  EXPECT_EQ(inlined->skeleton_id(), ur5_.skeleton_id());
  EXPECT_EQ(inlined->geometry(), v1::CHAIN_GEOMETRY_THREE_PARALLEL);
}

TEST_F(AnalyticTest, BadInputGetsItsCodeAndNamesTheField) {
  // DescribeChain: unknown frames, an empty tip, a configuration of the wrong size.
  auto tip = client_->DescribeChain(ur5_.skeleton_id(), "", "no_such_tip");
  EXPECT_EQ(tip.status().code(), absl::StatusCode::kNotFound) << tip.status();
  EXPECT_TRUE(absl::StrContains(tip.status().message(), "no_such_tip")) << tip.status();
  auto base = client_->DescribeChain(ur5_.skeleton_id(), "no_such_base", "tool0");
  EXPECT_EQ(base.status().code(), absl::StatusCode::kNotFound) << base.status();
  EXPECT_TRUE(absl::StrContains(base.status().message(), "no_such_base")) << base.status();
  auto empty = client_->DescribeChain(ur5_.skeleton_id(), "", "");
  EXPECT_EQ(empty.status().code(), absl::StatusCode::kInvalidArgument) << empty.status();
  EXPECT_TRUE(absl::StrContains(empty.status().message(), "tip")) << empty.status();
  v1::DescribeChainRequest sized;
  sized.set_skeleton_id(ur5_.skeleton_id());
  sized.set_tip("tool0");
  sized.add_configuration(0.5);
  auto wrong = client_->DescribeChain(sized);
  EXPECT_EQ(wrong.status().code(), absl::StatusCode::kInvalidArgument) << wrong.status();
  EXPECT_TRUE(absl::StrContains(wrong.status().message(), "configuration")) << wrong.status();

  // SolveIk: an unknown tip, redundancy_samples out of [1, 4096].
  Rng rng(3);
  const std::vector<double> q = Random(ur5_, rng);
  const v1::IkTarget target = PoseTarget("tool0", Fk(ur5_.skeleton_id(), q, "tool0"));
  v1::SolveIkRequest req = Request(ur5_.skeleton_id(), target, v1::IK_METHOD_ANALYTIC);
  req.mutable_options()->add_tips("no_such_tip");
  auto tips = client_->SolveIk(req);
  EXPECT_EQ(tips.status().code(), absl::StatusCode::kNotFound) << tips.status();
  EXPECT_TRUE(absl::StrContains(tips.status().message(), "no_such_tip")) << tips.status();
  for (int samples : {-1, 5000}) {
    v1::SolveIkRequest bad = Request(iiwa_.skeleton_id(), target, v1::IK_METHOD_ANALYTIC);
    bad.mutable_problems(0)->mutable_targets(0)->set_frame("flange");
    bad.mutable_options()->set_redundancy_samples(samples);
    auto r = client_->SolveIk(bad);
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << r.status();
    EXPECT_TRUE(absl::StrContains(r.status().message(), "options.redundancy_samples"))
        << r.status();
    EXPECT_TRUE(absl::StrContains(r.status().message(), absl::StrCat(samples))) << r.status();
  }

  // Bytes that do not decode as a DescribeChainRequest: INVALID_ARGUMENT naming the method
  // (the service parses raw payloads itself, as for every RPC).
  grpc::GenericStub raw(client_->channel());
  grpc::ClientContext ctx;
  ctx.set_deadline(testing::DeadlineIn(absl::Seconds(10)));
  grpc::Slice slice(std::string("\xff\xff\xff\xff"));
  grpc::ByteBuffer bytes(&slice, 1), answer;
  std::promise<grpc::Status> done;
  raw.UnaryCall(&ctx, "/kinematics.v1.Kinematics/DescribeChain", grpc::StubOptions(), &bytes,
                &answer, [&done](grpc::Status st) { done.set_value(std::move(st)); });
  const grpc::Status undecodable = done.get_future().get();
  EXPECT_EQ(undecodable.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
      << undecodable.error_message();
  EXPECT_TRUE(absl::StrContains(undecodable.error_message(), "DescribeChain"))
      << undecodable.error_message();

  // ANALYTIC on a chain without a closed form: the message carries the library's reason.
  auto described = client_->DescribeChain(planar3_.skeleton_id(), "", "tip");
  ASSERT_TRUE(described.ok()) << described.status();
  ASSERT_FALSE(described->reason().empty());
  v1::IkTarget planar_target;
  planar_target.set_frame("tip");
  planar_target.mutable_position()->set_x(1.2);
  planar_target.mutable_position()->set_y(0.6);
  planar_target.mutable_orientation()->set_w(1);
  auto planar =
      client_->SolveIk(Request(planar3_.skeleton_id(), planar_target, v1::IK_METHOD_ANALYTIC));
  EXPECT_TRUE(planar.status().code() == absl::StatusCode::kInvalidArgument ||
              planar.status().code() == absl::StatusCode::kFailedPrecondition)
      << planar.status();
  EXPECT_TRUE(absl::StrContains(planar.status().message(), described->reason()))
      << planar.status() << "\nreason: " << described->reason();
}

}  // namespace
}  // namespace kin
