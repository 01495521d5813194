# SPDX-License-Identifier: Apache-2.0
# examples/consumer — a project outside the tree that uses an installed kinematics package:
#   cmake -S examples/consumer -B /tmp/consumer -G Ninja -DCMAKE_PREFIX_PATH=PREFIX
#   ninja -C /tmp/consumer && /tmp/consumer/consumer HOST:PORT
# (scripts/package-test.sh does this against a temporary prefix, in CI.)
cmake_minimum_required(VERSION 3.25)
project(kinematics_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(kinematics 1.0 CONFIG REQUIRED)

# The library alone (no gRPC).
add_executable(library_only library_only.cc)
target_link_libraries(library_only PRIVATE kinematics::kin)

# The library and the client: FK computed here and by a server, compared.
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE kinematics::kin kinematics::client)
