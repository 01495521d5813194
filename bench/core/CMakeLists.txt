# SPDX-License-Identifier: Apache-2.0
# kin-bench-core: FK and Jacobian, ours vs Orocos KDL on the shared robots' chains, and FK on
# random trees of 10 / 100 / 1000 joints. bench/core/report.py runs it and prints the table.
add_executable(kin-bench-core core_bench.cc)
target_include_directories(kin-bench-core PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(kin-bench-core PRIVATE
                           KIN_DEFAULT_MODELS_DIR="${PROJECT_SOURCE_DIR}/../shared/models")
target_link_libraries(kin-bench-core PRIVATE kin_lib kin_kdl_peer urdfdom::urdfdom_model
                      benchmark::benchmark)
