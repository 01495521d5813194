# SPDX-License-Identifier: Apache-2.0
# IK methods (one file each) and their shared parts, compiled into kin_lib.
target_sources(kin_lib PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/analytic.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/analytic_2link.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/analytic_geometry.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/ccd.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/common.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/damped_least_squares.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/fabrik.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/goals.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/ik.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/ik_workspace.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/jacobian_transpose.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/null_space.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/pseudoinverse.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/setup.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/subproblems.cc
)
