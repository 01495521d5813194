# SPDX-License-Identifier: Apache-2.0
# kin-motion-gbench: motion-level IK (kinematics/motion_ik.h) with Google Benchmark: SolveMotion
# on a 1000-frame CMU clip (toes planted, one hand offset) against a loop of plain per-frame
# SolveIk calls with the same goals in the same run, and RetargetMotion onto TALOS' legs.
add_executable(kin-motion-gbench motion_gbench.cc)
target_link_libraries(kin-motion-gbench PRIVATE kin_lib benchmark::benchmark)
target_compile_definitions(kin-motion-gbench PRIVATE
  KIN_DEFAULT_MODELS_DIR="${PROJECT_SOURCE_DIR}/../shared/models")
