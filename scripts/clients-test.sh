#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# clients-test.sh — every language client against the real server (build/bin/kinematics-server,
# from the CI's test step): the Python package (scripts/python-client-test.sh), then the Go, Ruby
# and Java examples (examples/<lang>/run.sh). Each installs what it needs from Debian, generates
# its code into a temporary directory and starts its own server on a free loopback port. All run
# even when one fails; the exit status is non-zero if any did. Prints each one's time.
# Env: KIN_SERVER_BIN (default build/bin/kinematics-server), KIN_CLIENTS="python go ruby java".
set -uo pipefail
cd "$(dirname "$0")/.." || exit 1
export KIN_SERVER_BIN=${KIN_SERVER_BIN:-$PWD/build/bin/kinematics-server}
[ -x "$KIN_SERVER_BIN" ] || { echo "clients-test: no server at $KIN_SERVER_BIN" >&2; exit 1; }
failed=()
for lang in ${KIN_CLIENTS:-python go ruby java}; do
  case "$lang" in
    python) cmd=(bash scripts/python-client-test.sh) ;;
    *) cmd=(bash "examples/$lang/run.sh") ;;
  esac
  t0=$(date +%s)
  if timeout 900 "${cmd[@]}"; then rc=0; else rc=$?; fi
  echo "clients-test: $lang took $(( $(date +%s) - t0 )) s (exit $rc)"
  [ "$rc" -eq 0 ] || failed+=("$lang")
done
echo "clients-test: failed: ${failed[*]:-none}"
[ "${#failed[@]}" -eq 0 ]
