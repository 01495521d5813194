// SPDX-License-Identifier: Apache-2.0
// Cartesian paths: on UR5 (built-in DH model and the shared URDF) and Panda, every
// configuration of the path puts the tool on the straight line between the poses with the
// interpolated orientation (checked by FK), consecutive configurations are close, and a path
// that leaves the workspace stops with fraction < 1.

#include <cstdlib>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "kinematics/cartesian_path.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/samples.h"
#include "kinematics/urdf.h"

namespace kin {
namespace {

struct Arm {
  const char* name;
  const char* urdf;  // nullptr: the built-in DH UR5
  const char* tip;
  bool ur5_start;  // start from a bent UR5 pose (its mid-range, all zeros, is singular)
};

std::string ModelsDir() {
  const char* dir = std::getenv("KIN_MODELS_DIR");
  return dir ? dir : KIN_DEFAULT_MODELS_DIR;
}

class CartesianPathTest : public ::testing::TestWithParam<Arm> {
 protected:
  void SetUp() override {
    const Arm& arm = GetParam();
    Skeleton skeleton;
    if (arm.urdf == nullptr) {
      skeleton = samples::Ur5Dh();
    } else {
      const std::string path = ModelsDir() + "/urdf/" + arm.urdf;
      if (!std::ifstream(path).good()) {
        GTEST_SKIP() << "shared models folder absent (" << path << "): set KIN_MODELS_DIR";
      }
      skeleton = *LoadUrdfFile(path);
    }
    model_ = *CompileSkeleton(skeleton);
    // A comfortable start, away from singularities: mid-range plus a fixed offset.
    start_ = MidRangeConfiguration(*model_);
    if (arm.ur5_start) start_ << 0.1, -1.2, 1.4, -0.3, 1.57, 0.2;
    Rng rng(42);
    for (int i = 0; i < model_->nq; ++i) start_[i] += 0.3 * (rng.Uniform01() - 0.5);
    ClampToLimits(*model_, start_);
    Workspace ws(*model_);
    start_pose_ = *ComputeFramePose(*model_, ws, start_, *model_->FindFrame(arm.tip));
  }

  CartesianPathRequest Request(const Eigen::Vector3d& offset) const {
    CartesianPathRequest r;
    r.start = start_;
    r.frame = GetParam().tip;
    CartesianWaypoint w;
    w.position = start_pose_.translation + offset;
    w.orientation = Eigen::Quaterniond(start_pose_.rotation) *
                    Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
    r.waypoints.push_back(w);
    r.max_step_m = 0.005;
    r.max_step_rad = 0.02;
    r.ik.deadline = absl::Now() + absl::Seconds(30);
    return r;
  }

  std::shared_ptr<const Model> model_;
  Eigen::VectorXd start_;
  Pose start_pose_;
};

TEST_P(CartesianPathTest, FollowsTheStraightLineWithinTolerance) {
  const Model& m = *model_;
  IkWorkspace ws(m);
  const CartesianPathRequest request = Request(Eigen::Vector3d(0.08, -0.05, 0.06));
  auto path = ComputeCartesianPath(m, ws, request);
  ASSERT_TRUE(path.ok()) << path.status();
  EXPECT_EQ(path->stop, CartesianPathStop::kCompleted) << path->detail;
  EXPECT_DOUBLE_EQ(path->fraction, 1.0);
  ASSERT_EQ(static_cast<int>(path->configurations.size()), path->total_steps + 1);
  const Eigen::Vector3d a = start_pose_.translation, b = request.waypoints[0].position;
  const Eigen::Quaterniond qa(start_pose_.rotation), qb = request.waypoints[0].orientation;
  Workspace fk(m);
  const FrameIndex tip = *m.FindFrame(GetParam().tip);
  Eigen::VectorXd dq(m.nv);
  for (size_t k = 0; k < path->configurations.size(); ++k) {
    const Eigen::VectorXd& q = path->configurations[k];
    EXPECT_TRUE(WithinLimits(m, q));
    const Pose p = *ComputeFramePose(m, fk, q, tip);
    const double u = path->path_parameter[k];
    // Independent check: the point on the segment and the slerped orientation at u.
    EXPECT_LT((p.translation - (a + u * (b - a))).norm(), 1e-5) << "step " << k;
    EXPECT_LT(Eigen::Quaterniond(p.rotation).angularDistance(qa.slerp(u, qb)), 1e-5)
        << "step " << k;
    if (k > 0) {
      Difference(m, path->configurations[k - 1], q, dq);
      EXPECT_LE(dq.cwiseAbs().maxCoeff(), request.jump_threshold);
    }
  }
}

TEST_P(CartesianPathTest, LeavingTheWorkspaceGivesAFractionBelowOne) {
  const Model& m = *model_;
  IkWorkspace ws(m);
  auto path = ComputeCartesianPath(m, ws, Request(Eigen::Vector3d(3.0, 0.0, 0.0)));
  ASSERT_TRUE(path.ok()) << path.status();
  EXPECT_NE(path->stop, CartesianPathStop::kCompleted);
  EXPECT_LT(path->fraction, 1.0);
  EXPECT_GT(path->fraction, 0.0);
  EXPECT_FALSE(path->detail.empty());
  EXPECT_EQ(path->configurations.size(), path->path_parameter.size());
}

TEST_P(CartesianPathTest, BadRequestsNameTheField) {
  const Model& m = *model_;
  IkWorkspace ws(m);
  CartesianPathRequest r = Request(Eigen::Vector3d(0.01, 0, 0));
  r.max_step_m = 0;
  EXPECT_EQ(ComputeCartesianPath(m, ws, r).status().code(), absl::StatusCode::kInvalidArgument);
  r = Request(Eigen::Vector3d(0.01, 0, 0));
  r.waypoints[0].orientation.coeffs() *= 2;
  auto s = ComputeCartesianPath(m, ws, r);
  EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.status().message().find("waypoints[0].orientation"), std::string::npos);
  r = Request(Eigen::Vector3d(0.01, 0, 0));
  r.frame = "nope";
  EXPECT_EQ(ComputeCartesianPath(m, ws, r).status().code(), absl::StatusCode::kNotFound);
}

INSTANTIATE_TEST_SUITE_P(Arms, CartesianPathTest,
                         ::testing::Values(Arm{"Ur5Dh", nullptr, "tool0", true},
                                           Arm{"Ur5Urdf", "ur5.urdf", "tool0", true},
                                           Arm{"Panda", "panda.urdf", "panda_link8", false}),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace kin
