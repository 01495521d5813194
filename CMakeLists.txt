cmake_minimum_required(VERSION 3.25)
project(kinematics_service LANGUAGES CXX C)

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
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(KIN_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(KIN_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
