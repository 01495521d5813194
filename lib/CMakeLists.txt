# SPDX-License-Identifier: Apache-2.0
# kin_base: what every program of the project shares and that needs neither Eigen nor protobuf:
# reading a file (kinematics/file.h) and text hygiene (kinematics/text.h). The client library and
# the CLI link only this part of lib/.
add_library(kin_base
  kinematics/file.cc
  kinematics/text.cc
)
target_include_directories(kin_base PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                           $<BUILD_INTERFACE:${KIN_GENERATED_DIR}>
                                           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(kin_base PUBLIC absl::status absl::statusor absl::strings absl::str_format)
set_target_properties(kin_base PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME base
                                          OUTPUT_NAME kinematics_base)
add_library(kinematics::base ALIAS kin_base)

# kin_lib: the kinematics library. Eigen + Abseil (+ urdfdom for the importer); no protobuf, no gRPC.
#
# The core (skeletons, models, FK, the Jacobian, configuration utilities) is listed once, here:
# tests/core compiles the same list a second time with EIGEN_RUNTIME_NO_MALLOC, so it is also
# handed to the parent scope as KIN_LIB_CORE_SOURCES.
set(KIN_LIB_CORE_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/kinematics/configuration.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/kinematics/forward_kinematics.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/kinematics/jacobian.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/kinematics/model.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/kinematics/samples.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/kinematics/skeleton.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/kinematics/workspace.cc
)
set(KIN_LIB_CORE_SOURCES ${KIN_LIB_CORE_SOURCES} PARENT_SCOPE)
add_library(kin_lib
  ${KIN_LIB_CORE_SOURCES}
  kinematics/bvh.cc
  kinematics/bvh_export.cc
  kinematics/cartesian_path.cc
  kinematics/interpolation.cc
  kinematics/motion.cc
  kinematics/motion_ik.cc
  kinematics/motion_root.cc
  kinematics/motion_retarget.cc
  kinematics/urdf.cc
  kinematics/urdf_scan.cc
)
# The IK methods (one file each) add their sources to kin_lib from their own folder.
add_subdirectory(kinematics/ik)
target_include_directories(kin_lib PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                          $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(kin_lib
  PUBLIC kin_base Eigen3::Eigen absl::status absl::statusor absl::strings absl::str_format
         absl::span absl::flat_hash_map absl::flat_hash_set absl::time
  PRIVATE urdfdom::urdfdom_model console_bridge::console_bridge
          $<BUILD_INTERFACE:${KIN_TINYXML_LIBRARY}> $<INSTALL_INTERFACE:tinyxml>)
if(KIN_NO_MALLOC_CHECK)
  target_compile_definitions(kin_lib PUBLIC EIGEN_RUNTIME_NO_MALLOC)
endif()
# Installed as libkinematics.a, exported as kinematics::kin (cmake/install.cmake).
set_target_properties(kin_lib PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME kin
                                         OUTPUT_NAME kinematics)
add_library(kinematics::kin ALIAS kin_lib)
