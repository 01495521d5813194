# SPDX-License-Identifier: Apache-2.0
# IK tests (GoogleTest). Shared robots come from KIN_MODELS_DIR, default ../shared/models.
set(KIN_IK_TEST_DEFINITIONS KIN_DEFAULT_MODELS_DIR="${PROJECT_SOURCE_DIR}/../shared/models")

add_executable(kin_ik_test ik_roundtrip_test.cc ik_behaviour_test.cc ik_clamp_test.cc
  ik_goals_test.cc ik_analytic_test.cc)
find_package(Threads REQUIRED)
target_link_libraries(kin_ik_test PRIVATE kin_lib GTest::gmock GTest::gtest_main absl::time Threads::Threads)
target_compile_definitions(kin_ik_test PRIVATE ${KIN_IK_TEST_DEFINITIONS})
gtest_discover_tests(kin_ik_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ik)

# Own binary: replaces the global operator new to count allocations.
add_executable(kin_ik_alloc_test ik_alloc_test.cc)
target_link_libraries(kin_ik_alloc_test PRIVATE kin_lib GTest::gtest_main)
target_compile_definitions(kin_ik_alloc_test PRIVATE ${KIN_IK_TEST_DEFINITIONS})
gtest_discover_tests(kin_ik_alloc_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ik)
