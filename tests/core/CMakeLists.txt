# SPDX-License-Identifier: Apache-2.0
# Core tests of lib/kinematics: closed forms from the lecture, finite differences, Orocos KDL,
# validation, configuration utilities, threads, and allocation checks.

find_package(Threads REQUIRED)
set(KIN_CORE_TEST_DEFINITIONS KIN_DEFAULT_MODELS_DIR="${PROJECT_SOURCE_DIR}/../shared/models")

# kin-test-core: everything that runs against the regular kin_lib.
add_executable(kin-test-core
  configuration_test.cc
  fk_api_test.cc
  hostile_parse_test.cc
  jacobian_fd_test.cc
  kdl_compare_test.cc
  lecture_test.cc
  threads_test.cc
  urdf_test.cc
  validation_test.cc
)
target_include_directories(kin-test-core PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(kin-test-core PRIVATE ${KIN_CORE_TEST_DEFINITIONS})
target_link_libraries(kin-test-core PRIVATE kin_lib kin_kdl_peer urdfdom::urdfdom_model
                      absl::strings GTest::gtest_main Threads::Threads)
gtest_discover_tests(kin-test-core DISCOVERY_TIMEOUT 60)

# kin-test-core-alloc: replaces malloc & co. and global operator new/delete with counting
# versions and asserts that FK and the Jacobian allocate nothing after warm-up (every
# allocation, Eigen's and std's, in kin_lib as built for everyone; under ASan/TSan only
# operator new is counted).
add_executable(kin-test-core-alloc no_allocation_test.cc)
target_include_directories(kin-test-core-alloc PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(kin-test-core-alloc PRIVATE ${KIN_CORE_TEST_DEFINITIONS})
target_link_libraries(kin-test-core-alloc PRIVATE kin_lib GTest::gtest_main)
gtest_discover_tests(kin-test-core-alloc DISCOVERY_TIMEOUT 60)

# kin-test-core-eigen-nomalloc: Eigen's own check. EIGEN_RUNTIME_NO_MALLOC must be defined in
# the library code too, so the FK / Jacobian sources are compiled here a second time with it
# (this executable does not link kin_lib, so there is one definition of everything), and
# eigen_assert is routed to a counter (eigen_malloc_hook.h) so the check also fires in Release.
# The list is lib/CMakeLists.txt's KIN_LIB_CORE_SOURCES (FK, the Jacobian, the configuration
# utilities and what they need; not the URDF importer).
add_library(kin_core_nomalloc_lib STATIC ${KIN_LIB_CORE_SOURCES})
target_include_directories(kin_core_nomalloc_lib PUBLIC ${PROJECT_SOURCE_DIR}/lib)
target_compile_definitions(kin_core_nomalloc_lib PUBLIC EIGEN_RUNTIME_NO_MALLOC)
target_compile_options(kin_core_nomalloc_lib PUBLIC
                       -include ${CMAKE_CURRENT_SOURCE_DIR}/eigen_malloc_hook.h)
target_link_libraries(kin_core_nomalloc_lib
  PUBLIC kin_base Eigen3::Eigen absl::status absl::statusor absl::strings absl::str_format absl::span
         absl::flat_hash_map absl::time)
add_executable(kin-test-core-eigen-nomalloc eigen_no_malloc_test.cc)
target_include_directories(kin-test-core-eigen-nomalloc PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(kin-test-core-eigen-nomalloc PRIVATE ${KIN_CORE_TEST_DEFINITIONS})
target_link_libraries(kin-test-core-eigen-nomalloc PRIVATE kin_core_nomalloc_lib
                      GTest::gtest_main)
gtest_discover_tests(kin-test-core-eigen-nomalloc DISCOVERY_TIMEOUT 60)
