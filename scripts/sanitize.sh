#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# sanitize.sh address|thread [ctest args] — builds the tests with a sanitizer in
# build-asan/ (AddressSanitizer + UndefinedBehaviorSanitizer) or build-tsan/ (ThreadSanitizer)
# and runs them: the whole suite under ASan+UBSan; the concurrency and integration tests under
# TSan (the single-threaded unit tests add nothing there). Benchmarks are not built.
set -euo pipefail
cd "$(dirname "$0")/.."
kind=${1:?usage: sanitize.sh address|thread [ctest args]}
shift
bash scripts/deps.sh test
case "$kind" in
  address) dir=build-asan ;;
  thread) dir=build-tsan ;;
  *) echo "sanitize.sh: unknown sanitizer '$kind'" >&2; exit 2 ;;
esac
# -g1 (line tables): sanitizer reports name file and line, and CI does not pay for full debug
# information of every gRPC / Eigen template instantiation in the compile and the link.
cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DKIN_SANITIZE="$kind" \
      -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" \
      -DKIN_BUILD_TESTS=ON -DKIN_BUILD_BENCH=OFF -DKIN_BUILD_SERVICE=${KIN_SANITIZE_SERVICE:-ON} >/dev/null
if [ "$kind" = thread ]; then
  # Only what the TSan suite runs (tests/CMakeLists.txt: kin-integration-suite, the executables
  # of the 'integration' and 'concurrency' tests and the programs they start): the unit-test
  # binaries would cost a third of the build for nothing here.
  ninja -C "$dir" -j"$(nproc)" kin-integration-suite
else
  ninja -C "$dir" -j"$(nproc)"
fi
supp="$PWD/fuzz/lsan.supp"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1"
export LSAN_OPTIONS="suppressions=$supp"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# ignore_noninstrumented_modules: Debian's gRPC, protobuf and libstdc++ are not built with
# -fsanitize=thread, so TSan sees their memcpy/memset calls (through its interceptors) but none of
# their locks. A TLS handshake that fails, for example, makes gRPC's event-engine thread copy a
# channel-argument string the main thread wrote under gRPC's own mutex: reported as a race whose
# stacks hold no frame of ours. Accesses made by our (instrumented) code are still all checked.
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:ignore_noninstrumented_modules=1:suppressions=$PWD/tests/tsan.supp"
cd "$dir"
start=$(date +%s)
if [ "$kind" = thread ]; then
  # Tests labelled 'concurrency' or 'integration' in their CMakeLists, one at a time: each starts
  # an instrumented server next to an instrumented client, and two such pairs on 2 cores turn
  # the tests' generous deadlines into timing failures.
  ctest --output-on-failure -j1 --timeout 240 -L 'concurrency|integration' "$@"
else
  ctest --output-on-failure -j"$(nproc)" --timeout 900 "$@"
fi
echo "sanitize.sh: $kind suite ran in $(( $(date +%s) - start )) s"
