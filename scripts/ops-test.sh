#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# ops-test.sh — three kinematics-server replicas behind a real nginx, scraped by a real
# Prometheus, all on free loopback ports, all started here and stopped on any exit (trap):
#   1. installs Debian 12's nginx-core and prometheus (and the Python client's packages) with
#      scripts/deps.sh when missing;
#   2. starts three replicas (--listen=127.0.0.1:0 and --http_listen=127.0.0.1:0, port files);
#   3. runs nginx as its own process (-p/-c/-e in a temporary directory, daemon off) with a
#      config made from docker/nginx/kinematics.conf: grpc_pass to an upstream of the three,
#      listening with http2 on a free loopback port;
#   4. runs Debian's prometheus with docker/prometheus/prometheus.yml (scrape_interval 1s,
#      temporary TSDB) scraping the three /metrics;
#   5. runs scripts/ops-test.py with the Python client (installed offline in a temporary venv,
#      as scripts/python-client-test.sh does) through nginx: re-registration on replicas that
#      never saw a skeleton, identical ids everywhere, calls spread over the three, a replica
#      SIGKILLed mid-run with 0 failed calls, then Prometheus' HTTP API (up, sums, p99).
# Exits non-zero with an "ops-test: FAIL: ..." line (and the logs' tails) on any failure.
# Env: KIN_BUILD (default build: the binaries are $KIN_BUILD/bin/kinematics-server),
#      KIN_OPS_KEEP=1 keeps the temporary directory (logs, configs) after the run.
# shellcheck disable=SC2016  # the templates' placeholders are matched as literal '${NAME}' text
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$PWD
BUILD=${KIN_BUILD:-$REPO/build}
SERVER_BIN=$BUILD/bin/kinematics-server
SECONDS=0

fail() { echo "ops-test: FAIL: $*" >&2; exit 1; }
[ -x "$SERVER_BIN" ] || fail "no server binary at $SERVER_BIN (set KIN_BUILD, or build it: ninja -C build kinematics-server)"

timeout 600 bash scripts/deps.sh only nginx-core prometheus curl python3-grpcio python3-grpc-tools \
  python3-protobuf python3-numpy python3-venv python3-pip python3-setuptools python3-wheel
NGINX=$(command -v nginx || echo /usr/sbin/nginx)
PROMETHEUS=$(command -v prometheus || echo /usr/bin/prometheus)
[ -x "$NGINX" ] || fail "no nginx after installing nginx-core"
[ -x "$PROMETHEUS" ] || fail "no prometheus after installing prometheus"
echo "ops-test: $("$NGINX" -v 2>&1); $("$PROMETHEUS" --version 2>&1 | head -1); packages ready after ${SECONDS} s"

