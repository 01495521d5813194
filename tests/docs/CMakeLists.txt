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
