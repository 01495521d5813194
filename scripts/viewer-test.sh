#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# viewer-test.sh — the browser viewer (web/viewer) in Debian's headless Chromium against the real
# kinematics-server: the page's ?selftest=1 hook registers samples/planar_2link.urdf, moves the
# joint sliders, drags the IK target and scrubs samples/walk_cycle.bvh; the driver
# (web/viewer/tests/selftest_driver.py, over the DevTools protocol) checks the drawn tip against
# the FK closed form on screen and in the scene, the manipulability, IK, playback, that the
# screenshots are not blank and that no JS error happened. Target: well under 60 s.
#
# Today the HTTP side is the stand-in web/viewer/devserver.py (a Python gateway to the gRPC
# port). Later, only the URL changes:
#   VIEWER_URL=http://127.0.0.1:PORT/ bash scripts/viewer-test.sh   any running viewer origin
#   VIEWER_HTTP=server bash scripts/viewer-test.sh                  the server's own port:
#       kinematics-server --http_listen=127.0.0.1:0 --http_port_file=F (not implemented yet)
# Env: KIN_SERVER_BIN (default build/bin/kinematics-server), CHROMIUM (default chromium),
#      VIEWER_OUT (keep screenshots + selftest.json there), VIEWER_SCREENSHOT (copy the final
#      screenshot there, e.g. docs/viewer.png), VIEWER_SKIP_DIST_CHECK=1 (skip npm: the check
#      that the committed web/viewer/dist matches its sources, and the node unit tests).
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$PWD
export KIN_SERVER_BIN=${KIN_SERVER_BIN:-$REPO/build/bin/kinematics-server}
t0=$(date +%s)

timeout 900 bash scripts/deps.sh only chromium python3-pil python3-websocket python3-grpcio \
  python3-grpc-tools python3-protobuf fonts-dejavu-core

# The committed bundle must be what the sources build (esbuild's output is deterministic); the
# manipulability arithmetic against closed forms (node --test).
if [ "${VIEWER_SKIP_DIST_CHECK:-0}" != 1 ]; then
  if command -v npm >/dev/null; then
    (cd web/viewer && timeout 300 npm ci --no-audit --no-fund --loglevel=error && timeout 120 node build.mjs --check \
      && timeout 60 node --test tests/linalg.test.mjs)
  else
    echo "viewer-test: no npm, the dist freshness check is skipped"
  fi
fi

work=$(mktemp -d /tmp/viewer-test.XXXXXX)
dev_pid=""
# shellcheck source=scripts/server-lib.sh
source scripts/server-lib.sh
# shellcheck disable=SC2317  # called by the EXIT trap
cleanup() {
  if [ -n "$dev_pid" ] && kill -0 "$dev_pid" 2>/dev/null; then
    kill -TERM "$dev_pid" 2>/dev/null || true
    for _ in $(seq 30); do kill -0 "$dev_pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$dev_pid" 2>/dev/null || true
  fi
  kin_server_stop
  rm -rf "$work"
}
trap cleanup EXIT

wait_port_file() {  # FILE PID WHAT: the port once FILE is written (bounded: 30 s)
  for _ in $(seq 300); do
    if [ -s "$1" ]; then tr -d '[:space:]' <"$1"; return 0; fi
    kill -0 "$2" 2>/dev/null || { echo "viewer-test: $3 exited before listening" >&2; return 1; }
    sleep 0.1
  done
  echo "viewer-test: $3 wrote no port file in 30 s" >&2
  return 1
}

url=${VIEWER_URL:-}
if [ -z "$url" ]; then
  if [ "${VIEWER_HTTP:-devserver}" = server ]; then
    kin_server_start "$KIN_SERVER_BIN" "$work" --log_errors=false \
      --http_listen=127.0.0.1:0 --http_port_file="$work/http_port" \
      --http_static_dir="$PWD/web/viewer/dist" || exit 1
    url="http://127.0.0.1:$(wait_port_file "$work/http_port" "$KIN_SERVER_PID" kinematics-server)/"
  else
    kin_server_start "$KIN_SERVER_BIN" "$work" --log_errors=false || exit 1
    timeout 300 /usr/bin/python3 web/viewer/devserver.py --grpc="127.0.0.1:$KIN_SERVER_PORT" \
      --listen=127.0.0.1:0 --port_file="$work/http_port" 2>"$work/devserver.log" &
    dev_pid=$!
    url="http://127.0.0.1:$(wait_port_file "$work/http_port" "$dev_pid" devserver.py)/" \
      || { cat "$work/devserver.log" >&2; exit 1; }
  fi
fi
echo "viewer-test: viewer at $url"

out=${VIEWER_OUT:-$work/out}
args=(--url="$url" --timeout_s=60 --chromium="${CHROMIUM:-chromium}" --out_dir="$out")
[ -n "${VIEWER_SCREENSHOT:-}" ] && args+=(--save_screenshot="$VIEWER_SCREENSHOT")
rc=0
timeout -k 10 90 /usr/bin/python3 web/viewer/tests/selftest_driver.py "${args[@]}" || rc=$?
if [ $rc -ne 0 ] && [ -z "${VIEWER_OUT:-}" ]; then
  keep=$(mktemp -d /tmp/viewer-test-failed.XXXXXX)
  cp -r "$out/." "$keep/" 2>/dev/null || true
  cp "$work"/*.log "$keep/" 2>/dev/null || true
  echo "viewer-test: screenshots, selftest.json and logs kept in $keep"
fi
echo "viewer-test: $(( $(date +%s) - t0 )) s, exit $rc"
exit $rc
