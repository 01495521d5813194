# kin-ikbench: the TRAC-IK protocol runner (ours vs Orocos KDL in the same binary).
add_executable(kin-ikbench ik_bench.cc)
target_link_libraries(kin-ikbench PRIVATE kin_lib kin_kdl_peer absl::time)
target_compile_definitions(kin-ikbench PRIVATE
  KIN_DEFAULT_MODELS_DIR="${PROJECT_SOURCE_DIR}/../shared/models")

# kin-ik-gbench: per-solve Google Benchmark timing, ours vs KDL (range 0..2 = ur5, panda, iiwa14).
add_executable(kin-ik-gbench ik_gbench.cc)
target_link_libraries(kin-ik-gbench PRIVATE kin_lib kin_kdl_peer benchmark::benchmark absl::time)
target_compile_definitions(kin-ik-gbench PRIVATE
  KIN_DEFAULT_MODELS_DIR="${PROJECT_SOURCE_DIR}/../shared/models")

# A small run of the protocol as a test (the full table: see docs/ik.md).
if(KIN_BUILD_TESTS)
  add_test(NAME kin_ikbench_smoke
           COMMAND kin-ikbench --samples 20 --slow_samples 4 --json)
  set_tests_properties(kin_ikbench_smoke PROPERTIES LABELS "ik;bench" TIMEOUT 300)
endif()
