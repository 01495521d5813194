// SPDX-License-Identifier: Apache-2.0
// No heap allocation inside an IK iteration or restart: a counting global operator new, and two
// solves of the same shape that differ only in their iteration budget (5 vs 400 iterations, with
// restarts) must allocate exactly the same number of times, after a warm-up solve.

#include <atomic>
#include <cstdlib>
#include <new>

#include "gtest/gtest.h"
#include "ik_test_util.h"
#include "kinematics/ik/ik.h"
#include "kinematics/samples.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

// (GCC warns about malloc/free pairing inside replaced operators; it is the intended pairing.)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace kin {
namespace {

long CountSolve(const Model& model, IkWorkspace& ws, const IkRequest& request, IkResult* out) {
  const long before = g_allocations.load();
  absl::StatusOr<IkResult> r = SolveIk(model, ws, request);
  const long after = g_allocations.load();
  EXPECT_TRUE(r.ok()) << r.status();
  if (r.ok()) *out = *std::move(r);
  return after - before;
}

class NoAllocationTest : public testing::TestWithParam<IkMethod> {};

TEST_P(NoAllocationTest, IterationsDoNotAllocate) {
  auto model = iktest::Compile(samples::Iiwa14Dh());
  IkWorkspace ws(*model);
  IkRequest request;
  request.method = GetParam();
  IkTarget t;
  t.frame = "flange";
  t.position = Eigen::Vector3d(0.4, 0.2, 0.6);
  // Not provably out of reach, but no configuration matches this point with this orientation
  // within 1e-9: the solver keeps iterating and restarting.
  t.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()));
  t.point_in_frame = Eigen::Vector3d(0.0, 0.0, 2.0);
  request.targets = {t};
  request.position_tolerance = 1e-12;
  request.orientation_tolerance = 1e-12;
  request.max_attempt_iterations = 20;  // restarts every 20 iterations
  IkResult result;
  request.max_iterations = 50;
  CountSolve(*model, ws, request, &result);  // warm-up
  request.max_iterations = 5;
  const long small = CountSolve(*model, ws, request, &result);
  EXPECT_EQ(result.iterations, 5);
  request.max_iterations = 400;
  const long large = CountSolve(*model, ws, request, &result);
  EXPECT_EQ(result.iterations, 400);
  EXPECT_GT(result.restarts, 2);
  EXPECT_EQ(small, large) << "allocations grow with the number of iterations / restarts";
}

INSTANTIATE_TEST_SUITE_P(AllIterativeMethods, NoAllocationTest,
                         testing::Values(IkMethod::kDampedLeastSquares, IkMethod::kPseudoinverse,
                                         IkMethod::kJacobianTranspose, IkMethod::kCcd,
                                         IkMethod::kFabrik),
                         [](const testing::TestParamInfo<IkMethod>& info) {
                           return IkMethodName(info.param);
                         });

}  // namespace
}  // namespace kin
