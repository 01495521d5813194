# SPDX-License-Identifier: Apache-2.0
# kin_server: the service implementation (proto <-> lib conversion, skeleton cache, handlers,
# the gRPC service; service.h says which file holds which RPC). kinematics-server: its main().
find_package(OpenSSL REQUIRED GLOBAL)
# /metrics: prometheus-cpp (core: metric families and the text format); the HTTP port:
# cpp-httplib (Debian ships it as a shared library with a pkg-config file).
find_package(prometheus-cpp CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(KIN_HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)

add_library(kin_server
  animation_handlers.cc
  call_interceptor.cc
  http_gateway.cc
  metrics.cc
  motion_handlers.cc
  convert.cc
  core.cc
  cpu_pool.cc
  fk_handlers.cc
  ik_convert.cc
  ik_handlers.cc
  log.cc
  pose_output.cc
  raw_codec.cc
  server_info.cc
  service.cc
  session_reactor.cc
  skeleton_cache.cc
  skeleton_handlers.cc
  status_mapping.cc
  tls.cc
)
target_include_directories(kin_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kin_server
  PUBLIC kin_lib kin_proto gRPC::grpc++ protobuf::libprotobuf absl::status absl::statusor
         absl::strings absl::time absl::flat_hash_map absl::inlined_vector
  PRIVATE OpenSSL::Crypto PkgConfig::KIN_HTTPLIB)
# metrics.h exposes prometheus-cpp types.
target_link_libraries(kin_server PUBLIC prometheus-cpp::core)
# server_info.cc reads kin_git_revision.h, rewritten at each build when the revision changed.
add_dependencies(kin_server kin_git_revision)

add_executable(kinematics-server server_main.cc http_start.cc)
target_link_libraries(kinematics-server PRIVATE kin_server kin_skeleton_file gRPC::grpc++_reflection
                      gRPC::grpcpp_channelz
                      absl::flags absl::flags_parse absl::flags_usage absl::flags_config)
# --http_static_dir=auto falls back to the source tree's viewer for a binary run from the build.
target_compile_definitions(kinematics-server PRIVATE
                           KIN_SOURCE_VIEWER_DIR="${PROJECT_SOURCE_DIR}/web/viewer/dist")
