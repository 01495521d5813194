#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# docker-smoke.sh — builds docker/Dockerfile with podman and smoke-tests the image:
#   1. makes the local base images (../shared/tools/container-base-images.sh: podman, debian:bookworm,
#      debian:bookworm-slim) and builds the image (--format docker keeps the HEALTHCHECK);
#   2. runs it with --network host, the server on a non-default port (--listen=0.0.0.0:$PORT, default
#      50151, so that nothing on 50051 clashes), two sample skeletons preloaded;
#   3. waits for grpc.health.v1 SERVING with the host's CLI, runs the image's own HEALTHCHECK, checks the
#      server runs as the non-root user;
#   4. registers a skeleton from the host with the CLI (the id must equal the one the container
#      preloaded: content-addressed) and checks an FK answer against the closed form;
#   5. sends SIGTERM and checks the container exits 0 within $STOP_LIMIT_S seconds, having logged its
#      drain ("stopping on signal 15" ... "stopped after").
# Prints the image size and the build time. Every wait is bounded; the container is removed on any
# exit (trap). Must run as root (podman). The host CLI: $KIN_CLI, else build/bin/kinematics-cli (the
# CI's test step builds it; built here into build/ if missing).
# Env: KIN_IMAGE (default kinematics:smoke), KIN_SMOKE_PORT (50151), KIN_SHARED_DIR (../shared),
#      KIN_SKIP_IMAGE_BUILD=1 (reuse an existing $KIN_IMAGE).
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$PWD
IMAGE=${KIN_IMAGE:-kinematics:smoke}
PORT=${KIN_SMOKE_PORT:-50151}
SHARED=${KIN_SHARED_DIR:-$REPO/../shared}
CLI=${KIN_CLI:-$REPO/build/bin/kinematics-cli}
NAME=kin-smoke-$$
STOP_LIMIT_S=5
ADDR=127.0.0.1:$PORT

say() { echo "docker-smoke: $*"; }
fail() { echo "docker-smoke: FAIL: $*" >&2; exit 1; }

[ "$(id -u)" -eq 0 ] || fail "run as root (podman, container-base-images.sh)"

# ---- the host CLI ------------------------------------------------------------------------------
if [ ! -x "$CLI" ]; then
  say "no host CLI at $CLI: building kinematics-cli into build/"
  bash scripts/deps.sh serve
  cmake -S "$REPO" -B "$REPO/build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
  ninja -C "$REPO/build" -j2 kinematics-cli
  CLI=$REPO/build/bin/kinematics-cli
fi

# ---- image -------------------------------------------------------------------------------------
t0=$(date +%s)
timeout 900 bash "$SHARED/tools/container-base-images.sh"
t1=$(date +%s)
say "base images ready in $((t1 - t0)) s"
if [ "${KIN_SKIP_IMAGE_BUILD:-0}" = 1 ] && podman image exists "$IMAGE"; then
  say "reusing image $IMAGE (KIN_SKIP_IMAGE_BUILD=1)"
  build_s=0
else
  say "building $IMAGE from docker/Dockerfile"
  b0=$(date +%s)
  timeout 2400 podman build --format docker --pull=never --network host -t "$IMAGE" \
    -f docker/Dockerfile . > /tmp/kin-docker-build.log 2>&1 \
    || { tail -50 /tmp/kin-docker-build.log; fail "podman build failed (log: /tmp/kin-docker-build.log)"; }
  build_s=$(( $(date +%s) - b0 ))
fi
size_bytes=$(podman image inspect "$IMAGE" --format '{{.Size}}')
size_mb=$(( size_bytes / 1000000 ))
say "image $IMAGE: ${size_mb} MB (${size_bytes} bytes), build time ${build_s} s"

# ---- run ---------------------------------------------------------------------------------------
cleanup() {
  local rc=$?
  if podman container exists "$NAME" 2>/dev/null; then
    if [ $rc -ne 0 ]; then
      echo "---- container log ($NAME) ----" >&2
      podman logs "$NAME" >&2 2>&1 || true
    fi
    podman rm -f -t 2 "$NAME" >/dev/null 2>&1 || true
  fi
  exit $rc
}
trap cleanup EXIT

# Nothing may already listen on the port (another run, a developer's server).
if "$CLI" --server="$ADDR" --deadline_ms=500 health >/dev/null 2>&1; then
  fail "something already serves on $ADDR (set KIN_SMOKE_PORT)"
