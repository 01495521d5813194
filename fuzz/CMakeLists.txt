# SPDX-License-Identifier: Apache-2.0
# libFuzzer targets (clang-14 only: configure with CC=clang-14 CXX=clang++-14 -DKIN_BUILD_FUZZ=ON).
# Each target links the code under test built with -fsanitize=fuzzer-no-link,address,undefined.
set(KIN_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
function(kin_fuzzer name)
  add_executable(${name} ${ARGN})
  target_compile_options(${name} PRIVATE ${KIN_FUZZ_FLAGS})
  target_link_options(${name} PRIVATE ${KIN_FUZZ_FLAGS})
  target_link_libraries(${name} PRIVATE kin_lib)
endfunction()
kin_fuzzer(fuzz_urdf urdf_fuzzer.cc)
kin_fuzzer(fuzz_bvh bvh_fuzzer.cc)
kin_fuzzer(fuzz_skeleton skeleton_fuzzer.cc)
if(KIN_BUILD_SERVICE)
  add_subdirectory(service)
endif()
