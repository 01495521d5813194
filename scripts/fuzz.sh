#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# fuzz.sh [SECONDS] — builds the libFuzzer targets with clang-14 (ASan + UBSan) in build-fuzz/
# and runs each for SECONDS (default 60) on a scratch copy of its corpus (fuzz/corpus/<target>,
# plus ../shared/models when present). Prints executions per target; exits non-zero on a crash.
# Memory blow-ups are findings too: a run whose RSS passes 2 GiB, or a single allocation of
# more than 512 MiB, fails (-rss_limit_mb / -malloc_limit_mb), with its input kept.
# Environment: KIN_FUZZ_TARGETS="fuzz_a fuzz_b" runs only those; KIN_FUZZ_CORPUS_ROOT=DIR keeps
# each target's corpus in DIR/<name> across runs (seeded from fuzz/corpus) instead of a scratch
# copy, and its crash inputs in DIR/artifacts (scripts/fuzz-campaign.sh uses both).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh fuzz
SECONDS_PER_TARGET=${1:-60}
SAN="-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer"
# -gline-tables-only: crash reports name file and line without full debug information.
CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -gline-tables-only -DNDEBUG" \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -gline-tables-only -DNDEBUG" \
  -DKIN_BUILD_FUZZ=ON -DKIN_BUILD_TESTS=OFF -DKIN_BUILD_BENCH=OFF \
  -DKIN_BUILD_SERVICE=${KIN_FUZZ_SERVICE:-ON} -DCMAKE_CXX_FLAGS="$SAN" -DCMAKE_C_FLAGS="$SAN" >/dev/null
shopt -s nullglob
targets=""
for f in fuzz/*_fuzzer.cc; do n=${f##*/}; targets+=" fuzz_${n%_fuzzer.cc}"; done
[ "${KIN_FUZZ_SERVICE:-ON}" = ON ] && for f in fuzz/service/*_fuzzer.cc; do n=${f##*/}; targets+=" fuzz_${n%_fuzzer.cc}"; done
targets=${KIN_FUZZ_TARGETS:-$targets}
ninja -C build-fuzz -j"$(nproc)" $targets
models=../shared/models
status=0
for t in $targets; do
  name=${t#fuzz_}
  if [ -n "${KIN_FUZZ_CORPUS_ROOT:-}" ]; then
    work=$KIN_FUZZ_CORPUS_ROOT/$name
    artifacts=$KIN_FUZZ_CORPUS_ROOT/artifacts
    mkdir -p "$work" "$artifacts"
  else
    work=$(mktemp -d)
    artifacts=build-fuzz
  fi
  [ -d "fuzz/corpus/$name" ] && cp -r "fuzz/corpus/$name/." "$work/"
  case "$name" in
    urdf) [ -d "$models/urdf" ] && cp "$models"/urdf/*.urdf "$work/" ;;
    bvh) [ -d "$models/bvh" ] && cp "$models"/bvh/*.bvh "$work/" ;;
  esac
  log=$(mktemp)
  if LSAN_OPTIONS="suppressions=$PWD/fuzz/lsan.supp" ./build-fuzz/bin/$t -max_total_time="$SECONDS_PER_TARGET" -max_len=1048576 -rss_limit_mb=2048 \
       -malloc_limit_mb=512 -print_final_stats=1 -artifact_prefix="$artifacts/$t-" "$work" >"$log" 2>&1; then
    execs=$(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}')
    echo "fuzz: $t ok, $execs executions in ${SECONDS_PER_TARGET}s"
  else
    echo "fuzz: $t FAILED"; tail -40 "$log"; status=1
  fi
  [ -n "${KIN_FUZZ_CORPUS_ROOT:-}" ] || rm -rf "$work"
  rm -f "$log"
done
exit $status
