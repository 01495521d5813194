// SPDX-License-Identifier: Apache-2.0
// File: tests/core/threads_test.cc
//
// Eight threads share one std::shared_ptr<const Model>, each with its own Workspace, and compute
// FK of every frame and Jacobians of several frames for the same configurations as a serial run:
// the results are bitwise identical. (Run under KIN_SANITIZE=thread to check for races.)

#include <cstring>
#include <memory>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Core>

#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/jacobian.h"
#include "kinematics/model.h"
#include "kinematics/samples.h"
#include "kinematics/workspace.h"
#include "tests/core/random_skeleton.h"
#include "tests/core/test_support.h"

namespace kin {
namespace {

// Everything one run computes for one configuration, flattened.
std::vector<double> Compute(const Model& model, Workspace& ws, const Eigen::VectorXd& q, bool* ok) {
  std::vector<double> out;
  *ok = ForwardKinematics(model, ws, q).ok();
  for (const Pose& p : ws.world_T_frame) {
    out.insert(out.end(), p.rotation.data(), p.rotation.data() + 9);
    out.insert(out.end(), p.translation.data(), p.translation.data() + 3);
  }
  Eigen::MatrixXd jac(6, model.nv);
  const int n = model.num_frames();
  for (int f : {n - 1, n / 2, 1}) {
    *ok &= ComputeJacobian(model, ws, q, FrameIndex(f), Eigen::Vector3d(0.1, -0.2, 0.3),
                           FrameIndex(n / 3), jac)
               .ok();
    out.insert(out.end(), jac.data(), jac.data() + jac.size());
  }
  return out;
}

void RunThreads(std::shared_ptr<const Model> model, uint64_t seed) {
  constexpr int kConfigs = 200, kThreads = 8;
  Rng rng(seed);
  std::vector<Eigen::VectorXd> configs;
  for (int k = 0; k < kConfigs; ++k) configs.push_back(RandomConfiguration(*model, rng));
  // Serial reference.
  std::vector<std::vector<double>> serial(kConfigs);
  {
    Workspace ws(*model);
    for (int k = 0; k < kConfigs; ++k) {
      bool ok = false;
      serial[k] = Compute(*model, ws, configs[k], &ok);
      ASSERT_TRUE(ok);
    }
  }
  // Each thread does every configuration, starting at a different one, several times.
  std::vector<std::vector<std::vector<double>>> results(kThreads);
  std::vector<int> failures(kThreads, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t, shared = model] {
      Workspace ws(*shared);  // own workspace, shared model
      results[t].resize(kConfigs);
      for (int rep = 0; rep < 3; ++rep) {
        for (int i = 0; i < kConfigs; ++i) {
          const int k = (i + t * 25) % kConfigs;
          bool ok = false;
          std::vector<double> r = Compute(*shared, ws, configs[k], &ok);
          if (!ok) ++failures[t];
          if (rep > 0 && r != results[t][k]) ++failures[t];
          results[t][k] = std::move(r);
        }
      }
    });
  }
  for (std::thread& th : threads) th.join();
  for (int t = 0; t < kThreads; ++t) {
    EXPECT_EQ(failures[t], 0) << "thread " << t;
    for (int k = 0; k < kConfigs; ++k) {
      ASSERT_EQ(results[t][k].size(), serial[k].size());
      EXPECT_EQ(
          std::memcmp(results[t][k].data(), serial[k].data(), serial[k].size() * sizeof(double)), 0)
          << "thread " << t << " configuration " << k;
    }
  }
}

TEST(ThreadsTest, EightThreadsOnARandomTreeMatchSerialBitwise) {
  Rng rng(2024);
  auto m = CompileSkeleton(::kin::testing::RandomSkeleton(rng, 80));
  ASSERT_TRUE(m.ok()) << m.status();
  RunThreads(*m, 11);
}

TEST(ThreadsTest, EightThreadsOnUr5MatchSerialBitwise) {
  auto m = CompileSkeleton(samples::Ur5Dh());
  ASSERT_TRUE(m.ok()) << m.status();
  RunThreads(*m, 12);
}

}  // namespace
}  // namespace kin
