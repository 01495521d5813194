// SPDX-License-Identifier: Apache-2.0
// File: tests/core/eigen_malloc_hook.h
//
// Force-included (-include) into every translation unit of kin-test-core-eigen-nomalloc and its
// copy of the library sources, before Eigen: routes eigen_assert to a counter so that Eigen's
// EIGEN_RUNTIME_NO_MALLOC check ("heap allocation is forbidden") is reported even in Release
// builds, where the default eigen_assert is compiled out by NDEBUG.

#ifndef KIN_TESTS_CORE_EIGEN_MALLOC_HOOK_H_
#define KIN_TESTS_CORE_EIGEN_MALLOC_HOOK_H_

namespace kin_test {
// Defined in eigen_no_malloc_test.cc: records the failed expression.
void EigenAssertFailed(const char* expression, const char* file, int line);
}  // namespace kin_test

#define eigen_assert(x)                                      \
  do {                                                       \
    if (!static_cast<bool>(x)) {                             \
      ::kin_test::EigenAssertFailed(#x, __FILE__, __LINE__); \
    }                                                        \
  } while (false)

#endif  // KIN_TESTS_CORE_EIGEN_MALLOC_HOOK_H_
