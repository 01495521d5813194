# SPDX-License-Identifier: Apache-2.0
include(GoogleTest)
add_subdirectory(core)
add_subdirectory(ik)
add_subdirectory(anim)
add_subdirectory(regression)
add_subdirectory(math)
if(KIN_BUILD_SERVICE)
  add_subdirectory(integration)
  add_subdirectory(replicas)
  add_subdirectory(reliability)
  add_subdirectory(docs)
  # kin-integration-suite: the executables of every test labelled 'integration' or
  # 'concurrency' and the programs they start — what scripts/sanitize.sh thread builds (CTest
  # learns gtest names only after a build, so the list is kept here, next to the labels: a test
  # folder adding such an executable appends it to KIN_INTEGRATION_TARGETS).
  set_property(GLOBAL APPEND PROPERTY KIN_INTEGRATION_TARGETS
               kin-test-integration kin-test-service-core kin-test-joint-v-index
               kin-test-reliability kin-soak kinematics-server kinematics-cli)
  get_property(kin_integration_targets GLOBAL PROPERTY KIN_INTEGRATION_TARGETS)
  add_custom_target(kin-integration-suite DEPENDS ${kin_integration_targets})
endif()