tmp=$(mktemp -d /tmp/kin-ops-test.XXXXXX)
# nginx's workers (user nobody when started as root) must reach their temporary directories.
chmod 755 "$tmp"
pids=()
cleanup() {
  local rc=$?
  set +e
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null; done
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$p" 2>/dev/null
    wait "$p" 2>/dev/null
  done
  if [ "$rc" -ne 0 ]; then
    for f in "$tmp"/r*/server.log "$tmp"/nginx/error.log "$tmp"/prometheus.log "$tmp"/venv-install.log; do
      [ -s "$f" ] || continue
      echo "---- ${f#"$tmp"/} (last 20 lines)" >&2
      tail -n 20 "$f" >&2
    done
  fi
  if [ "${KIN_OPS_KEEP:-0}" = 1 ]; then echo "ops-test: kept $tmp" >&2; else rm -rf "$tmp"; fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# A free loopback port for the programs that cannot report the one they bound (nginx,
# prometheus): bound to :0 and released (a small race, taken up by the start checks below).
free_port() {
  /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

# wait_http URL WHAT PID: until URL answers (any HTTP status), bounded by 30 s.
wait_http() {
  local url=$1 what=$2 pid=$3
  for _ in $(seq 300); do
    curl -s -o /dev/null --max-time 1 "$url" && return 0
    kill -0 "$pid" 2>/dev/null || fail "$what exited at start"
    sleep 0.1
  done
  fail "$what does not answer $url after 30 s"
}

# The Python client, installed offline in a venv (in the background, while the rest starts).
rm -rf clients/python/build clients/python/src/kinematics_client.egg-info
( timeout 120 /usr/bin/python3 -m venv --system-site-packages "$tmp/venv" &&
  timeout 300 "$tmp/venv/bin/pip" install --quiet --no-build-isolation --no-index "$REPO/clients/python" ) \
  >"$tmp/venv-install.log" 2>&1 &
venv_pid=$!
pids+=("$venv_pid")

# 2. Three replicas.
# shellcheck source=scripts/server-lib.sh disable=SC1091
. scripts/server-lib.sh
replicas_json=""
FAIL_TIMEOUT_S=5  # nginx skips a failed replica for this long (as in the template's comment)
upstream=""
targets=""
for i in 1 2 3; do
  d=$tmp/r$i
  mkdir -p "$d"
  kin_server_start "$SERVER_BIN" "$d" --http_listen=127.0.0.1:0 --http_port_file="$d/http_port" \
    --preload_samples=false || fail "replica r$i did not start"
  pids+=("$KIN_SERVER_PID")
  for _ in $(seq 100); do [ -s "$d/http_port" ] && break; sleep 0.1; done
  [ -s "$d/http_port" ] || fail "replica r$i wrote no HTTP port file in 10 s"
  http_port=$(tr -d '[:space:]' <"$d/http_port")
  wait_http "http://127.0.0.1:$http_port/healthz" "replica r$i" "$KIN_SERVER_PID"
  replicas_json+="${replicas_json:+, }{\"name\": \"r$i\", \"grpc\": \"127.0.0.1:$KIN_SERVER_PORT\", \"http\": \"127.0.0.1:$http_port\", \"pid\": $KIN_SERVER_PID}"
  upstream+="${upstream:+$'\n    '}server 127.0.0.1:$KIN_SERVER_PORT max_fails=1 fail_timeout=${FAIL_TIMEOUT_S}s;"
  targets+="${targets:+, }\"127.0.0.1:$http_port\""
  echo "ops-test: replica r$i pid $KIN_SERVER_PID: gRPC 127.0.0.1:$KIN_SERVER_PORT, HTTP 127.0.0.1:$http_port"
done
KIN_SERVER_PID=""  # the replicas are stopped by cleanup, not by server-lib

# 3. nginx: the operators' snippet with the placeholders filled, inside a main config whose
# pid, logs and temporary paths are all in the temporary directory.
ngx=$tmp/nginx
mkdir -p "$ngx"
start_nginx() {
  nginx_port=$(free_port)
  local snippet
  snippet=$(<docker/nginx/kinematics.conf)
  snippet=${snippet//'${KIN_NGINX_LISTEN}'/127.0.0.1:$nginx_port}
  snippet=${snippet//'${KIN_UPSTREAM_SERVERS}'/$upstream}
  snippet=${snippet//'${KIN_ACCESS_LOG}'/$ngx/access.log}
  printf '%s\n' "$snippet" >"$ngx/kinematics.conf"
  cat >"$ngx/nginx.conf" <<EOF
# Generated by scripts/ops-test.sh around docker/nginx/kinematics.conf.
worker_processes 1;
pid $ngx/nginx.pid;
error_log $ngx/error.log warn;
events { worker_connections 512; }
http {
    client_body_temp_path $ngx/client_body;
    proxy_temp_path $ngx/proxy;
    fastcgi_temp_path $ngx/fastcgi;
    uwsgi_temp_path $ngx/uwsgi;
    scgi_temp_path $ngx/scgi;
    include $ngx/kinematics.conf;
}
EOF
  "$NGINX" -e "$ngx/error.log" -p "$ngx" -c "$ngx/nginx.conf" -t -q || fail "nginx rejects its config ($ngx/nginx.conf)"
  "$NGINX" -e "$ngx/error.log" -p "$ngx" -c "$ngx/nginx.conf" -g 'daemon off;' &
  nginx_pid=$!
  # Up when it answers on its port (HTTP/2 without TLS: prior knowledge).
  for _ in $(seq 100); do
    curl -s -o /dev/null --max-time 1 --http2-prior-knowledge "http://127.0.0.1:$nginx_port/" && return 0
    kill -0 "$nginx_pid" 2>/dev/null || return 1
    sleep 0.1
  done
  return 1
}
started=0
for attempt in 1 2 3; do
  if start_nginx; then started=1; break; fi
  kill -KILL "$nginx_pid" 2>/dev/null || true
  wait "$nginx_pid" 2>/dev/null || true
  echo "ops-test: nginx did not start on port $nginx_port (attempt $attempt)" >&2
done
[ "$started" = 1 ] || fail "nginx did not start (see $ngx/error.log)"
pids+=("$nginx_pid")
echo "ops-test: nginx pid $nginx_pid on 127.0.0.1:$nginx_port (grpc_pass to the three)"

# 4. Prometheus scraping the three replicas every second.
prom_cfg=$(<docker/prometheus/prometheus.yml)
prom_cfg=${prom_cfg//'${KIN_SCRAPE_INTERVAL}'/1s}
prom_cfg=${prom_cfg//'${KIN_SCRAPE_TARGETS}'/[$targets]}
printf '%s\n' "$prom_cfg" >"$tmp/prometheus.yml"
prom_started=0
for attempt in 1 2 3; do
  prom_port=$(free_port)
  "$PROMETHEUS" --config.file="$tmp/prometheus.yml" --storage.tsdb.path="$tmp/tsdb" \
    --web.listen-address="127.0.0.1:$prom_port" --log.level=warn >"$tmp/prometheus.log" 2>&1 &
  prom_pid=$!
  for _ in $(seq 300); do
    if curl -sf -o /dev/null --max-time 1 "http://127.0.0.1:$prom_port/-/ready"; then prom_started=1; break; fi
    kill -0 "$prom_pid" 2>/dev/null || break
    sleep 0.1
  done
  [ "$prom_started" = 1 ] && break
  kill -KILL "$prom_pid" 2>/dev/null || true
  wait "$prom_pid" 2>/dev/null || true
  echo "ops-test: prometheus did not start on port $prom_port (attempt $attempt)" >&2
done
[ "$prom_started" = 1 ] || fail "prometheus did not become ready (see its log below)"
pids+=("$prom_pid")
echo "ops-test: prometheus pid $prom_pid on 127.0.0.1:$prom_port (scrape_interval 1s)"

# A planar 2-link arm no replica knows (l1 = 0.7 m, l2 = 0.4 m; the samples are not preloaded
# either): FK has a closed form.
cat >"$tmp/arm.urdf" <<'EOF'
<?xml version="1.0"?>
<robot name="ops_test_2link">
  <link name="base"/><link name="link1"/><link name="link2"/><link name="tip"/>
  <joint name="theta1" type="continuous">
    <parent link="base"/><child link="link1"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="theta2" type="continuous">
    <parent link="link1"/><child link="link2"/><origin xyz="0.7 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="tip" type="fixed">
    <parent link="link2"/><child link="tip"/><origin xyz="0.4 0 0" rpy="0 0 0"/>
  </joint>
</robot>
EOF
cat >"$tmp/config.json" <<EOF
{"nginx": "127.0.0.1:$nginx_port", "prometheus": "http://127.0.0.1:$prom_port",
 "urdf": "$tmp/arm.urdf", "l1": 0.7, "l2": 0.4, "access_log": "$ngx/access.log",
 "fail_timeout_s": $FAIL_TIMEOUT_S,
 "replicas": [$replicas_json]}
EOF

wait "$venv_pid" || fail "installing clients/python into a venv failed (log below)"
echo "ops-test: everything up after ${SECONDS} s; running the checks"
# From the temporary directory, so that the installed package is the one imported.
(cd "$tmp" && timeout 150 "$tmp/venv/bin/python" "$REPO/scripts/ops-test.py" "$tmp/config.json") ||
  fail "the checks failed (above)"
echo "ops-test: PASS in ${SECONDS} s"
