# SPDX-License-Identifier: Apache-2.0
# kin-ikbench: the IK benchmarks, ours vs Orocos KDL (or ours under another setting) in the same
# binary; one mode per source file (protocol, posture, priorities, sessions, analytic).
add_executable(kin-ikbench
  ik_bench.cc
  bench_common.cc
  bench_protocol.cc
  bench_posture.cc
  bench_priorities.cc
  bench_sessions.cc
  bench_analytic.cc)
target_include_directories(kin-ikbench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(kin-ikbench PRIVATE kin_lib kin_kdl_peer absl::time absl::strings
                      absl::str_format absl::status absl::statusor)
target_compile_definitions(kin-ikbench PRIVATE
  KIN_DEFAULT_MODELS_DIR="${PROJECT_SOURCE_DIR}/../shared/models")

# kin-ik-gbench: per-solve Google Benchmark timing, ours vs KDL (range 0..2 = ur5, panda, iiwa14).
add_executable(kin-ik-gbench ik_gbench.cc)
target_link_libraries(kin-ik-gbench PRIVATE kin_lib kin_kdl_peer benchmark::benchmark absl::time)
target_compile_definitions(kin-ik-gbench PRIVATE
  KIN_DEFAULT_MODELS_DIR="${PROJECT_SOURCE_DIR}/../shared/models")

# Small runs of each mode as tests (the full tables: docs/ik.md, docs/ik-bench-goals.md and
# docs/ik-analytic-bench.md).
if(KIN_BUILD_TESTS)
  add_test(NAME kin_ikbench_smoke
           COMMAND kin-ikbench --samples 20 --slow_samples 4 --json)
  set_tests_properties(kin_ikbench_smoke PROPERTIES LABELS "ik;bench" TIMEOUT 300)

  # The new modes through smoke.cmake: exit status 0, every output line a JSON object with the
  # mode's fields, at least the expected number of rows; SKIPPED without ../shared/models.
  set(models "${PROJECT_SOURCE_DIR}/../shared/models")
  set(tsv "${CMAKE_CURRENT_BINARY_DIR}/smoke_chains.tsv")
  file(WRITE "${tsv}"
       "# name\turdf\tbase\ttip (written by bench/ik/CMakeLists.txt for kin_ikbench_chains_smoke)\n"
       "iiwa_upper\t${models}/urdf/iiwa14.urdf\tiiwa_link_2\tiiwa_link_ee\n"
       "talos_right_arm\t${models}/urdf/talos_full_v2.urdf\ttorso_2_link\tarm_right_7_link\n")
  # kin_ikbench_smoke_test(NAME ROWS FIELD ALLOWED ARG...): at least ROWS rows, each with FIELD
  # or, for a method matching the regex ALLOWED, an "error" (a request the method refuses).
  # KIN_SMOKE_NEEDS_MODELS (OFF for a run whose built-in chains need no model file).
  set(KIN_SMOKE_NEEDS_MODELS ON)
  function(kin_ikbench_smoke_test name rows field allowed)
    list(JOIN ARGN "|" args)  # smoke.cmake splits them back
    add_test(NAME kin_ikbench_${name}_smoke
             COMMAND ${CMAKE_COMMAND} -DBIN=$<TARGET_FILE:kin-ikbench> -DMODELS=${models}
                     -DROWS=${rows} -DFIELD=${field} "-DALLOWED=${allowed}"
                     "-DARGS=${args}" -DNEEDS_MODELS=${KIN_SMOKE_NEEDS_MODELS}
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/smoke.cmake)
    set_tests_properties(kin_ikbench_${name}_smoke PROPERTIES
                         LABELS "ik;bench" TIMEOUT 300 SKIP_REGULAR_EXPRESSION "SKIPPED:")
  endfunction()
  # ccd and fabrik take world targets only: they refuse a base that is not the root (ur5's
  # base_link hangs below "world").
  kin_ikbench_smoke_test(chain 20 success_rate "^(ccd|fabrik)$"
                         --urdf ${models}/urdf/ur5.urdf --base base_link --tip tool0
                         --name ur5_cli --samples 20 --slow_samples 2)
  kin_ikbench_smoke_test(chains 8 success_rate NONE --chains ${tsv} --method damped_least_squares
                         --samples 20)
  kin_ikbench_smoke_test(free_axis 6 success_rate NONE --chain ur5 --free_axis=z
                         --method damped_least_squares --samples 20)
  kin_ikbench_smoke_test(posture 21 dist_mean NONE --mode posture --samples 10)
  kin_ikbench_smoke_test(priorities 12 l0_pos_max_m NONE --mode priorities --samples 4)
  kin_ikbench_smoke_test(sessions 18 jumps_per_1000 NONE --mode sessions --steps 40)
  # The closed form: --mode analytic (every row has a "variant"; a chain without a closed form
  # has a describe row with its reason, not an error) and --method analytic in the protocol.
  kin_ikbench_smoke_test(analytic_chain 10 variant NONE --mode analytic --samples 20
                         --slow_samples 2 --numeric_budget_us 200 --budget_ms 1
                         --urdf ${models}/urdf/ur5.urdf --base base_link --tip tool0 --name ur5_cli)
  kin_ikbench_smoke_test(analytic_protocol 2 success_rate NONE --method analytic --samples 20
                         --urdf ${models}/urdf/ur5.urdf --base base_link --tip tool0)
  # The default chains: the DH samples (ur5_dh, puma560_dh: 10 rows each; iiwa14_dh: 8) run
  # without the shared models, which add their chains when present.
  set(KIN_SMOKE_NEEDS_MODELS OFF)
  kin_ikbench_smoke_test(analytic 28 variant NONE --mode analytic --samples 20 --slow_samples 2
                         --numeric_budget_us 200 --budget_ms 1)
endif()
