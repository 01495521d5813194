# SPDX-License-Identifier: Apache-2.0
# kin-demo: loads a sample skeleton and prints FK and a Jacobian (no server needed).
add_executable(kin-demo demo.cc)
target_link_libraries(kin-demo PRIVATE kin_lib)
