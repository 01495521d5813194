# SPDX-License-Identifier: Apache-2.0
# Integration tests: the real kinematics-server binary on a loopback port, driven through the
# client library (C++) and through Python's grpcio with stubs generated at test time.

find_package(Threads REQUIRED)

add_executable(kin-test-integration
  analytic_test.cc
  motion_test.cc
  server_info_test.cc
  animation_test.cc
  cli_analytic_test.cc
  cli_ik_test.cc
  cli_test.cc
  http_test.cc
  ik_goals_test.cc
  service_test.cc
  skeleton_proto.cc
)
target_include_directories(kin-test-integration PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(kin-test-integration PRIVATE
  KIN_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/samples" KIN_TEST_PROJECT_VERSION="${PROJECT_VERSION}")
target_link_libraries(kin-test-integration PRIVATE kin_test_support kin_client kin_lib
                      GTest::gtest_main Threads::Threads PkgConfig::KIN_HTTPLIB)
add_dependencies(kin-test-integration kinematics-server kinematics-cli)
gtest_discover_tests(kin-test-integration
  TEST_PREFIX "integration."
  DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS integration TIMEOUT 120)

# The Python client test: Debian's /usr/bin/python3 with python3-grpcio and python3-grpc-tools
# (not a python3 found on PATH, which may be another interpreter without them).
add_test(NAME integration.python_client
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python_client_test.py
          --server=$<TARGET_FILE:kinematics-server>
          --proto_dir=${PROJECT_SOURCE_DIR}/proto
          --models_dir=${PROJECT_SOURCE_DIR}/../shared/models)
set_tests_properties(integration.python_client PROPERTIES
  LABELS integration TIMEOUT 120 SKIP_RETURN_CODE 77)

# In-process tests of the handler layer and the skeleton cache (compilations, scratch reuse,
# heap allocations per request counted with a replaced operator new, LRU, canonical hash).
add_executable(kin-test-service-core core_cache_test.cc skeleton_proto.cc)
target_include_directories(kin-test-service-core PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(kin-test-service-core PRIVATE
  KIN_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/samples")
target_link_libraries(kin-test-service-core PRIVATE kin_server kin_test_support kin_client
                      kin_lib GTest::gtest_main Threads::Threads)
gtest_discover_tests(kin-test-service-core
  TEST_PREFIX "integration."
  DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS integration TIMEOUT 60)

# SkeletonInfo.joint_v_index against the Jacobian's column layout (a ball joint: nq != nv).
add_executable(kin-test-joint-v-index joint_v_index_test.cc)
target_include_directories(kin-test-joint-v-index PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(kin-test-joint-v-index PRIVATE kin_test_support kin_client
                      GTest::gtest_main Threads::Threads)
add_dependencies(kin-test-joint-v-index kinematics-server)
gtest_discover_tests(kin-test-joint-v-index
  TEST_PREFIX "integration."
  DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS integration TIMEOUT 120)
