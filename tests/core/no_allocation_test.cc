// SPDX-License-Identifier: Apache-2.0
// File: tests/core/no_allocation_test.cc
//
// FK and the Jacobian do not allocate: this executable replaces malloc & co. (glibc allows it;
// the replacements forward to __libc_malloc etc.) and the global operator new / delete with
// counting versions, and asserts that, after a warm-up call, ForwardKinematics,
// ComputeFramePose, ComputeJacobian (world and another frame), the internal hot paths,
// Integrate, Difference and CheckConfiguration make no heap allocation at all (Eigen's and the
// standard library's included), on the sample arms, random trees with every joint type and,
// when present, TALOS. Under AddressSanitizer / ThreadSanitizer, which own malloc, only
// operator new is counted (Eigen allocates with malloc, so that build checks std containers
// only; the normal build checks everything).

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <new>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Core>

#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/jacobian.h"
#include "kinematics/model.h"
#include "kinematics/samples.h"
#include "kinematics/urdf.h"
#include "kinematics/workspace.h"
#include "tests/core/random_skeleton.h"
#include "tests/core/test_support.h"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define KIN_COUNT_MALLOC 0
#else
#define KIN_COUNT_MALLOC 1
#endif

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
inline void Count() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
}

#if KIN_COUNT_MALLOC
}  // namespace
extern "C" {
void* __libc_malloc(std::size_t);
void __libc_free(void*);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void* malloc(std::size_t n) {
  Count();
  return __libc_malloc(n);
}
void free(void* p) { __libc_free(p); }
void* calloc(std::size_t a, std::size_t b) {
  Count();
  return __libc_calloc(a, b);
}
void* realloc(void* p, std::size_t n) {
  Count();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t align, std::size_t n) {
  Count();
  return __libc_memalign(align, n);
}
void* aligned_alloc(std::size_t align, std::size_t n) {
  Count();
  return __libc_memalign(align, n);
}
int posix_memalign(void** out, std::size_t align, std::size_t n) {
  Count();
  *out = __libc_memalign(align, n);
  return *out == nullptr ? ENOMEM : 0;
}
}  // extern "C"
namespace {
#endif

void* CountedAlloc(std::size_t size, std::size_t align) {
  if (!KIN_COUNT_MALLOC) Count();  // otherwise malloc below counts
  if (size == 0) size = 1;
  void* p = nullptr;
  if (align > alignof(std::max_align_t)) {
    if (posix_memalign(&p, align, size) != 0) p = nullptr;
  } else {
    p = std::malloc(size);
  }
  return p;
}
}  // namespace

void* operator new(std::size_t size) {
  void* p = CountedAlloc(size, 0);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t size) {
  void* p = CountedAlloc(size, 0);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return CountedAlloc(size, 0);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return CountedAlloc(size, 0);
}
void* operator new(std::size_t size, std::align_val_t al) {
  void* p = CountedAlloc(size, static_cast<std::size_t>(al));
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t size, std::align_val_t al) {
  void* p = CountedAlloc(size, static_cast<std::size_t>(al));
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace kin {
namespace {

// Counts allocations made while `fn` runs (no gtest macro inside the counted region).
template <typename Fn>
long CountAllocations(Fn&& fn) {
  g_allocations.store(0);
  g_counting.store(true);
  fn();
  g_counting.store(false);
  return g_allocations.load();
}

void ExpectNoAllocations(const Model& model, uint64_t seed) {
  Workspace ws(model);
  Rng rng(seed);
  const Eigen::VectorXd q = RandomConfiguration(model, rng);
  const Eigen::VectorXd q2 = RandomConfiguration(model, rng);
  Eigen::VectorXd dq = Eigen::VectorXd::Constant(model.nv, 0.01);
  Eigen::VectorXd q_out(model.nq), dq_out(model.nv);
  Eigen::MatrixXd jac(6, model.nv);
  Eigen::Matrix<double, 6, Eigen::Dynamic> jac6(6, model.nv);  // fixed-row storage
  const FrameIndex tip(model.num_frames() - 1), mid(model.num_frames() / 2);
  const Eigen::Vector3d point(0.1, 0.2, -0.3);
  bool ok = true;
  auto run = [&] {
    ok &= ForwardKinematics(model, ws, q).ok();
    ok &= CheckConfiguration(model, q2).ok();
    auto pose = ComputeFramePose(model, ws, q2, tip, mid);
    ok &= pose.ok();
    ok &= ComputeJacobian(model, ws, q, tip, point, kRootFrame, jac).ok();
    ok &= ComputeJacobian(model, ws, q2, tip, point, mid, jac).ok();
    ok &= ComputeJacobian(model, ws, q2, mid, Eigen::Vector3d::Zero(), tip, jac6).ok();
    internal::ForwardKinematicsUnchecked(model, ws, q.data());
    internal::JacobianFromPoses(model, ws, tip.value, point, jac);
    Integrate(model, q, dq, q_out);
    Difference(model, q, q2, dq_out);
  };
  run();  // warm-up
  ASSERT_TRUE(ok);
  const long allocations = CountAllocations(run);
  EXPECT_TRUE(ok);
  EXPECT_EQ(allocations, 0) << model.skeleton.name;
  // The counter works: a dynamic-size Eigen temporary and a std::string allocate.
  const long control = CountAllocations([&] {
    if (KIN_COUNT_MALLOC) {
      Eigen::MatrixXd big = jac * jac.transpose() + Eigen::MatrixXd::Identity(6, 6);
      ok &= big(0, 0) != 12345.0;
    }
    std::string s(100, 'x');
    ok &= s[3] == 'x';
  });
  EXPECT_GE(control, KIN_COUNT_MALLOC ? 2 : 1);
}

TEST(NoAllocationTest, SampleArms) {
  for (const Skeleton& s : {samples::PlanarTwoLink(), samples::PlanarThreeLink(), samples::Ur5Dh(),
                            samples::Iiwa14Dh()}) {
    auto m = CompileSkeleton(s);
    ASSERT_TRUE(m.ok()) << m.status();
    ExpectNoAllocations(**m, 1);
  }
}

TEST(NoAllocationTest, RandomTreesWithEveryJointType) {
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    Rng rng(seed);
    auto m = CompileSkeleton(::kin::testing::RandomSkeleton(rng, 100));
    ASSERT_TRUE(m.ok()) << m.status();
    ExpectNoAllocations(**m, seed);
  }
}

TEST(NoAllocationTest, Talos) {
  KIN_SKIP_IF_NO_MODELS(models);
  auto s = LoadUrdfFile(models + "/urdf/talos_full_v2.urdf");
  ASSERT_TRUE(s.ok()) << s.status();
  auto m = CompileSkeleton(*s);
  ASSERT_TRUE(m.ok()) << m.status();
  ExpectNoAllocations(**m, 5);
}

}  // namespace
}  // namespace kin
