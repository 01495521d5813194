# SPDX-License-Identifier: Apache-2.0
# kin_client: the C++ client library (typed calls, deadlines, TLS-ready credentials, transparent
# re-registration, IkSession wrapper); kinematics-cli: the command-line client.
add_library(kin_client kinematics_client.cc)
target_include_directories(kin_client PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Installed as libkinematics_client.a, exported as kinematics::client.
set_target_properties(kin_client PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME client
                                            OUTPUT_NAME kinematics_client)
add_library(kinematics::client ALIAS kin_client)
target_link_libraries(kin_client
  PUBLIC kin_proto kin_base gRPC::grpc++ protobuf::libprotobuf absl::status absl::statusor absl::strings
         absl::time absl::span absl::flat_hash_map)

# cli_main.cc: main() and the help; cli_commands.cc: the command table and the handlers;
# cli_flags.cc: the flags and their strict enum readers; cli_ik_flags.cc: the IK chain, weight,
# objective, closed-form and per-target flags; cli_input.cc: flags and files -> requests; cli_output.cc /
# cli_table.cc: JSON, tables and errors with a hint; cli_solutions.cc: ik --all_solutions' FK check.
add_executable(kinematics-cli cli_main.cc cli_commands.cc cli_motion.cc cli_flags.cc cli_ik_flags.cc cli_input.cc
                              cli_output.cc cli_solutions.cc cli_table.cc)
target_include_directories(kinematics-cli PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(kinematics-cli PRIVATE kin_client kin_skeleton_file kin_base Eigen3::Eigen
                      absl::flags absl::flags_parse
                      absl::flags_usage absl::flags_config absl::flags_reflection absl::strings absl::str_format)
