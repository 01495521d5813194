# SPDX-License-Identifier: Apache-2.0
# kin_proto: C++ messages and gRPC stubs generated from proto/ with protoc + grpc_cpp_plugin.
# Headers are included as "kinematics/v1/kinematics.pb.h", "kinematics/v1/kinematics.grpc.pb.h"
# and "grpc/health/v1/health.grpc.pb.h".
find_package(Protobuf REQUIRED GLOBAL)
find_package(gRPC CONFIG REQUIRED GLOBAL)
find_program(KIN_GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)

set(KIN_PROTO_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "Root of the .proto files")
set(kin_proto_files
  kinematics/v1/kinematics.proto
  grpc/health/v1/health.proto
)

set(kin_proto_srcs)
set(kin_proto_hdrs)
foreach(proto ${kin_proto_files})
  string(REGEX REPLACE "\\.proto$" "" base ${proto})
  set(out_base ${CMAKE_CURRENT_BINARY_DIR}/${base})
  set(outs ${out_base}.pb.cc ${out_base}.pb.h ${out_base}.grpc.pb.cc ${out_base}.grpc.pb.h)
  add_custom_command(
    OUTPUT ${outs}
    COMMAND ${Protobuf_PROTOC_EXECUTABLE}
            --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
            --cpp_out=${CMAKE_CURRENT_BINARY_DIR}
            --grpc_out=${CMAKE_CURRENT_BINARY_DIR}
            --plugin=protoc-gen-grpc=${KIN_GRPC_CPP_PLUGIN}
            ${CMAKE_CURRENT_SOURCE_DIR}/${proto}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${proto}
    COMMENT "protoc ${proto}"
    VERBATIM)
  list(APPEND kin_proto_srcs ${out_base}.pb.cc ${out_base}.grpc.pb.cc)
  list(APPEND kin_proto_hdrs ${out_base}.pb.h ${out_base}.grpc.pb.h)
endforeach()

add_library(kin_proto ${kin_proto_srcs} ${kin_proto_hdrs})
# Installed under include/kinematics/proto/ (not include/grpc/, which is gRPC's own).
target_include_directories(kin_proto PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}>
                                            $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/kinematics/proto>)
target_link_libraries(kin_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
# Generated code is not ours to warn about.
target_compile_options(kin_proto PRIVATE -Wno-unused-parameter)
set_target_properties(kin_proto PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME proto
                                           OUTPUT_NAME kinematics_proto)
set(KIN_PROTO_FILES ${kin_proto_files} CACHE INTERNAL "The .proto files, relative to proto/")
set(KIN_PROTO_HEADERS ${kin_proto_hdrs} CACHE INTERNAL "The generated C++ headers")
add_library(kinematics::proto ALIAS kin_proto)

# kin_skeleton_file: a skeleton file (.urdf, .bvh, .json) as a SkeletonSource; for the server's
# preloading and the CLI (hand-written, beside the generated code it needs).
add_library(kin_skeleton_file skeleton_file.cc)
target_include_directories(kin_skeleton_file PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kin_skeleton_file PUBLIC kin_proto kin_base absl::statusor absl::strings)
set_target_properties(kin_skeleton_file PROPERTIES POSITION_INDEPENDENT_CODE ON)
