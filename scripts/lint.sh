#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# lint.sh — the project's written habits, checked:
#   1. formatting: clang-format-14 --dry-run -Werror (.clang-format) on every C++ file
#      git tracks;
#   2. clang-tidy-14 (.clang-tidy: bugprone-*, performance-* as errors; function size as a
#      warning) on every source file of lib/, server/ and client/, with the compile commands of
#      the Release build (build/, made by scripts/test.sh; configured here when absent);
#   3. every source file git tracks (C++, proto, Python, shell, JavaScript, Go, Ruby, Java, CMake)
#      names its license: an "SPDX-License-Identifier: Apache-2.0" line among its first three.
# LINT_TIDY_FILES="a.cc b.cc" limits step 2 to those files. Exit status: non-zero on any finding.
set -uo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh lint || exit 1
BUILD=${BUILD_DIR:-build}
rc=0

echo "lint: clang-format"
bad=()
while IFS= read -r f; do
  clang-format-14 --dry-run -Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done < <(git ls-files '*.cc' '*.h')
if [ ${#bad[@]} -gt 0 ]; then
  echo "lint: ${#bad[@]} file(s) not formatted; run: clang-format-14 -i ${bad[*]}"
  clang-format-14 --dry-run "${bad[0]}" 2>&1 | head -20
  rc=1
fi

echo "lint: license lines"
unlicensed=()
while IFS= read -r f; do
  head -3 "$f" | grep -q 'SPDX-License-Identifier: Apache-2.0' || unlicensed+=("$f")
done < <(git ls-files '*.cc' '*.h' '*.proto' '*.py' '*.sh' '*.js' '*.mjs' '*.go' '*.rb' '*.java' \
                       '*.cmake' '*CMakeLists.txt' | grep -v '^releases/')
if [ ${#unlicensed[@]} -gt 0 ]; then
  echo "lint: ${#unlicensed[@]} file(s) without an SPDX-License-Identifier line: ${unlicensed[*]}"
  rc=1
fi

echo "lint: clang-tidy"
if [ ! -f "$BUILD/compile_commands.json" ]; then
  cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DKIN_BUILD_TESTS=ON \
        -DKIN_BUILD_BENCH=ON -DKIN_BUILD_SERVICE=ON >/dev/null || exit 1
fi
# The generated protobuf headers must exist for server/ and client/ files.
ninja -C "$BUILD" -j"$(nproc)" kin_proto >/dev/null || exit 1
files=${LINT_TIDY_FILES:-$(git ls-files 'lib/*.cc' 'server/*.cc' 'client/*.cc')}
log=$(mktemp)
# shellcheck disable=SC2086
printf '%s\n' $files | xargs -P"$(nproc)" -n1 clang-tidy-14 -p "$BUILD" --quiet >"$log" 2>&1
tidy_rc=$?
grep -E '(warning|error):' "$log" | sort -u
errors=$(grep -c -E ' error: ' "$log" || true)
warnings=$(grep -c -E ' warning: ' "$log" || true)
echo "lint: clang-tidy: $errors error(s), $warnings warning(s) in $(printf '%s\n' $files | wc -l) files"
rm -f "$log"
[ "$tidy_rc" -eq 0 ] || rc=1
exit $rc
