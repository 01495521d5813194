#!/usr/bin/env bash
# fuzz.sh [SECONDS] — builds the libFuzzer targets with clang-14 (ASan + UBSan) in build-fuzz/
# and runs each for SECONDS (default 60) on a scratch copy of its corpus (fuzz/corpus/<target>,
# plus ../shared/models when present). Prints executions per target; exits non-zero on a crash.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh fuzz
SECONDS_PER_TARGET=${1:-60}
SAN="-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer"
CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DKIN_BUILD_FUZZ=ON -DKIN_BUILD_TESTS=OFF -DKIN_BUILD_BENCH=OFF \
  -DKIN_BUILD_SERVICE=${KIN_FUZZ_SERVICE:-ON} -DCMAKE_CXX_FLAGS="$SAN" -DCMAKE_C_FLAGS="$SAN" >/dev/null
shopt -s nullglob
targets=""
for f in fuzz/*_fuzzer.cc; do n=${f##*/}; targets+=" fuzz_${n%_fuzzer.cc}"; done
[ "${KIN_FUZZ_SERVICE:-ON}" = ON ] && for f in fuzz/service/*_fuzzer.cc; do n=${f##*/}; targets+=" fuzz_${n%_fuzzer.cc}"; done
ninja -C build-fuzz -j"$(nproc)" $targets
models=../shared/models
status=0
for t in $targets; do
  name=${t#fuzz_}
  work=$(mktemp -d)
  [ -d "fuzz/corpus/$name" ] && cp -r "fuzz/corpus/$name/." "$work/"
  case "$name" in
    urdf) [ -d "$models/urdf" ] && cp "$models"/urdf/*.urdf "$work/" ;;
    bvh) [ -d "$models/bvh" ] && cp "$models"/bvh/*.bvh "$work/" ;;
  esac
  log=$(mktemp)
  if LSAN_OPTIONS="suppressions=$PWD/fuzz/lsan.supp" ./build-fuzz/bin/$t -max_total_time="$SECONDS_PER_TARGET" -max_len=1048576 -rss_limit_mb=4096 \
       -print_final_stats=1 -artifact_prefix="build-fuzz/$t-" "$work" >"$log" 2>&1; then
    execs=$(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}')
    echo "fuzz: $t ok, $execs executions in ${SECONDS_PER_TARGET}s"
  else
    echo "fuzz: $t FAILED"; tail -40 "$log"; status=1
  fi
  rm -rf "$work" "$log"
done
exit $status