fi

SK=/usr/share/kinematics/skeletons
# podman's healthcheck timers need systemd; without it podman prints a harmless error here.
podman run -d --init --network host --name "$NAME" -e KIN_HEALTH_ADDR="$ADDR" "$IMAGE" \
  --listen=0.0.0.0:"$PORT" --plaintext --skeleton="$SK/two_link.urdf,$SK/scara.json" --grace_period_ms=3000 \
  2> >(grep -v 'systemd' >&2) >/dev/null
say "container $NAME started (server on 0.0.0.0:$PORT, host network)"

# ---- health ------------------------------------------------------------------------------------
deadline=$(( $(date +%s) + 30 ))
until out=$("$CLI" --server="$ADDR" --deadline_ms=1000 --compact health 2>&1) \
      && grep -q '"SERVING"' <<<"$out"; do
  [ "$(podman inspect "$NAME" --format '{{.State.Running}}')" = true ] || fail "container exited"
  [ "$(date +%s)" -lt "$deadline" ] || fail "health not SERVING within 30 s (last: $out)"
  sleep 0.5
done
say "host CLI health: $out"
timeout 20 podman healthcheck run "$NAME" 2> >(grep -v 'systemd' >&2) \
  || fail "the image's HEALTHCHECK (kinematics-cli health inside the container) failed"
say "image HEALTHCHECK: healthy"
uid=$(timeout 10 podman exec "$NAME" id -u)
[ "$uid" = 10001 ] || fail "server runs as uid $uid, expected the non-root 10001"
say "runs as uid $uid (non-root)"

# ---- register + FK from the host ---------------------------------------------------------------
reg=$("$CLI" --server="$ADDR" --deadline_ms=5000 --compact register docker/skeletons/two_link.urdf)
id=$(python3 -c 'import json,sys; d=json.loads(sys.argv[1]); print(d["info"]["skeleton_id"]); assert d["already_registered"] is True, d' "$reg") \
  || fail "register: unexpected answer $reg (expected already_registered: the container preloaded it)"
podman logs "$NAME" 2>&1 | grep -q "preloaded $SK/two_link.urdf .* id $id" \
  || fail "the host's id $id is not the one the container preloaded"
say "registered two_link.urdf from the host: id $id (same as preloaded in the container)"
fk=$("$CLI" --server="$ADDR" --deadline_ms=5000 --compact fk --skeleton_id="$id" --q='[0.5,0.5]' --frames=tip)
python3 - "$fk" <<'EOF' || fail "FK answer wrong: $fk"
import json, math, sys
d = json.loads(sys.argv[1])
x, y, z = d["poses"][0:3]
ex, ey = math.cos(0.5) + math.cos(1.0), math.sin(0.5) + math.sin(1.0)   # l1 = l2 = 1 m
assert d["frames"] == ["tip"] and d["num_configurations"] == 1, d
assert abs(x - ex) < 1e-9 and abs(y - ey) < 1e-9 and abs(z) < 1e-9, (x, y, z, ex, ey)
print("docker-smoke: FK tip at q=[0.5,0.5]: (%.12f, %.12f, %.1g) = closed form" % (x, y, z))
EOF

# ---- SIGTERM -----------------------------------------------------------------------------------
s0=$(date +%s%N)
podman kill --signal TERM "$NAME" >/dev/null
code=$(timeout $((STOP_LIMIT_S + 5)) podman wait "$NAME") || fail "container still running $((STOP_LIMIT_S + 5)) s after SIGTERM"
stop_ms=$(( ($(date +%s%N) - s0) / 1000000 ))
[ "$code" = 0 ] || fail "exit status $code after SIGTERM (expected 0)"
[ "$stop_ms" -le $((STOP_LIMIT_S * 1000)) ] || fail "took $stop_ms ms to stop (limit ${STOP_LIMIT_S} s)"
logs=$(podman logs "$NAME" 2>&1)
grep -q "stopping on signal 15" <<<"$logs" && grep -q "stopped after" <<<"$logs" \
  || fail "no drain in the log after SIGTERM"
say "SIGTERM: exit status 0 after ${stop_ms} ms; $(grep 'stopped after' <<<"$logs" | sed 's/.*kinematics-server: //')"
say "summary: image ${size_mb} MB, build ${build_s} s, stop ${stop_ms} ms"
echo "docker-smoke: 1 passed, 0 failed"
