#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# http-clients-test.sh — the JSON-over-HTTP clients of examples/http (curl + jq, Python's urllib,
# PHP with php-curl) against ONE real kinematics-server started here with its HTTP port on a
# free loopback port (--http_listen=127.0.0.1:0). Each client checks health, RegisterSkeleton,
# FK and the Jacobian against the closed form, SolveIk, the error statuses and deadlines (see
# the head of each file). All run even when one fails; prints each one's result and time; exit
# status non-zero if any failed. Target: a few seconds (the Debian packages' install aside).
# Env: KIN_BUILD (build directory, default $REPO/build), KIN_SERVER_BIN (default
#      $KIN_BUILD/bin/kinematics-server), KIN_HTTP_CLIENTS (default "curl python php"),
#      KIN_PYTHON (default /usr/bin/python3, else python3 on PATH).
set -uo pipefail
cd "$(dirname "$0")/.." || exit 1
REPO=$PWD
KIN_BUILD=${KIN_BUILD:-$REPO/build}
server_bin=${KIN_SERVER_BIN:-$KIN_BUILD/bin/kinematics-server}
python=${KIN_PYTHON:-$(command -v /usr/bin/python3 || command -v python3)}
t0=$(date +%s)

timeout 900 bash scripts/deps.sh only curl jq php-cli php-curl || {
  echo "http-clients-test: installing curl jq php-cli php-curl failed" >&2; exit 1; }
[ -x "$server_bin" ] || { echo "http-clients-test: no server binary at $server_bin (set KIN_BUILD or KIN_SERVER_BIN)" >&2; exit 1; }

work=$(mktemp -d "${TMPDIR:-/tmp}/kin-http-clients.XXXXXX")
# shellcheck source=scripts/server-lib.sh
source scripts/server-lib.sh
# shellcheck disable=SC2317  # invoked by the EXIT trap
cleanup() {
  kin_server_stop
  rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

t_server=$(date +%s)
kin_server_start "$server_bin" "$work" --preload_samples=false \
  --http_listen=127.0.0.1:0 --http_port_file="$work/http_port" || exit 1
# kin_server_start waits for the gRPC port file; the HTTP port file is written next to it.
for _ in $(seq 100); do [ -s "$work/http_port" ] && break; sleep 0.1; done
[ -s "$work/http_port" ] || { echo "http-clients-test: no HTTP port file after 10 s:" >&2; cat "$work/server.log" >&2; exit 1; }
http="127.0.0.1:$(tr -d '[:space:]' <"$work/http_port")"
echo "http-clients-test: server up in $(( $(date +%s) - t_server )) s, HTTP on $http (gRPC on 127.0.0.1:$KIN_SERVER_PORT)"

failed=() passed=()
for client in ${KIN_HTTP_CLIENTS:-curl python php}; do
  case "$client" in
    curl) cmd=(bash examples/http/curl.sh "$http") ;;
    python) cmd=("$python" examples/http/urllib_client.py "$http") ;;
    php) cmd=(php examples/http/client.php "$http") ;;
    *) echo "http-clients-test: unknown client '$client' (curl, python, php)" >&2; failed+=("$client"); continue ;;
  esac
  echo "=== http-clients-test: $client: ${cmd[*]}"
  t1=$(date +%s%N)
  if timeout 60 "${cmd[@]}"; then rc=0; else rc=$?; fi
  ms=$(( ($(date +%s%N) - t1) / 1000000 ))
  if [ "$rc" -eq 0 ]; then
    passed+=("$client")
    echo "=== http-clients-test: $client PASS in $ms ms"
  else
    failed+=("$client")
    echo "=== http-clients-test: $client FAIL (exit $rc) in $ms ms"
  fi
done

if ! kill -0 "$KIN_SERVER_PID" 2>/dev/null; then
  echo "http-clients-test: the server died during the run" >&2
  failed+=(server)
fi
if [ "${#failed[@]}" -gt 0 ]; then
  echo "http-clients-test: server log (last 30 lines):" >&2
  tail -30 "$work/server.log" >&2
fi
echo "http-clients-test: passed: ${passed[*]:-none}; failed: ${failed[*]:-none}; $(( $(date +%s) - t0 )) s in all"
[ "${#failed[@]}" -eq 0 ]
