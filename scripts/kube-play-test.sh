#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# kube-play-test.sh — runs the Kubernetes manifests (docker/k8s/*.yaml) for real with
# `podman kube play` (podman 4.3, as root, host network only) and checks what podman emulates:
#   0. scripts/k8s-validate.sh: schema + cross-object checks of every document, including the
#      kinds podman ignores (Services, PodDisruptionBudget) — KIN_KUBE_SKIP_VALIDATE=1 skips it;
#   1. a temporary copy of the manifests adapted to one machine (scripts/kube-play-adapt.py says
#      what and why: the local image, 1 replica, 0.0.0.0:50051 -> 127.0.0.1:$KIN_KUBE_PORT, the grpc
#      liveness probe as the equivalent exec probe); the repository's manifests are not changed;
#   2. `podman kube play --network host`: the Deployment's pod runs, with the manifest's
#      securityContext (uid:gid, read-only root, no capabilities, no-new-privileges, a seccomp
#      filter) and limits (memory, CPU) as the manifest says them;
#   3. readiness as the grpc probes see it: grpc.health.v1 SERVING from the host's CLI on
#      127.0.0.1:$KIN_KUBE_PORT (bounded wait; podman 4.3 runs no startup/readiness probes), and
#      podman's view of liveness: `podman healthcheck run` (no systemd here to schedule it);
#   4. register samples/planar_2link.urdf and docker/skeletons/two_link.urdf from the host: both
#      must be already registered (--preload_samples and --skeleton of the manifest), then FK of
#      planar_2link against the closed form;
#   5. a crash (SIGKILL of the server's process) is restarted by podman (restartPolicy Always);
#   6. graceful stop: `podman pod stop -t <terminationGracePeriodSeconds>` (SIGTERM; exit 0, the
#      drain logged) — then `podman kube down`, and nothing of it may be left (pod, containers,
#      the emptyDir's volume). `podman kube down` alone SIGKILLs at once in podman 4.3 (exit 137,
#      no grace period), hence the stop first, as a kubelet would.
# The trap always runs `podman kube down` once the play started. Prints the timings.
# Needs an image built by scripts/docker-smoke.sh (it never builds one) and the host CLI.
# Env: KIN_IMAGE (default localhost/kinematics:smoke), KIN_KUBE_PORT (50161),
#      KIN_CLI (default build/bin/kinematics-cli), KIN_KUBE_SKIP_VALIDATE=1.
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$PWD
IMAGE=${KIN_IMAGE:-localhost/kinematics:smoke}
PORT=${KIN_KUBE_PORT:-50161}
CLI=${KIN_CLI:-$REPO/build/bin/kinematics-cli}
ADDR=127.0.0.1:$PORT
PLAYED=0
WORK=""

say() { echo "kube-play-test: $*"; }
fail() { echo "kube-play-test: FAIL: $*" >&2; exit 1; }
now_ms() { echo $(( $(date +%s%N) / 1000000 )); }

