# SPDX-License-Identifier: Apache-2.0
cmake_minimum_required(VERSION 3.25)
# The version: semantic (MAJOR.MINOR.PATCH), tagged vMAJOR.MINOR.PATCH on main (README,
# "Versions"); CHANGELOG.md lists each release. kinematics.v1 (the gRPC API) only grows
# compatibly within a major version (buf breaking, in CI).
project(kinematics VERSION 1.0.0 LANGUAGES CXX C
        DESCRIPTION "Forward kinematics, Jacobians and inverse kinematics as a library and a gRPC service")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(KIN_BUILD_TESTS "Build the test suite" ON)
option(KIN_BUILD_BENCH "Build the benchmarks (needs Orocos KDL)" ON)
option(KIN_BUILD_SERVICE "Build proto/, server/ and client/ (needs gRPC)" ON)
set(KIN_SANITIZE "" CACHE STRING "Sanitizer build: '', 'address' (ASan+UBSan) or 'thread'")
option(KIN_BUILD_FUZZ "Build the libFuzzer targets in fuzz/ (clang only)" OFF)
option(KIN_NO_MALLOC_CHECK "Compile hot paths with EIGEN_RUNTIME_NO_MALLOC checks" OFF)

include(GNUInstallDirs)

# Every executable lands in build/bin/.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

add_compile_options(-Wall -Wextra)
if(KIN_SANITIZE STREQUAL "address")
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
elseif(KIN_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  # Lets the test helpers widen timing margins that TSan's slowdown would otherwise break.
  add_compile_definitions(KIN_UNDER_TSAN=1)
  add_link_options(-fsanitize=thread)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(absl REQUIRED)
find_package(urdfdom REQUIRED)
find_package(console_bridge REQUIRED)
# TinyXML (1): urdfdom's own XML parser (liburdfdom-dev depends on libtinyxml-dev); the URDF
# importer uses it to check the link tree before urdfdom builds it (lib/kinematics/urdf.cc).
find_library(KIN_TINYXML_LIBRARY tinyxml REQUIRED)

# Generated headers: kinematics/version.h (installed with the library), kin_build_info.h and
# kin_git_revision.h (the server's GetServerInfo; not installed).
set(KIN_GENERATED_DIR ${PROJECT_BINARY_DIR}/generated)
configure_file(cmake/version.h.in ${KIN_GENERATED_DIR}/kinematics/version.h @ONLY)
configure_file(cmake/build_info.h.in ${KIN_GENERATED_DIR}/kin_build_info.h @ONLY)
add_custom_target(kin_git_revision
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DOUT=${KIN_GENERATED_DIR}/kin_git_revision.h -P ${PROJECT_SOURCE_DIR}/cmake/git_revision.cmake
  BYPRODUCTS ${KIN_GENERATED_DIR}/kin_git_revision.h
  COMMENT "git describe" VERBATIM)

add_subdirectory(lib)
if(KIN_BUILD_SERVICE)
  add_subdirectory(proto)
  add_subdirectory(server)
  add_subdirectory(client)
endif()
add_subdirectory(apps)

if(KIN_BUILD_TESTS OR KIN_BUILD_BENCH)
  find_package(orocos_kdl REQUIRED)
  find_library(KDL_PARSER_LIBRARY kdl_parser REQUIRED)
  # Orocos KDL + kdl_parser as one imported target: the test oracle and benchmark peer.
  add_library(kin_kdl_peer INTERFACE)
  target_include_directories(kin_kdl_peer SYSTEM INTERFACE ${orocos_kdl_INCLUDE_DIRS})
  target_link_libraries(kin_kdl_peer INTERFACE ${orocos_kdl_LIBRARIES} ${KDL_PARSER_LIBRARY})
endif()

if(KIN_BUILD_TESTS)
  enable_testing()
endif()
if(KIN_BUILD_TESTS OR KIN_BUILD_BENCH)
  find_package(GTest REQUIRED)
  if(KIN_BUILD_SERVICE)
    # The server child process and shell helpers, for the tests and the service benchmarks.
    add_subdirectory(tests/support)
  endif()
endif()
if(KIN_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(KIN_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(KIN_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()

# cmake --install, the exported package (find_package(kinematics)), pkg-config, CPack .debs.
include(cmake/install.cmake)
