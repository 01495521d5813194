// SPDX-License-Identifier: Apache-2.0
// File: tests/reliability/handler_regression_test.cc
//
// Regression inputs found by the request-handler fuzzers (fuzz/service/), replayed in-process
// through KinematicsCore with the fuzzers' limits, each step asserted with a message (the
// fuzzers only trap). Inputs: fuzz/corpus/<target>/regression-*.

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "absl/strings/match.h"

#include "fuzz/service/service_fuzz.h"
#include "tests/reliability/rel_support.h"

namespace kin::reliability {
namespace {

using kin::fuzz::Server;

std::string Corpus(const std::string& path) {
  return ReadFileOrEmpty(std::string(KIN_FUZZ_CORPUS_DIR) + "/" + path);
}

// fuzz_register: a skeleton whose normalized form (from GetSkeleton), registered again, must get
// the same content-hash id (replicas and restarts rely on ids being stable).
TEST(HandlerRegression, RegisterNormalizedSkeletonRoundTripKeepsTheId) {
  const std::string bytes = Corpus("register/regression-normalized-roundtrip");
  ASSERT_FALSE(bytes.empty()) << "missing regression input";
  v1::RegisterSkeletonRequest req;
  ASSERT_TRUE(req.ParseFromString(bytes));
  v1::RegisterSkeletonResponse resp;
  const absl::Status s = Server().core.RegisterSkeleton(req, &resp, server::CallContext());
  ASSERT_TRUE(s.ok()) << s;
  v1::GetSkeletonRequest get;
  get.set_skeleton_id(resp.info().skeleton_id());
  v1::GetSkeletonResponse got;
  ASSERT_TRUE(Server().core.GetSkeleton(get, &got, server::CallContext()).ok());
  v1::RegisterSkeletonRequest again;
  *again.mutable_source()->mutable_skeleton() = got.skeleton();
  v1::RegisterSkeletonResponse again_resp;
  const absl::Status s2 = Server().core.RegisterSkeleton(again, &again_resp, server::CallContext());
  ASSERT_TRUE(s2.ok()) << s2 << "\ninput:\n"
                       << req.DebugString() << "\nnormalized:\n"
                       << got.skeleton().DebugString();
  EXPECT_EQ(again_resp.info().skeleton_id(), resp.info().skeleton_id())
      << "input:\n"
      << req.DebugString() << "\nnormalized:\n"
      << got.skeleton().DebugString();
}

// fuzz_register: a revolute axis (0, 0, -4.8e232) is finite and not zero, but its squared norm
// overflows: normalizing it must give (0, 0, -1) — or the registration must be refused naming
// the axis — never a zero or NaN axis in the compiled skeleton.
TEST(HandlerRegression, HugeFiniteAxisNormalizesToAUnitAxisOrIsRefused) {
  const std::string bytes = Corpus("register/regression-huge-axis");
  ASSERT_FALSE(bytes.empty()) << "missing regression input";
  v1::RegisterSkeletonRequest req;
  ASSERT_TRUE(req.ParseFromString(bytes));
  ASSERT_EQ(req.source().skeleton().frames(1).axis().z(), -4.8128060861321977e+232);
  v1::RegisterSkeletonResponse resp;
  const absl::Status s = Server().core.RegisterSkeleton(req, &resp, server::CallContext());
  if (!s.ok()) {
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
    EXPECT_TRUE(absl::StrContains(s.message(), "axis")) << s;
    return;
  }
  v1::GetSkeletonRequest get;
  get.set_skeleton_id(resp.info().skeleton_id());
  v1::GetSkeletonResponse got;
  ASSERT_TRUE(Server().core.GetSkeleton(get, &got, server::CallContext()).ok());
  const v1::Vector3& axis = got.skeleton().frames(1).axis();
  EXPECT_EQ(axis.x(), 0.0);
  EXPECT_EQ(axis.y(), 0.0);
  EXPECT_EQ(axis.z(), -1.0) << "normalized axis of link1: (" << axis.x() << ", " << axis.y() << ", "
                            << axis.z() << ")";
  // And the joint moves the chain: FK of q = (0.5, 0, 0) puts the tip at angle -0.5 rad.
  v1::ForwardKinematicsRequest fk;
  fk.set_skeleton_id(resp.info().skeleton_id());
  for (double q : {0.5, 0.0, 0.0}) fk.add_configurations(q);
  fk.add_frames("tip");
  v1::ForwardKinematicsResponse out;
  const absl::Status f = Server().core.ForwardKinematics(fk, &out, server::CallContext());
  ASSERT_TRUE(f.ok()) << f;
  EXPECT_NEAR(out.poses(0), 0.9 * std::cos(-0.5), 1e-9);
  EXPECT_NEAR(out.poses(1), 0.9 * std::sin(-0.5), 1e-9);
}

}  // namespace
}  // namespace kin::reliability
