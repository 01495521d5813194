# SPDX-License-Identifier: Apache-2.0
# Documentation completeness: every CLI flag in docs/cli.md, every proto message, field, enum
# value and RPC in docs/api.md (runs kinematics-cli --helpfull; no server).
add_executable(kin-test-docs docs_complete_test.cc)
target_include_directories(kin-test-docs PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(kin-test-docs PRIVATE KIN_DOCS_DIR="${PROJECT_SOURCE_DIR}/docs")
target_link_libraries(kin-test-docs PRIVATE kin_test_support kin_proto absl::strings
                      GTest::gtest_main)
add_dependencies(kin-test-docs kinematics-cli)
gtest_discover_tests(kin-test-docs
  TEST_PREFIX "docs."
  DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS docs TIMEOUT 60)

# The documentation as a tested artifact: scripts/doc-examples.py runs every shell and Python
# example of README.md and docs/*.md against a kinematics-server it starts on a free loopback
# port and compares their output with the doc's. The Node.js examples need clients/node's npm
# dependencies: scripts/node-test.sh (a CI stage) runs them after `npm ci`.
add_test(NAME docs.examples
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/doc-examples.py
          --build=${CMAKE_BINARY_DIR} --only=sh,python
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(docs.examples PROPERTIES
  LABELS docs TIMEOUT 300 SKIP_RETURN_CODE 77)
