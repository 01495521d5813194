# SPDX-License-Identifier: Apache-2.0
add_executable(kin_math_test rotation_test.cc sincos_test.cc)
target_link_libraries(kin_math_test PRIVATE kin_lib GTest::gtest_main)
gtest_discover_tests(kin_math_test DISCOVERY_TIMEOUT 60)
