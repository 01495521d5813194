#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# serve.sh [server flags] — installs what is missing, builds the server and the CLI (Release,
# build/), and runs kinematics-server in the foreground on 127.0.0.1:50051 with the built-in
# sample skeletons preloaded (the lecture's 2- and 3-link arms, UR5 and iiwa14 from their DH
# parameters) plus the shared UR5 and Panda URDFs when ../shared/models is there. Ctrl-C stops
# it cleanly. The HTTP port is on 127.0.0.1:8080 (KIN_HTTP=PORT to move it, KIN_HTTP= for none):
# /metrics, POST /v1/<Method> (JSON) and the viewer at /. Extra arguments are passed to the
# server (e.g. --listen=0.0.0.0:50051).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh serve
BUILD=${BUILD_DIR:-build}
if [ -f "$BUILD/CMakeCache.txt" ]; then
  cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
else
  # A first build for serving only: no tests or benchmarks (their packages are not needed).
  cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DKIN_BUILD_TESTS=OFF \
        -DKIN_BUILD_BENCH=OFF >/dev/null
fi
ninja -C "$BUILD" -j"$(nproc)" kinematics-server kinematics-cli

preload=()
for f in ../shared/models/urdf/ur5.urdf ../shared/models/urdf/panda.urdf; do
  [ -f "$f" ] && preload+=("$f")
done
skeleton_flag=()
if [ ${#preload[@]} -gt 0 ]; then
  skeleton_flag=("--skeleton=$(IFS=,; echo "${preload[*]}")")
fi

# The HTTP port (metrics, JSON API, the viewer at /) on loopback; KIN_HTTP= (empty) turns it off.
http=${KIN_HTTP-8080}
http_flag=()
[ -n "$http" ] && http_flag=("--http_listen=$http")

echo "serve.sh: starting kinematics-server; its ready line ends with a CLI call to paste in another shell (binaries in $BUILD/bin)${http:+; the viewer: http://127.0.0.1:$http/}. Ctrl-C stops it."
exec "$BUILD/bin/kinematics-server" "${skeleton_flag[@]}" "${http_flag[@]}" "$@"
