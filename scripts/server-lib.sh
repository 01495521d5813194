# shellcheck shell=bash
# SPDX-License-Identifier: Apache-2.0
# server-lib.sh — sourced by the scripts that run a client against a real kinematics-server
# (examples/*/run.sh, scripts/package-test.sh):
#   kin_server_start BIN DIR [FLAGS...]  starts BIN on a free loopback port (--listen=127.0.0.1:0
#                                        --port_file=DIR/port), its log in DIR/server.log; waits
#                                        for the port (bounded: 30 s); sets KIN_SERVER_PID and
#                                        KIN_SERVER_PORT. Returns 1 (log printed) when it fails.
#   kin_server_stop                      SIGTERM, then SIGKILL after 5 s; safe to call twice
#                                        (call it from the caller's EXIT trap).
KIN_SERVER_PID=""
export KIN_SERVER_PORT=""  # read by the scripts that source this file

kin_server_start() {
  local bin=$1 dir=$2
  shift 2
  [ -x "$bin" ] || { echo "server-lib: no server binary at $bin (set KIN_SERVER_BIN)" >&2; return 1; }
  rm -f "$dir/port"
  "$bin" --listen=127.0.0.1:0 --port_file="$dir/port" "$@" >"$dir/server.log" 2>&1 &
  KIN_SERVER_PID=$!
  for _ in $(seq 300); do
    if [ -s "$dir/port" ]; then
      KIN_SERVER_PORT=$(tr -d '[:space:]' <"$dir/port")
      return 0
    fi
    if ! kill -0 "$KIN_SERVER_PID" 2>/dev/null; then
      echo "server-lib: the server exited before listening:" >&2
      cat "$dir/server.log" >&2
      KIN_SERVER_PID=""
      return 1
    fi
    sleep 0.1
  done
  echo "server-lib: no port file after 30 s:" >&2
  cat "$dir/server.log" >&2
  return 1
}

kin_server_stop() {
  if [ -n "$KIN_SERVER_PID" ] && kill -0 "$KIN_SERVER_PID" 2>/dev/null; then
    kill -TERM "$KIN_SERVER_PID" 2>/dev/null || true
    for _ in $(seq 50); do kill -0 "$KIN_SERVER_PID" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$KIN_SERVER_PID" 2>/dev/null || true
    wait "$KIN_SERVER_PID" 2>/dev/null || true
  fi
  KIN_SERVER_PID=""
}
