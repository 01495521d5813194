# SPDX-License-Identifier: Apache-2.0
# Request-handler fuzzers: arbitrary bytes decoded into each request message and run through
# the server's handlers in-process (KinematicsCore, server/core.h). Seeds:
# fuzz/corpus/<name>/ (written by build/bin/kin-fuzz-seeds, tests/reliability/make_fuzz_seeds.cc).
foreach(name register get_skeleton forward_kinematics jacobian solve_ik ik_session hostile_register
             describe_chain)
  kin_fuzzer(fuzz_${name} ${name}_fuzzer.cc)
  target_link_libraries(fuzz_${name} PRIVATE kin_server)
endforeach()
