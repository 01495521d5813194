# SPDX-License-Identifier: Apache-2.0
# kin-loadgen: RPC load generator (callback client, its own process) against kinematics-server,
# with grpc.health.v1 Health/Check as the in-run baseline. See docs/service.md for the table.
add_executable(kin-loadgen load_generator.cc)
target_include_directories(kin-loadgen PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(kin-loadgen PRIVATE
  KIN_DEFAULT_MODELS_DIR="${PROJECT_SOURCE_DIR}/../shared/models")
target_link_libraries(kin-loadgen PRIVATE kin_server kin_lib kin_proto gRPC::grpc++
                      absl::flags absl::flags_parse absl::strings absl::str_format)
add_dependencies(kin-loadgen kinematics-server)

# kin-bench-motion: FK of the 994-frame CMU clip through PlayMotion vs frame by frame in the
# library, same run (Google Benchmark; starts its own kinematics-server).
add_executable(kin-bench-motion motion_bench.cc)
target_include_directories(kin-bench-motion PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(kin-bench-motion PRIVATE kin_test_support kin_client kin_lib
                      benchmark::benchmark)
