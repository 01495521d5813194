# SPDX-License-Identifier: Apache-2.0
# Regression tests for crashes found by the fuzzers (fuzz/); each input is also in the corpus.
add_executable(kin_regression_test fuzz_regression_test.cc)
target_link_libraries(kin_regression_test PRIVATE kin_lib GTest::gtest_main GTest::gmock)
target_compile_definitions(kin_regression_test PRIVATE
  KIN_FUZZ_CORPUS_DIR="${PROJECT_SOURCE_DIR}/fuzz/corpus")
gtest_discover_tests(kin_regression_test DISCOVERY_TIMEOUT 60)
