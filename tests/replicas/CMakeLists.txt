# SPDX-License-Identifier: Apache-2.0
# Interchangeable replicas: three kinematics-server processes behind one round_robin channel.
# The test starts the real server binary, so it depends on it.
add_executable(replicas_test replicas_test.cc)
target_link_libraries(replicas_test PRIVATE kin_test_support kin_client GTest::gtest_main
                      absl::strings absl::time absl::synchronization)
gtest_discover_tests(replicas_test PROPERTIES LABELS "replicas;integration" TIMEOUT 120)
