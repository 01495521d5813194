# SPDX-License-Identifier: Apache-2.0
# Test support shared by every suite that runs the real binaries: the server child process,
# a shell command with its output, scratch directories and files, the models directory.
add_library(kin_test_support STATIC files.cc server_process.cc)
target_include_directories(kin_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(kin_test_support PRIVATE
  KIN_SERVER_BINARY="$<TARGET_FILE:kinematics-server>"
  KIN_CLI_BINARY="$<TARGET_FILE:kinematics-cli>"
  KIN_DEFAULT_MODELS_DIR="${PROJECT_SOURCE_DIR}/../shared/models")
target_link_libraries(kin_test_support PUBLIC kin_client absl::strings absl::time GTest::gtest
                      PRIVATE PkgConfig::KIN_HTTPLIB)
add_dependencies(kin_test_support kinematics-server kinematics-cli)
