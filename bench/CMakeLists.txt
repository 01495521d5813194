# SPDX-License-Identifier: Apache-2.0
add_subdirectory(core)
add_subdirectory(ik)
add_subdirectory(motion)
if(KIN_BUILD_SERVICE)
  add_subdirectory(service)
endif()
