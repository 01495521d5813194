#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# viewer-test.sh — the browser viewer (web/viewer) in Debian's headless Chromium against the real
# kinematics-server, which serves the page itself (--http_static_dir=web/viewer/dist) at / on its
# HTTP port: the page's ?selftest=1 hook registers samples/planar_2link.urdf, moves the joint
# sliders, drags the IK target, plays and scrubs samples/walk_cycle.bvh, races two loads, and the
# driver (web/viewer/tests/selftest_driver.py, over the DevTools protocol) chooses a URDF in the
# file input while the walk plays; it checks the drawn tip against the FK closed form on screen
# and in the scene, the manipulability, IK, playback, that a newer load always wins, that the
# screenshots are not blank and that no JS error happened. About 25 s once Chromium is installed
# (npm ci + the dist check: a few seconds more).
#
#   bash scripts/viewer-test.sh                                   the server's own HTTP port:
#       kinematics-server --http_listen=127.0.0.1:0 --http_port_file=F --http_static_dir=...
#   VIEWER_HTTP=devserver bash scripts/viewer-test.sh             the Python stand-in
#       web/viewer/devserver.py (a gateway to the gRPC port; needs python3-grpcio)
#   VIEWER_URL=http://127.0.0.1:PORT/ bash scripts/viewer-test.sh any running viewer origin
#   VIEWER_SCREENSHOT=docs/viewer.png VIEWER_ROBOT=../shared/models/urdf/panda.urdf \
#     bash scripts/viewer-test.sh                                 the README's picture: the robot
#       chosen in the file input at the end, posed, IK target on (4 more checks)
# Env: BUILD_DIR (default build; the server is $BUILD_DIR/bin/kinematics-server), KIN_SERVER_BIN
#      (overrides it), CHROMIUM (default chromium), VIEWER_OUT (keep screenshots + selftest.json
#      there), VIEWER_SCREENSHOT (copy the final screenshot there), VIEWER_ROBOT (a URDF for the
#      final screenshot), VIEWER_SKIP_DIST_CHECK=1 (skip npm: the check that the committed
#      web/viewer/dist matches its sources, and the node unit tests).
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$PWD
BUILD=${BUILD_DIR:-build}
case $BUILD in /*) ;; *) BUILD=$REPO/$BUILD ;; esac
export KIN_SERVER_BIN=${KIN_SERVER_BIN:-$BUILD/bin/kinematics-server}
t0=$(date +%s)

mode=${VIEWER_HTTP:-server}
deps=(chromium python3-pil python3-websocket fonts-dejavu-core)
[ "$mode" = devserver ] && [ -z "${VIEWER_URL:-}" ] && deps+=(python3-grpcio python3-grpc-tools python3-protobuf)
timeout 900 bash scripts/deps.sh only "${deps[@]}"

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
  if [ "$mode" = server ]; then
    kin_server_start "$KIN_SERVER_BIN" "$work" --log_errors=false \
      --http_listen=127.0.0.1:0 --http_port_file="$work/http_port" \
      --http_static_dir="$PWD/web/viewer/dist" || exit 1
    url="http://127.0.0.1:$(wait_port_file "$work/http_port" "$KIN_SERVER_PID" kinematics-server)/"
  elif [ "$mode" = devserver ]; then
    kin_server_start "$KIN_SERVER_BIN" "$work" --log_errors=false || exit 1
    timeout 300 /usr/bin/python3 web/viewer/devserver.py --grpc="127.0.0.1:$KIN_SERVER_PORT" \
      --listen=127.0.0.1:0 --port_file="$work/http_port" 2>"$work/devserver.log" &
    dev_pid=$!
    url="http://127.0.0.1:$(wait_port_file "$work/http_port" "$dev_pid" devserver.py)/" \
      || { cat "$work/devserver.log" >&2; exit 1; }
  else
    echo "viewer-test: VIEWER_HTTP=$mode: server or devserver" >&2
    exit 2
  fi
fi
echo "viewer-test: viewer at $url"

out=${VIEWER_OUT:-$work/out}
args=(--url="$url" --timeout_s=60 --chromium="${CHROMIUM:-chromium}" --out_dir="$out")
[ -n "${VIEWER_SCREENSHOT:-}" ] && args+=(--save_screenshot="$VIEWER_SCREENSHOT")
[ -n "${VIEWER_ROBOT:-}" ] && args+=(--robot="$VIEWER_ROBOT")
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