cleanup() {
  local rc=$?
  if [ "$PLAYED" = 1 ]; then
    if [ $rc -ne 0 ] && podman container exists "$CTR" 2>/dev/null; then
      echo "---- server log ($CTR) ----" >&2
      podman logs "$CTR" 2>&1 | tail -40 >&2 || true
    fi
    timeout 60 podman kube down "$PLAY" >/dev/null 2>&1 || echo "kube-play-test: podman kube down failed" >&2
  fi
  [ -z "$WORK" ] || rm -rf "$WORK"
  exit $rc
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

T0=$(now_ms)
[ "$(id -u)" -eq 0 ] || fail "run as root (podman)"
command -v podman >/dev/null || fail "no podman (bash ../shared/tools/container-base-images.sh installs it)"
podman image exists "$IMAGE" \
  || fail "no image $IMAGE: run scripts/docker-smoke.sh first (it builds it; this test never builds images)"
[ -x "$CLI" ] || fail "no host CLI at $CLI (build it: ninja -C build kinematics-cli, or set KIN_CLI)"
PY=/usr/bin/python3   # Debian's, with python3-yaml (scripts/kube-play-adapt.py)
if ! "$PY" -c 'import yaml' 2>/dev/null; then
  say "installing Debian's python3-yaml (scripts/kube-play-adapt.py)"
  apt-get -o DPkg::Lock::Timeout=600 update -qq
  DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600 install -y -qq python3-yaml >/dev/null
fi

# ---- 0. offline validation ---------------------------------------------------------------------
if [ "${KIN_KUBE_SKIP_VALIDATE:-0}" != 1 ]; then
  v0=$(now_ms)
  bash scripts/k8s-validate.sh
  validate_ms=$(( $(now_ms) - v0 ))
  say "manifests validated in ${validate_ms} ms"
else
  validate_ms=0
fi

# ---- 1. the adapted copy -----------------------------------------------------------------------
WORK=$(mktemp -d /tmp/kin-kube-play.XXXXXX)
PLAY=$WORK/play.yaml
"$PY" scripts/kube-play-adapt.py --image "$IMAGE" --port "$PORT" --out "$PLAY" \
  docker/k8s/deployment.yaml docker/k8s/service.yaml >"$WORK/meta" || fail "kube-play-adapt.py failed"
declare -A meta
while IFS='=' read -r key value; do meta[$key]=$value; done <"$WORK/meta"
POD=${meta[deployment]}-pod-0
CTR=$POD-${meta[container]}
GRACE=${meta[grace]}
say "adapted copy $PLAY: ${meta[changes]}"


# Nothing of ours may exist already (another run, a developer's pod); never removed here.
podman pod exists "$POD" && fail "a pod $POD already exists (podman kube down it first)"
podman volume exists tmp && fail "a podman volume 'tmp' exists: podman 4.3 makes the emptyDir 'tmp' a volume of that name and kube down would remove it"
if "$CLI" --server="$ADDR" --deadline_ms=500 health >/dev/null 2>&1; then
  fail "something already serves on $ADDR (set KIN_KUBE_PORT)"
fi

# ---- 2. play -----------------------------------------------------------------------------------
p0=$(now_ms)
PLAYED=1
timeout 60 podman kube play --network host "$PLAY" >"$WORK/play.out" 2> >(grep -v systemd >&2) \
  || { cat "$WORK/play.out"; fail "podman kube play failed"; }
play_ms=$(( $(now_ms) - p0 ))
pods=$(podman pod ps --filter "name=^${meta[deployment]}-pod-" --format '{{.Name}} {{.Status}}')
[ "$pods" = "$POD Running" ] || fail "expected the one pod '$POD Running', podman lists: ${pods:-nothing}"
say "podman kube play: pod $POD Running in ${play_ms} ms (manifest replicas ${meta[replicas]}, played 1)"

fmt='{{.Config.User}}|{{.HostConfig.ReadonlyRootfs}}|{{len .HostConfig.CapAdd}}|{{.HostConfig.SecurityOpt}}|{{.HostConfig.Memory}}|{{.HostConfig.NanoCpus}}|{{.HostConfig.RestartPolicy.Name}}|{{.HostConfig.NetworkMode}}'
IFS='|' read -r user ro capadd secopt mem cpus restart net < <(podman inspect "$CTR" --format "$fmt")
[ "$user" = "${meta[user]}" ] || fail "runs as $user, the manifest says runAsUser:runAsGroup ${meta[user]}"
[ "$ro" = true ] || fail "root filesystem not read-only"
capdrop=$(podman inspect "$CTR" --format '{{len .HostConfig.CapDrop}}')
[ "$capadd" = 0 ] || fail "capabilities added: $capadd"
[ "$capdrop" -ge 10 ] || fail "capabilities not all dropped ($capdrop dropped)"
grep -q no-new-privileges <<<"$secopt" || fail "allowPrivilegeEscalation: false not applied ($secopt)"
[ "$mem" = "${meta[mem_bytes]}" ] || fail "memory limit $mem bytes, the manifest says ${meta[mem_bytes]}"
[ "$cpus" = "${meta[nano_cpus]}" ] || fail "CPU limit $cpus nano-CPUs, the manifest says ${meta[nano_cpus]}"
[ "$restart" = always ] || fail "restart policy $restart, a Deployment's pods restart always"
[ "$net" = host ] || fail "network mode $net (expected host)"
# The kernel's view of the server process (seccompProfile RuntimeDefault, capabilities, no_new_privs).
spid=$(podman inspect "$CTR" --format '{{.State.Pid}}')
status=$(cat "/proc/$spid/status")
grep -q $'^Seccomp:\t2' <<<"$status" || fail "the server runs without a seccomp filter"
grep -q $'^CapEff:\t0000000000000000' <<<"$status" || fail "the server has effective capabilities"
grep -q $'^NoNewPrivs:\t1' <<<"$status" || fail "the server may gain privileges"
say "container $CTR: uid:gid $user, read-only root, seccomp filter, no capabilities, no-new-privileges, $(( mem >> 20 )) MiB / $(( cpus / 1000000 )) mCPU, restart $restart"

# ---- 3. readiness and liveness -----------------------------------------------------------------
wait_serving() {  # $1 = limit in seconds; sets out
  local deadline=$(( $(date +%s) + $1 ))
  until out=$("$CLI" --server="$ADDR" --deadline_ms=1000 --compact health 2>&1) \
        && grep -q '"SERVING"' <<<"$out"; do
    [ "$(date +%s)" -lt "$deadline" ] || fail "health not SERVING within $1 s (last: $out)"
    sleep 0.2
  done
}
wait_serving 30
ready_ms=$(( $(now_ms) - p0 ))
say "ready: host CLI health on $ADDR: $out, ${ready_ms} ms after kube play started"
hc=$(podman inspect "$CTR" --format '{{if .Config.Healthcheck}}{{join .Config.Healthcheck.Test " "}}{{end}}')
[ -n "$hc" ] || fail "podman made no healthcheck of the livenessProbe"
h0=$(now_ms)
timeout 20 podman healthcheck run "$CTR" 2> >(grep -v systemd >&2) || fail "podman healthcheck run (the livenessProbe) failed"
[ "$(podman inspect "$CTR" --format '{{.State.Health.Status}}')" = healthy ] || fail "podman does not say healthy"
say "liveness: podman healthcheck '$hc' -> healthy in $(( $(now_ms) - h0 )) ms"

# ---- 4. registration and FK from the host ------------------------------------------------------
f0=$(now_ms)
reg_id() {  # $1 = file; prints the id, requires already_registered
  local reg
  reg=$("$CLI" --server="$ADDR" --deadline_ms=5000 --compact register "$1")
  python3 -c 'import json,sys; d=json.loads(sys.argv[1]); assert d["already_registered"] is True, d; print(d["info"]["skeleton_id"])' "$reg" \
    || fail "register $1: $reg (expected already_registered: the manifest preloads it)"
}
id=$(reg_id samples/planar_2link.urdf)
id2=$(reg_id docker/skeletons/two_link.urdf)
say "samples/planar_2link.urdf: id ${id:0:16}... already registered (--preload_samples); two_link.urdf: ${id2:0:16}... (--skeleton)"
fk=$("$CLI" --server="$ADDR" --deadline_ms=5000 --compact fk --skeleton_id="$id" --q='[0.3,-1.1]' --frames=tip)
python3 - "$fk" <<'EOF' || fail "FK answer wrong: $fk"
import json, math, sys
d = json.loads(sys.argv[1])
x, y, z = d["poses"][0:3]
q1, q2 = 0.3, -1.1
ex, ey = math.cos(q1) + math.cos(q1 + q2), math.sin(q1) + math.sin(q1 + q2)   # l1 = l2 = 1 m
assert d["frames"] == ["tip"] and d["num_configurations"] == 1, d
assert abs(x - ex) < 1e-9 and abs(y - ey) < 1e-9 and abs(z) < 1e-9, (x, y, z, ex, ey)
print("kube-play-test: FK planar_2link tip at q=[0.3,-1.1]: (%.12f, %.12f, %.1g) = closed form" % (x, y, z))
EOF
fk_ms=$(( $(now_ms) - f0 ))

# ---- 5. crash -> restart -----------------------------------------------------------------------
c0=$(now_ms)
pid=$(podman inspect "$CTR" --format '{{.State.Pid}}')
[ "$pid" -gt 1 ] || fail "no server pid ($pid)"
kill -KILL "$pid"
deadline=$(( $(date +%s) + 20 ))
until [ "$(podman inspect "$CTR" --format '{{.RestartCount}}')" -ge 1 ]; do
  [ "$(date +%s)" -lt "$deadline" ] || fail "podman did not restart the killed server within 20 s"
  sleep 0.2
done
wait_serving 20
restart_ms=$(( $(now_ms) - c0 ))
say "crash: SIGKILL of pid $pid -> restarted by podman, SERVING again in ${restart_ms} ms"

# ---- 6. graceful stop, kube down -----------------------------------------------------------------
s0=$(now_ms)
timeout $(( GRACE + 10 )) podman pod stop -t "$GRACE" "$POD" >/dev/null 2> >(grep -v systemd >&2) || fail "podman pod stop failed"
stop_ms=$(( $(now_ms) - s0 ))
code=$(podman inspect "$CTR" --format '{{.State.ExitCode}}')
[ "$code" = 0 ] || fail "server exit status $code after SIGTERM (expected 0)"
logs=$(podman logs "$CTR" 2>&1)
grep -q "stopping on signal 15" <<<"$logs" || fail "no 'stopping on signal 15' in the server log"
grep -q "stopped after" <<<"$logs" || fail "no 'stopped after' (end of the drain) in the server log"
[ "$stop_ms" -lt $(( GRACE * 1000 )) ] || fail "stop took ${stop_ms} ms, not within terminationGracePeriodSeconds $GRACE"
say "SIGTERM (pod stop -t $GRACE): exit 0 in ${stop_ms} ms; $(grep 'stopped after' <<<"$logs" | tail -1 | sed 's/.*kinematics-server: //')"
# The manifest's preStop hook (sleep N) would make the stop last > N s: podman 4.3 does not run it.
if [ "${meta[prestop]}" -gt 0 ] && [ "$stop_ms" -lt $(( meta[prestop] * 1000 )) ]; then
  say "(its preStop 'sleep ${meta[prestop]}' did not run: podman 4.3 ignores lifecycle hooks)"
fi
d0=$(now_ms)
timeout 60 podman kube down "$PLAY" >/dev/null 2> >(grep -v systemd >&2) || fail "podman kube down failed"
down_ms=$(( $(now_ms) - d0 ))
PLAYED=0
left=$(podman pod ps --filter "name=^${meta[deployment]}-pod-" --format '{{.Name}}')
[ -z "$left" ] || fail "pods left after kube down: $left"
podman container exists "$CTR" && fail "container $CTR left after kube down"
[ -z "$(podman ps -a --filter "name=^${POD}" --format '{{.Names}}')" ] || fail "containers of $POD left"
podman volume exists tmp && fail "the emptyDir's volume 'tmp' left after kube down"
if "$CLI" --server="$ADDR" --deadline_ms=500 health >/dev/null 2>&1; then
  fail "something still serves on $ADDR after kube down"
fi
say "podman kube down in ${down_ms} ms: no pod, container or volume left, $ADDR closed"

total_ms=$(( $(now_ms) - T0 ))
say "timings (ms): validate ${validate_ms}, play ${play_ms}, ready ${ready_ms}, register+FK ${fk_ms}, crash-restart ${restart_ms}, stop ${stop_ms}, down ${down_ms}, total ${total_ms}"
echo "kube-play-test: 1 passed, 0 failed"
