# kin_client: the C++ client library (typed calls, deadlines, TLS-ready credentials, transparent
# re-registration, IkSession wrapper); kinematics-cli: the command-line client.
add_library(kin_client kinematics_client.cc)
target_include_directories(kin_client PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kin_client
  PUBLIC kin_proto gRPC::grpc++ protobuf::libprotobuf absl::status absl::statusor absl::strings
         absl::time absl::span absl::flat_hash_map)

add_executable(kinematics-cli cli_main.cc)
target_link_libraries(kinematics-cli PRIVATE kin_client absl::flags absl::flags_parse
                      absl::flags_usage absl::strings)
