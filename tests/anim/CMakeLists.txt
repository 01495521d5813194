# SPDX-License-Identifier: Apache-2.0
add_executable(kin_anim_test bvh_export_test.cc bvh_test.cc cartesian_path_test.cc
                             interpolation_test.cc motion_ik_test.cc motion_test.cc
                             squad_clip_test.cc)
target_link_libraries(kin_anim_test PRIVATE kin_lib GTest::gtest_main)
target_compile_definitions(kin_anim_test PRIVATE
  KIN_DEFAULT_MODELS_DIR="${PROJECT_SOURCE_DIR}/../shared/models")
gtest_discover_tests(kin_anim_test DISCOVERY_TIMEOUT 60)
