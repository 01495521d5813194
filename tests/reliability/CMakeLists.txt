# SPDX-License-Identifier: Apache-2.0
# Reliability and security tests (docs/reliability.md): the real kinematics-server and
# kinematics-cli binaries on loopback ports. The bad-input catalogue, limits, deadlines and
# cancellation, faults (kill -9, SIGTERM, corrupted files), TLS / mutual TLS with certificates
# made by the openssl CLI at test time, and the soak tool (a short run is a ctest test).

find_package(Threads REQUIRED)

add_library(kin_rel_support STATIC rel_support.cc)
target_include_directories(kin_rel_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kin_rel_support PUBLIC kin_test_support kin_client absl::strings absl::time)

add_executable(kin-test-reliability
  bad_input_test.cc
  limits_test.cc
  deadline_test.cc
  fault_test.cc
  hostile_test.cc
  tls_test.cc
)
target_link_libraries(kin-test-reliability PRIVATE kin_rel_support kin_client GTest::gtest_main
                      Threads::Threads)
target_compile_definitions(kin-test-reliability PRIVATE
  KIN_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/samples")
gtest_discover_tests(kin-test-reliability
  TEST_PREFIX "reliability."
  DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS "integration;reliability" TIMEOUT 240)

# The soak tool: N concurrent client streams of mixed calls for a bounded time against a server
# it starts itself (or --server=HOST:PORT). The full run (64 streams, 60 s) is by hand:
#   build/bin/kin-soak --streams=64 --duration_s=60
# CI runs a 10 s version.
add_executable(kin-soak soak_main.cc)
target_link_libraries(kin-soak PRIVATE kin_rel_support kin_client absl::flags absl::flags_parse
                      absl::strings absl::time Threads::Threads)
if(KIN_SANITIZE STREQUAL "thread")
  # Under ThreadSanitizer (5-15x slower, client and server both instrumented, 2 cores) 64
  # streams only measure overload; 16 streams with long deadlines still race every path.
  add_test(NAME reliability.soak_short
           COMMAND kin-soak --streams=16 --duration_s=10 --deadline_ms=60000)
else()
  add_test(NAME reliability.soak_short COMMAND kin-soak --streams=64 --duration_s=10)
endif()
set_tests_properties(reliability.soak_short PROPERTIES
  LABELS "integration;concurrency;reliability" TIMEOUT 240)

# Writes the seed corpora of the request-handler fuzzers (fuzz/service/):
#   build/bin/kin-fuzz-seeds fuzz/corpus
add_executable(kin-fuzz-seeds make_fuzz_seeds.cc)
target_link_libraries(kin-fuzz-seeds PRIVATE kin_rel_support kin_client absl::strings)
# --help prints the usage (exit 0); a flag is not taken as the output folder (exit 2).
add_test(NAME reliability.fuzz_seeds_help COMMAND kin-fuzz-seeds --help)
add_test(NAME reliability.fuzz_seeds_unknown_flag COMMAND kin-fuzz-seeds --bogus)
set_tests_properties(reliability.fuzz_seeds_help PROPERTIES
  LABELS reliability PASS_REGULAR_EXPRESSION "usage: kin-fuzz-seeds DIR")
set_tests_properties(reliability.fuzz_seeds_unknown_flag PROPERTIES LABELS reliability WILL_FAIL TRUE)

# Regression inputs of the request-handler fuzzers, replayed in-process (links the server code).
add_executable(kin-test-reliability-handlers handler_regression_test.cc)
target_link_libraries(kin-test-reliability-handlers PRIVATE kin_rel_support kin_server
                      GTest::gtest_main)
target_compile_definitions(kin-test-reliability-handlers PRIVATE
  KIN_FUZZ_CORPUS_DIR="${PROJECT_SOURCE_DIR}/fuzz/corpus")
gtest_discover_tests(kin-test-reliability-handlers
  TEST_PREFIX "reliability."
  DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS "reliability" TIMEOUT 120)
