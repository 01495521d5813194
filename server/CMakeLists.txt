# kin_server: the service implementation (proto <-> lib conversion, skeleton cache, handlers);
# kinematics-server: its main().
find_package(OpenSSL REQUIRED GLOBAL)

add_library(kin_server
  convert.cc
  cpu_pool.cc
  ik_bridge.cc
  log.cc
  service.cc
  skeleton_cache.cc
  status_mapping.cc
  tls.cc
)
target_include_directories(kin_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kin_server
  PUBLIC kin_lib kin_proto gRPC::grpc++ protobuf::libprotobuf absl::status absl::statusor
         absl::strings absl::time absl::flat_hash_map absl::inlined_vector
  PRIVATE OpenSSL::Crypto)

add_executable(kinematics-server server_main.cc)
target_link_libraries(kinematics-server PRIVATE kin_server gRPC::grpc++_reflection
                      absl::flags absl::flags_parse absl::flags_usage)
